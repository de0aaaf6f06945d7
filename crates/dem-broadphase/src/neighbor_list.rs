//! The Verlet neighbour list with a skin, built on a hierarchical cell grid.

use crate::grid::{Aabb, CellGrid, SlotRanges};
use crate::BroadphaseError;
use dem_core::{check_positive, Dim, VecOps, NO_BODY};
use rayon::prelude::*;

/// Most size classes of the hierarchical grid. Class `l` holds radii in
/// `(r_max / 2^(L-l), r_max / 2^(L-1-l)]`, so eight classes cover a size ratio of 128; anything
/// smaller than that shares the finest class (correct, just less efficient).
pub const MAX_LEVELS: usize = 8;
/// Particles per work item of the parallel search. Fixed, so the concatenation order (and the
/// output) does not depend on the thread count.
const CHUNK: usize = 512;
/// Level tag of a particle left out of the search (non-finite position or radius).
const EXCLUDED: u8 = u8::MAX;

#[derive(Clone, Debug, Default)]
struct ChunkBuf {
    /// Pairs `[i, j]`, `j > i`, found by the query of `i`, in (i, j) order.
    forward: Vec<[u32; 2]>,
    /// Pairs `[j, i]`, `j < i`, found by the query of `i` (half stencil, or a coarser class),
    /// packed as `j << 32 | i`, in no particular order.
    backward: Vec<u64>,
}

/// Running extremes of the valid particles (a commutative, associative reduction).
#[derive(Copy, Clone)]
struct Stats {
    bb: Aabb,
    r_min: f64,
    r_max: f64,
}

impl Stats {
    const EMPTY: Stats = Stats {
        bb: Aabb::EMPTY,
        r_min: f64::INFINITY,
        r_max: f64::NEG_INFINITY,
    };
    fn merge(mut self, o: Stats) -> Stats {
        self.bb = self.bb.union(o.bb);
        self.r_min = self.r_min.min(o.r_min);
        self.r_max = self.r_max.max(o.r_max);
        self
    }
}

/// A Verlet neighbour list (half list) with a skin, as in LAMMPS and LIGGGHTS.
///
/// [`build`](Self::build) stores every pair `(i, j)` with
/// `|x_i - x_j|^2 < (r_i + r_j + skin)^2` (evaluated exactly so: `(x_i - x_j).length_squared()`
/// against `((r_i + r_j) + skin)^2`), once, as `[i, j]` with `i < j`. Between builds the list
/// stays valid (holds every touching pair) as long as no particle has moved more than
/// `skin / 2` since the build, which [`needs_rebuild`](Self::needs_rebuild) checks.
///
/// * Indices `>= n_local` are ghosts (copies of particles owned by another domain): local-ghost
///   pairs are listed, ghost-ghost pairs are not. Since ghosts come last, the lower index of a
///   pair is always local.
/// * Clump members sharing a body id (`body[i] == body[j] != NO_BODY`) are never paired.
/// * Particles with a non-finite position or radius are left out (never paired).
/// * The output is sorted lexicographically and identical for any thread count.
/// * Radii must not change between builds without a rebuild (growing particles: rebuild).
///
/// See the crate documentation for the algorithm and its cost.
#[derive(Clone, Debug)]
pub struct NeighborList<D: Dim> {
    skin: f64,
    pairs: Vec<[u32; 2]>,
    saved: Vec<D::Vector>,
    built: bool,
    rebuild_count: u64,
    level_count: usize,
    level: Vec<u8>,
    members: Vec<Vec<u32>>,
    grids: Vec<CellGrid<D>>,
    chunks: Vec<ChunkBuf>,
    backward: Vec<u64>,
}

