//! One level of the hierarchical cell grid: a counting-sorted bucket array, dense or hashed.

use dem_core::{Dim, VecOps};
use rayon::prelude::*;

/// Above this many members the bucket computation runs in parallel.
const PAR_MIN: usize = 8192;
/// Cell coordinates are clamped to `[0, COORD_LIMIT]`. Clamping is monotone, so two points
/// within one cell width of each other still land in the same or adjacent cells; it only
/// merges cells that are absurdly far away (and those are distance-checked anyway).
const COORD_LIMIT: i64 = 1 << 40;

/// An axis-aligned bounding box in up to three components (unused components are 0).
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Aabb {
    /// Lower corner, m.
    pub min: [f64; 3],
    /// Upper corner, m.
    pub max: [f64; 3],
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf).
    pub const EMPTY: Aabb = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    /// Grows the box to hold `x`.
    #[inline]
    pub fn grow<V: VecOps>(&mut self, x: V) {
        for k in 0..V::COMPONENTS {
            let c = x.get(k);
            self.min[k] = self.min[k].min(c);
            self.max[k] = self.max[k].max(c);
        }
    }

    /// The union of two boxes (associative and commutative, so a parallel reduction is exact).
    #[inline]
    pub fn union(mut self, o: Aabb) -> Aabb {
        for k in 0..3 {
            self.min[k] = self.min[k].min(o.min[k]);
            self.max[k] = self.max[k].max(o.max[k]);
        }
        self
    }

    /// True when no point was added.
    pub fn is_empty(&self) -> bool {
        self.min[0] > self.max[0]
    }

    /// The largest absolute coordinate, m (scales the round-off margin of the cell size).
    pub fn max_abs(&self, n: usize) -> f64 {
        (0..n).fold(0.0f64, |m, k| {
            m.max(self.min[k].abs()).max(self.max[k].abs())
        })
    }
}

#[derive(Copy, Clone, Debug, PartialEq)]
enum Mode {
    /// Row-major cells over the bounding box; bucket = linear cell index.
    Dense,
    /// Cells hashed into `1 << bits` buckets (used when the box would need too many cells).
    Hashed { bits: u32 },
}

/// One grid level. Members are counting-sorted by bucket; within a bucket they keep increasing
/// particle index, so the layout (and everything derived from it) is deterministic. Positions
/// and radii are copied into bucket order so a candidate scan reads contiguous memory.
#[derive(Clone, Debug)]
pub(crate) struct CellGrid<D: Dim> {
    origin: [f64; 3],
    inv_cell: f64,
    dims: [i64; 3],
    mode: Mode,
    starts: Vec<u32>,
    bucket_of: Vec<u32>,
    /// Particle index of each slot.
    pub idx: Vec<u32>,
    /// Position of each slot, m.
    pub pos: Vec<D::Vector>,
    /// Radius of each slot, m.
    pub rad: Vec<f64>,
}

impl<D: Dim> Default for CellGrid<D> {
    fn default() -> Self {
        Self {
            origin: [0.0; 3],
            inv_cell: 1.0,
            dims: [1; 3],
            mode: Mode::Dense,
            starts: Vec::new(),
            bucket_of: Vec::new(),
            idx: Vec::new(),
            pos: Vec::new(),
            rad: Vec::new(),
        }
    }
}

#[inline]
fn hash_cell(c: [i64; 3], bits: u32) -> u32 {
    let mut h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    (h >> (64 - bits)) as u32
}

impl<D: Dim> CellGrid<D> {
    /// Bytes of heap held (capacities of the arrays).
    pub fn heap_bytes(&self) -> usize {
        (self.starts.capacity() + self.bucket_of.capacity() + self.idx.capacity()) * 4
            + self.pos.capacity() * std::mem::size_of::<D::Vector>()
            + self.rad.capacity() * 8
    }

    /// True when the level holds no particle.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }

    /// True when the level fell back to hashing.
    #[cfg(test)]
    pub fn is_hashed(&self) -> bool {
        matches!(self.mode, Mode::Hashed { .. })
    }

