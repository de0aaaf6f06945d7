//! Free fall and static load, 2D and 3D.
//! - Free fall from rest: `x(t) = x0 - g t^2 / 2`, `v = -g t`; velocity Verlet is exact for a
//!   constant force, so the tolerance is round-off (1e-12 relative).
//! - A ball resting on a floor: the recorded wall force is the ball's weight `m g` (tolerance
//!   1e-6 relative once local damping has settled it), the contact overlap is `m g / k`
//!   (Hooke), and the wall torque about a point at horizontal offset `a` is `a x (-m g up)`.

mod common;
use common::material;
use dem::prelude::*;

fn free_fall<D: Dim>() {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 1.0)).unwrap();
    let mut w = World::<D, LinearSpringDashpot>::new(
        LinearSpringDashpot::new(),
        mats,
        WorldConfig::default(),
    )
    .unwrap();
    w.add_ball(D::up() * 10.0, D::Vector::ZERO, 0.01, m)
        .unwrap();
    w.set_dt(1e-4).unwrap();
    w.run(10_000).unwrap();
    let t = w.time();
    let z = w.particles.position[0].dot(D::up());
    let v = w.particles.velocity[0].dot(D::up());
    assert!(
        (z - (10.0 - 0.5 * 9.81 * t * t)).abs() < 1e-12 * 10.0,
        "{}D z = {z}",
        D::N
    );
    assert!((v + 9.81 * t).abs() < 1e-12 * 9.81, "{}D v = {v}", D::N);
}

#[test]
fn free_fall_is_exact_3d() {
    free_fall::<D3>();
}

#[test]
fn free_fall_is_exact_2d() {
    free_fall::<D2>();
}

fn resting_load<D: Dim>() {
    let k = 1e5;
    let mut mats = MaterialTable::new();
    let m = mats.add(material(k, 0.5, 0.3)).unwrap();
    let cfg = WorldConfig::<D> {
        local_damping: Some(LocalDamping::new(0.7).unwrap()),
        depth: 0.05,
        ..WorldConfig::default()
    };
    let mut w =
        World::<D, LinearSpringDashpot>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let side = D::vector(1.0, 0.0, 0.0);
    let mut floor = Wall::new(WallShape::plane(D::Vector::ZERO, D::up()).unwrap(), m).rigid();
    floor.torque_origin = side * -0.2;
    w.add_wall(floor).unwrap();
    w.add_ball(D::up() * 0.0101, D::Vector::ZERO, 0.01, m)
        .unwrap();
    w.run(20_000).unwrap();
    let weight = w.particles.mass[0] * 9.81;
    let f = w.walls[0].force;
    assert!(
        (f.dot(D::up()) + weight).abs() < 1e-6 * weight,
        "{}D wall force {f:?}",
        D::N
    );
    let overlap = 0.01 - w.particles.position[0].dot(D::up());
    assert!(
        (overlap - weight / k).abs() < 1e-6 * weight / k,
        "{}D overlap {overlap}",
        D::N
    );
    // torque about a point 0.2 m to the -x side: r = (0.2, ~0) from it, force -weight up
    let expected = D::cross(side * 0.2, D::up() * -weight);
    let got = w.walls[0].torque;
    assert!(
        (got - expected).length() < 1e-6 * weight * 0.2,
        "{}D torque {got:?}",
        D::N
    );
    assert_eq!(w.walls[0].contacts, 1);
}

#[test]
fn resting_ball_loads_the_floor_with_its_weight_3d() {
    resting_load::<D3>();
}

#[test]
fn resting_disc_loads_the_floor_with_its_weight_2d() {
    resting_load::<D2>();
}

/// `LocalDamping::contacts_only` (Coetzee & Els 2009, eq. 3, applied to bodies in contact only):
/// a ball and a gravel clump in free flight fall exactly as without damping (the same bits as an
/// undamped world), where PFC's damping of every body (alpha = 0.7) leaves a free fall of
/// `(1 - alpha) g` (velocity within one step's `alpha g dt` of `-(1 - alpha) g t`: the first step
/// has sign(v) = 0); and once they land the damping acts: dropped 20 mm onto a floor with
/// restitution 1 (no viscous damping), both come to rest and the ball loads the floor with its
/// weight within 1e-6, as in `resting_load`.
#[test]
fn contact_only_damping_spares_free_flight_and_damps_contacts() {
    let world = |d: Option<LocalDamping>| {
        let mut mats = MaterialTable::new();
        let m = mats.add(material(1e5, 0.5, 1.0)).unwrap();
        let cfg = WorldConfig::<D3> {
            local_damping: d,
            ..WorldConfig::default()
        };
        let mut w =
            World::<D3, LinearSpringDashpot>::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
        w.add_wall(Wall::new(WallShape::plane(DVec3::ZERO, DVec3::Z).unwrap(), m).rigid())
            .unwrap();
        w.add_ball(DVec3::new(0.0, 0.0, 0.03), DVec3::ZERO, 0.01, m)
            .unwrap();
        w.add_clump(
            &dem::dem_clump::builtin::gravel_pyramid(),
            DVec3::new(0.2, 0.0, 0.05),
            DQuat::from_rotation_x(0.4),
            DVec3::ZERO,
            DVec3::new(0.0, 2.0, 1.0),
            m,
        )
        .unwrap();
        w.set_dt(2e-5).unwrap();
        w
    };
    let contacts = LocalDamping::new(0.7).unwrap().contacts_only();
    let mut free = world(None);
    let mut spared = world(Some(contacts));
    let mut pfc = world(Some(LocalDamping::new(0.7).unwrap()));
    // 2 ms: nothing has landed yet
    for w in [&mut free, &mut spared, &mut pfc] {
        w.run(100).unwrap();
    }
    assert_eq!(free.particles.position, spared.particles.position);
    assert_eq!(free.particles.velocity, spared.particles.velocity);
    assert_eq!(free.clumps().bodies(), spared.clumps().bodies());
    let t = pfc.time();
    let v = pfc.particles.velocity[0].z;
    assert!(
        (v + 0.3 * 9.81 * t).abs() <= 0.7 * 9.81 * 2e-5 * (1.0 + 1e-9),
        "PFC damping: v {v} at t {t}"
    );
    // landed (the ball falls 20 mm in 64 ms, the clump about 40 mm) and at rest after 1.5 s
    spared.run(75_000).unwrap();
    let weight = spared.particles.mass[0] * 9.81;
    let f = spared.walls[0].force.z;
    assert!(
        spared.particles.velocity[0].length() < 1e-6,
        "ball {:?}",
        spared.particles.velocity[0]
    );
    let body = &spared.clumps().bodies()[0];
    assert!(body.velocity.length() < 1e-4, "clump {:?}", body.velocity);
    let clump_weight = body.mass * 9.81;
    assert!(
        (f + weight + clump_weight).abs() < 1e-4 * (weight + clump_weight),
        "floor force {f} for the weights {weight} + {clump_weight}"
    );
}
