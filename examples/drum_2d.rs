//! A 2D rotating drum of corn: 150 tear-drop clumps (two discs each, the paper's corn) tumble in
//! a drum of 150 mm radius, a closed 64-segment polyline turning at 2 rad/s (about 19 rpm).
//! Prints how far the drum carries the bed up: the angle of the line from the drum axis to the
//! bed's centre of mass (0 deg at rest at the bottom). With the corn's low wall friction (0.12)
//! on a smooth drum the bed mostly slips (a few degrees); real drums have lifters. Writes a
//! VTK series (`target/examples/drum_2d/drum.pvd`; the `body` field colours each kernel).
//!
//! Run: `cargo run --release --example drum_2d`

use dem::dem_clump::builtin;
use dem::dem_clump::generate::{
    generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
};
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem::prelude::*;
use dem_io::VtkSeries;
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let depth = 0.1; // out-of-plane thickness of the slice, m
    let mut mats = MaterialTable::new();
    let corn = mats.add(
        Material::new("corn", 855.0)?
            .with_stiffness(450e3, 450e3)?
            .with_friction(0.12)?,
    )?;
    let config = WorldConfig::<D2> {
        depth,
        local_damping: Some(LocalDamping::new(0.2)?),
        ..WorldConfig::default()
    };
    let mut world = World::new(LinearSpringDashpot::new(), mats, config)?;
    let radius = 0.15;
    let rim: Vec<DVec2> = (0..64)
        .map(|k| DVec2::from_angle(k as f64 / 64.0 * std::f64::consts::TAU) * radius)
        .collect();
    let drum = MeshWall::<D2>::new(Arc::new(MeshGeometry::polyline_path(&rim, true)?), corn)?
        .with_motion(DVec2::ZERO, 2.0)?;
    world.add_mesh_wall(drum)?;
    let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
    let inside = Container::<D2>::Box {
        min: DVec2::new(-0.09, -0.11),
        max: DVec2::new(0.09, 0.05),
    };
    let mut settings = SampleSettings::new(855.0);
    settings.depth = depth;
    world.add_sample(
        &generate(&shapes, &inside, SampleTarget::Count(150), &settings)?,
        corn,
    )?;
    let mut series = VtkSeries::new("target/examples/drum_2d", "drum")?;
    let frames = 60;
    let steps_per_frame = (3.0 / frames as f64 / world.dt()?) as u64;
    for _ in 0..frames {
        series.write_frame(world.time(), &world.particles, &world.walls)?;
        world.run(steps_per_frame)?;
    }
    let bodies = world.clumps().bodies();
    let mass: f64 = bodies.iter().map(|b| b.mass).sum();
    let com = bodies.iter().map(|b| b.position * b.mass).sum::<DVec2>() / mass;
    println!(
        "after {:.1} s: {} kernels ({:.3} kg), bed centre of mass {:.1} deg from the bottom, against the rotation",
        world.time(),
        bodies.len(),
        mass,
        com.x.atan2(-com.y).to_degrees()
    );
    println!("VTK series: {}", series.pvd_path().display());
    Ok(())
}
