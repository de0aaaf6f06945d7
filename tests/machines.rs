//! Rigid bodies, ropes, constraints and servo walls against closed forms.

mod common;
use common::material;
use dem::prelude::*;
use dem::{AxisConstraint, Body, Rope, Servo, ServoTarget, WallRef};
use dem_integrator::RigidBody;
use glam::{DQuat, DVec3};

fn empty<D: Dim>() -> World<D, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    mats.add(material(1e5, 0.0, 1.0)).unwrap();
    let mut w = World::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
    w.set_dt(1e-3).unwrap();
    w
}

/// Free fall of a body: velocity Verlet integrates a constant force exactly, so
/// z = z0 - g t^2 / 2 to round-off (1e-12 m) after 1 s.
fn free_fall<D: Dim>(inertia: D::AngVector, q: D::Rotation) {
    let mut w = empty::<D>();
    let b = RigidBody::new(2.0, inertia, D::up(), q).unwrap();
    w.add_body(Body::new(b), &[]).unwrap();
    w.run(1000).unwrap();
    let z = w.bodies()[0].state.position.dot(D::up());
    assert!((z - (1.0 - 0.5 * 9.81)).abs() < 1e-12, "{}D: z = {z}", D::N);
}

#[test]
fn body_free_fall() {
    free_fall::<D2>(0.1, 0.3);
    free_fall::<D3>(DVec3::new(0.1, 0.2, 0.3), DQuat::from_rotation_x(0.3));
}

/// A constrained body: dragged at 10 mm/s along x (the 2D bucket of section 5.1), free
/// vertically, rotation locked, under gravity, a side force and a torque. It must move only
/// along its free axis: x = 0.01 t exactly, z = -g t^2 / 2 (1e-12 m), no rotation at all.
#[test]
fn constrained_body_moves_only_along_free_axes() {
    let mut w = empty::<D3>();
    let mut body =
        Body::new(RigidBody::new(1.0, DVec3::ONE, DVec3::ZERO, DQuat::IDENTITY).unwrap());
    body.axes = [
        AxisConstraint::Velocity(0.01),
        AxisConstraint::Fixed,
        AxisConstraint::Free,
    ];
    body.rotation_locked = true;
    body.external_force = DVec3::new(5.0, 3.0, 0.0);
    body.external_torque = DVec3::new(1.0, -2.0, 0.5);
    w.add_body(body, &[]).unwrap();
    w.run(1000).unwrap();
    let s = &w.bodies()[0].state;
    assert!((s.position.x - 0.01).abs() < 1e-12, "x {}", s.position.x);
    assert_eq!(s.position.y, 0.0);
    assert!(
        (s.position.z + 0.5 * 9.81).abs() < 1e-12,
        "z {}",
        s.position.z
    );
    assert_eq!(s.orientation, DQuat::IDENTITY);
    let mut w2 = empty::<D2>();
    let mut body = Body::new(RigidBody::new(1.0, 1.0, glam::DVec2::ZERO, 0.0).unwrap());
    body.axes[0] = AxisConstraint::Velocity(0.01);
    body.rotation_locked = true;
    body.external_torque = 3.0;
    w2.add_body(body, &[]).unwrap();
    w2.run(1000).unwrap();
    let s = &w2.bodies()[0].state;
    assert!((s.position.x - 0.01).abs() < 1e-12);
    assert!((s.position.y + 0.5 * 9.81).abs() < 1e-12);
    assert_eq!(s.orientation, 0.0);
}

/// A point-like body on a stiff rope is a pendulum: period
/// `T = 2 pi sqrt(l/g) (1 + theta0^2/16 + 11 theta0^4/3072)` (large-amplitude series), with
/// `l` the rope's static length. Tolerance 2e-4 relative on the mean of three periods.
#[test]
fn pendulum_on_a_rope_follows_the_analytic_period() {
    let mut w = empty::<D3>();
    w.set_dt(1e-4).unwrap();
    let (m, k, l0, th): (f64, f64, f64, f64) = (1.0, 1e6, 1.0, 0.05);
    let l = l0 + m * 9.81 / k;
    let anchor = DVec3::new(0.0, 0.0, 1.0);
    let x0 = anchor + DVec3::new(th.sin(), 0.0, -th.cos()) * l;
    let mut body = Body::new(RigidBody::new(m, DVec3::splat(1e-3), x0, DQuat::IDENTITY).unwrap());
    body.ropes
        .push(Rope::new(DVec3::ZERO, anchor, k, l0).unwrap());
    w.add_body(body, &[]).unwrap();
    let mut crossings = Vec::new();
    let mut prev = x0.x;
    for _ in 0..70_000 {
        w.step().unwrap();
        let x = w.bodies()[0].state.position.x;
        if prev > 0.0 && x <= 0.0 {
            crossings.push(w.time() - 1e-4 * x / (x - prev));
        }
        prev = x;
    }
    assert!(crossings.len() >= 4);
    let period = (crossings[3] - crossings[0]) / 3.0;
    let expect = std::f64::consts::TAU
        * (l / 9.81).sqrt()
        * (1.0 + th * th / 16.0 + 11.0 * th.powi(4) / 3072.0);
    assert!(
        ((period - expect) / expect).abs() < 2e-4,
        "period {period} vs {expect}"
    );
    assert!(w.bodies()[0].ropes[0].tension > 0.0);
}

