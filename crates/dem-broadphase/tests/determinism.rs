//! The neighbour list, the contact store and a pair-force gather give identical results on 1
//! and 2 threads.

mod common;

use common::scene;
use dem_broadphase::{ContactStore, NeighborList};
use dem_core::{Dim, ParticleId, VecOps, D2, D3};
use rayon::prelude::*;

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

/// Builds the list, syncs a store and gathers a fake pair force per particle; returns all of it.
fn run<D: Dim>() -> (Vec<[u32; 2]>, Vec<u32>, Vec<u32>, Vec<u64>) {
    let s = scene::<D>(3, 20_000, 5.0, true, 0.1, 0.05);
    let mut nl = NeighborList::<D>::new(3e-4).unwrap();
    nl.build(&s.x, &s.r, s.n_local, &s.body);
    let ids: Vec<ParticleId> = (0..s.x.len() as u64).rev().map(ParticleId).collect();
    let mut cs = ContactStore::<f64>::new();
    cs.sync(nl.pairs(), &ids);
    let f: Vec<f64> = cs
        .pairs()
        .par_iter()
        .map(|&[a, b]| 1.0 / (s.x[a as usize] - s.x[b as usize]).length().max(1e-9))
        .collect();
    let gathered: Vec<u64> = (0..s.x.len())
        .into_par_iter()
        .map(|p| {
            cs.incident(p)
                .iter()
                .map(|&e| {
                    if e & 1 == 0 {
                        f[(e >> 1) as usize]
                    } else {
                        -f[(e >> 1) as usize]
                    }
                })
                .sum::<f64>()
                .to_bits()
        })
        .collect();
    (
        nl.pairs().to_vec(),
        cs.incidence_offsets().to_vec(),
        cs.incidence().to_vec(),
        gathered,
    )
}

#[test]
fn one_and_two_threads_agree() {
    let one = pool(1).install(run::<D3>);
    let two = pool(2).install(run::<D3>);
    assert!(
        one.0.len() > 10_000,
        "the scene should be dense: {} pairs",
        one.0.len()
    );
    assert!(one == two);
    let one = pool(1).install(run::<D2>);
    let two = pool(2).install(run::<D2>);
    assert!(one == two);
}