    /// Number of buckets (cells in dense mode).
    #[cfg(test)]
    pub fn bucket_count(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    #[inline]
    fn coords(&self, x: D::Vector) -> [i64; 3] {
        let mut c = [0i64; 3];
        for (k, ck) in c.iter_mut().enumerate().take(D::N) {
            // x >= origin (the box holds every point), so truncation is the floor; `as`
            // saturates, and the clamp keeps a point that round-off pushes one cell out of the
            // box (either face) inside it
            let t = (x.get(k) - self.origin[k]) * self.inv_cell;
            *ck = (t as i64).clamp(0, self.dims[k] - 1);
        }
        c
    }

    #[inline]
    fn bucket(&self, c: [i64; 3]) -> u32 {
        match self.mode {
            Mode::Dense => (c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])) as u32,
            Mode::Hashed { bits } => hash_cell(c, bits),
        }
    }

    /// Rebuilds the level from `members` (increasing particle indices) over the box `bb` with
    /// cells of width `cell` (m). The dense grid is used when it needs at most
    /// `max(8 * members, 4096)` cells, otherwise the cells are hashed into about `2 * members`
    /// buckets: memory stays O(members) however far particles fly apart.
    pub fn rebuild(
        &mut self,
        members: &[u32],
        positions: &[D::Vector],
        radii: &[f64],
        bb: &Aabb,
        cell: f64,
    ) {
        let m = members.len();
        self.origin = bb.min;
        self.inv_cell = 1.0 / cell;
        let mut dims_f = [1.0f64; 3];
        for (k, d) in dims_f.iter_mut().enumerate().take(D::N) {
            *d = ((bb.max[k] - bb.min[k]) * self.inv_cell).floor() + 1.0;
        }
        let total = dims_f[0] * dims_f[1] * dims_f[2];
        let cap = (8 * m).clamp(4096, 1 << 31) as f64;
        let nb = if total <= cap {
            self.mode = Mode::Dense;
            for (d, f) in self.dims.iter_mut().zip(dims_f) {
                *d = f as i64;
            }
            total as usize
        } else {
            let bits = (2 * m).max(16).next_power_of_two().trailing_zeros();
            self.mode = Mode::Hashed { bits };
            for (d, f) in self.dims.iter_mut().zip(dims_f) {
                // dims_f is 1 in the unused components
                *d = f.min(COORD_LIMIT as f64) as i64;
            }
            1usize << bits
        };

        let mut bucket_of = std::mem::take(&mut self.bucket_of);
        bucket_of.resize(m, 0);
        let this = &*self;
        let bucket_of_p = |&p: &u32| this.bucket(this.coords(positions[p as usize]));
        if m >= PAR_MIN {
            bucket_of
                .par_iter_mut()
                .zip(members.par_iter())
                .with_min_len(1024)
                .for_each(|(b, p)| *b = bucket_of_p(p));
        } else {
            for (b, p) in bucket_of.iter_mut().zip(members) {
                *b = bucket_of_p(p);
            }
        }
        self.bucket_of = bucket_of;

        // counting sort: count into starts[b + 1], prefix-sum, scatter with starts[b] as the
        // cursor, then shift back by one bucket
        self.starts.clear();
        self.starts.resize(nb + 1, 0);
        for &b in &self.bucket_of {
            self.starts[b as usize + 1] += 1;
        }
        for b in 0..nb {
            self.starts[b + 1] += self.starts[b];
        }
        self.idx.resize(m, 0);
        self.pos.resize(m, D::Vector::ZERO);
        self.rad.resize(m, 0.0);
        for (&b, &p) in self.bucket_of.iter().zip(members) {
            let s = self.starts[b as usize] as usize;
            self.starts[b as usize] += 1;
            self.idx[s] = p;
            self.pos[s] = positions[p as usize];
            self.rad[s] = radii[p as usize];
        }
        for b in (1..=nb).rev() {
            self.starts[b] = self.starts[b - 1];
        }
        self.starts[0] = 0;
    }

    /// True for a dense grid (where [`half_stencil`](Self::half_stencil) applies).
    pub fn is_dense(&self) -> bool {
        self.mode == Mode::Dense
    }

    /// The half stencil of a dense grid, for a query by one of its own members at `x`: the own
    /// cell (flagged: the lower index takes the pair) and the 13 (3D) or 4 (2D) neighbour
    /// cells that come after it in (z, y, x) order. Each pair of members in the same or
    /// adjacent cells is then seen from exactly one side: half the distance tests of the full
    /// 27-cell block. (A hashed grid cannot use it: cells that share a bucket would be seen
    /// from both sides.)
    #[inline]
    pub fn half_stencil(&self, x: D::Vector, out: &mut SlotRanges) {
        debug_assert!(self.is_dense());
        out.n = 0;
        let c = self.coords(x);
        let d = self.dims;
        let lin = |cx: i64, cy: i64, cz: i64| (cx + d[0] * (cy + d[1] * cz)) as usize;
        let x_lo = (c[0] - 1).max(0);
        let x_hi = (c[0] + 1).min(d[0] - 1);
        // a row of three cells adjacent in x is one contiguous slot range
        let row = |cy: i64, cz: i64, out: &mut SlotRanges| {
            if cy >= 0 && cy < d[1] && cz < d[2] {
                let a = self.starts[lin(x_lo, cy, cz)];
                let b = self.starts[lin(x_hi, cy, cz) + 1];
                out.push(a, b, false);
            }
        };
        let own = lin(c[0], c[1], c[2]);
        out.push(self.starts[own], self.starts[own + 1], true);
        if c[0] + 1 < d[0] {
            out.push(self.starts[own + 1], self.starts[own + 2], false);
        }
        row(c[1] + 1, c[2], out);
        if D::N == 3 {
            for dy in -1..=1 {
                row(c[1] + dy, c[2] + 1, out);
            }
        }
    }

    /// The slot ranges of the cells that meet the box `[x - reach, x + reach]` (per axis),
    /// clipped to the 3^N block around the cell of `x`: every member within `reach` of `x` is
    /// in one of them, and no slot is in two. `reach` (m) should not exceed the cell width,
    /// where the clip loses nothing; it then spans 2 cells per axis for most points (8 in 3D
    /// rather than 27), which is what makes small-on-coarse queries cheap. Every range gets the
    /// flag `higher_only`.
    #[inline]
    pub fn candidates(&self, x: D::Vector, reach: f64, higher_only: bool, out: &mut SlotRanges) {
        out.n = 0;
        let mut lo = [0i64; 3];
        let mut hi = [0i64; 3];
        let r = reach * self.inv_cell;
        for k in 0..D::N {
            // truncation equals the floor wherever the clamp to >= 0 does not take over
            let t = (x.get(k) - self.origin[k]) * self.inv_cell;
            let top = self.dims[k] - 1;
            let c = (t as i64).clamp(0, top);
            lo[k] = ((t - r) as i64).max(c - 1).clamp(0, top);
            hi[k] = ((t + r) as i64).min(c + 1).clamp(0, top);
        }
        match self.mode {
            Mode::Dense => {
                let d = self.dims;
                let lin = |cx: i64, cy: i64, cz: i64| (cx + d[0] * (cy + d[1] * cz)) as usize;
                // cells adjacent in x are adjacent buckets: one contiguous slot range per row
                for cz in lo[2]..=hi[2] {
                    for cy in lo[1]..=hi[1] {
                        let a = self.starts[lin(lo[0], cy, cz)];
                        let b = self.starts[lin(hi[0], cy, cz) + 1];
                        out.push(a, b, higher_only);
                    }
                }
            }
            Mode::Hashed { bits } => {
                // distinct cells may share a bucket: list each bucket once. At load factor
                // <= 1/2 most buckets are empty, so only occupied ones (identified by their
                // first slot) go through the duplicate check.
                let mut seen = [u32::MAX; 27];
                let mut n_seen = 0;
                for cz in lo[2]..=hi[2] {
                    for cy in lo[1]..=hi[1] {
                        for cx in lo[0]..=hi[0] {
                            let b = hash_cell([cx, cy, cz], bits) as usize;
                            let (a, e) = (self.starts[b], self.starts[b + 1]);
                            if e == a || seen[..n_seen].contains(&a) {
                                continue;
                            }
                            seen[n_seen] = a;
                            n_seen += 1;
                            out.push(a, e, higher_only);
                        }
                    }
                }
            }
        }
    }
}