impl<D: Dim> NeighborList<D> {
    /// An empty list that [`needs_rebuild`](Self::needs_rebuild). `skin` (m) must be finite and
    /// positive; a typical choice is 10-40 % of the smallest radius (LAMMPS `neighbor` distance):
    /// larger skins rebuild less often but list more pairs.
    pub fn new(skin: f64) -> Result<Self, BroadphaseError> {
        check_positive("skin", skin)?;
        Ok(Self {
            skin,
            pairs: Vec::new(),
            saved: Vec::new(),
            built: false,
            rebuild_count: 0,
            level_count: 0,
            level: Vec::new(),
            members: Vec::new(),
            grids: Vec::new(),
            chunks: Vec::new(),
            backward: Vec::new(),
        })
    }

    /// The skin, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// The pairs of the last build: `[i, j]` local indices (`j` may be a ghost), `i < j`,
    /// sorted lexicographically. Empty before the first build.
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// The list's persistent state (skin, pairs, positions at the last build, rebuild count),
    /// for a checkpoint. The grids are scratch and are not part of it.
    pub fn state(&self) -> NeighborState<D> {
        NeighborState {
            skin: self.skin,
            pairs: self.pairs.clone(),
            saved: self.saved.clone(),
            built: self.built,
            rebuild_count: self.rebuild_count,
            level_count: self.level_count,
        }
    }

    /// A list restored from [`state`](Self::state): it answers
    /// [`needs_rebuild`](Self::needs_rebuild) and [`pairs`](Self::pairs) exactly as the list it
    /// was saved from, so a resumed run rebuilds at the same steps. Refuses a bad skin or a
    /// pair that indexes beyond the saved positions.
    pub fn from_state(state: NeighborState<D>) -> Result<Self, BroadphaseError> {
        let mut list = Self::new(state.skin)?;
        let n = state.saved.len();
        if let Some(p) = state
            .pairs
            .iter()
            .find(|p| p[0] as usize >= n || p[1] as usize >= n)
        {
            return Err(BroadphaseError::BadState(format!(
                "pair [{}, {}] indexes beyond the {n} saved positions",
                p[0], p[1]
            )));
        }
        list.pairs = state.pairs;
        list.saved = state.saved;
        list.built = state.built;
        list.rebuild_count = state.rebuild_count;
        list.level_count = state.level_count;
        Ok(list)
    }

    /// How many times [`build`](Self::build) has run.
    pub fn rebuild_count(&self) -> u64 {
        self.rebuild_count
    }

    /// Number of size classes (grid levels) used by the last build (0 before it, or when no
    /// particle was valid).
    pub fn level_count(&self) -> usize {
        self.level_count
    }

    /// Marks the list stale, so the next [`needs_rebuild`](Self::needs_rebuild) answers true:
    /// call it when radii change or particles are added, removed or reordered in storage
    /// (a reorder alone also trips the displacement test, but only by accident of positions).
    pub fn invalidate(&mut self) {
        self.built = false;
    }

    /// True when the list must be rebuilt before it can be trusted: never built, the particle
    /// count changed, or some particle moved more than `skin / 2` (strictly) from its position
    /// at the last build. A non-finite position also answers true. Runs in parallel.
    pub fn needs_rebuild(&self, positions: &[D::Vector]) -> bool {
        if !self.built || positions.len() != self.saved.len() {
            return true;
        }
        let half = 0.5 * self.skin;
        let limit = half * half;
        positions
            .par_iter()
            .zip(self.saved.par_iter())
            .with_min_len(4096)
            .any(|(&x, &x0)| {
                let d2 = (x - x0).length_squared();
                d2 > limit || d2.is_nan()
            })
    }

    /// The positions saved at the last build (m), when the list is built: a caller that moves
    /// the particles itself can test the displacement in the same pass (a particle further than
    /// `skin / 2` from its saved position, or a non-finite one, means the list is stale; see
    /// [`needs_rebuild`](Self::needs_rebuild)). `None` when the list must be rebuilt anyway.
    pub fn reference_positions(&self) -> Option<&[D::Vector]> {
        self.built.then_some(&self.saved[..])
    }

