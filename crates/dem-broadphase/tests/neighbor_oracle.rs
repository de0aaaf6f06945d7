//! `NeighborList::build` against the O(n^2) oracle, in 2D and 3D: uniform and clustered
//! positions, size ratios 1 to 10, random skins, ghosts and clump ids. The pair sets must be
//! equal exactly (same criterion, same floating-point expression).

mod common;

use common::{oracle, scene, Rng};
use dem_broadphase::NeighborList;
use dem_core::{Dim, VecOps, D2, D3};
use proptest::prelude::*;

#[allow(clippy::too_many_arguments)]
fn check<D: Dim>(
    seed: u64,
    n: usize,
    ratio: f64,
    clustered: bool,
    ghost_frac: f64,
    clump_frac: f64,
    skin_factor: f64,
    outliers: usize,
) -> Result<(), TestCaseError> {
    let mut s = scene::<D>(seed, n, ratio, clustered, ghost_frac, clump_frac);
    // a few particles flown far away force the hashed grids (and pairs among the outliers)
    let mut rng = Rng(seed ^ 0x5eed);
    let far = rng.vector::<D>(1e4);
    for k in 0..outliers.min(n) {
        let i = rng.below(n as u64) as usize;
        s.x[i] = far * (1.0 + (k % 2) as f64) + rng.vector::<D>(2e-3);
    }
    let skin = 1e-3 * skin_factor;
    let mut nl = NeighborList::<D>::new(skin).unwrap();
    nl.build(&s.x, &s.r, s.n_local, &s.body);
    let want = oracle::<D>(&s.x, &s.r, s.n_local, &s.body, skin);
    prop_assert_eq!(nl.pairs(), &want[..]);
    // a second build on the same buffers gives the same answer
    nl.build(&s.x, &s.r, s.n_local, &s.body);
    prop_assert_eq!(nl.pairs(), &want[..]);
    prop_assert_eq!(nl.rebuild_count(), 2);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn matches_oracle_3d(
        seed in any::<u64>(), n in 0usize..400, ratio in 1.0f64..10.0, clustered in any::<bool>(),
        ghost_frac in 0.0f64..0.5, clump_frac in 0.0f64..0.5, skin_factor in 0.01f64..2.0,
        outliers in prop_oneof![Just(0usize), 1usize..6],
    ) {
        check::<D3>(seed, n, ratio, clustered, ghost_frac, clump_frac, skin_factor, outliers)?;
    }

    #[test]
    fn matches_oracle_2d(
        seed in any::<u64>(), n in 0usize..400, ratio in 1.0f64..10.0, clustered in any::<bool>(),
        ghost_frac in 0.0f64..0.5, clump_frac in 0.0f64..0.5, skin_factor in 0.01f64..2.0,
        outliers in prop_oneof![Just(0usize), 1usize..6],
    ) {
        check::<D2>(seed, n, ratio, clustered, ghost_frac, clump_frac, skin_factor, outliers)?;
    }

    /// Monodisperse and exactly-two-size scenes sit on the class boundaries.
    #[test]
    fn matches_oracle_on_class_boundaries(seed in any::<u64>(), n in 1usize..300, two in any::<bool>()) {
        let mut s = scene::<D3>(seed, n, 1.0, false, 0.2, 0.1);
        if two {
            for (i, r) in s.r.iter_mut().enumerate() {
                *r = if i % 3 == 0 { 2e-3 } else { 1e-3 };
            }
        }
        let mut nl = NeighborList::<D3>::new(2e-4).unwrap();
        nl.build(&s.x, &s.r, s.n_local, &s.body);
        prop_assert_eq!(nl.pairs(), &oracle::<D3>(&s.x, &s.r, s.n_local, &s.body, 2e-4)[..]);
    }
}

/// A lattice with the cutoff equal to the spacing: the strict `<` must agree with the oracle.
#[test]
fn lattice_at_the_cutoff() {
    let mut x = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                x.push(D3::vector(
                    i as f64 * 1e-3,
                    j as f64 * 1e-3,
                    k as f64 * 1e-3,
                ));
            }
        }
    }
    let r = vec![0.45e-3; x.len()];
    let mut nl = NeighborList::<D3>::new(0.1e-3).unwrap();
    nl.build(&x, &r, x.len(), &[]);
    assert_eq!(nl.pairs(), &oracle::<D3>(&x, &r, x.len(), &[], 0.1e-3)[..]);
}

