//! Property tests (proptest) of every law — linear, Hertz-Mindlin, linear + rolling, Hertz +
//! rolling — in 2D and 3D: Newton's third law and the history sign under swapping the pair,
//! invariance under rotating the configuration (translation invariance is structural: a
//! `ContactInput` holds only relative quantities), the Coulomb bound, continuity of the force
//! as overlap -> 0, non-negative energies and finite output over wide parameter ranges.
//! Tolerance: 1e-9 of the contact's force scale (round-off of rotated inputs).

mod common;

use common::{TestDim, TestHistory};
use dem_contact::prelude::*;
use dem_core::prelude::*;
use proptest::prelude::*;

/// One random contact: geometry, kinematics and a few earlier steps that build the history.
#[derive(Clone, Debug)]
struct Scene {
    normal: [f64; 3],
    pre_normal_tilt: [f64; 3],
    overlap_frac: f64,
    velocity: [f64; 3],
    omega: [f64; 3],
    pre_velocities: Vec<[f64; 3]>,
    rotation: [f64; 3],
    radius: f64,
    density: f64,
}

fn v3(scale: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-scale..scale)
}

fn scene(max_speed: f64) -> impl Strategy<Value = Scene> {
    (
        v3(1.0),
        v3(0.2),
        1e-7..0.05f64,
        v3(max_speed),
        v3(100.0),
        prop::collection::vec(v3(max_speed), 0..4),
        v3(3.0),
        1e-6..1.0f64,
        100.0..20000.0f64,
    )
        .prop_map(|(n, t, f, v, w, pre, q, r, rho)| Scene {
            normal: n,
            pre_normal_tilt: t,
            overlap_frac: f,
            velocity: v,
            omega: w,
            pre_velocities: pre,
            rotation: q,
            radius: r,
            density: rho,
        })
}

struct Checked {
    mu: f64,
    mu_roll: f64,
    total_cap: bool,
    tension: bool,
}

fn input<D: TestDim>(s: &Scene, l_stiff: f64, normal: D::Vector, v: D::Vector) -> ContactInput<D> {
    let m = s.density * s.radius.powi(3);
    let r = s.radius / 2.0;
    let d = s.overlap_frac * r;
    ContactInput {
        normal,
        overlap: d,
        relative_velocity: v,
        relative_omega: D::ang(s.omega),
        effective_mass: m,
        effective_radius: r,
        // a tenth of the critical step
        dt: 0.2 * (m / l_stiff).sqrt(),
    }
}

fn close<V: VecOps>(a: V, b: V, tol: f64) -> bool {
    (a - b).length() <= tol
}