    /// Rebuilds the list from `positions` (m) and `radii` (m); `n_local` particles are local,
    /// the rest ghosts; `body` holds each particle's clump id or [`NO_BODY`] (an empty slice
    /// means no clumps). Saves the positions for [`needs_rebuild`](Self::needs_rebuild).
    ///
    /// # Panics
    /// If `radii` (or a non-empty `body`) is not as long as `positions`, if
    /// `n_local > positions.len()`, or if there are `u32::MAX` particles or more.
    pub fn build(&mut self, positions: &[D::Vector], radii: &[f64], n_local: usize, body: &[u32]) {
        let n = positions.len();
        assert_eq!(radii.len(), n, "radii and positions differ in length");
        assert!(
            body.is_empty() || body.len() == n,
            "body and positions differ in length"
        );
        assert!(
            n_local <= n,
            "n_local = {n_local} exceeds the {n} particles"
        );
        assert!(n < u32::MAX as usize, "too many particles for u32 indices");
        self.saved.clear();
        self.saved.extend_from_slice(positions);
        self.built = true;
        self.rebuild_count += 1;
        self.pairs.clear();
        self.level_count = 0;

        let valid = |i: usize| positions[i].is_finite_vec() && radii[i].is_finite();
        let stats = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .fold(
                || Stats::EMPTY,
                |mut s, i| {
                    if valid(i) {
                        s.bb.grow(positions[i]);
                        s.r_min = s.r_min.min(radii[i]);
                        s.r_max = s.r_max.max(radii[i]);
                    }
                    s
                },
            )
            .reduce(|| Stats::EMPTY, Stats::merge);
        if stats.bb.is_empty() {
            return;
        }

        // size classes: depth d(r) = halvings of r_max until r is above the threshold
        let r_top = stats.r_max;
        let depth = |r: f64| {
            let mut d = 0usize;
            let mut t = 0.5 * r_top;
            while d < MAX_LEVELS - 1 && r <= t {
                d += 1;
                t *= 0.5;
            }
            d
        };
        let levels = depth(stats.r_min) + 1;
        self.level_count = levels;
        self.level.resize(n, EXCLUDED);
        self.level
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(i, l)| {
                *l = if valid(i) {
                    (levels - 1 - depth(radii[i])) as u8
                } else {
                    EXCLUDED
                };
            });
        // all MAX_LEVELS slots are kept, so their buffers survive a build with fewer classes
        self.members.resize_with(MAX_LEVELS, Vec::new);
        self.grids.resize_with(MAX_LEVELS, CellGrid::default);
        let mut r_level = [f64::NEG_INFINITY; MAX_LEVELS];
        for m in &mut self.members {
            m.clear();
        }
        for (i, &l) in self.level.iter().enumerate() {
            if l != EXCLUDED {
                self.members[l as usize].push(i as u32);
                r_level[l as usize] = r_level[l as usize].max(radii[i]);
            }
        }
        // The cell must exceed every cutoff searched on it: a pair of classes a <= b has
        // r_i + r_j + skin <= 2 r_max(b) + skin. The margin absorbs round-off in the cell
        // coordinates, which grows with the coordinates' magnitude.
        let margin = 16.0 * f64::EPSILON * stats.bb.max_abs(D::N);
        let by_level = self.grids.iter_mut().zip(&self.members).zip(r_level);
        for ((grid, members), r_l) in by_level.take(levels) {
            let cell = (2.0 * r_l.max(0.0) + self.skin) * (1.0 + 1e-6) + margin;
            grid.rebuild(members, positions, radii, &stats.bb, cell);
        }

