//! Scene helpers shared by the validation tests.
#![allow(dead_code)]

use dem::dem_contact::{ContactLaw, DashpotSpec, LinearSpringDashpot};
use dem::prelude::*;

/// A material of density 2500 kg/m^3 with particle stiffness `k` (N/m) in both directions.
pub fn material(k: f64, friction: f64, restitution: f64) -> Material {
    Material::new("test", 2500.0)
        .unwrap()
        .with_stiffness(k, k)
        .unwrap()
        .with_friction(friction)
        .unwrap()
        .with_restitution(restitution)
        .unwrap()
}

/// A linear law that lets the dashpot pull (so the closed forms of the damped oscillator hold).
pub fn linear_tension() -> LinearSpringDashpot {
    LinearSpringDashpot::new()
        .with_tension(true)
        .with_dashpot(DashpotSpec::PairRestitution)
        .unwrap()
}

/// What one head-on impact measured.
#[derive(Debug, Clone, Copy)]
pub struct Impact {
    pub restitution: f64,
    pub duration: f64,
    pub max_overlap: f64,
    pub dt: f64,
}

/// One ball (radius `r`) hits a rigid floor (or, `pair = true`, a second identical ball coming
/// the other way) at normal speed `v`; no gravity. Steps of `dt` until separation.
pub fn impact<D: Dim, L: ContactLaw<D>>(
    law: L,
    mat: Material,
    r: f64,
    v: f64,
    dt: f64,
    pair: bool,
) -> Impact {
    let mut mats = MaterialTable::new();
    let m = mats.add(mat).unwrap();
    let cfg = WorldConfig::<D> {
        skin: Some(0.1 * r),
        ..WorldConfig::<D>::zero_gravity()
    };
    let mut w = World::<D, L>::new(law, mats, cfg).unwrap();
    let up = D::up();
    if pair {
        // exactly touching at t = 0, closing at 2v
        w.add_ball(up * -r, up * v, r, m).unwrap();
        w.add_ball(up * r, up * -v, r, m).unwrap();
    } else {
        w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, up).unwrap(), m).rigid())
            .unwrap();
        w.add_ball(up * r, up * -v, r, m).unwrap();
    }
    w.set_dt(dt).unwrap();
    w.prepare().unwrap();
    let mut touching_steps = 0u64;
    let mut max_overlap: f64 = 0.0;
    for _ in 0..10_000_000u64 {
        w.step().unwrap();
        let p = &w.particles;
        let overlap = if pair {
            2.0 * r - (p.position[1] - p.position[0]).length()
        } else {
            r - p.position[0].dot(up)
        };
        max_overlap = max_overlap.max(overlap);
        let touching = w.touching_pairs() + w.touching_wall_contacts() > 0;
        if touching {
            touching_steps += 1;
        } else if touching_steps > 0 {
            break;
        }
    }
    let vout = w.particles.velocity[0].dot(up);
    Impact {
        restitution: vout.abs() / v,
        duration: touching_steps as f64 * dt,
        max_overlap,
        dt,
    }
}

/// A seeded uniform generator on [0, 1) (a 64-bit LCG, the top 53 bits): the tests' jitter, the same
/// numbers on every platform.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}