fn check<D: TestDim, L>(law: &L, p: &L::Params, c: &Checked, s: &Scene) -> Result<(), TestCaseError>
where
    L: ContactLaw<D>,
    L::History: TestHistory<D>,
{
    let n = D::unit(s.normal);
    let r = s.radius / 2.0;
    let d = s.overlap_frac * r;
    let k = law.max_stiffness(p, r, d.max(0.05 * r));
    let v = D::vec(s.velocity);
    let base = input::<D>(s, k, n, v);
    // history from earlier steps with a slightly different normal
    let n_pre = D::unit([
        s.normal[0] + s.pre_normal_tilt[0],
        s.normal[1] + s.pre_normal_tilt[1],
        s.normal[2] + s.pre_normal_tilt[2],
    ]);
    let mut h = L::History::default();
    for pv in &s.pre_velocities {
        let mut pi = base;
        pi.normal = n_pre;
        pi.relative_velocity = D::vec(*pv);
        law.compute(p, &pi, &mut h);
    }
    let h0 = h;
    let out = law.compute(p, &base, &mut h);
    let m = base.effective_mass;
    let scale = (1.0 + c.mu) * (k * (d + v.length() * base.dt) + 4.0 * (m * k).sqrt() * v.length())
        + out.force.length()
        + (1.0 + c.mu) * h0.vector().length() * k.max(1.0);
    let tol = 1e-9 * scale;

    // finite output, non-negative energies
    prop_assert!(out.force.is_finite_vec() && out.rolling_torque.is_finite_vec());
    prop_assert!(out.normal_force.is_finite() && out.elastic_energy.is_finite());
    prop_assert!(out.elastic_energy >= 0.0);
    prop_assert!(out.damping_dissipation >= 0.0 && out.damping_dissipation.is_finite());
    prop_assert!(out.slip_dissipation >= 0.0 && out.slip_dissipation.is_finite());
    prop_assert!(out.rolling_dissipation >= 0.0 && out.rolling_dissipation.is_finite());
    prop_assert!(h.vector().is_finite_vec());
    if !c.tension {
        prop_assert!(out.normal_force >= 0.0);
    }
    // normal_force is the component of force along -normal
    prop_assert!((out.force.dot(n) + out.normal_force).abs() <= tol);

    // Coulomb bound |F_t| <= mu F_n (total cap)
    let ft = out.force + n * out.normal_force;
    if c.total_cap {
        prop_assert!(
            ft.length() <= c.mu * out.normal_force.max(0.0) * (1.0 + 1e-9) + tol,
            "|F_t| {} > mu F_n {}",
            ft.length(),
            c.mu * out.normal_force
        );
    }
    // rolling torque bound mu_r R* F_n
    prop_assert!(
        out.rolling_torque.length() <= c.mu_roll * r * out.normal_force.max(0.0) * (1.0 + 1e-12)
    );

    // Newton's third law and the history under swapping i and j
    let mut sw = base;
    sw.normal = -n;
    sw.relative_velocity = -v;
    sw.relative_omega = -base.relative_omega;
    let mut hs = L::swap_history(&h0);
    let out_j = law.compute(p, &sw, &mut hs);
    prop_assert!(
        close(out_j.force, -out.force, tol),
        "{:?} vs {:?}",
        out_j.force,
        out.force
    );
    prop_assert!(close(
        out_j.rolling_torque,
        -out.rolling_torque,
        tol * r + 1e-300
    ));
    prop_assert!((out_j.normal_force - out.normal_force).abs() <= tol);
    prop_assert!(close(
        hs.vector(),
        L::swap_history(&h).vector(),
        1e-9 * (h.vector().length() + h0.vector().length()) + 1e-300
    ));

    // rotating the whole configuration rotates the force, torque and history
    let q = D::rot(s.rotation);
    let mut rot = base;
    rot.normal = D::rotate(q, n);
    rot.relative_velocity = D::rotate(q, v);
    rot.relative_omega = D::rotate_ang(q, base.relative_omega);
    let mut hr = h0.rotated(q);
    let out_r = law.compute(p, &rot, &mut hr);
    prop_assert!(close(out_r.force, D::rotate(q, out.force), tol));
    prop_assert!(close(
        out_r.rolling_torque,
        D::rotate_ang(q, out.rolling_torque),
        tol * r + 1e-300
    ));
    prop_assert!(
        (out_r.elastic_energy - out.elastic_energy).abs() <= 1e-7 * out.elastic_energy + 1e-300
    );
    prop_assert!(close(
        hr.vector(),
        h.rotated(q).vector(),
        1e-9 * (h.vector().length() + h0.vector().length()) + 1e-300
    ));

    // continuity as overlap -> 0 (fresh contact, not approaching): |F| <= (1 + mu) S(d) d -> 0.
    // Only with the total cap: under PFC's elastic cap an un-slipping shear dashpot acts at any
    // overlap, so the shear force jumps at first touch by design.
    let vt = v - n * v.dot(n);
    let receding = vt - n * (1e-3 * v.length());
    for (frac, vel) in [
        (1e-3, receding),
        (1e-6, receding),
        (1e-9, receding),
        (1e-9, D::Vector::ZERO),
    ] {
        let mut tiny = base;
        tiny.overlap = frac * d;
        tiny.relative_velocity = vel;
        let mut hf = L::History::default();
        let o = law.compute(p, &tiny, &mut hf);
        let s_d = law.max_stiffness(p, r, tiny.overlap);
        if !c.tension && c.total_cap {
            prop_assert!(
                o.force.length() <= (1.0 + c.mu) * s_d * tiny.overlap * (1.0 + 1e-9) + 1e-300
            );
        }
    }
    Ok(())
}