/// A slack rope does not push, and a winch reeling in lifts the body: after the rope goes taut
/// the body rises at the winch speed (steady state: tension = weight, stretch constant).
#[test]
fn rope_is_tension_only_and_winch_lifts() {
    let mut w = empty::<D2>();
    w.set_dt(1e-4).unwrap();
    let anchor = glam::DVec2::new(0.0, 2.0);
    let mut body = Body::new(RigidBody::new(1.0, 1.0, glam::DVec2::ZERO, 0.0).unwrap());
    // rest length 2.5 > distance 2: slack, the body falls freely for a while
    body.ropes.push(
        Rope::new(glam::DVec2::ZERO, anchor, 1e5, 2.5)
            .unwrap()
            .with_damping(600.0)
            .unwrap()
            .with_winch(-0.2)
            .unwrap(),
    );
    w.add_body(body, &[]).unwrap();
    w.run(1000).unwrap();
    let y = w.bodies()[0].state.position.y;
    assert!(
        (y + 0.5 * 9.81 * 0.01).abs() < 1e-9,
        "slack: free fall, y {y}"
    );
    w.run(60_000).unwrap();
    let v = w.bodies()[0].state.velocity.y;
    assert!((v - 0.2).abs() < 1e-3, "rising at the winch speed: {v}");
    let t = w.bodies()[0].ropes[0].tension;
    assert!((t - 9.81).abs() < 1e-2 * 9.81, "tension {t}");
}

/// A PFC servo wall on a 4 x 4 square lattice of discs between a floor and two side walls
/// (no gravity): it must reach the target stress and hold it within 1 % (the floor then
/// carries the same force, checked too).
#[test]
fn servo_wall_holds_target_stress_on_a_bed() {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.3, 0.5)).unwrap();
    let cfg = WorldConfig::<D2> {
        depth: 0.01,
        local_damping: Some(LocalDamping::new(0.7).unwrap()),
        ..WorldConfig::zero_gravity()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let r = 0.005;
    let width = 8.0 * r;
    use glam::DVec2;
    let floor = w
        .add_wall(Wall::new(
            WallShape::plane(DVec2::ZERO, DVec2::Y).unwrap(),
            m,
        ))
        .unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(DVec2::ZERO, DVec2::X).unwrap(),
        m,
    ))
    .unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(DVec2::new(width, 0.0), -DVec2::X).unwrap(),
        m,
    ))
    .unwrap();
    let top = w
        .add_wall(Wall::new(
            WallShape::plane(DVec2::new(0.0, 8.0 * r + 5e-4), -DVec2::Y).unwrap(),
            m,
        ))
        .unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let x = DVec2::new(r + 2.0 * r * i as f64, r + 2.0 * r * j as f64);
            w.add_ball(x, DVec2::ZERO, r, m).unwrap();
        }
    }
    let stress = 1e4;
    let area = width * 0.01;
    let servo = Servo::new(
        vec![WallRef::Plain(top)],
        -DVec2::Y,
        ServoTarget::Stress { stress, area },
        0.05,
    )
    .unwrap();
    w.add_servo(servo).unwrap();
    w.run(10_000).unwrap();
    let target = stress * area;
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        w.step().unwrap();
        let top_f = w.servos()[0].measured;
        let floor_f = -w.walls[floor].force.y;
        worst = worst
            .max(((top_f - target) / target).abs())
            .max(((floor_f - target) / target).abs());
    }
    assert!(worst < 0.01, "servo error {worst:e} (target {target} N)");
}
