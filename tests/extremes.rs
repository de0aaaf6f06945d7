//! Extreme cases through the public `World` API (issue 8): very stiff contacts with the automatic
//! time step, 10 micrometre particles, 100 m/s impacts, a heavily overlapped start, and a long
//! run whose energy ledger must still close. Each case names the closed form it checks
//! (`dem_contact`'s closed forms of the damped linear oscillator, Johnson 1985 for Hertz) and
//! its tolerance.

mod common;
use common::{linear_tension, material};
use dem::dem_contact::{
    damping_ratio_from_restitution, effective_youngs_modulus, hertz_contact_duration,
    hertz_max_overlap, linear_contact_duration, linear_max_overlap, linear_restitution, ContactLaw,
    HertzMindlin,
};
use dem::prelude::*;

/// What one head-on impact on a rigid floor measured.
#[derive(Debug, Clone, Copy)]
struct Hit {
    restitution: f64,
    duration: f64,
    max_overlap: f64,
    dt: f64,
    closure: f64,
}

/// The time step of a run: automatic with this safety factor (0.1 is the default), or fixed, s.
#[derive(Debug, Clone, Copy)]
enum Step {
    Auto(f64),
    Fixed(f64),
}
const AUTO: Step = Step::Auto(0.1);

/// A ball of radius `r` at normal speed `v` onto a rigid floor, just out of contact, no gravity;
/// `dt` chooses the time step. Steps until the ball has left the floor.
fn hit<D: Dim, L: ContactLaw<D>>(
    law: L,
    mat: Material,
    r: f64,
    v: f64,
    dt: Step,
) -> Result<Hit, SimulationError> {
    let mut mats = MaterialTable::new();
    let m = mats.add(mat)?;
    let safety = match dt {
        Step::Auto(s) => s,
        Step::Fixed(_) => 0.1,
    };
    let cfg = WorldConfig::<D> {
        track_energy: true,
        safety_factor: safety,
        ..WorldConfig::<D>::zero_gravity()
    };
    let mut w = World::<D, L>::new(law, mats, cfg)?;
    let up = D::up();
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, up)?, m).rigid())?;
    w.add_ball(up * r, up * -v, r, m)?;
    if let Step::Fixed(dt) = dt {
        w.set_dt(dt)?;
    }
    let dt = w.dt()?;
    let (mut touching, mut max_overlap) = (0u64, 0.0f64);
    for _ in 0..1_000_000 {
        w.step()?;
        max_overlap = max_overlap.max(r - w.particles.position[0].dot(up));
        if w.touching_wall_contacts() > 0 {
            touching += 1;
        } else if touching > 0 {
            break;
        }
    }
    assert!(touching > 0, "the ball never touched");
    Ok(Hit {
        restitution: w.particles.velocity[0].dot(up) / v,
        duration: touching as f64 * dt,
        max_overlap,
        dt,
        closure: w.ledger().closure_error,
    })
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        ((got - want) / want).abs() <= rel,
        "{what}: measured {got:e}, expected {want:e}, tolerance {rel:e} relative"
    );
}