        let n_chunks = n.div_ceil(CHUNK);
        self.chunks.resize_with(n_chunks, ChunkBuf::default);
        let lv = Levels {
            grids: &self.grids[..levels],
            r_max: &r_level,
            margin,
        };
        let level = &self.level;
        let skin = self.skin;
        self.chunks[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, buf)| {
                buf.forward.clear();
                buf.backward.clear();
                let start = c * CHUNK;
                let end = (start + CHUNK).min(n);
                for (i, &a) in (start..end).zip(&level[start..end]) {
                    if a == EXCLUDED {
                        continue;
                    }
                    search_one(
                        i, a as usize, &lv, positions, radii, n_local, body, skin, buf,
                    );
                }
            });

        let (forward, backward) = self.chunks[..n_chunks].iter().fold((0, 0), |(f, b), c| {
            (f + c.forward.len(), b + c.backward.len())
        });
        // exact: a list a few pairs longer than the last must not double the buffer
        self.pairs.reserve_exact(forward + backward);
        self.backward.clear();
        self.backward.reserve_exact(backward);
        for b in &self.chunks[..n_chunks] {
            self.pairs.extend_from_slice(&b.forward);
            self.backward.extend_from_slice(&b.backward);
        }
        if !self.backward.is_empty() {
            if self.backward.len() > 16_384 {
                self.backward.par_sort_unstable();
            } else {
                self.backward.sort_unstable();
            }
            merge_in_place(&mut self.pairs, &self.backward);
        }
    }

    /// Bytes of heap the list holds (capacities): `(pairs, scratch)`, where `pairs` is the
    /// output list (8 bytes per pair) and `scratch` everything kept for the next build (the
    /// saved positions, the size classes, the grids, the per-chunk and set-aside pairs).
    pub fn heap_bytes(&self) -> (usize, usize) {
        use std::mem::size_of;
        let v = size_of::<D::Vector>();
        let grids: usize = self.grids.iter().map(CellGrid::heap_bytes).sum();
        let chunks: usize = self
            .chunks
            .iter()
            .map(|c| c.forward.capacity() * 8 + c.backward.capacity() * 8)
            .sum();
        let members: usize = self.members.iter().map(|m| m.capacity() * 4).sum();
        let scratch = self.saved.capacity() * v
            + self.level.capacity()
            + members
            + grids
            + chunks
            + self.chunks.capacity() * size_of::<ChunkBuf>()
            + self.backward.capacity() * 8;
        (self.pairs.capacity() * 8, scratch)
    }
}

/// What a query needs to know of each class: its grid, its largest radius (m) and the
/// round-off margin of the reach (m).
struct Levels<'a, D: Dim> {
    grids: &'a [CellGrid<D>],
    r_max: &'a [f64; MAX_LEVELS],
    margin: f64,
}

/// The query of particle `i` (class `a`): its own class with the half stencil (dense grid) or
/// for partners `j > i` (hashed grid), then every coarser class for all partners, reaching
/// `r_i + r_max(b) + skin` (plus the margin; at most the cell width of `b`). Each pair is
/// found exactly once: within a class by the half-stencil or lower-index rule, across classes
/// by its smaller particle. Pairs with `j > i` go straight to the output, the others are set
/// aside.
#[allow(clippy::too_many_arguments)]
#[inline]
fn search_one<D: Dim>(
    i: usize,
    a: usize,
    levels: &Levels<'_, D>,
    positions: &[D::Vector],
    radii: &[f64],
    n_local: usize,
    body: &[u32],
    skin: f64,
    buf: &mut ChunkBuf,
) {
    let xi = positions[i];
    let ri = radii[i];
    let ghost_i = i >= n_local;
    let body_i = if body.is_empty() { NO_BODY } else { body[i] };
    let mark = buf.forward.len();
    let mut ranges = SlotRanges::default();
    for (b, g) in levels.grids.iter().enumerate().skip(a) {
        if g.is_empty() {
            continue;
        }
        let same = b == a;
        if same && g.is_dense() {
            g.half_stencil(xi, &mut ranges);
        } else {
            // within a hashed class the lower index takes the pair, and a ghost has only
            // ghosts above it
            if same && ghost_i {
                continue;
            }
            let reach =
                (ri.max(0.0) + levels.r_max[b].max(0.0) + skin) * (1.0 + 1e-6) + levels.margin;
            g.candidates(xi, reach, same, &mut ranges);
        }
        for &(lo, hi, higher_only) in ranges.as_slice() {
            let (lo, hi) = (lo as usize, hi as usize);
            let slots = g.idx[lo..hi].iter().zip(&g.pos[lo..hi]).zip(&g.rad[lo..hi]);
            for ((&j, &xj), &rj) in slots {
                let j = j as usize;
                let cut = ri + rj + skin;
                // non-short-circuit `&`: one well-predicted branch (most candidates are too
                // far) instead of unpredictable index tests per candidate
                let hit = ((xi - xj).length_squared() < cut * cut)
                    & (!higher_only | (j > i))
                    & (!ghost_i | (j < n_local));
                if hit && (body_i == NO_BODY || body[j] != body_i) {
                    if j > i {
                        buf.forward.push([i as u32, j as u32]);
                    } else {
                        buf.backward.push((j as u64) << 32 | i as u64);
                    }
                }
            }
        }
    }
    buf.forward[mark..].sort_unstable();
}

