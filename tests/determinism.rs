//! Determinism: the same scene stepped on 1 and on 2 threads gives identical state bits
//! (the pair forces are gathered in a fixed order, and every reduction adds fixed chunks in
//! order).

mod common;
use common::material;
use dem::dem_walls::{MeshGeometry, MeshWall};
use dem::prelude::*;

fn scene<D: Dim>() -> World<D, LinearSpringDashpot> {
    scene_with::<D>(false)
}

/// The scene, with the energy ledger on or off.
fn scene_with<D: Dim>(track_energy: bool) -> World<D, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let cfg = WorldConfig::<D> {
        local_damping: Some(LocalDamping::new(0.1).unwrap()),
        track_energy,
        ..WorldConfig::<D>::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let (x, y) = (D::vector(1.0, 0.0, 0.0), D::up());
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, y).unwrap(), m))
        .unwrap();
    w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, x).unwrap(), m))
        .unwrap();
    w.add_wall(Wall::new(WallShape::plane(x * 0.2, -x).unwrap(), m))
        .unwrap();
    let z = if D::N == 3 {
        D::vector(0.0, 1.0, 0.0)
    } else {
        D::Vector::ZERO
    };
    if D::N == 3 {
        w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, z).unwrap(), m))
            .unwrap();
        w.add_wall(Wall::new(WallShape::plane(z * 0.05, -z).unwrap(), m))
            .unwrap();
    }
    // a jittered lattice, sizes 2-3.5 mm
    let mut rnd = common::uniform(12345);
    // 4500 balls in 3D, 2250 discs in 2D: above the size below which a world steps on one
    // thread (2048 particles), so that two threads do share the stages
    let (nz, nj) = if D::N == 3 { (6, 30) } else { (1, 90) };
    for i in 0..25 {
        for j in 0..nj {
            for k in 0..nz {
                let r = 0.002 + 0.0015 * rnd();
                let p = x * (0.006 + 0.0075 * i as f64 + 0.001 * rnd())
                    + y * (0.006 + 0.0075 * j as f64)
                    + z * (0.006 + 0.0075 * k as f64);
                let v = x * (rnd() - 0.5) + y * (rnd() - 0.5) + z * (rnd() - 0.5);
                w.add_ball(p, v, r, m).unwrap();
            }
        }
    }
    w
}

/// Runs `f` on a pool of `threads` workers.
fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn hash_on<D: Dim>(threads: usize) -> u64 {
    on_threads(threads, || {
        let mut w = scene::<D>();
        w.run(1500).unwrap();
        assert!(w.neighbor_rebuilds() > 1);
        eprintln!(
            "{}D touching {} rebuilds {} t {}",
            D::N,
            w.touching_pairs(),
            w.neighbor_rebuilds(),
            w.time()
        );
        assert!(w.touching_pairs() > 10);
        w.state_hash()
    })
}

#[test]
fn same_bits_on_one_and_two_threads_3d() {
    assert_eq!(hash_on::<D3>(1), hash_on::<D3>(2));
}

#[test]
fn same_bits_on_one_and_two_threads_2d() {
    assert_eq!(hash_on::<D2>(1), hash_on::<D2>(2));
}

/// The fused force path (no energy ledger: pair forces summed onto the particles in blocks, each
/// block adding the wall forces of its own candidates, found by local index) against the buffered
/// path of the ledger (every pair force into a buffer, the gather, then the walls' serial loop
/// over their candidates): the same per-particle sums in the same order, so the same positions
/// and velocities, bit for bit, on 2 and 3 threads (2 and 3 blocks) as on 1. A block that missed
/// a wall candidate of its own, or took one of another block's, would differ at the first wall
/// contact.
#[test]
fn fused_path_with_walls_matches_the_ledger_path() {
    let run = |threads: usize, track: bool| {
        on_threads(threads, || {
            let mut w = scene_with::<D3>(track);
            w.run(1500).unwrap();
            eprintln!("walls touched {}", w.touching_wall_contacts());
            assert!(w.neighbor_rebuilds() > 1);
            assert!(w.touching_wall_contacts() > 10);
            let bits = |v: &[DVec3]| {
                v.iter()
                    .map(|x| x.to_array().map(f64::to_bits))
                    .collect::<Vec<_>>()
            };
            (bits(&w.particles.position), bits(&w.particles.velocity))
        })
    };
    let reference = run(1, true);
    for threads in [1, 2, 3] {
        assert!(run(threads, false) == reference, "{threads} threads");
    }
}

