//! Rolling resistance (Ai et al. 2011, type A) end to end: a ball rolling without slip on a
//! floor feels the constant torque `mu_r r m g` against its spin and decelerates uniformly at
//! `a = mu_r g r^2 / (k r^2 + r^2) = mu_r g / (1 + k)` with `I = k m r^2`: sphere `5/7 mu_r g`,
//! disc `2/3 mu_r g` (rigid-body mechanics of rolling). Tolerance 2 % on the speed lost in 0.1 s.
//! Without the wrapper the same ball keeps its speed (to 1e-3 relative).

mod common;
use common::material;
use dem::dem_contact::{ContactLaw, RollingResistance};
use dem::prelude::*;

fn roll<D: Dim, L: ContactLaw<D>>(law: L, mu_r: f64) -> (f64, f64) {
    let (r, v0, kn) = (0.01, 0.5, 1e6);
    let mut mats = MaterialTable::new();
    let mat = material(kn, 0.5, 0.3).with_rolling_friction(mu_r).unwrap();
    let m = mats.add(mat).unwrap();
    let mut w = World::<D, L>::new(law, mats, WorldConfig::default()).unwrap();
    let floor = WallShape::plane(D::Vector::ZERO, D::up()).unwrap();
    w.add_wall(Wall::new(floor, m).rigid()).unwrap();
    let mass = 2500.0 * D::ball_volume(r, 1.0);
    let sink = mass * 9.81 / kn;
    let x = D::vector(1.0, 0.0, 0.0);
    let i = w.add_ball(D::up() * (r - sink), x * v0, r, m).unwrap();
    // spin of rolling without slip: the contact point (at -r up) is at rest
    let spin = if D::N == 3 {
        vec![0.0, v0 / r, 0.0]
    } else {
        vec![-v0 / r]
    };
    w.particles.omega[i] = D::AngVector::from_components(&spin).unwrap();
    let steps = (0.1 / w.dt().unwrap()).round() as u64;
    w.run(steps).unwrap();
    (w.particles.velocity[0].dot(x), w.time())
}

fn check<D: Dim>(k_inertia: f64) {
    let (mu_r, v0, g) = (0.1, 0.5, 9.81);
    let law = RollingResistance::new(LinearSpringDashpot::new());
    let (v, t) = roll::<D, _>(law, mu_r);
    let expected_loss = mu_r * g / (1.0 + k_inertia) * t;
    let loss = v0 - v;
    assert!(
        (loss - expected_loss).abs() < 0.02 * expected_loss,
        "{}D: speed lost {loss} vs {expected_loss}",
        D::N
    );
    let (v_free, _) = roll::<D, _>(LinearSpringDashpot::new(), mu_r);
    assert!(
        (v_free - v0).abs() < 1e-3 * v0,
        "{}D: free rolling speed {v_free}",
        D::N
    );
}

#[test]
fn rolling_sphere_decelerates_at_five_sevenths_mu_r_g() {
    check::<D3>(0.4);
}

#[test]
fn rolling_disc_decelerates_at_two_thirds_mu_r_g() {
    check::<D2>(0.5);
}