/// Merges the sorted pair list `b` (packed as `lo << 32 | hi`) into the sorted list `a`, in
/// place: `a` grows by `b.len()` and is filled from the back, the larger head first (from `b`
/// on a tie, so equal pairs end up with `a`'s first, as a forward merge puts them). No second
/// copy of the list is made.
fn merge_in_place(a: &mut Vec<[u32; 2]>, b: &[u64]) {
    let unpack = |k: u64| [(k >> 32) as u32, k as u32];
    let mut i = a.len();
    a.resize(i + b.len(), [0, 0]);
    let mut w = a.len();
    for j in (0..b.len()).rev() {
        let pb = unpack(b[j]);
        // move every element of `a` above `pb` up, then place `pb`
        while i > 0 && a[i - 1] > pb {
            w -= 1;
            i -= 1;
            a[w] = a[i];
        }
        w -= 1;
        a[w] = pb;
    }
    debug_assert_eq!(w, i);
}

#[cfg(test)]
mod tests {
    #[test]
    fn state_round_trips_and_bad_state_is_refused() {
        use dem_core::D2;
        let x: Vec<glam::DVec2> = (0..4)
            .map(|i| glam::DVec2::new(i as f64 * 2.05e-3, 0.0))
            .collect();
        let mut list = NeighborList::<D2>::new(1e-4).unwrap();
        list.build(&x, &[1e-3; 4], 4, &[]);
        let back = NeighborList::<D2>::from_state(list.state()).unwrap();
        assert_eq!(back.pairs(), list.pairs());
        assert_eq!(back.rebuild_count(), 1);
        assert!(!back.needs_rebuild(&x));
        let mut moved = x.clone();
        moved[2].x += 0.6e-4; // more than skin/2
        assert!(back.needs_rebuild(&moved));
        let mut bad = list.state();
        bad.pairs.push([1, 9]);
        let e = NeighborList::<D2>::from_state(bad).unwrap_err();
        assert!(e.to_string().contains("[1, 9]"), "{e}");
    }

    use super::*;
    use dem_core::{DVec2, DVec3, D2, D3};

    #[test]
    fn merge_in_place_matches_a_sort() {
        let a = vec![[0, 3], [1, 2], [1, 5], [4, 6], [7, 8]];
        let b: Vec<[u32; 2]> = vec![[0, 1], [1, 2], [2, 0], [9, 9]];
        let packed: Vec<u64> = b
            .iter()
            .map(|p| (p[0] as u64) << 32 | p[1] as u64)
            .collect();
        let mut want = [a.clone(), b].concat();
        want.sort();
        let mut got = a;
        merge_in_place(&mut got, &packed);
        assert_eq!(got, want);
        let mut empty = Vec::new();
        merge_in_place(&mut empty, &packed[..2]);
        assert_eq!(empty, vec![[0, 1], [1, 2]]);
    }

