//! A funnel meshed from an STL file: `examples/data/funnel.stl` (a binary STL in millimetres, as a
//! CAD export would be: a cone frustum of 96 facets, top radius 60 mm, outlet radius 12 mm, 60 mm
//! tall, walls 38.7 deg from vertical) is read with a unit scale of 0.001 m/mm, and 300 glass beads
//! (radius 2.5 mm) rained into it drain through the outlet onto a floor 80 mm below. Prints the
//! mesh statistics and the mass that has passed the outlet over time; writes a VTK series with the
//! mesh (`target/examples/stl_funnel/funnel.pvd`).
//!
//! Run: `cargo run --release --example stl_funnel`

use dem::dem_walls::{read_stl, MeshWall, StlOptions};
use dem::prelude::*;
use dem_io::{CellTag, PolyMesh, VtkSeries};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::Path::new("target/examples/stl_funnel");
    std::fs::create_dir_all(out)?;
    let stl = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/funnel.stl");
    let mesh = Arc::new(read_stl(
        &stl,
        &StlOptions {
            scale: 1e-3,
            ..StlOptions::default()
        },
    )?);
    let s = mesh.stats();
    println!(
        "funnel.stl: {} triangles, {} open edges, {} degenerate removed",
        s.elements, s.open_edges, s.degenerate_removed
    );
    let mut mats = MaterialTable::new();
    let glass = mats.add(
        Material::new("glass", 2500.0)?
            .with_friction(0.3)?
            .with_restitution(0.5)?,
    )?;
    let config = WorldConfig::<D3> {
        local_damping: Some(LocalDamping::new(0.1)?),
        ..WorldConfig::default()
    };
    let mut world = World::new(LinearSpringDashpot::new(), mats, config)?;
    world.add_mesh_wall(MeshWall::<D3>::new(mesh.clone(), glass)?)?;
    world.add_wall(Wall::new(
        WallShape::plane(DVec3::new(0.0, 0.0, -0.08), DVec3::Z)?,
        glass,
    ))?;
    for k in 0..300 {
        let (a, l) = (k as f64 * 2.39996, (k / 30) as f64); // golden-angle spiral, 30 per layer
        let rho = 0.008 + 0.03 * ((k % 30) as f64 / 30.0).sqrt();
        world.add_ball(
            DVec3::new(rho * a.cos(), rho * a.sin(), 0.07 + 0.0055 * l),
            DVec3::ZERO,
            0.0025,
            glass,
        )?;
    }
    let mut series = VtkSeries::new(out, "funnel")?;
    let mut walls_mesh = PolyMesh::new();
    walls_mesh.add_triangles(
        CellTag::wall(1, DVec3::ZERO),
        mesh.vertices(),
        mesh.elements(),
    )?;
    let (frames, total) = (40, world.particles.total_mass());
    let steps = (1.5 / frames as f64 / world.dt()?) as u64;
    for f in 0..frames {
        series.write_frame_with_mesh(world.time(), &world.particles, &world.walls, &walls_mesh)?;
        world.run(steps)?;
        let below: f64 = (0..world.particles.len())
            .filter(|&i| world.particles.position[i].z < 0.0)
            .map(|i| world.particles.mass[i])
            .sum();
        if f % 8 == 7 {
            println!(
                "t = {:.2} s: {:.0} % of the beads have passed the outlet",
                world.time(),
                100.0 * below / total
            );
        }
    }
    println!("VTK series: {}", series.pvd_path().display());
    Ok(())
}