/// kn = 1e10 N/m with the automatic time step (0.1 x the stable limit 2 sqrt(m/k), about 16
/// steps per contact). The discrete dynamics in units of sqrt(m/k) do not depend on k, so the
/// restitution, duration / sqrt(m/k) (within two steps of the closed form), peak overlap (undamped: 2 % of the closed form) / (v sqrt(m/k)) and ledger closure of the impact
/// must equal those at kn = 1e5 to rounding (1e-9 relative).
///
/// Against the closed forms: undamped (e = 1), restitution 1 to 1 % and ledger closure within
/// (w dt)^2 / 4 = 1 % (+5 %), the bounded swing of velocity Verlet's energy on a linear spring
/// (w dt = 0.2 at the default step; measured 0.44 % and 0.999 %). Damped (e = 0.5), the dashpot acts on
/// the half-step velocity, a first-order error: at the default step the restitution is 0.528
/// (5.5 % high) and the ledger misses 9 % (measured). So the assertion is the order: halving the
/// safety factor twice (16, 32, 64 steps per contact) must halve the closure error each time
/// (ratio in [1.6, 2.4]; measured 9.0 %, 4.4 %, 2.2 %) and at least halve the restitution error
/// (measured 2.8 %, 1.5 %, 0.19 % of e), and at 64 steps per contact restitution and
/// peak overlap must be within 1.5 % of the closed forms (first order: 5.5 % / 4).
fn stiff<D: Dim>() {
    let (r, v) = (0.01, 1.0);
    let mass = 2500.0 * D::ball_volume(r, 1.0);
    let impact = |k: f64, e: f64, step: Step| {
        let h = hit::<D, _>(linear_tension(), material(k, 0.0, e), r, v, step).unwrap();
        let t0 = (mass / k).sqrt();
        (
            h,
            [
                h.restitution,
                h.duration / t0,
                h.max_overlap / (v * t0),
                h.closure,
            ],
        )
    };
    for e in [1.0, 0.5] {
        let (_, soft) = impact(1e5, e, AUTO);
        let (hard, scaled) = impact(1e10, e, AUTO);
        for q in 0..4 {
            close("k-invariance", scaled[q], soft[q], 1e-9);
        }
        // a rigid wall: m* = m, k = kn; the default step is 0.1 x 2 sqrt(m/k)
        close("automatic dt", hard.dt, 0.2 * (mass / 1e10).sqrt(), 1e-12);
        let zeta = damping_ratio_from_restitution(e);
        let tc = linear_contact_duration(mass, 1e10, zeta);
        // one step of sampling, one of the first-order dashpot error (measured 0.07 and 1.09)
        assert!(
            (hard.duration - tc).abs() <= 2.0 * hard.dt,
            "{hard:?} vs {tc:e}"
        );
        let dmax = linear_max_overlap(mass, 1e10, zeta, v);
        if e == 1.0 {
            close("undamped overlap", hard.max_overlap, dmax, 0.02);
            // velocity Verlet's energy error is O((w dt)^2), w dt = 0.2 here: 1 %
            close("undamped restitution", hard.restitution, 1.0, 0.01);
            // velocity Verlet conserves v^2/2 + w^2 x^2 (1 - (w dt)^2 / 4) / 2 exactly on a linear
            // spring, so the true energy it reports swings by (w dt)^2 / 4 = 1 % in contact
            let bound = 0.04 / 4.0;
            assert!(
                hard.closure < 1.05 * bound,
                "undamped closure {:e}",
                hard.closure
            );
            continue;
        }
        let e_exact = linear_restitution(zeta);
        let mut errors = Vec::new();
        for s in [0.1, 0.05, 0.025] {
            let (h, _) = impact(1e10, e, Step::Auto(s));
            errors.push(((h.restitution - e_exact).abs(), h.closure));
            if s == 0.025 {
                close(
                    "damped restitution, 64 steps",
                    h.restitution,
                    e_exact,
                    0.015,
                );
                close("damped overlap, 64 steps", h.max_overlap, dmax, 0.015);
            }
        }
        for w in errors.windows(2) {
            let (re, ce) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
            assert!(re >= 1.6, "{}D restitution errors {errors:?}", D::N);
            assert!(
                (1.6..=2.4).contains(&ce),
                "{}D closure errors {errors:?}",
                D::N
            );
        }
    }
}

#[test]
fn stiff_contacts_1e10_automatic_dt_3d() {
    stiff::<D3>();
}

#[test]
fn stiff_contacts_1e10_automatic_dt_2d() {
    stiff::<D2>();
}