/// Up to 27 half-open slot ranges `[lo, hi)` of a [`CellGrid`], each with a flag: `true` when
/// only partners of higher index than the query count (the first `n` are used).
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct SlotRanges {
    r: [(u32, u32, bool); 27],
    n: usize,
}

impl SlotRanges {
    #[inline]
    fn push(&mut self, lo: u32, hi: u32, higher_only: bool) {
        if hi > lo {
            self.r[self.n] = (lo, hi, higher_only);
            self.n += 1;
        }
    }

    /// The used ranges.
    #[inline]
    pub fn as_slice(&self) -> &[(u32, u32, bool)] {
        &self.r[..self.n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{DVec3, D3};

    fn collect(g: &CellGrid<D3>, x: DVec3, reach: f64) -> Vec<u32> {
        let mut v = Vec::new();
        let mut r = SlotRanges::default();
        g.candidates(x, reach, false, &mut r);
        for &(lo, hi, _) in r.as_slice() {
            v.extend_from_slice(&g.idx[lo as usize..hi as usize]);
        }
        v.sort_unstable();
        v
    }

    #[test]
    fn dense_and_hashed_find_the_same_neighbours() {
        let pos: Vec<DVec3> = (0..200)
            .map(|i| {
                let t = i as f64;
                DVec3::new(
                    (t * 0.37).sin() * 3.0,
                    (t * 0.71).cos() * 3.0,
                    (t * 0.13).sin(),
                )
            })
            .collect();
        let radii = vec![0.1; pos.len()];
        let members: Vec<u32> = (0..pos.len() as u32).collect();
        let mut bb = Aabb::EMPTY;
        pos.iter().for_each(|&x| bb.grow(x));
        let mut dense = CellGrid::<D3>::default();
        dense.rebuild(&members, &pos, &radii, &bb, 0.5);
        assert!(!dense.is_hashed());
        // a tiny cell forces hashing; use the same cell width by comparing against brute force
        let mut hashed = CellGrid::<D3>::default();
        hashed.rebuild(&members, &pos, &radii, &bb, 0.01);
        assert!(hashed.is_hashed());
        assert!(hashed.bucket_count() <= 512);
        for &x in &pos {
            let near: Vec<u32> = (0..pos.len() as u32)
                .filter(|&j| (pos[j as usize] - x).length() < 0.5)
                .collect();
            let cand = collect(&dense, x, 0.5);
            assert!(near.iter().all(|j| cand.contains(j)));
            let near: Vec<u32> = (0..pos.len() as u32)
                .filter(|&j| (pos[j as usize] - x).length() < 0.01)
                .collect();
            let cand = collect(&hashed, x, 0.01);
            assert!(near.iter().all(|j| cand.contains(j)));
            let mut dedup = cand.clone();
            dedup.dedup();
            assert_eq!(dedup, cand, "a member was visited twice");
        }
    }

    #[test]
    fn half_stencil_sees_each_close_pair_exactly_once() {
        use dem_core::{DVec2, D2};
        fn run<D: Dim>(pos: Vec<D::Vector>, cell: f64) {
            let radii = vec![0.0; pos.len()];
            let members: Vec<u32> = (0..pos.len() as u32).collect();
            let mut bb = Aabb::EMPTY;
            pos.iter().for_each(|&x| bb.grow(x));
            let mut g = CellGrid::<D>::default();
            g.rebuild(&members, &pos, &radii, &bb, cell);
            assert!(g.is_dense());
            let mut seen = std::collections::HashMap::new();
            let mut r = SlotRanges::default();
            for (p, &x) in pos.iter().enumerate() {
                g.half_stencil(x, &mut r);
                for &(lo, hi, higher_only) in r.as_slice() {
                    for s in lo as usize..hi as usize {
                        let q = g.idx[s] as usize;
                        if q == p || (higher_only && q < p) {
                            continue;
                        }
                        *seen.entry((p.min(q), p.max(q))).or_insert(0) += 1;
                    }
                }
            }
            assert!(seen.values().all(|&c| c == 1), "a pair seen twice");
            for p in 0..pos.len() {
                for q in p + 1..pos.len() {
                    if (pos[p] - pos[q]).length() < cell {
                        assert!(seen.contains_key(&(p, q)), "missed {p}-{q}");
                    }
                }
            }
        }
        let p3: Vec<DVec3> = (0..300)
            .map(|i| {
                let t = i as f64;
                DVec3::new((t * 0.37).sin(), (t * 0.71).cos(), (t * 0.13).sin()) * 2.0
            })
            .collect();
        run::<D3>(p3, 0.4);
        let p2: Vec<DVec2> = (0..300)
            .map(|i| {
                let t = i as f64;
                DVec2::new((t * 0.37).sin(), (t * 1.71).cos()) * 2.0
            })
            .collect();
        run::<D2>(p2, 0.3);
    }
}
