//! The energy ledger. Without damping or friction the total energy of a bouncing ball and of a
//! bouncing pair must be conserved: velocity Verlet is symplectic and the linear contact force
//! is continuous at contact onset, so the energy after each bounce returns to its value before
//! it up to O(dt^3) per bounce. Tolerance 1e-6 relative over 1e5 steps, measured out of contact
//! (inside a contact the scheme's bounded O(dt^2) oscillation of the shadow energy shows).
//! With dissipation on, the ledger's closure error must stay small (1e-3 relative at ~50 steps
//! per contact, the O(dt^2) bound).

mod common;
use common::material;
use dem::dem_contact::LinearSpringDashpot;
use dem::prelude::*;

fn total(w: &World<impl Dim, LinearSpringDashpot>) -> f64 {
    w.ledger().mechanical()
}

fn bouncing<D: Dim>(pair: bool) {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.0, 1.0)).unwrap();
    let cfg = WorldConfig::<D> {
        track_energy: true,
        depth: 0.01,
        ..WorldConfig::<D>::default()
    };
    let mut w =
        World::<D, LinearSpringDashpot>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(D::Vector::ZERO, D::up()).unwrap(),
        m,
    ))
    .unwrap();
    w.add_ball(D::up() * 0.012, D::Vector::ZERO, 0.01, m)
        .unwrap();
    if pair {
        w.add_ball(D::up() * 0.04, D::Vector::ZERO, 0.01, m)
            .unwrap();
    }
    // about 1600 steps per contact
    let (limit, _) = w.stable_time_step().unwrap();
    w.set_dt(0.001 * limit).unwrap();
    w.prepare().unwrap();
    let e0 = total(&w);
    // the energy scale: the drop height's potential energy (the mechanical total starts at 0
    // because potential energy is measured from the initial state)
    let mass: f64 = w.particles.mass.iter().sum();
    let scale = mass * 9.81 * 0.01;
    let mut worst: f64 = 0.0;
    let mut samples = 0;
    for _ in 0..100_000 {
        w.step().unwrap();
        if w.touching_pairs() + w.touching_wall_contacts() == 0 {
            worst = worst.max((total(&w) - e0).abs() / scale);
            samples += 1;
        }
    }
    assert!(samples > 10_000);
    assert!(
        worst < 1e-6,
        "{}D pair={pair}: relative energy drift {worst:e}",
        D::N
    );
    assert!(w.ledger().dissipated() == 0.0);
}

#[test]
fn bouncing_ball_conserves_energy_3d() {
    bouncing::<D3>(false);
}

#[test]
fn bouncing_pair_conserves_energy_3d() {
    bouncing::<D3>(true);
}

#[test]
fn bouncing_pair_conserves_energy_2d() {
    bouncing::<D2>(true);
}

/// A damped, frictional, locally damped pile: the ledger books every joule. Contact
/// dissipation is booked with the half-step velocity the force was computed with, a first-order
/// estimate, so the closure error falls with dt: at ~150 steps per contact it must be below
/// 0.1 %, and below its value at twice the step.
fn ledger_closes<D: Dim>(safety: f64) -> f64 {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let cfg = WorldConfig::<D> {
        track_energy: true,
        local_damping: Some(LocalDamping::new(0.3).unwrap()),
        depth: 0.01,
        ..WorldConfig::<D>::default()
    };
    let mut w =
        World::<D, LinearSpringDashpot>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    w.add_wall(Wall::new(
        WallShape::plane(D::Vector::ZERO, D::up()).unwrap(),
        m,
    ))
    .unwrap();
    let side = D::vector(1.0, 0.0, 0.0);
    for k in 0..20 {
        let x = side * (0.004 * ((k * 7 % 5) as f64 - 2.0));
        w.add_ball(
            D::up() * (0.015 + 0.021 * k as f64) + x,
            side * 0.1,
            0.01,
            m,
        )
        .unwrap();
    }
    let (limit, _) = w.stable_time_step().unwrap();
    w.set_dt(safety * limit).unwrap();
    w.run((0.15 / (safety * limit)) as u64).unwrap();
    let l = *w.ledger();
    assert!(l.dissipated_dashpot > 0.0 && l.dissipated_slip > 0.0);
    assert!(l.dissipated_local_damping > 0.0);
    l.closure_error
}

fn ledger_converges<D: Dim>() {
    let coarse = ledger_closes::<D>(0.02);
    let fine = ledger_closes::<D>(0.01);
    assert!(fine < 1e-3, "{}D closure error {fine:e}", D::N);
    assert!(fine < coarse, "{}D closure {coarse:e} -> {fine:e}", D::N);
}

#[test]
fn ledger_closes_with_all_dissipation_3d() {
    ledger_converges::<D3>();
}

#[test]
fn ledger_closes_with_all_dissipation_2d() {
    ledger_converges::<D2>();
}
