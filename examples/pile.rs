//! A first scene: a column of balls rains onto a floor between two side walls and settles,
//! once as 2D discs (0.05 m deep) and once as 3D spheres, from the same generic function.
//!
//! Run: `cargo run --release --example pile`

use dem::prelude::*;

/// Drops `n` balls of radius 5 mm in a column, runs `seconds` of simulated time with PFC local
/// damping 0.7, and returns (height of the highest ball centre, coordination number).
fn pile<D: Dim>(n: usize, seconds: f64) -> Result<(f64, f64), SimulationError> {
    let mut mats = MaterialTable::new();
    let glass = mats.add(
        Material::new("glass beads", 2500.0)?
            .with_stiffness(1e5, 1e5)?
            .with_friction(0.5)?
            .with_restitution(0.5)?,
    )?;
    let config = WorldConfig::<D> {
        local_damping: Some(LocalDamping::new(0.7)?),
        depth: 0.05,
        ..WorldConfig::default()
    };
    let mut world = World::new(LinearSpringDashpot::new(), mats, config)?;
    let (x, up) = (D::vector(1.0, 0.0, 0.0), D::up());
    world.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, up)?, glass))?;
    world.add_wall(Wall::new(WallShape::plane(x * -0.03, x)?, glass))?;
    world.add_wall(Wall::new(WallShape::plane(x * 0.03, -x)?, glass))?;
    for k in 0..n {
        // a zig-zag column, 11 mm apart vertically, so no two balls start overlapping
        let side = if k % 2 == 0 { -0.01 } else { 0.01 };
        world.add_ball(
            x * side + up * (0.006 + 0.011 * k as f64),
            D::Vector::ZERO,
            0.005,
            glass,
        )?;
    }
    let steps = (seconds / world.dt()?).ceil() as u64;
    world.run(steps)?;
    let top = world
        .particles
        .position
        .iter()
        .map(|p| p.dot(up))
        .fold(f64::MIN, f64::max);
    Ok((top, world.coordination_number()))
}

fn main() -> Result<(), SimulationError> {
    let (h2, z2) = pile::<D2>(40, 1.0)?;
    println!(
        "2D discs:   top centre at {:.4} m, coordination number {z2:.2}",
        h2
    );
    let (h3, z3) = pile::<D3>(40, 1.0)?;
    println!(
        "3D spheres: top centre at {:.4} m, coordination number {z3:.2}",
        h3
    );
    Ok(())
}
