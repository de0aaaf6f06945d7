//! Checkpoint and restart: a run saved at step N and resumed in a freshly built scene
//! continues with the same bits as the uninterrupted run (positions, velocities, spins,
//! forces, time; and the energy ledger), in 2D and 3D, on the fused path (no energy tracking,
//! spatial sorting on) and on the tracked path (energy ledger, local damping), with a moving
//! wall, across neighbour-list rebuilds.

mod common;
use common::material;
use dem::prelude::*;
use std::path::PathBuf;

fn scene<D: Dim>(track: bool) -> World<D, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.6)).unwrap();
    let cfg = WorldConfig::<D> {
        local_damping: track.then(|| LocalDamping::new(0.1).unwrap()),
        track_energy: track,
        spatial_sort: !track,
        ..WorldConfig::<D>::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let (x, y) = (D::vector(1.0, 0.0, 0.0), D::up());
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, y).unwrap(), m))
        .unwrap();
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, x).unwrap(), m))
        .unwrap();
    // a side wall closing in at 5 cm/s
    let closing = Wall::new(WallShape::plane(x * 0.1, -x).unwrap(), m)
        .with_velocity(x * -0.05)
        .unwrap();
    w.add_wall(closing).unwrap();
    let mut rnd = common::uniform(99);
    let nz = if D::N == 3 { 3 } else { 1 };
    // in 3D "up" is z, so the lattice spans x, z (up) and y as depth
    let depth = if D::N == 3 {
        D::vector(0.0, 1.0, 0.0)
    } else {
        D::Vector::ZERO
    };
    for i in 0..12 {
        for j in 0..10 {
            for k in 0..nz {
                let r = 0.0027 + 0.0003 * rnd();
                let p = x * (0.005 + 0.0058 * i as f64)
                    + y * (0.005 + 0.0058 * j as f64)
                    + depth * (0.005 + 0.0058 * k as f64);
                let v = (x * (rnd() - 0.5) + y * (rnd() - 0.5) + depth * (rnd() - 0.5)) * 0.5;
                w.add_ball(p, v, r, m).unwrap();
            }
        }
    }
    if D::N == 3 {
        let d = D::vector(0.0, 1.0, 0.0);
        w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, d).unwrap(), m))
            .unwrap();
        w.add_wall(Wall::new(WallShape::plane(d * 0.025, -d).unwrap(), m))
            .unwrap();
    }
    w
}

fn dir() -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("dem-checkpoint");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn resume_matches<D: Dim>(track: bool) {
    let (before, after) = (60, 900);
    let mut a = scene::<D>(track);
    a.run(before).unwrap();
    let file = dir().join(format!("w{}d-{track}.checkpoint", D::N));
    a.save_checkpoint(&file).unwrap();
    // contacts with tangential history must span the checkpoint
    let at_save = a.touching_pairs();
    assert!(at_save > 20, "{at_save} contacts at the checkpoint");
    let rebuilds_at_save = a.neighbor_rebuilds();
    a.run(after).unwrap();
    assert!(
        a.neighbor_rebuilds() > rebuilds_at_save,
        "the resumed stretch must cross a neighbour-list rebuild"
    );
    let mut b = scene::<D>(track);
    b.load_checkpoint(&file).unwrap();
    assert_eq!(b.steps(), before);
    b.run(after).unwrap();
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.state_hash(), b.state_hash(), "{}D track={track}", D::N);
    assert_eq!(a.neighbor_rebuilds(), b.neighbor_rebuilds());
    assert_eq!(a.walls[2].shape, b.walls[2].shape);
    if track {
        assert_eq!(a.ledger(), b.ledger());
        assert!(a.ledger().dissipated_local_damping > 0.0);
    }
}

#[test]
fn resumed_run_has_the_same_bits_3d() {
    resume_matches::<D3>(false);
    resume_matches::<D3>(true);
}

#[test]
fn resumed_run_has_the_same_bits_2d() {
    resume_matches::<D2>(false);
    resume_matches::<D2>(true);
}

#[test]
fn a_bad_checkpoint_is_refused_with_its_reason() {
    let mut a = scene::<D2>(false);
    a.run(10).unwrap();
    let file = dir().join("truncated.checkpoint");
    a.save_checkpoint(&file).unwrap();
    // contacts with tangential history must span the checkpoint
    let at_save = a.touching_pairs();
    assert!(at_save > 20, "{at_save} contacts at the checkpoint");
    let bytes = std::fs::read(&file).unwrap();
    assert!(!file.with_extension("checkpoint.tmp").exists());
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    let e = scene::<D2>(false).load_checkpoint(&file).unwrap_err();
    assert!(e.to_string().contains("not a checkpoint"), "{e}");
    // a 2D state into a 3D world
    std::fs::write(&file, &bytes).unwrap();
    let mut w3 = scene::<D3>(false);
    let e = w3.load_checkpoint(&file).unwrap_err();
    assert!(e.to_string().contains("bad checkpoint"), "{e}");
    // a scene with a different number of walls
    let mut fewer = scene::<D2>(false);
    fewer.walls.pop();
    let e = fewer.load_checkpoint(&file).unwrap_err();
    assert!(e.to_string().contains("walls saved"), "{e}");
    let e = scene::<D2>(false)
        .load_checkpoint(&dir().join("missing"))
        .unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
}

