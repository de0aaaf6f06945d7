//! Timing of a packed bed (run with `cargo test --release -p dem-broadphase --test timing --
//! --ignored --nocapture`). Not an assertion on speed: a record of it.

mod common;

use common::Rng;
use dem_broadphase::{spatial_order, CellOrder, ContactStore, NeighborList};
use dem_core::{Dim, ParticleId, D3};
use std::time::Instant;

#[test]
#[ignore]
fn bed_of_80k_spheres() {
    // jittered simple-cubic bed: 44^3 = 85184 spheres of radius 2 mm, spacing 4.1 mm
    let mut rng = Rng(1);
    let mut x = Vec::new();
    for i in 0..44 {
        for j in 0..44 {
            for k in 0..44 {
                let p = D3::vector(i as f64, j as f64, k as f64) * 4.1e-3;
                x.push(p + rng.vector::<D3>(0.05e-3));
            }
        }
    }
    // a shuffled storage order, then the Morton order the world would use
    for i in (1..x.len()).rev() {
        x.swap(i, rng.below(i as u64 + 1) as usize);
    }
    let r = vec![2e-3; x.len()];
    let ids: Vec<ParticleId> = (0..x.len() as u64).map(ParticleId).collect();
    for sorted in [false, true] {
        let xs: Vec<_> = if sorted {
            spatial_order::<D3>(&x, 4.8e-3, CellOrder::default())
                .unwrap()
                .iter()
                .map(|&p| x[p as usize])
                .collect()
        } else {
            x.clone()
        };
        let mut nl = NeighborList::<D3>::new(0.8e-3).unwrap();
        let mut cs = ContactStore::<[f64; 3]>::new();
        nl.build(&xs, &r, xs.len(), &[]);
        cs.sync(nl.pairs(), &ids);
        let reps = 20;
        let t = Instant::now();
        for _ in 0..reps {
            nl.build(&xs, &r, xs.len(), &[]);
        }
        let build = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        for _ in 0..reps {
            cs.sync(nl.pairs(), &ids);
        }
        let sync = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        let mut flag = false;
        for _ in 0..reps {
            flag |= nl.needs_rebuild(&xs);
        }
        let check = t.elapsed().as_secs_f64() / reps as f64;
        assert!(!flag);
        println!(
            "sorted {sorted}: {} spheres, {} pairs ({:.2}/sphere), build {:.2} ms, sync {:.2} ms, check {:.3} ms ({} threads)",
            xs.len(),
            nl.pairs().len(),
            nl.pairs().len() as f64 / xs.len() as f64,
            build * 1e3,
            sync * 1e3,
            check * 1e3,
            rayon::current_num_threads()
        );
    }
}

/// A polydisperse cloud (radii log-uniform over a ratio of 10) against a monodisperse one with
/// the same count and solid fraction: the multilevel grid keeps the cost per particle close.
#[test]
#[ignore]
fn polydisperse_ratio_10() {
    for ratio in [1.0, 5.0, 10.0] {
        let s = common::scene::<D3>(5, 80_000, ratio, false, 0.0, 0.0);
        let mut nl = NeighborList::<D3>::new(0.2e-3).unwrap();
        let perm = spatial_order::<D3>(&s.x, 4e-3, CellOrder::default()).unwrap();
        let x: Vec<_> = perm.iter().map(|&p| s.x[p as usize]).collect();
        let r: Vec<_> = perm.iter().map(|&p| s.r[p as usize]).collect();
        nl.build(&x, &r, x.len(), &[]);
        let reps = 10;
        let t = Instant::now();
        for _ in 0..reps {
            nl.build(&x, &r, x.len(), &[]);
        }
        println!(
            "ratio {ratio}: {} pairs, {} levels, build {:.2} ms",
            nl.pairs().len(),
            nl.level_count(),
            t.elapsed().as_secs_f64() / reps as f64 * 1e3
        );
    }
}