/// 10 micrometre glass spheres (E = 70 GPa, nu = 0.25, 2500 kg/m^3) at 0.1 m/s on a rigid
/// wall, Hertz undamped, 200 steps per contact: restitution 1 to 1e-3, duration and peak
/// overlap against Johnson's closed forms to 1 %. Then the linear law (kn = 1e3 N/m, e = 0.3)
/// at 400 steps per contact against the damped-oscillator closed forms, 0.5 % (the tolerances
/// of the 10 mm tests in hertz_impact.rs and linear_impact.rs: nothing may depend on size).
#[test]
fn ten_micrometre_particles() {
    let (r, v) = (1e-5, 0.1);
    let mass = 2500.0 * D3::ball_volume(r, 1.0);
    let glass = Material::new("glass", 2500.0)
        .unwrap()
        .with_elastic(70e9, 0.25)
        .unwrap();
    let e_star = effective_youngs_modulus((70e9, 0.25), None);
    let tc = hertz_contact_duration(mass, r, e_star, v);
    let h = hit::<D3, _>(HertzMindlin::new(), glass, r, v, Step::Fixed(tc / 200.0)).unwrap();
    close("hertz restitution", h.restitution, 1.0, 1e-3);
    close("hertz duration", h.duration, tc, 0.01);
    close(
        "hertz overlap",
        h.max_overlap,
        hertz_max_overlap(mass, r, e_star, v),
        0.01,
    );
    // the automatic step resolves the contact (at least 10 steps)
    let auto = hit::<D3, _>(
        HertzMindlin::new(),
        Material::new("glass", 2500.0)
            .unwrap()
            .with_elastic(70e9, 0.25)
            .unwrap(),
        r,
        v,
        AUTO,
    )
    .unwrap();
    assert!(tc / auto.dt > 10.0, "{} steps per contact", tc / auto.dt);
    close(
        "hertz restitution, automatic dt",
        auto.restitution,
        1.0,
        0.01,
    );

    let zeta = damping_ratio_from_restitution(0.3);
    let tc = linear_contact_duration(mass, 1e3, zeta);
    let l = hit::<D3, _>(
        linear_tension(),
        material(1e3, 0.0, 0.3),
        r,
        v,
        Step::Fixed(tc / 400.0),
    )
    .unwrap();
    close("linear restitution", l.restitution, 0.3, 5e-3);
    assert!(
        (l.duration - tc).abs() < l.dt + 5e-3 * tc,
        "{l:?} vs {tc:e}"
    );
    close(
        "linear overlap",
        l.max_overlap,
        linear_max_overlap(mass, 1e3, zeta, v),
        5e-3,
    );
}

