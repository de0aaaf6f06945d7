//! Single-impact validation against closed forms, with the velocity-Verlet integrator of
//! `common`. Each test names the formula and its tolerance.

mod common;

use common::impact;
use dem_contact::prelude::*;
use dem_contact::*;
use dem_core::prelude::*;

/// Linear spring-dashpot with tension allowed, normal impact: restitution
/// `exp(-beta pi / sqrt(1 - beta^2))`, duration `pi / (w0 sqrt(1 - beta^2))` and max overlap
/// `(v/w0) exp(-beta acos(beta) / sqrt(1 - beta^2))` (derived in `linear_max_overlap`), for
/// damping ratios 0 ... 0.6, at 400 steps per contact: tolerance 1 % (restitution, duration,
/// overlap), measured errors are well below.
fn linear_closed_forms<D: Dim>() {
    let (m, k, v) = (0.01, 1e5, 1.0);
    for beta in [0.0, 0.05, 0.2, 0.4, 0.6] {
        let p = LinearParams::direct(
            k,
            k,
            0.0,
            DashpotSpec::Ratio {
                normal: beta,
                shear: beta,
            },
        )
        .unwrap()
        .with_tension(true);
        let tc = linear_contact_duration(m, k, beta);
        let dt = tc / 400.0;
        let r = impact::<D, _>(&LinearSpringDashpot::new(), &p, m, 0.01, -D::up() * v, dt);
        let e = r.velocity_after.dot(D::up()) / v;
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(
            rel(e, linear_restitution(beta)) < 0.01,
            "beta {beta}: e {e}"
        );
        assert!(
            rel(r.duration, tc) < 0.01,
            "beta {beta}: t {} vs {tc}",
            r.duration
        );
        let dmax = linear_max_overlap(m, k, beta, v);
        assert!(
            rel(r.max_overlap, dmax) < 0.01,
            "beta {beta}: {} vs {dmax}",
            r.max_overlap
        );
        // energy ledger KE + elastic + dissipated closes to O(dt): 2 %
        assert!(
            r.energy_error < 0.02,
            "beta {beta}: ledger {}",
            r.energy_error
        );
    }
}

#[test]
fn linear_restitution_duration_overlap_d2() {
    linear_closed_forms::<D2>();
}

#[test]
fn linear_restitution_duration_overlap_d3() {
    linear_closed_forms::<D3>();
}

/// Restitution-specified dashpot reproduces the requested e (linear law, tension allowed,
/// exact in continuous time; 1 % at 400 steps per contact).
#[test]
fn linear_restitution_spec_gives_requested_e() {
    for e_req in [0.3, 0.5, 0.9] {
        let p = LinearParams::direct(1e5, 1e5, 0.0, DashpotSpec::Restitution(e_req))
            .unwrap()
            .with_tension(true);
        let beta = damping_ratio_from_restitution(e_req);
        let dt = linear_contact_duration(0.01, 1e5, beta) / 400.0;
        let r = impact::<D3, _>(&LinearSpringDashpot::new(), &p, 0.01, 0.01, -DVec3::Z, dt);
        assert!(
            (r.velocity_after.z / e_req - 1.0).abs() < 0.01,
            "{e_req}: {}",
            r.velocity_after.z
        );
    }
}

