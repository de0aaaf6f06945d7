//! Undamped Hertz impacts against Hertz theory (Johnson 1985, Sec. 11.4): contact duration
//! `t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)` and peak force `F = 4/3 E* sqrt(R*) d_max^(3/2)`,
//! `d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)`. Sphere on a rigid wall (`E* = E / (1 - nu^2)`)
//! and two identical spheres (`E* = E / (2 (1 - nu^2))`, `R* = R/2`, `m* = m/2`, closing speed 2v).
//! Tolerance: 1 % on duration and peak force at ~400 steps per contact. In 2D the library applies
//! the same point-contact law to the disc radii (see `dem_contact::HertzMindlin`), with the disc
//! mass set by its depth, so the same closed forms hold with the disc mass.

use dem::dem_contact::{hertz_contact_duration, hertz_max_force, DashpotSpec, HertzMindlin};
use dem::prelude::*;

fn run<D: Dim>(pair: bool) {
    let (r, v, young, nu, rho) = (0.01, 1.0, 1e8, 0.3, 2500.0);
    let mat = Material::new("h", rho)
        .unwrap()
        .with_elastic(young, nu)
        .unwrap();
    let mass = rho * D::ball_volume(r, 1.0);
    let (m_eff, r_eff, e_star, v_rel) = if pair {
        (
            mass / 2.0,
            r / 2.0,
            young / (2.0 * (1.0 - nu * nu)),
            2.0 * v,
        )
    } else {
        (mass, r, young / (1.0 - nu * nu), v)
    };
    let tc = hertz_contact_duration(m_eff, r_eff, e_star, v_rel);
    let fmax = hertz_max_force(m_eff, r_eff, e_star, v_rel);
    let dt = tc / 400.0;
    let mut mats = MaterialTable::new();
    let m = mats.add(mat).unwrap();
    let law = HertzMindlin::new().with_dashpot(DashpotSpec::None).unwrap();
    let mut w = World::<D, _>::new(law, mats, WorldConfig::zero_gravity()).unwrap();
    if pair {
        w.add_ball(D::up() * -r, D::up() * v, r, m).unwrap();
        w.add_ball(D::up() * r, D::up() * -v, r, m).unwrap();
    } else {
        let floor = WallShape::plane(D::Vector::ZERO, D::up()).unwrap();
        w.add_wall(Wall::new(floor, m).rigid()).unwrap();
        w.add_ball(D::up() * r, D::up() * -v, r, m).unwrap();
    }
    w.set_dt(dt).unwrap();
    let mut steps = 0u64;
    let mut peak: f64 = 0.0;
    loop {
        w.step().unwrap();
        let f = w.particles.force[if pair { 1 } else { 0 }].dot(D::up());
        if w.touching_pairs() + w.touching_wall_contacts() > 0 {
            steps += 1;
            peak = peak.max(f.abs());
        } else if steps > 0 {
            break;
        }
        assert!(steps < 100_000);
    }
    let dur = steps as f64 * dt;
    assert!(
        (dur - tc).abs() < 0.01 * tc,
        "pair={pair}: duration {dur} vs {tc}"
    );
    assert!(
        (peak - fmax).abs() < 0.01 * fmax,
        "pair={pair}: peak force {peak} vs {fmax}"
    );
    let e = w.particles.velocity[0].dot(D::up()).abs() / v;
    assert!((e - 1.0).abs() < 1e-3, "undamped Hertz restitution {e}");
}

#[test]
fn hertz_sphere_on_rigid_wall() {
    run::<D3>(false);
}

#[test]
fn hertz_sphere_sphere() {
    run::<D3>(true);
}

#[test]
fn hertz_disc_on_rigid_wall_2d() {
    run::<D2>(false);
}

#[test]
fn hertz_disc_disc_2d() {
    run::<D2>(true);
}
