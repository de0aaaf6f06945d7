//! A ball launched sliding (speed v0, no spin) on a rough floor slides until its contact point
//! stops, then rolls. Rigid-body theory with Coulomb friction mu: sphere (I = 2/5 m r^2)
//! `t* = 2 v0 / (7 mu g)`, final speed `5 v0 / 7`; disc (I = 1/2 m r^2) `t* = v0 / (3 mu g)`,
//! final speed `2 v0 / 3`. Tolerance: 2 % on t* (the tangential spring takes a few contact
//! periods to load) and 1 % on the rolling speed.

mod common;
use common::material;
use dem::prelude::*;

fn run<D: Dim>(inertia_ratio: f64) {
    let (r, v0, mu, g, k) = (0.01, 1.0, 0.3, 9.81, 1e6);
    let mut mats = MaterialTable::new();
    let m = mats.add(material(k, mu, 0.3)).unwrap();
    let mut w = World::<D, LinearSpringDashpot>::new(
        LinearSpringDashpot::new(),
        mats,
        WorldConfig::default(),
    )
    .unwrap();
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, D::up()).unwrap(), m).rigid())
        .unwrap();
    let mass = 2500.0 * D::ball_volume(r, 1.0);
    let sink = mass * g / k; // static overlap on a rigid floor
    let x = D::vector(1.0, 0.0, 0.0);
    w.add_ball(D::up() * (r - sink), x * v0, r, m).unwrap();
    let dt = w.dt().unwrap();
    let t_star = v0 / ((1.0 + 1.0 / inertia_ratio) * mu * g);
    let v_roll = v0 / (1.0 + inertia_ratio);
    let mut t_stick = None;
    while w.time() < 2.0 * t_star {
        w.step().unwrap();
        let p = &w.particles;
        // contact point velocity along x: v + (omega x (-r up)) . x
        let vc = (p.velocity[0] + D::ang_cross(p.omega[0], D::up() * -r)).dot(x);
        if t_stick.is_none() && vc.abs() < 1e-3 * v0 {
            t_stick = Some(w.time());
        }
    }
    let t_stick = t_stick.expect("never rolled");
    assert!(
        (t_stick - t_star).abs() < 0.02 * t_star,
        "{}D: t* {t_stick} vs {t_star}",
        D::N
    );
    let v = w.particles.velocity[0].dot(x);
    assert!(
        (v - v_roll).abs() < 0.01 * v_roll,
        "{}D: rolling speed {v} vs {v_roll}",
        D::N
    );
    let _ = dt;
}

#[test]
fn sphere_starts_rolling_at_two_sevenths() {
    // 1 / (1 + 1/(2/5)) -> t* = 2 v0 / (7 mu g); v = v0 / (1 + 2/5) = 5/7 v0
    run::<D3>(0.4);
}

#[test]
fn disc_starts_rolling_at_one_third() {
    // I = 1/2 m r^2: t* = 2 v0 / (3 * 2 mu g) = v0 / (3 mu g); v = 2/3 v0
    run::<D2>(0.5);
}