    #[test]
    fn skin_is_validated() {
        assert!(NeighborList::<D3>::new(0.0).is_err());
        assert!(NeighborList::<D3>::new(f64::NAN).is_err());
        let e = NeighborList::<D2>::new(-1.0).unwrap_err();
        assert!(e.to_string().contains("skin"));
        assert_eq!(NeighborList::<D2>::new(1e-3).unwrap().skin(), 1e-3);
    }

    #[test]
    fn two_touching_discs_and_a_far_one() {
        let mut nl = NeighborList::<D2>::new(0.1).unwrap();
        let x = [DVec2::ZERO, DVec2::new(2.05, 0.0), DVec2::new(10.0, 0.0)];
        nl.build(&x, &[1.0; 3], 3, &[]);
        assert_eq!(nl.pairs(), &[[0, 1]]);
        assert_eq!(nl.level_count(), 1);
        assert!(!nl.needs_rebuild(&x));
        nl.invalidate();
        assert!(nl.needs_rebuild(&x));
    }

    #[test]
    fn size_classes_split_a_wide_distribution() {
        let mut nl = NeighborList::<D3>::new(0.01).unwrap();
        let x = [
            DVec3::ZERO,
            DVec3::new(1.06, 0.0, 0.0),
            DVec3::new(0.0, 0.15, 0.0),
        ];
        nl.build(&x, &[1.0, 0.04, 0.1], 3, &[]);
        assert_eq!(nl.level_count(), 5);
        // 0-1: 1.06 > 1.05; 0-2: 0.15 < 1.11; 1-2: |(1.06, -0.15)| > 0.15
        assert_eq!(nl.pairs(), &[[0, 2]]);
    }

    #[test]
    fn far_apart_clusters_hash_in_linear_memory() {
        let mut x = Vec::new();
        for c in 0..4 {
            for i in 0..250 {
                let t = i as f64;
                let off = 1e6 * c as f64;
                x.push(DVec3::new(
                    off + (t * 0.3).sin() * 0.05,
                    -off + (t * 0.7).cos() * 0.05,
                    0.01 * (t * 0.11).sin(),
                ));
            }
        }
        let r: Vec<f64> = (0..x.len())
            .map(|i| 1e-3 * (1.0 + 9.0 * ((i * 37) % 100) as f64 / 100.0))
            .collect();
        let mut nl = NeighborList::<D3>::new(1e-4).unwrap();
        nl.build(&x, &r, x.len(), &[]);
        let buckets: usize = nl.grids[..nl.level_count]
            .iter()
            .map(|g| g.bucket_count())
            .sum();
        assert!(nl.level_count >= 4);
        assert!(nl.grids.iter().any(|g| g.is_hashed()));
        assert!(buckets <= 8 * 4096, "{buckets} buckets for 1000 particles");
    }

    #[test]
    fn non_finite_particles_are_left_out() {
        let mut nl = NeighborList::<D3>::new(0.1).unwrap();
        let x = [
            DVec3::ZERO,
            DVec3::new(f64::NAN, 0.0, 0.0),
            DVec3::new(0.5, 0.0, 0.0),
        ];
        nl.build(&x, &[1.0; 3], 3, &[]);
        assert_eq!(nl.pairs(), &[[0, 2]]);
        assert!(nl.needs_rebuild(&x));
    }
}

/// The persistent part of a [`NeighborList`] (see [`NeighborList::state`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct NeighborState<D: Dim> {
    /// Skin, m.
    pub skin: f64,
    /// The half list, sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Positions at the last build, m.
    pub saved: Vec<D::Vector>,
    /// Whether the list has been built (and not invalidated since).
    pub built: bool,
    /// Builds so far.
    pub rebuild_count: u64,
    /// Grid levels of the last build.
    pub level_count: usize,
}