/// Undamped Hertz, sphere-sphere and sphere-rigid-wall (Johnson 1985): duration
/// `2.868 (m*^2/(R* E*^2 v))^(1/5)` and peak force `4/3 E* sqrt(R*) d_max^(3/2)`, tolerance
/// 0.5 % at about 1000 steps per contact; restitution 1 to 0.1 %.
fn hertz_closed_forms<D: Dim>() {
    let law = HertzMindlin::new();
    let glass = Material::new("glass", 2500.0)
        .unwrap()
        .with_elastic(1e8, 0.25)
        .unwrap();
    let pair = PairProperties::new(0.0, 1.0, 0.0).unwrap();
    let (radius, v): (f64, f64) = (0.005, 2.0);
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    for wall in [false, true] {
        let p = if wall {
            ContactLaw::<D>::pair_params(&law, &glass, None, &pair).unwrap()
        } else {
            ContactLaw::<D>::pair_params(&law, &glass, Some(&glass), &pair).unwrap()
        };
        let (m_eff, r_eff) = if wall {
            (m, radius)
        } else {
            (m / 2.0, radius / 2.0)
        };
        let tc = hertz_contact_duration(m_eff, r_eff, p.e_star, v);
        let r = impact::<D, _>(&law, &p, m_eff, r_eff, -D::up() * v, tc / 1000.0);
        let fmax = hertz_max_force(m_eff, r_eff, p.e_star, v);
        let dmax = hertz_max_overlap(m_eff, r_eff, p.e_star, v);
        assert!(
            (r.duration / tc - 1.0).abs() < 0.005,
            "wall {wall}: {} vs {tc}",
            r.duration
        );
        assert!(
            (r.max_force / fmax - 1.0).abs() < 0.005,
            "wall {wall}: {} vs {fmax}",
            r.max_force
        );
        assert!((r.max_overlap / dmax - 1.0).abs() < 0.005);
        assert!((r.velocity_after.dot(D::up()) / v - 1.0).abs() < 1e-3);
    }
}

#[test]
fn hertz_duration_and_peak_force_d2() {
    hertz_closed_forms::<D2>();
}

#[test]
fn hertz_duration_and_peak_force_d3() {
    hertz_closed_forms::<D3>();
}

/// Oblique impacts with friction and damping (linear, both caps, and Hertz): the energy ledger
/// KE + elastic + dashpot + slip closes to 1 % (linear) / 2 % (Hertz) of the initial KE at ~1000 steps per contact, and
/// the Coulomb cap makes the tangential impulse at most mu times the normal one.
fn oblique<D: Dim>() {
    let v0 = D::vector(1.5, -1.0, 0.0) * 1.0;
    let v0 = if D::N == 3 {
        D::vector(1.5, 0.0, -1.0)
    } else {
        v0
    };
    let (m, k) = (0.01, 1e5);
    let dt = linear_contact_duration(m, k, 0.0) / 1000.0;
    for cap in [CoulombCap::Total, CoulombCap::Elastic] {
        for spec in [DashpotSpec::None, DashpotSpec::Restitution(0.5)] {
            let p = LinearParams::direct(k, k, 0.3, spec).unwrap().with_cap(cap);
            let r = impact::<D, _>(&LinearSpringDashpot::new(), &p, m, 0.01, v0, dt);
            // LAMMPS's total-cap reset with a dashpot stronger than the cap stores spring energy
            // that no work supplied (see CoulombCap::Total), so that case is not a ledger test
            if !(cap == CoulombCap::Total && spec != DashpotSpec::None) {
                assert!(
                    r.energy_error < 0.01,
                    "{cap:?} {spec:?}: {}",
                    r.energy_error
                );
            }
            let dvn = r.velocity_after.dot(D::up()) - v0.dot(D::up());
            let dvt = (r.velocity_after - v0) - D::up() * dvn;
            assert!(
                dvt.length() <= 0.3 * dvn * 1.001,
                "{cap:?}: {} vs {dvn}",
                dvt.length()
            );
        }
    }
    let p = HertzParams::direct(5e7, 2e7, 0.3, DashpotSpec::Restitution(0.7))
        .unwrap()
        .with_cap(CoulombCap::Elastic);
    let tc = hertz_contact_duration(m, 0.01, 5e7, 1.0);
    let r = impact::<D, _>(&HertzMindlin::new(), &p, m, 0.01, v0, tc / 1000.0);
    assert!(r.energy_error < 0.02, "hertz: {}", r.energy_error);
}

#[test]
fn oblique_energy_ledger_d2() {
    oblique::<D2>();
}

#[test]
fn oblique_energy_ledger_d3() {
    oblique::<D3>();
}
