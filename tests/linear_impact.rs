//! Linear spring-dashpot impacts against the closed forms of the damped harmonic oscillator
//! (e.g. Schäfer, Dippel & Wolf 1996, J. Phys. I France 6; Luding 2008): with tension allowed,
//! `e = exp(-zeta pi / sqrt(1 - zeta^2))`, `t_c = pi / (omega_0 sqrt(1 - zeta^2))`,
//! `omega_0 = sqrt(k / m*)`, and the maximum overlap of the damped oscillator.
//! Tolerances: 0.5 % on e and the maximum overlap, one time step plus 0.5 % on the duration,
//! at about 400 steps per contact.

mod common;
use common::*;
use dem::dem_contact::{
    damping_ratio_from_restitution, linear_contact_duration, linear_max_overlap, linear_restitution,
};
use dem::prelude::*;

fn check<D: Dim>(pair: bool) {
    let (r, v, k) = (0.01, 0.5, 1e5);
    for e in [0.2, 0.5, 0.8, 1.0] {
        let mat = material(k, 0.0, e);
        let mass = 2500.0 * D::ball_volume(r, 1.0);
        // pair: two particle springs in series (k/2) and m* = m/2; wall: rigid, k and m
        let (m_eff, k_c, v_rel) = if pair {
            (mass / 2.0, k / 2.0, 2.0 * v)
        } else {
            (mass, k, v)
        };
        let zeta = damping_ratio_from_restitution(e);
        let tc = linear_contact_duration(m_eff, k_c, zeta);
        let dt = tc / 400.0;
        let got = impact::<D, _>(linear_tension(), mat, r, v, dt, pair);
        let e_exact = linear_restitution(zeta);
        assert!(
            (e_exact - e).abs() < 1e-12,
            "closed form round trip {e_exact} vs {e}"
        );
        assert!(
            (got.restitution - e).abs() < 5e-3 * e,
            "{}D pair={pair} e={e}: measured restitution {}",
            D::N,
            got.restitution
        );
        assert!(
            (got.duration - tc).abs() < dt + 5e-3 * tc,
            "{}D pair={pair} e={e}: duration {} vs {tc}",
            D::N,
            got.duration
        );
        // the overlap in the pair case is the sum of both balls' approach
        let dmax = linear_max_overlap(m_eff, k_c, zeta, v_rel);
        assert!(
            (got.max_overlap - dmax).abs() < 5e-3 * dmax,
            "{}D pair={pair} e={e}: max overlap {} vs {dmax}",
            D::N,
            got.max_overlap
        );
    }
}

#[test]
fn sphere_on_rigid_wall_3d() {
    check::<D3>(false);
}

#[test]
fn sphere_sphere_3d() {
    check::<D3>(true);
}

#[test]
fn disc_on_rigid_wall_2d() {
    check::<D2>(false);
}

#[test]
fn disc_disc_2d() {
    check::<D2>(true);
}

/// Without tension the normal force is clamped at zero, so the dashpot cannot pull at the end of
/// the contact: the ball leaves earlier and faster than the closed form says (restitution
/// higher, duration shorter). The closed form must not be met: this pins that the clamp acts.
#[test]
fn clamped_dashpot_rebounds_faster_than_the_tensile_closed_form() {
    let (r, v, k, e) = (0.01, 0.5, 1e5, 0.5);
    let mass = 2500.0 * D3::ball_volume(r, 1.0);
    let zeta = damping_ratio_from_restitution(e);
    let tc = linear_contact_duration(mass, k, zeta);
    let got = impact::<D3, _>(
        dem::dem_contact::LinearSpringDashpot::new(),
        material(k, 0.0, e),
        r,
        v,
        tc / 400.0,
        false,
    );
    assert!(
        got.restitution > e * 1.02,
        "restitution {} should exceed {e}",
        got.restitution
    );
    assert!(
        got.duration < tc - got.dt,
        "duration {} should be below {tc}",
        got.duration
    );
}

/// The integration error of velocity Verlet shrinks as dt^2: the rebound position a fixed time
/// after an undamped wall impact (exact answer: the ball leaves after pi sqrt(m/k) with the
/// reversed speed) at 25, 50 and 100 steps per contact; each halving of dt must cut the error
/// by a factor within [3.4, 4.6] (ideal 4).
#[test]
fn integration_error_is_second_order() {
    let (r, v, k) = (0.01, 0.5, 1e5);
    let mass = 2500.0 * D3::ball_volume(r, 1.0);
    let tc = std::f64::consts::PI * (mass / k).sqrt();
    let t_end = 2.0 * tc;
    let exact = r + v * (t_end - tc);
    let err = |n: f64| {
        let dt = tc / n;
        let mut mats = MaterialTable::new();
        let m = mats.add(material(k, 0.0, 1.0)).unwrap();
        let mut w =
            World::<D3, _>::new(linear_tension(), mats, WorldConfig::zero_gravity()).unwrap();
        w.add_wall(Wall::new(WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(), m).rigid())
            .unwrap();
        w.add_ball(DVec3::new(0.0, 0.0, r), DVec3::new(0.0, 0.0, -v), r, m)
            .unwrap();
        w.set_dt(dt).unwrap();
        w.run((t_end / dt).round() as u64).unwrap();
        (w.particles.position[0].z - exact).abs()
    };
    let (e1, e2, e3) = (err(25.0), err(50.0), err(100.0));
    for (a, b) in [(e1, e2), (e2, e3)] {
        let ratio = a / b;
        assert!(
            (3.4..4.6).contains(&ratio),
            "error ratio {ratio} ({e1:e}, {e2:e}, {e3:e})"
        );
    }
}
