//! A 3D hopper of spheres: 192 glass beads rain into an inverted pyramid of four plane walls
//! inclined 30 degrees from vertical, closed by a gate (a floor plane) at its 6 cm wide throat,
//! and settle. Prints how much of the weight the gate carries (the inclined walls take the
//! rest, as Janssen's arching predicts) and writes a VTK series to open in ParaView
//! (`target/examples/hopper_3d/hopper.pvd`: Glyph, sphere, scale by `radius_m`, factor 2).
//!
//! Planes make only convex containers, so the gate cannot open into an outlet; discharge
//! needs mesh walls (see the STL funnel example of the mesh issue).
//!
//! Run: `cargo run --release --example hopper_3d`

use dem::prelude::*;
use dem_io::VtkSeries;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut mats = MaterialTable::new();
    let glass = mats.add(
        Material::new("glass beads", 2500.0)?
            .with_friction(0.4)?
            .with_restitution(0.5)?,
    )?;
    let config = WorldConfig::<D3> {
        local_damping: Some(LocalDamping::new(0.3)?),
        ..WorldConfig::default()
    };
    let mut world = World::new(LinearSpringDashpot::new(), mats, config)?;
    let (half_throat, tilt) = (0.03, 30f64.to_radians());
    world.add_wall(Wall::new(WallShape::plane(DVec3::ZERO, DVec3::Z)?, glass))?; // the gate
    for side in [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y] {
        // through the throat's edge, leaning outwards; the normal points into the hopper
        let normal = -side * tilt.cos() + DVec3::Z * tilt.sin();
        world.add_wall(Wall::new(
            WallShape::plane(side * half_throat, normal)?,
            glass,
        ))?;
    }
    let r = 0.004;
    for k in 0..192 {
        let (i, j, l) = (k % 8, (k / 8) % 8, k / 64);
        let jitter = 0.0005 * ((k * 7) % 3) as f64;
        let x = DVec3::new(i as f64 - 3.5, j as f64 - 3.5, 0.0) * 0.0095;
        world.add_ball(
            x + DVec3::new(jitter, 0.0, 0.03 + 0.0095 * l as f64),
            DVec3::ZERO,
            r,
            glass,
        )?;
    }
    let mut series = VtkSeries::new("target/examples/hopper_3d", "hopper")?;
    let frames = 40;
    let steps_per_frame = (1.0 / frames as f64 / world.dt()?) as u64;
    for _ in 0..frames {
        series.write_frame(world.time(), &world.particles, &world.walls)?;
        world.run(steps_per_frame)?;
    }
    series.write_frame(world.time(), &world.particles, &world.walls)?;
    let weight = world.particles.total_mass() * 9.81;
    let top = world
        .particles
        .position
        .iter()
        .map(|x| x.z)
        .fold(0.0, f64::max);
    println!(
        "after {:.2} s: the gate carries {:.1} % of the {weight:.3} N weight; highest centre {:.1} mm",
        world.time(),
        100.0 * -world.walls[0].force.z / weight,
        top * 1e3
    );
    println!("VTK series: {}", series.pvd_path().display());
    Ok(())
}
