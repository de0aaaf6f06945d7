//! `ContactStore::sync`: history carried by global id across a permutation of the storage,
//! pairs that left dropped, canonical orientation, complete and ordered incidence lists.

mod common;

use common::{scene, Rng};
use dem_broadphase::{spatial_order, CellOrder, ContactStore, NeighborList};
use dem_core::{Dim, ParticleId, D2, D3};
use proptest::prelude::*;
use std::collections::HashMap;

/// History = the global ids of the pair as the store saw them, so a carried value can be
/// checked against the pair it lands on, orientation included.
type Hist = (u64, u64);

fn check_incidence(cs: &ContactStore<Hist>, n: usize) {
    let off = cs.incidence_offsets();
    assert_eq!(off.len(), n + 1);
    assert_eq!(off[n] as usize, 2 * cs.len());
    assert_eq!(cs.incidence().len(), 2 * cs.len());
    let mut seen = vec![0u8; 2 * cs.len()];
    for p in 0..n {
        let list = cs.incident(p);
        assert!(
            list.windows(2).all(|w| (w[0] >> 1) < (w[1] >> 1)),
            "not increasing in k"
        );
        for &e in list {
            let (k, s) = ((e >> 1) as usize, (e & 1) as usize);
            assert_eq!(cs.pairs()[k][s] as usize, p);
            seen[e as usize] += 1;
        }
    }
    assert!(
        seen.iter().all(|&c| c == 1),
        "every (pair, side) exactly once"
    );
}

fn check_orientation(cs: &ContactStore<Hist>, ids: &[ParticleId]) {
    for &[a, b] in cs.pairs() {
        assert!(ids[a as usize] < ids[b as usize]);
    }
}

fn run<D: Dim>(seed: u64, n: usize, ratio: f64) {
    let mut rng = Rng(seed ^ 0xabcdef);
    let s = scene::<D>(seed, n, ratio, true, 0.0, 0.0);
    // global ids: a random injection, unrelated to storage order
    let mut ids: Vec<ParticleId> = (0..n)
        .map(|i| ParticleId(rng.below(1 << 40) * 1024 + i as u64))
        .collect();
    let mut x = s.x.clone();
    let mut r = s.r.clone();
    let skin = 5e-4;
    let mut nl = NeighborList::<D>::new(skin).unwrap();
    let mut cs = ContactStore::<Hist>::new();
    nl.build(&x, &r, n, &[]);
    cs.sync(nl.pairs(), &ids);
    assert_eq!(cs.len(), nl.pairs().len());
    assert_eq!(cs.carried_count(), 0);
    check_orientation(&cs, &ids);
    check_incidence(&cs, n);
    // stamp every pair with its ids
    let stamp: Vec<Hist> = cs
        .pairs()
        .iter()
        .map(|&[a, b]| (ids[a as usize].0, ids[b as usize].0))
        .collect();
    cs.history_mut().copy_from_slice(&stamp);
    let before: HashMap<Hist, ()> = stamp.iter().map(|&h| (h, ())).collect();

    // reorder the storage (Morton order of the moved particles) and move them: some pairs leave,
    // some arrive
    for xi in x.iter_mut() {
        *xi += rng.vector::<D>(2.0 * skin);
    }
    let perm = spatial_order::<D>(&x, 4e-3, CellOrder::default()).unwrap();
    x = perm.iter().map(|&p| x[p as usize]).collect();
    r = perm.iter().map(|&p| r[p as usize]).collect();
    ids = perm.iter().map(|&p| ids[p as usize]).collect();
    nl.build(&x, &r, n, &[]);
    cs.sync(nl.pairs(), &ids);
    check_orientation(&cs, &ids);
    check_incidence(&cs, n);
    let mut carried = 0;
    for (k, &[a, b]) in cs.pairs().iter().enumerate() {
        let key = (ids[a as usize].0, ids[b as usize].0);
        if before.contains_key(&key) {
            assert_eq!(cs.history()[k], key, "history carried to the same id pair");
            carried += 1;
        } else {
            assert_eq!(
                cs.history()[k],
                (0, 0),
                "a new pair starts from the default"
            );
        }
    }
    assert_eq!(carried, cs.carried_count());
    if before.len() > 50 {
        assert!(carried > 0, "some contacts survive a small motion");
    }
    // the pairs that left are gone: the store holds exactly the new list (re-oriented)
    let mut listed: Vec<[u32; 2]> = cs
        .pairs()
        .iter()
        .map(|&[a, b]| [a.min(b), a.max(b)])
        .collect();
    listed.sort_unstable();
    assert_eq!(listed, nl.pairs());
    // an empty sync drops everything
    cs.sync(&[], &ids);
    assert!(cs.is_empty());
    assert_eq!(cs.incidence_offsets(), vec![0u32; n + 1].as_slice());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn history_follows_ids_3d(seed in any::<u64>(), n in 1usize..300, ratio in 1.0f64..6.0) {
        run::<D3>(seed, n, ratio);
    }
    #[test]
    fn history_follows_ids_2d(seed in any::<u64>(), n in 1usize..300, ratio in 1.0f64..6.0) {
        run::<D2>(seed, n, ratio);
    }
}