#[test]
fn empty_and_single() {
    let mut nl = NeighborList::<D2>::new(1e-3).unwrap();
    nl.build(&[], &[], 0, &[]);
    assert!(nl.pairs().is_empty());
    assert!(!nl.needs_rebuild(&[]));
    let one = [D2::vector(1.0, 2.0, 0.0)];
    assert!(nl.needs_rebuild(&one));
    nl.build(&one, &[0.1], 1, &[]);
    assert!(nl.pairs().is_empty());
    assert!(!nl.needs_rebuild(&one));
    // a single ghost, and a local-ghost pair
    let two = [D2::vector(0.0, 0.0, 0.0), D2::vector(0.15, 0.0, 0.0)];
    nl.build(&two, &[0.1, 0.1], 0, &[]);
    assert!(nl.pairs().is_empty(), "ghost-ghost pairs are not listed");
    nl.build(&two, &[0.1, 0.1], 1, &[]);
    assert_eq!(nl.pairs(), &[[0, 1]]);
    nl.build(&two, &[0.1, 0.1], 2, &[4, 4]);
    assert!(nl.pairs().is_empty(), "members of one clump are not paired");
}

/// Three clusters 1e6 m apart: the grid falls back to hashing instead of allocating ~1e27 cells,
/// and the answer is still exact.
#[test]
fn far_apart_particles_do_not_blow_memory() {
    let mut rng = Rng(42);
    let offsets = [
        D3::vector(0.0, 0.0, 0.0),
        D3::vector(1e6, -1e6, 1e6),
        D3::vector(-1e6, 1e6, 2e6),
    ];
    let x: Vec<_> = (0..1500)
        .map(|i| offsets[i % 3] + rng.vector::<D3>(0.02))
        .collect();
    let r: Vec<f64> = (0..x.len()).map(|_| rng.range(1e-3, 3e-3)).collect();
    let mut nl = NeighborList::<D3>::new(5e-4).unwrap();
    nl.build(&x, &r, x.len(), &[]);
    assert_eq!(nl.pairs(), &oracle::<D3>(&x, &r, x.len(), &[], 5e-4)[..]);
    assert!(!nl.pairs().is_empty());
    // and in 2D, with one particle far away alone
    let mut x2: Vec<_> = (0..500).map(|_| rng.vector::<D2>(0.02)).collect();
    x2.push(D2::vector(1e6, 1e6, 0.0));
    let r2 = vec![1e-3; x2.len()];
    let mut nl2 = NeighborList::<D2>::new(5e-4).unwrap();
    nl2.build(&x2, &r2, x2.len(), &[]);
    assert_eq!(
        nl2.pairs(),
        &oracle::<D2>(&x2, &r2, x2.len(), &[], 5e-4)[..]
    );
}

/// needs_rebuild: false below skin/2, true above; true when the count changes.
#[test]
fn rebuild_criterion_is_half_the_skin() {
    fn run<D: Dim>() {
        let skin = 4e-4;
        let s = scene::<D>(7, 300, 3.0, false, 0.0, 0.0);
        let mut nl = NeighborList::<D>::new(skin).unwrap();
        assert!(nl.needs_rebuild(&s.x));
        nl.build(&s.x, &s.r, s.n_local, &[]);
        assert!(!nl.needs_rebuild(&s.x));
        let mut rng = Rng(9);
        // every particle moves 0.49 skin/2 in a random direction
        let moved: Vec<D::Vector> =
            s.x.iter()
                .map(|&x| {
                    let mut d = rng.vector::<D>(1.0);
                    while d.length() < 1e-3 {
                        d = rng.vector::<D>(1.0);
                    }
                    x + d * (0.49 * skin / d.length())
                })
                .collect();
        assert!(!nl.needs_rebuild(&moved));
        let mut one = s.x.clone();
        one[123] += D::up() * (0.51 * skin);
        assert!(nl.needs_rebuild(&one));
        assert!(nl.needs_rebuild(&s.x[..299]));
        nl.build(&moved, &s.r, s.n_local, &[]);
        assert!(!nl.needs_rebuild(&moved));
        assert_eq!(nl.rebuild_count(), 2);
    }
    run::<D2>();
    run::<D3>();
}

/// Every contact (gap < 0) that forms while all displacements stay below skin/2 is in the
/// list built before the motion: the reason for the skin.
#[test]
fn list_stays_valid_within_half_skin() {
    let skin = 5e-4;
    let s = scene::<D3>(11, 600, 5.0, true, 0.0, 0.0);
    let mut nl = NeighborList::<D3>::new(skin).unwrap();
    nl.build(&s.x, &s.r, s.n_local, &[]);
    let mut rng = Rng(5);
    let moved: Vec<_> =
        s.x.iter()
            .map(|&x| {
                let d = rng.vector::<D3>(1.0);
                x + d * (0.499 * skin / d.length().max(1e-12))
            })
            .collect();
    assert!(!nl.needs_rebuild(&moved));
    let touching = oracle::<D3>(&moved, &s.r, s.n_local, &[], 1e-300);
    for p in touching {
        assert!(nl.pairs().binary_search(&p).is_ok(), "missed contact {p:?}");
    }
}