/// A kill while the next checkpoint is being written: `save_checkpoint` writes `FILE.tmp` and renames it
/// onto `FILE`, so a kill before the rename leaves a torn `FILE.tmp` (here: the first half of the next
/// checkpoint's bytes) and the previous `FILE` whole: it loads, at its step. The next save replaces the
/// torn temporary file and leaves none.
#[test]
fn a_kill_mid_write_leaves_the_previous_checkpoint_whole() {
    let mut a = scene::<D2>(false);
    a.run(10).unwrap();
    let file = dir().join("killed.checkpoint");
    a.save_checkpoint(&file).unwrap();
    a.run(10).unwrap();
    let next = dir().join("next.checkpoint");
    a.save_checkpoint(&next).unwrap();
    let torn = std::fs::read(&next).unwrap();
    let tmp = file.with_extension("checkpoint.tmp");
    std::fs::write(&tmp, &torn[..torn.len() / 2]).unwrap();
    let mut b = scene::<D2>(false);
    b.load_checkpoint(&file).unwrap();
    assert_eq!(b.steps(), 10);
    a.save_checkpoint(&file).unwrap();
    assert!(!tmp.exists());
    let mut c = scene::<D2>(false);
    c.load_checkpoint(&file).unwrap();
    assert_eq!(c.steps(), 20);
}

/// Corn clumps raining into a box onto a bucket-shaped polyline carried by a dynamic body on a
/// rope, with a servo holding a stress on a lid: clumps, mesh contacts, body, rope and servo
/// state all resume with the same bits.
fn machine_scene() -> World<D2, LinearSpringDashpot> {
    use dem::dem_clump::builtin;
    use dem::dem_clump::generate::{
        generate, Container, SampleSettings, SampleTarget, ShapeDistribution,
    };
    use dem::dem_integrator::RigidBody;
    use dem::dem_walls::{bucket, MeshWall};
    use dem::{Body, Rope, Servo, ServoTarget, WallRef};
    use glam::DVec2;
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.3, 0.5)).unwrap();
    let cfg = WorldConfig::<D2> {
        depth: 0.01,
        local_damping: Some(LocalDamping::new(0.3).unwrap()),
        ..WorldConfig::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    for (p, n) in [
        (DVec2::ZERO, DVec2::Y),
        (DVec2::ZERO, DVec2::X),
        (DVec2::new(0.3, 0.0), -DVec2::X),
    ] {
        w.add_wall(Wall::new(WallShape::plane(p, n).unwrap(), m))
            .unwrap();
    }
    let lid = w
        .add_wall(Wall::new(
            WallShape::plane(DVec2::new(0.0, 0.4), -DVec2::Y).unwrap(),
            m,
        ))
        .unwrap();
    let shapes = ShapeDistribution::single(builtin::corn(), builtin::corn_size());
    let container = Container::<D2>::Box {
        min: DVec2::new(0.01, 0.005),
        max: DVec2::new(0.29, 0.07),
    };
    let mut set = SampleSettings::new(855.0);
    set.depth = 0.01;
    let sample = generate(&shapes, &container, SampleTarget::Count(80), &set).unwrap();
    w.add_sample(&sample, m).unwrap();
    let geometry = std::sync::Arc::new(bucket::bucket_profile_2d().unwrap());
    let mesh = MeshWall::<D2>::new(geometry, m)
        .unwrap()
        .with_pose(DVec2::new(0.25, 0.12), 0.0)
        .unwrap();
    let mesh = w.add_mesh_wall(mesh).unwrap();
    let mut body = Body::new(RigidBody::new(2.0, 0.01, DVec2::new(0.15, 0.12), 0.0).unwrap());
    body.ropes
        .push(Rope::new(DVec2::ZERO, DVec2::new(0.15, 0.5), 1e4, 0.42).unwrap());
    w.add_body(body, &[mesh]).unwrap();
    let servo = Servo::new(
        vec![WallRef::Plain(lid)],
        -DVec2::Y,
        ServoTarget::Stress {
            stress: 50.0,
            area: 0.3 * 0.01,
        },
        0.05,
    )
    .unwrap();
    w.add_servo(servo).unwrap();
    w
}

#[test]
fn clumps_meshes_bodies_ropes_and_servos_resume_with_the_same_bits() {
    let (before, after) = (6000, 6000);
    let mut a = machine_scene();
    a.run(before).unwrap();
    let file = dir().join("machines.checkpoint");
    a.save_checkpoint(&file).unwrap();
    a.run(after).unwrap();
    let mut b = machine_scene();
    b.load_checkpoint(&file).unwrap();
    b.run(after).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(a.clumps().bodies(), b.clumps().bodies());
    assert_eq!(a.bodies()[0].state, b.bodies()[0].state);
    assert_eq!(a.servos(), b.servos());
    assert_eq!(a.walls[3].shape, b.walls[3].shape);
    // the scene did something: clumps touch, the servo moved its lid
    let touching = a.touching_pairs() + a.touching_wall_contacts();
    assert!(touching > 3, "{touching} contacts");
    assert!(a.walls[3].shape != machine_scene().walls[3].shape);
}
