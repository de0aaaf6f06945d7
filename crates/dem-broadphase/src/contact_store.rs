//! Pair list with contact history carried across neighbour-list rebuilds, and the pair-to-particle
//! incidence used for a deterministic parallel force gather.

use dem_core::ParticleId;
use rayon::prelude::*;

/// Above this many pairs the key sort runs in parallel.
const PAR_SORT_MIN: usize = 16_384;
/// "No earlier pair" in the merge's source map.
const NONE: u32 = u32::MAX;

/// Rearranges `h` in place so that `h[k]` becomes the old `h[src[k]]` (or `H::default()` where
/// `src[k] == NONE`) for `k` in `0..src.len()`, and `h` ends `src.len()` long. `src` must be
/// injective on its non-`NONE` entries (each old value goes to at most one place), which the
/// merge guarantees. The map "k takes from src[k]" is then a set of disjoint chains and
/// cycles: a chain starts at a position whose old value nobody takes and is copied along
/// towards its end; a cycle needs one temporary. O(len) moves, two bit sets of scratch.
fn gather_in_place<H: Copy + Default>(h: &mut Vec<H>, src: &[u32]) {
    let p_new = src.len();
    let m = h.len().max(p_new);
    h.reserve_exact(m - h.len());
    h.resize(m, H::default());
    let bit = |v: &[u64], i: usize| (v[i >> 6] >> (i & 63)) & 1 == 1;
    let set = |v: &mut [u64], i: usize| v[i >> 6] |= 1 << (i & 63);
    let mut needed = vec![0u64; m.div_ceil(64)];
    let mut done = vec![0u64; m.div_ceil(64)];
    for &s in src {
        if s != NONE {
            set(&mut needed, s as usize);
        }
    }
    for start in 0..p_new {
        if bit(&needed, start) || bit(&done, start) {
            continue;
        }
        let mut cur = start;
        loop {
            set(&mut done, cur);
            let s = src[cur];
            if s == NONE {
                h[cur] = H::default();
                break;
            }
            h[cur] = h[s as usize];
            if s as usize >= p_new {
                break;
            }
            cur = s as usize;
        }
    }
    // what is left are cycles among the new positions
    for start in 0..p_new {
        if bit(&done, start) {
            continue;
        }
        let first = h[start];
        let mut cur = start;
        loop {
            set(&mut done, cur);
            let s = src[cur] as usize;
            if s == start {
                h[cur] = first;
                break;
            }
            h[cur] = h[s];
            cur = s;
        }
    }
    h.truncate(p_new);
}

/// The pairs of the current neighbour list with one history value `H` per pair (tangential
/// spring, rolling spring, ... as the contact law declares), kept across rebuilds.
///
/// After each [`NeighborList::build`](crate::NeighborList::build) call
/// [`sync`](Self::sync) with the new pairs and the global ids: the stored list becomes the new
/// one and every pair that was already present, matched by its pair of *global* ids, keeps its
/// history; new pairs start from `H::default()`. Local indices may change between syncs (storage
/// reordered in space, particles migrated), ids may not.
///
/// **Orientation.** Pair `k` is stored as `[a, b]` (local indices) with `ids[a] < ids[b]`, so the
/// history is always seen from the lower-id particle as `i`: swapping the storage positions of
/// the two particles does not flip the sign of a tangential spring. The pairs keep the order of
/// the input list (sorted by local index, cache friendly).
///
/// **Matching** costs O(P log P) for P pairs: the new pairs are sorted by their key
/// (id_lo, id_hi, k) (in parallel for large P) and merged with the order kept from the previous
/// sync, a linear walk. Duplicate keys (possible only with periodic self-images) are matched in
/// order.
///
/// **Memory.** The store keeps one set of arrays: the pairs (8 bytes each), the history
/// (`size_of::<H>()`), the incidence (8 bytes per pair, 4 per particle), the key order of the
/// pairs (4 bytes per pair, pair indices sorted by key) and the ids of the last sync (8 bytes
/// per particle), from which the old keys are read again instead of being stored (24 bytes per
/// pair saved). During `sync` the new key order and the merge's source map (4 bytes per pair
/// each) live in the incidence buffer, the history is moved in place, and the new pairs
/// overwrite the old ones after the merge: no array is allocated twice, nothing is freed, and
/// [`heap_bytes`](Self::heap_bytes) reports what is held.
///
/// **Incidence.** `sync` also builds, for every particle `p` in `0..ids.len()`, the list of the
/// pairs it belongs to in increasing pair index, as CSR: entries
/// `incidence()[incidence_offsets()[p]..incidence_offsets()[p + 1]]`, each `k << 1 | s` with
/// `s = 0` when `p` is the pair's first member and `1` when second. A force loop can compute one
/// force per pair in parallel, then each particle sums its incident pair forces in this fixed
/// order: results are bitwise identical for any thread count.
#[derive(Clone, Debug)]
pub struct ContactStore<H: Copy + Default> {
    pairs: Vec<[u32; 2]>,
    history: Vec<H>,
    /// Pair indices sorted by key (ids of the two members, then the index): the order the next
    /// sync merges against.
    order: Vec<u32>,
    /// The ids of the last sync, indexed by the local indices of `pairs`.
    ids: Vec<u64>,
    offsets: Vec<u32>,
    /// The incidence lists; during `sync`, scratch for the new key order.
    incidence: Vec<u32>,
    carried: usize,
}