/// 100 m/s. A glass sphere (r = 10 mm, E = 70 GPa) on a rigid wall, Hertz undamped, 200 steps
/// per contact: peak overlap 7 % of the radius, below the 50 % stop; restitution 1 to 1e-3,
/// duration and peak overlap to 1 % of Johnson's closed forms. With the soft default linear law
/// (kn = 1e5 N/m) the same impact would overlap by v sqrt(m/k) = 3.2 x the radius: the run is
/// refused with ExcessiveOverlap naming the wall, and the state stays finite.
#[test]
fn hundred_metres_per_second() {
    let (r, v) = (0.01, 100.0);
    let mass = 2500.0 * D3::ball_volume(r, 1.0);
    let glass = || {
        Material::new("glass", 2500.0)
            .unwrap()
            .with_elastic(70e9, 0.25)
            .unwrap()
    };
    let e_star = effective_youngs_modulus((70e9, 0.25), None);
    let tc = hertz_contact_duration(mass, r, e_star, v);
    let dmax = hertz_max_overlap(mass, r, e_star, v);
    assert!(dmax / r > 0.05 && dmax / r < 0.1, "{dmax:e}");
    let h = hit::<D3, _>(HertzMindlin::new(), glass(), r, v, Step::Fixed(tc / 200.0)).unwrap();
    close("restitution", h.restitution, 1.0, 1e-3);
    close("duration", h.duration, tc, 0.01);
    close("overlap", h.max_overlap, dmax, 0.01);
    // the automatic step, taken at 1 % overlap where the Hertz spring is softer than at the 7 %
    // peak, still resolves this contact and conserves energy to 1 %
    let auto = hit::<D3, _>(HertzMindlin::new(), glass(), r, v, AUTO).unwrap();
    assert!(tc / auto.dt > 10.0, "{} steps per contact", tc / auto.dt);
    close("restitution, automatic dt", auto.restitution, 1.0, 0.01);

    let linear_overlap = v * (mass / 1e5).sqrt();
    assert!(linear_overlap > 3.0 * r);
    let err = hit::<D3, _>(
        LinearSpringDashpot::new(),
        material(1e5, 0.0, 1.0),
        r,
        v,
        AUTO,
    )
    .unwrap_err();
    match &err {
        SimulationError::ExcessiveOverlap {
            other,
            overlap,
            limit_fraction,
            ..
        } => {
            assert_eq!(other, "wall 0");
            assert!(*overlap > 0.5 * r && overlap.is_finite());
            assert_eq!(*limit_fraction, 0.5);
        }
        e => panic!("wrong error {e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("wall 0") && msg.contains("ParticleId(0)"),
        "{msg}"
    );
}

/// A 3 x 3 x 3 cube of spheres placed at 1.6 r spacing, so every neighbour pair overlaps by
/// 0.4 r (below the 0.5 r stop), no gravity, e = 0.5, friction 0.3. Released, the packing
/// pushes itself apart. No energy can be made: the kinetic energy never exceeds the initial
/// elastic energy (ledger), so no particle moves faster than sqrt(2 E0 / m) (1 % allowed for
/// the integrator's energy error at the automatic step); everything stays finite; and after
/// the contacts have opened the dashpots have taken energy out (kinetic < 0.9 E0).
/// Placed at 0.9 r spacing instead (overlap 1.1 r > 0.5 r), the start is refused with
/// ExcessiveOverlap at step 0 naming the particles.
#[test]
fn heavily_overlapped_packing_relaxes_or_is_refused() {
    let run = |spacing: f64| -> Result<(f64, f64, f64, World<D3, LinearSpringDashpot>), _> {
        let mut mats = MaterialTable::new();
        let m = mats.add(material(1e5, 0.3, 0.5)).unwrap();
        let cfg = WorldConfig::<D3> {
            track_energy: true,
            ..WorldConfig::<D3>::zero_gravity()
        };
        let mut w = World::<D3, _>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
        let r = 0.01;
        for i in 0..27 {
            let (a, b, c) = ((i % 3) as f64, ((i / 3) % 3) as f64, (i / 9) as f64);
            w.add_ball(DVec3::new(a, b, c) * spacing * r, DVec3::ZERO, r, m)
                .unwrap();
        }
        w.prepare()?;
        let e0 = w.ledger().elastic;
        let mut vmax: f64 = 0.0;
        for _ in 0..2000 {
            w.step()?;
            for v in &w.particles.velocity {
                assert!(v.is_finite());
                vmax = vmax.max(v.length());
            }
        }
        Ok((e0, vmax, w.ledger().kinetic_translational, w))
    };
    let (e0, vmax, ke, w) = run(1.6).unwrap();
    let mass = w.particles.mass[0];
    // 54 neighbour pairs, each 0.5 k d^2 with k = 5e4 N/m (two 1e5 springs in series), d = 4 mm
    close(
        "initial elastic energy",
        e0,
        54.0 * 0.5 * 5e4 * 0.004f64.powi(2),
        1e-9,
    );
    let bound = (2.0 * e0 / mass).sqrt();
    assert!(
        vmax <= 1.01 * bound,
        "max speed {vmax} m/s above {bound} m/s"
    );
    assert!(
        vmax > 0.1 * bound,
        "the packing did not push apart: {vmax} m/s"
    );
    assert!(
        w.touching_pairs() == 0,
        "contacts still closed after 2000 steps"
    );
    assert!(ke < 0.9 * e0 && ke > 0.0, "kinetic {ke} J of {e0} J");
    assert!(w.particles.position.iter().all(|x| x.is_finite()));

    match run(0.9).err().unwrap() {
        SimulationError::ExcessiveOverlap {
            step,
            particle,
            other,
            ..
        } => {
            assert_eq!(step, 0);
            assert!(other.starts_with("particle "), "{other}");
            assert!(particle.0 < 27);
        }
        e => panic!("wrong error {e}"),
    }
}

/// 10^6 steps (65 s simulated, about 16 steps per contact, thousands of bounces) of three
/// elastic frictionless balls in a closed box of six planes under gravity, started with
/// sideways and vertical speeds: nothing dissipates, so the total energy out of contact must
/// stay put. Velocity Verlet's energy error per contact at this step is a few tenths of a
/// percent (O((w dt)^2), w dt = 0.2), random in sign with the phase at which a contact starts, so
/// it must not accumulate linearly: the worst drift over 10^6 steps must be below 5 % and less
/// than 2 x the worst over the first 10^5 steps (linear growth would give 10 x). The ledger's
/// closure must agree with that drift (it measures the same energy). Measured: drift 1.89 %
/// after 10^5 steps, 2.23 % after 10^6 (x 1.18); about 3 s in the dev profile on one thread.
///
/// (With dissipation the ledger books dashpot and slip work with the half-step velocity, an
/// error of first order in dt, 9 % of one e = 0.5 impact at the default step: see
/// `stiff_contacts_*`, which asserts that order.)
#[test]
fn million_step_ledger_closes() {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.0, 1.0)).unwrap();
    let cfg = WorldConfig::<D3> {
        track_energy: true,
        ..WorldConfig::<D3>::default()
    };
    let mut w = World::<D3, _>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let (l, h) = (0.06, 0.1);
    let planes = [
        (DVec3::ZERO, DVec3::Z),
        (DVec3::new(0.0, 0.0, h), -DVec3::Z),
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(l, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, l, 0.0), -DVec3::Y),
    ];
    for (p, n) in planes {
        w.add_wall(Wall::new(WallShape::plane(p, n).unwrap(), m))
            .unwrap();
    }
    for (k, x) in [(0.015, 0.02), (0.03, 0.04), (0.045, 0.025)]
        .into_iter()
        .enumerate()
    {
        w.add_ball(
            DVec3::new(x.0, x.1, 0.02 + 0.025 * k as f64),
            DVec3::new(0.3, -0.2, 0.5 - 0.4 * k as f64),
            0.01,
            m,
        )
        .unwrap();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let t = std::time::Instant::now();
    w.prepare().unwrap();
    let e0 = w.ledger().mechanical();
    // the worst drift of the total energy out of contact, relative to the largest
    // kinetic + |potential| seen, over the first 1e5 steps and over all 1e6
    let (mut drift, mut drift_1e5, mut closure_1e5) = (0.0f64, 0.0, 0.0);
    pool.install(|| {
        for k in 1..=1_000_000u32 {
            w.step().unwrap();
            if w.touching_wall_contacts() + w.touching_pairs() == 0 {
                drift = drift.max((w.ledger().mechanical() - e0).abs() / w.ledger().scale);
            }
            if k == 100_000 {
                (drift_1e5, closure_1e5) = (drift, w.ledger().closure_error);
            }
        }
    });
    let l = *w.ledger();
    eprintln!(
        "energy drift {drift_1e5:e} after 1e5 steps, {drift:e} after 1e6; ledger closure \
         {closure_1e5:e} -> {:e}; {:?}",
        l.closure_error,
        t.elapsed()
    );
    assert_eq!(w.steps(), 1_000_000);
    assert!(w.particles.position.iter().all(|x| x.is_finite()));
    assert_eq!(l.dissipated(), 0.0);
    assert!(drift < 0.05, "energy drift {drift:e}");
    assert!(
        drift < 2.0 * drift_1e5,
        "energy drift grew from {drift_1e5:e} at 1e5 steps to {drift:e}"
    );
    assert!(
        l.closure_error >= drift && l.closure_error < 1.1 * drift,
        "closure {:e} vs drift {drift:e}",
        l.closure_error
    );
}
