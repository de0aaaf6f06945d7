//! Bad input and failing runs give errors that name the field, the value, the step and the
//! particle.

mod common;
use common::material;
use dem::prelude::*;

fn world() -> (World<D3, LinearSpringDashpot>, MaterialId) {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    (
        World::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap(),
        m,
    )
}

#[test]
fn time_step_above_the_stable_limit_is_refused_naming_both() {
    let (mut w, m) = world();
    w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
    w.add_ball(DVec3::new(1.0, 0.0, 0.0), DVec3::ZERO, 0.01, m)
        .unwrap();
    let (limit, _) = w.stable_time_step().unwrap();
    // two particles of kn = 1e5 in series (5e4 N/m), m* = m/2
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
    let expected = 2.0 * (0.5 * mass / 5e4).sqrt();
    assert!(
        (limit - expected).abs() < 1e-12 * expected,
        "{limit} vs {expected}"
    );
    w.set_dt(limit * 1.01).unwrap();
    let e = w.step().unwrap_err().to_string();
    assert!(e.contains("above the stable limit"), "{e}");
    assert!(
        e.contains(&format!("{:e}", limit * 1.01)) && e.contains(&format!("{limit:e}")),
        "{e}"
    );
    assert!(w.set_dt(-1.0).unwrap_err().to_string().contains("dt = -1"));
}

#[test]
fn bad_particle_and_config_values_are_named() {
    let (mut w, m) = world();
    let e = w
        .add_ball(DVec3::ZERO, DVec3::ZERO, -0.01, m)
        .unwrap_err()
        .to_string();
    assert!(e.contains("radius = -0.01"), "{e}");
    let e = w
        .add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, MaterialId(3))
        .unwrap_err()
        .to_string();
    assert!(e.contains("material id 3"), "{e}");
    let cfg = WorldConfig::<D3> {
        skin: Some(0.0),
        ..WorldConfig::<D3>::default()
    };
    let e = World::<D3, _>::new(LinearSpringDashpot::new(), MaterialTable::new(), cfg)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("skin = 0"), "{e}");
    let cfg = WorldConfig::<D3> {
        gravity: DVec3::new(0.0, f64::NAN, 0.0),
        ..WorldConfig::<D3>::default()
    };
    assert!(World::<D3, _>::new(LinearSpringDashpot::new(), MaterialTable::new(), cfg).is_err());
    assert!(LocalDamping::new(1.0).is_err());
}

#[test]
fn excessive_overlap_stops_with_step_and_particle() {
    let (mut w, m) = world();
    w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
    w.add_ball(DVec3::new(0.005, 0.0, 0.0), DVec3::ZERO, 0.01, m)
        .unwrap();
    let e = w.step().unwrap_err();
    match &e {
        SimulationError::ExcessiveOverlap {
            step,
            particle,
            overlap,
            ..
        } => {
            assert_eq!(*step, 0);
            assert_eq!(particle.0, 0);
            assert!((overlap - 0.015).abs() < 1e-12);
        }
        other => panic!("wrong error {other}"),
    }
    assert!(e.to_string().contains("particle 1"), "{e}");
}

#[test]
fn non_finite_state_stops_with_step_and_particle_and_keeps_positions() {
    let (mut w, m) = world();
    w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
    w.add_ball(DVec3::new(0.0199, 0.0, 0.0), DVec3::ZERO, 0.01, m)
        .unwrap();
    w.run(3).unwrap();
    w.particles.velocity[1] = DVec3::new(f64::NAN, 0.0, 0.0);
    let e = w.step().unwrap_err();
    assert!(
        matches!(e, SimulationError::NonFinite { step: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("step 3"), "{e}");
    // the other particle's state is still finite and readable
    assert!(w.particles.position[0].is_finite());
}