impl<H: Copy + Default> Default for ContactStore<H> {
    fn default() -> Self {
        Self::new()
    }
}

impl<H: Copy + Default> ContactStore<H> {
    /// An empty store.
    pub fn new() -> Self {
        Self {
            pairs: Vec::new(),
            history: Vec::new(),
            order: Vec::new(),
            ids: Vec::new(),
            offsets: vec![0],
            incidence: Vec::new(),
            carried: 0,
        }
    }

    /// Replaces the pair list by `pairs` (local indices into `ids`), carrying the history of
    /// every pair already present (matched by global id), and rebuilds the incidence lists for
    /// the `ids.len()` particles.
    ///
    /// # Panics
    /// If a pair index is out of range of `ids`, or there are `2^31` pairs or more.
    pub fn sync(&mut self, pairs: &[[u32; 2]], ids: &[ParticleId]) {
        let n = ids.len();
        assert!(
            pairs.len() < (1usize << 31),
            "too many pairs for the incidence encoding"
        );
        for (k, &[a, b]) in pairs.iter().enumerate() {
            assert!(
                (a as usize) < n && (b as usize) < n,
                "pair {k} = [{a}, {b}] is out of range of the {n} particles"
            );
        }
        // The key (id_lo, id_hi, k) is a total order over distinct pair indices, so the
        // unstable sort has one result whatever the thread count.
        let new_key = |k: u32| {
            let [a, b] = pairs[k as usize];
            let (ia, ib) = (ids[a as usize].0, ids[b as usize].0);
            (ia.min(ib), ia.max(ib), k)
        };
        // exact reservations: a list a few pairs longer than the last must not double a buffer
        let mut order = std::mem::take(&mut self.incidence);
        order.clear();
        order.reserve_exact(2 * pairs.len());
        order.extend(0..pairs.len() as u32);
        if order.len() >= PAR_SORT_MIN {
            order.par_sort_unstable_by_key(|&k| new_key(k));
        } else {
            order.sort_unstable_by_key(|&k| new_key(k));
        }

        // the old keys, read from the old (oriented) pairs and the old ids
        let (old_pairs, old_ids) = (&self.pairs, &self.ids);
        let old_key = |k: u32| {
            let [a, b] = old_pairs[k as usize];
            (old_ids[a as usize], old_ids[b as usize])
        };
        // the merge records, for each new pair, the old pair whose history it takes (`src`, in
        // the second half of the scratch), then the history is moved in place
        let p_new = pairs.len();
        order.resize(2 * p_new, NONE);
        let (new_order, src) = order.split_at_mut(p_new);
        let (mut o, mut carried) = (0, 0);
        let old_order = &self.order;
        for &k in &*new_order {
            let (lo, hi, _) = new_key(k);
            while o < old_order.len() && old_key(old_order[o]) < (lo, hi) {
                o += 1;
            }
            if o < old_order.len() && old_key(old_order[o]) == (lo, hi) {
                src[k as usize] = old_order[o];
                carried += 1;
                o += 1;
            }
        }
        self.carried = carried;
        gather_in_place(&mut self.history, src);
        order.truncate(p_new);
        self.order.clear();
        self.order.reserve_exact(p_new);
        self.order.extend_from_slice(&order);
        self.incidence = order;
        self.pairs.clear();
        self.pairs.reserve_exact(pairs.len());
        self.pairs.extend(pairs.iter().map(|&[a, b]| {
            if ids[b as usize].0 < ids[a as usize].0 {
                [b, a]
            } else {
                [a, b]
            }
        }));
        self.ids.clear();
        self.ids.reserve_exact(n);
        self.ids.extend(ids.iter().map(|id| id.0));
        self.build_incidence(n);
    }

