//! The rigid-body integrator on a torque-free asymmetric body (`dem_integrator::RigidBody`, NO_SQUISH
//! free rotation), against the analytic solution of Euler's equations in Jacobi elliptic functions
//! (`dem_clump::euler`, Landau & Lifshitz, Mechanics, section 37).

use dem::dem_clump::euler::TorqueFreeSolution;
use dem::dem_integrator::RigidBody;
use dem::prelude::*;

fn body(inertia: [f64; 3], w_body: [f64; 3], q: DQuat) -> RigidBody<D3> {
    let i = DVec3::from(inertia);
    let mut b = RigidBody::<D3>::new(1.0, i, DVec3::ZERO, q).unwrap();
    b.angular_momentum = q * (i * DVec3::from(w_body));
    b
}

fn step(b: &mut RigidBody<D3>, dt: f64) {
    b.kick(0.5 * dt);
    b.drift(dt);
    b.kick(0.5 * dt);
}

fn w_body(b: &RigidBody<D3>) -> DVec3 {
    b.orientation.inverse() * b.omega()
}

/// Largest |w_body - w_exact| over `t_end` seconds at step `dt`.
fn max_error(inertia: [f64; 3], w0: [f64; 3], dt: f64, t_end: f64) -> f64 {
    let q0 = DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 0.8);
    let exact = TorqueFreeSolution::new(inertia, w0).unwrap();
    let mut b = body(inertia, w0, q0);
    let n = (t_end / dt).round() as u64;
    let mut worst: f64 = 0.0;
    for k in 1..=n {
        step(&mut b, dt);
        let e = DVec3::from(exact.omega(k as f64 * dt));
        worst = worst.max((w_body(&b) - e).length());
    }
    worst
}

/// An asymmetric body (I = 1, 2, 3 kg m^2) tumbling from w = (0.5, 1.5, 1) rad/s for 10 s at dt = 1e-3 s:
/// the world angular momentum is conserved to round-off (1e-13 relative: every sub-step is an exact rotation
/// of the body-frame momentum), the kinetic energy to the scheme's bounded O(dt^2) error (1e-6 relative,
/// measured 2e-7), and the body-frame angular velocity follows the analytic solution (5e-4 rad/s).
#[test]
fn conserves_momentum_and_energy_and_follows_euler() {
    let (inertia, w0) = ([1.0, 2.0, 3.0], [0.5, 1.5, 1.0]);
    let mut b = body(inertia, w0, DQuat::from_rotation_y(0.3));
    let (l0, e0) = (b.angular_momentum, b.kinetic_energy());
    let mut worst_e: f64 = 0.0;
    let mut worst_l: f64 = 0.0;
    for _ in 0..10_000 {
        step(&mut b, 1e-3);
        worst_e = worst_e.max((b.kinetic_energy() / e0 - 1.0).abs());
        worst_l = worst_l.max((b.angular_momentum - l0).length() / l0.length());
    }
    // world L from the state's own angular velocity, not the stored momentum: q I q^-1 w
    let l_from_w = b.orientation * (DVec3::from(inertia) * w_body(&b));
    assert!(
        (l_from_w - l0).length() < 1e-13 * l0.length() * 10.0,
        "{l_from_w} vs {l0}"
    );
    assert!(worst_l < 1e-13, "momentum drift {worst_l:e}");
    assert!(worst_e < 1e-6, "energy error {worst_e:e}");
    let err = max_error(inertia, w0, 1e-3, 10.0);
    assert!(err < 5e-4, "max |w - w_exact| = {err:e} rad/s");
}

/// Second order: the largest error over 5 s falls by 4 (3.6 to 4.4) each time dt halves (4e-3, 2e-3, 1e-3 s).
#[test]
fn error_falls_fourfold_per_halving_of_dt() {
    let (inertia, w0) = ([1.0, 2.0, 3.0], [0.5, 1.5, 1.0]);
    let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&dt| max_error(inertia, w0, dt, 5.0))
        .collect();
    for k in 0..2 {
        let ratio = e[k] / e[k + 1];
        assert!((3.6..4.4).contains(&ratio), "errors {e:?}: ratio {ratio}");
    }
}

/// Rotation near the intermediate axis is unstable (the tennis-racket theorem): started at w = (0.01, 2, 0.01)
/// rad/s it flips, w2 reaching -2 within the analytic period (about 11 s here), and it follows the analytic
/// flip (1e-3 rad/s). Near the largest axis, w = (0.01, 0.01, 2), w3 never changes sign.
#[test]
fn intermediate_axis_flips_and_largest_axis_is_stable() {
    let inertia = [1.0, 2.0, 3.0];
    let w0 = [0.01, 2.0, 0.01];
    let exact = TorqueFreeSolution::new(inertia, w0).unwrap();
    let period = exact.period();
    let mut b = body(inertia, w0, DQuat::IDENTITY);
    let dt = 1e-3;
    let mut min_w2 = f64::INFINITY;
    for _ in 0..(period / dt) as u64 {
        step(&mut b, dt);
        min_w2 = min_w2.min(w_body(&b).y);
    }
    assert!(
        min_w2 < -1.99,
        "w2 went down to {min_w2} only (period {period} s)"
    );
    assert!(max_error(inertia, w0, dt, period) < 1e-3);
    let mut b = body(inertia, [0.01, 0.01, 2.0], DQuat::IDENTITY);
    for _ in 0..20_000 {
        step(&mut b, dt);
        assert!(w_body(&b).z > 1.99);
    }
}