/// Adding a particle between steps re-evaluates the forces of the current state; the contact
/// histories of the existing contacts must not take a second increment for that step. A ball
/// added far away changes nothing, so the run must match one without it, bit for bit (positions
/// of the original particles).
#[test]
fn adding_a_far_particle_mid_run_changes_nothing() {
    let run = |add: bool| {
        let mut w = scene::<D3>();
        w.run(300).unwrap();
        if add {
            let m = w.particles.material[0];
            w.add_ball(DVec3::new(0.1, 0.025, 10.0), DVec3::ZERO, 0.003, m)
                .unwrap();
        }
        w.run(300).unwrap();
        let n = w.particles.len() - usize::from(add);
        w.particles.position[..n].to_vec()
    };
    let (a, b) = (run(false), run(true));
    let diff = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(diff, 0, "{diff} of {} particles differ", a.len());
}

/// `run(n)` leaves each step's closing half kick to the next step's kick-drift pass; that must
/// give the bits of `n` single steps, including across neighbour rebuilds, and leave the
/// velocities fully kicked when it returns.
#[test]
fn run_gives_the_bits_of_single_steps() {
    let mut a = scene::<D3>();
    let mut b = scene::<D3>();
    a.run(150).unwrap();
    a.run(150).unwrap();
    for _ in 0..300 {
        b.step().unwrap();
    }
    assert!(a.neighbor_rebuilds() > 1);
    assert_eq!(a.state_hash(), b.state_hash());
    let v = |w: &World<D3, LinearSpringDashpot>| {
        w.particles
            .velocity
            .iter()
            .map(|v| v.to_array().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(v(&a), v(&b));
}

/// The determinism scene's box filled with clumps instead of balls: 750 bodies (3D: 4500) of
/// three templates (a pair, a bent triple, a single: a symmetric, an asymmetric and a spherical
/// top in 3D), so the clump stages run in several parts, with local damping and the energy
/// ledger on.
fn clump_scene<D: dem::dem_clump::ClumpDim>() -> World<D, LinearSpringDashpot> {
    let base = scene::<D>();
    let m = base.particles.material[0];
    let cfg = WorldConfig::<D> {
        local_damping: Some(LocalDamping::new(0.1).unwrap()),
        track_energy: true,
        ..WorldConfig::<D>::default()
    };
    let mut mats = MaterialTable::new();
    mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    for wall in base.walls.iter() {
        w.add_wall(wall.clone()).unwrap();
    }
    let (x, y) = (D::vector(1.0, 0.0, 0.0), D::up());
    let r = 0.0015;
    let templates = [
        ClumpTemplate::<D>::new("pair", vec![x * -0.0015, x * 0.0015], vec![r, r]).unwrap(),
        ClumpTemplate::<D>::new(
            "bent",
            vec![x * -0.0015, x * 0.0015, y * 0.0018],
            vec![r, r * 0.9, r * 0.8],
        )
        .unwrap(),
        ClumpTemplate::<D>::single("single", 0.002).unwrap(),
    ];
    for (k, i) in (0..base.particles.len()).enumerate() {
        let t = &templates[k % 3];
        // 3D: four times the balls' speeds (up to 2 m/s), so that the bodies collide within
        // the run (2D: the balls' speeds; faster 2D bodies overlap too far for this stiffness)
        let speed = if D::N == 3 { 4.0 } else { 1.0 };
        let (p, v) = (
            base.particles.position[i],
            base.particles.velocity[i] * speed,
        );
        w.add_clump(t, p, D::Rotation::IDENTITY, v, D::AngVector::ZERO, m)
            .unwrap();
    }
    w
}

fn clump_bits_on<D: dem::dem_clump::ClumpDim>(threads: usize) -> (u64, u64) {
    on_threads(threads, || {
        let mut w = clump_scene::<D>();
        w.run(1500).unwrap();
        eprintln!(
            "{}D clumps {} touching {} t {}",
            D::N,
            w.clumps().len(),
            w.touching_pairs(),
            w.time()
        );
        assert!(w.touching_pairs() > 10);
        (
            w.state_hash(),
            w.ledger().dissipated_local_damping.to_bits(),
        )
    })
}

/// Clumps: the body stages (gather, kicks, drift, member sync) are split between threads; the
/// state and the local-damping work must be the same bits on 1, 2 and 3 threads.
#[test]
fn clumps_give_the_same_bits_on_any_thread_count() {
    let one = clump_bits_on::<D3>(1);
    assert_eq!(one, clump_bits_on::<D3>(2));
    assert_eq!(one, clump_bits_on::<D3>(3));
    let one = clump_bits_on::<D2>(1);
    assert_eq!(one, clump_bits_on::<D2>(2));
    assert_eq!(one, clump_bits_on::<D2>(3));
}

/// 3000 balls in two layers on a triangle-mesh floor under gravity (the lower layer, 1500 balls,
/// starts on the mesh: several parts of the mesh contact pass, `MESH_PART` = 256 candidates each), with the
/// energy ledger on.
fn mesh_scene() -> World<D3, LinearSpringDashpot> {
    let mut mats = MaterialTable::new();
    let m = mats.add(material(1e5, 0.5, 0.5)).unwrap();
    let cfg = WorldConfig::<D3> {
        local_damping: Some(LocalDamping::new(0.1).unwrap()),
        track_energy: true,
        gravity: DVec3::new(0.0, 0.0, -9.81),
        ..WorldConfig::<D3>::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg).unwrap();
    let (lx, ly) = (0.38, 0.23);
    let v = vec![
        DVec3::ZERO,
        DVec3::new(lx, 0.0, 0.0),
        DVec3::new(lx, ly, 0.0),
        DVec3::new(0.0, ly, 0.0),
    ];
    let floor = MeshGeometry::triangles(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    w.add_mesh_wall(MeshWall::new(std::sync::Arc::new(floor), m).unwrap())
        .unwrap();
    for (p, n) in [
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(lx, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, ly, 0.0), -DVec3::Y),
    ] {
        w.add_wall(Wall::new(WallShape::plane(p, n).unwrap(), m))
            .unwrap();
    }
    let mut rnd = common::uniform(777);
    for i in 0..50 {
        for j in 0..30 {
            for k in 0..2 {
                let r = 0.002 + 0.0015 * rnd();
                let p = DVec3::new(
                    0.006 + 0.0075 * i as f64 + 0.001 * rnd(),
                    0.006 + 0.0075 * j as f64,
                    // the lower layer just touching the mesh
                    r + 0.0075 * k as f64,
                );
                let v = DVec3::new(rnd() - 0.5, rnd() - 0.5, 0.0) * 0.02;
                w.add_ball(p, v, r, m).unwrap();
            }
        }
    }
    w
}

/// A mesh wall's contact pass runs in parts: the state, the ledger and the mesh's load are the same
/// bits on 1, 2 and 3 threads.
#[test]
fn mesh_contacts_give_the_same_bits_on_any_thread_count() {
    let run = |threads: usize| {
        on_threads(threads, || {
            let mut w = mesh_scene();
            w.run(1500).unwrap();
            let mesh = &w.mesh_walls()[0];
            assert!(mesh.contacts > 2 * 256, "{} on the mesh", mesh.contacts);
            (
                w.state_hash(),
                format!("{:?}", w.ledger()),
                mesh.force.to_array().map(f64::to_bits),
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}