    /// Bytes of heap the store holds (the capacities of its arrays): see the type's
    /// "Memory" paragraph.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.pairs.capacity() * size_of::<[u32; 2]>()
            + self.history.capacity() * size_of::<H>()
            + self.order.capacity() * size_of::<u32>()
            + self.ids.capacity() * size_of::<u64>()
            + self.offsets.capacity() * size_of::<u32>()
            + self.incidence.capacity() * size_of::<u32>()
    }

    /// Restores a store saved as its [`history`](Self::history) for the neighbour-list pairs
    /// `pairs` over particles `ids`: the pairs are synced as at a rebuild, then the saved
    /// histories replace the carried ones, entry for entry. Refuses a history of the wrong
    /// length.
    pub fn restore(
        &mut self,
        pairs: &[[u32; 2]],
        ids: &[ParticleId],
        history: Vec<H>,
    ) -> Result<(), crate::BroadphaseError> {
        if history.len() != pairs.len() {
            return Err(crate::BroadphaseError::BadState(format!(
                "{} saved contact histories for {} pairs",
                history.len(),
                pairs.len()
            )));
        }
        if let Some(p) = pairs
            .iter()
            .find(|p| p[0] as usize >= ids.len() || p[1] as usize >= ids.len())
        {
            return Err(crate::BroadphaseError::BadState(format!(
                "pair [{}, {}] indexes beyond the {} particles",
                p[0],
                p[1],
                ids.len()
            )));
        }
        self.sync(pairs, ids);
        self.history = history;
        Ok(())
    }

    /// CSR by counting sort; scanning pairs in order gives each particle increasing k.
    fn build_incidence(&mut self, n: usize) {
        self.offsets.clear();
        self.offsets.reserve_exact(n + 1);
        self.offsets.resize(n + 1, 0);
        for &[a, b] in &self.pairs {
            self.offsets[a as usize + 1] += 1;
            self.offsets[b as usize + 1] += 1;
        }
        for p in 0..n {
            self.offsets[p + 1] += self.offsets[p];
        }
        self.incidence.resize(2 * self.pairs.len(), 0);
        // offsets[p] doubles as p's write cursor, then everything shifts back by one particle
        for (k, &[a, b]) in self.pairs.iter().enumerate() {
            for (s, p) in [(0u32, a), (1u32, b)] {
                let c = &mut self.offsets[p as usize];
                self.incidence[*c as usize] = (k as u32) << 1 | s;
                *c += 1;
            }
        }
        for p in (1..=n).rev() {
            self.offsets[p] = self.offsets[p - 1];
        }
        self.offsets[0] = 0;
    }

    /// The pairs `[a, b]` (local indices, `ids[a] < ids[b]`), in the order given to the last
    /// [`sync`](Self::sync).
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// The history of each pair, seen from its first member (lower global id).
    pub fn history(&self) -> &[H] {
        &self.history
    }

    /// Mutable history, one entry per pair.
    pub fn history_mut(&mut self) -> &mut [H] {
        &mut self.history
    }

    /// The pairs and their mutable history at once, for a parallel force loop
    /// (`pairs.par_iter().zip(history.par_iter_mut())`).
    pub fn pairs_and_history_mut(&mut self) -> (&[[u32; 2]], &mut [H]) {
        (&self.pairs, &mut self.history)
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when there is no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// How many pairs of the last [`sync`](Self::sync) kept an earlier history.
    pub fn carried_count(&self) -> usize {
        self.carried
    }

    /// Resets the history of pair `k` to `H::default()` (e.g. when a contact opens).
    ///
    /// # Panics
    /// If `k >= len()`.
    pub fn reset_history(&mut self, k: usize) {
        self.history[k] = H::default();
    }

    /// CSR offsets into [`incidence`](Self::incidence): `ids.len() + 1` entries of the last
    /// sync (one entry, 0, before any sync).
    pub fn incidence_offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// Concatenated incidence lists: entries `k << 1 | s` (pair index `k`, side `s`: 0 first
    /// member, 1 second), increasing `k` within each particle.
    pub fn incidence(&self) -> &[u32] {
        &self.incidence
    }

    /// The incidence list of particle `p` (see [`incidence`](Self::incidence)).
    ///
    /// # Panics
    /// If `p` is not a particle of the last sync.
    pub fn incident(&self, p: usize) -> &[u32] {
        &self.incidence[self.offsets[p] as usize..self.offsets[p + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(v: &[u64]) -> Vec<ParticleId> {
        v.iter().map(|&i| ParticleId(i)).collect()
    }

    /// Against the obvious gather into a new array, on maps with chains, cycles, fixed points,
    /// unmatched positions, and lists that grow and shrink.
    #[test]
    fn gather_in_place_matches_a_copy() {
        let mut seed = 12345u64;
        let mut next = |m: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        for case in 0..200 {
            let p_old = next(40) as usize;
            let p_new = next(40) as usize;
            let old: Vec<u64> = (0..p_old as u64).map(|i| 100 + i).collect();
            // a random injective partial map from new positions to old ones
            let mut pool: Vec<u32> = (0..p_old as u32).collect();
            let src: Vec<u32> = (0..p_new)
                .map(|_| {
                    if pool.is_empty() || next(4) == 0 {
                        NONE
                    } else {
                        pool.swap_remove(next(pool.len() as u64) as usize)
                    }
                })
                .collect();
            let want: Vec<u64> = src
                .iter()
                .map(|&s| if s == NONE { 0 } else { old[s as usize] })
                .collect();
            let mut h = old.clone();
            gather_in_place(&mut h, &src);
            assert_eq!(h, want, "case {case}: src {src:?}");
        }
        let mut h = vec![1.0, 2.0, 3.0];
        gather_in_place(&mut h, &[1, 2, 0]); // one 3-cycle
        assert_eq!(h, [2.0, 3.0, 1.0]);
    }

    #[test]
    fn orientation_follows_global_ids() {
        let mut cs = ContactStore::<f64>::new();
        cs.sync(&[[0, 1], [1, 2]], &ids(&[7, 3, 5]));
        assert_eq!(cs.pairs(), &[[1, 0], [1, 2]]);
        assert_eq!(cs.incident(1), &[0, 2]); // first member of pairs 0 and 1
        assert_eq!(cs.incident(0), &[1]);
        assert_eq!(cs.incident(2), &[3]);
    }

    #[test]
    fn reset_and_split_borrow() {
        let mut cs = ContactStore::<f64>::new();
        cs.sync(&[[0, 1]], &ids(&[0, 1]));
        let (p, h) = cs.pairs_and_history_mut();
        assert_eq!(p.len(), 1);
        h[0] = 2.5;
        cs.sync(&[[0, 1]], &ids(&[0, 1]));
        assert_eq!(cs.history(), &[2.5]);
        cs.reset_history(0);
        assert_eq!(cs.history(), &[0.0]);
        assert_eq!(cs.carried_count(), 1);
    }
}