fn linear_params(
    kn: f64,
    ks_ratio: f64,
    mu: f64,
    damp: u8,
    cap: bool,
    tension: bool,
) -> LinearParams {
    let spec = match damp {
        0 => DashpotSpec::None,
        1 => DashpotSpec::Restitution(0.4),
        2 => DashpotSpec::Ratio {
            normal: 0.7,
            shear: 0.3,
        },
        _ => DashpotSpec::MassProportional {
            gamma_n: 6657.938,
            gamma_t: 3328.969,
        },
    };
    LinearParams::direct(kn, kn * ks_ratio, mu, spec)
        .unwrap()
        .with_cap(if cap {
            CoulombCap::Total
        } else {
            CoulombCap::Elastic
        })
        .with_tension(tension)
}

fn hertz_params(e: f64, nu: f64, mu: f64, damp: u8, cap: bool, tension: bool) -> HertzParams {
    let law = HertzMindlin::new()
        .with_dashpot(match damp {
            0 => DashpotSpec::None,
            1 => DashpotSpec::Restitution(0.4),
            2 => DashpotSpec::Ratio {
                normal: 0.7,
                shear: 0.3,
            },
            _ => DashpotSpec::MassProportional {
                gamma_n: 6657.938,
                gamma_t: 3328.969,
            },
        })
        .unwrap()
        .with_cap(if cap {
            CoulombCap::Total
        } else {
            CoulombCap::Elastic
        })
        .with_tension(tension);
    let m = Material::new("m", 1000.0)
        .unwrap()
        .with_elastic(e, nu)
        .unwrap();
    let pair = PairProperties::new(mu, 0.5, 0.0).unwrap();
    ContactLaw::<D3>::pair_params(&law, &m, Some(&m), &pair).unwrap()
}

macro_rules! law_props {
    ($name:ident, $dim:ty) => {
        proptest! {
            #![proptest_config(ProptestConfig::with_cases(256))]
            #[test]
            fn $name(
                s in scene(1e3),
                kn in 1.0..1e12f64,
                ks_ratio in 0.1..2.0f64,
                e in 1e5..1e12f64,
                nu in -0.9..0.49f64,
                mu in 0.0..2.0f64,
                mu_r in 0.0..0.5f64,
                damp in 0u8..4,
                cap in any::<bool>(),
                tension in any::<bool>(),
            ) {
                let c = Checked { mu, mu_roll: 0.0, total_cap: cap, tension };
                let lp = linear_params(kn, ks_ratio, mu, damp, cap, tension);
                check::<$dim, _>(&LinearSpringDashpot::new(), &lp, &c, &s)?;
                let hp = hertz_params(e, nu, mu, damp, cap, tension);
                check::<$dim, _>(&HertzMindlin::new(), &hp, &c, &s)?;
                let c = Checked { mu_roll: mu_r, ..c };
                let rl = RollingResistance::new(LinearSpringDashpot::new());
                check::<$dim, _>(&rl, &RollingParams::new(lp, mu_r).unwrap(), &c, &s)?;
                let rh = RollingResistance::new(HertzMindlin::new());
                check::<$dim, _>(&rh, &RollingParams::new(hp, mu_r).unwrap(), &c, &s)?;
            }
        }
    };
}

law_props!(all_laws_d2, D2);
law_props!(all_laws_d3, D3);