/// Swapping the storage slots of two touching particles keeps the pair's orientation by id.
#[test]
fn swap_does_not_flip_history() {
    let mut cs = ContactStore::<f64>::new();
    let ids = [ParticleId(10), ParticleId(20)];
    cs.sync(&[[0, 1]], &ids);
    cs.history_mut()[0] = -3.0;
    let swapped = [ParticleId(20), ParticleId(10)];
    cs.sync(&[[0, 1]], &swapped);
    assert_eq!(cs.pairs(), &[[1, 0]], "first member is the lower id");
    assert_eq!(cs.history(), &[-3.0]);
    assert_eq!(cs.incident(1), &[0]);
    assert_eq!(cs.incident(0), &[1]);
}

#[test]
fn empty_store() {
    let cs = ContactStore::<f64>::default();
    assert!(cs.is_empty());
    assert_eq!(cs.incidence_offsets(), &[0]);
    let mut cs = ContactStore::<f64>::new();
    cs.sync(&[], &[]);
    assert_eq!(cs.incidence_offsets(), &[0]);
    assert_eq!(cs.len(), 0);
}

/// Issue 7 (memory): the store used to double-buffer its pairs, 24-byte keys and history, so
/// after the second sync it held two full sets. After any number of syncs it must hold one set
/// of its documented arrays, sized exactly for the last sync: pairs (8 B), history
/// (`size_of::<H>()`), key order (4 B) and incidence (8 B) per pair; ids (8 B) and offsets
/// (4 B) per particle. A list a few pairs longer than the last must not double a buffer either.
#[test]
fn store_holds_one_set_of_arrays() {
    use std::mem::size_of;
    let n = 2000usize;
    // a chain with next-but-one links: 2n - 3 pairs, sorted as a neighbour list gives them
    let mut pairs: Vec<[u32; 2]> = Vec::new();
    for i in 0..n as u32 {
        for j in [i + 1, i + 2] {
            if (j as usize) < n {
                pairs.push([i, j]);
            }
        }
    }
    let ids: Vec<ParticleId> = (0..n as u64)
        .map(|i| ParticleId((i * 7919) % 2003))
        .collect();
    let expect = |p: usize| p * (8 + size_of::<Hist>() + 4 + 8) + n * 8 + (n + 1) * 4;
    let mut cs = ContactStore::<Hist>::new();
    cs.sync(&pairs, &ids);
    assert_eq!(cs.heap_bytes(), expect(pairs.len()));
    cs.history_mut().iter_mut().for_each(|h| *h = (1, 1));
    // same pairs and count, storage reversed (ids move with their particles)
    let rev: Vec<ParticleId> = ids.iter().rev().copied().collect();
    let m = |i: u32| n as u32 - 1 - i;
    let mut moved: Vec<[u32; 2]> = pairs.iter().map(|&[a, b]| [m(b), m(a)]).collect();
    moved.sort_unstable();
    cs.sync(&moved, &rev);
    assert_eq!(cs.carried_count(), pairs.len());
    assert_eq!(cs.heap_bytes(), expect(pairs.len()));
    // three pairs more
    moved.extend([[0, 5], [0, 6], [0, 7]]);
    moved.sort_unstable();
    cs.sync(&moved, &rev);
    assert_eq!(cs.carried_count(), pairs.len());
    assert_eq!(cs.heap_bytes(), expect(moved.len()));
}
