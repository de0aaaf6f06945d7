//! The fused pair-force kernel: contact forces summed straight onto the particles, with no
//! per-pair force buffer and no separate gather pass, and the same bits as the buffered path.
//!
//! The gather of [`crate::kernels::gather`] adds each particle's contributions in ascending pair
//! index, starting from `m g`. A sequential loop over the pairs in index order that adds each
//! force to both particles as it goes produces exactly that order, so it gives the same bits
//! without the 72-byte buffer entry per pair and the second pass over it.
//!
//! In parallel the particles are cut into contiguous blocks, one per worker. The neighbour list
//! is sorted by the lower local index of each pair (the pair's *owner*), so the pairs owned by
//! a block form a contiguous range, and the other particle of a pair is in the same block or a
//! later one. A pair whose particles lie in two blocks (a *cross* pair) is evaluated first, in a
//! parallel pass, into the buffer; then every block, in parallel, starts its particles at `m g`,
//! adds the cross contributions it receives from earlier blocks (all of lower pair index than
//! its own range), and walks its own pair range in order, evaluating internal pairs and adding
//! the buffered owner side of its cross pairs. Every particle thus receives its contributions in
//! ascending pair index whatever the number of blocks: the result is the same bits on any number
//! of threads, and with one block it is the plain sequential loop.
//!
//! The blocks are cut by work, not by particle count ([`BlockPlan`]'s `build_blocks`), and the
//! cuts then follow the threads' measured speeds ([`BlockPlan::rebalance`]: on a virtual machine
//! one vCPU may run the same work slower than the other for seconds at a time), the
//! walls run as parts of their own beside the cross pairs, and on [`crate::World`]'s step the
//! gravity start `m g` of every force is written by the kick-drift pass before (the same
//! operation, one pass over the force and torque arrays fewer): none of this changes a bit.
//!
//! Adding a zero contribution (a candidate pair not touching) leaves a sum unchanged unless the
//! sum is `-0.0`; sums start at `m g + 0.0` and `+0.0`, which are never `-0.0`, and a sum of such
//! values is never `-0.0` in round-to-nearest, so skipping the zeros (here) and adding them (in
//! the gather) agree bit for bit.

use crate::kernels::{eval_pair, ContactStats, PairCtx, PairForce, PairView};
use crate::simd::{run_block, run_cross, Block, LinearD3};
use crate::team::{for_parts, for_parts_homed, Shared};
use dem_contact::ContactLaw;
use dem_core::{Dim, VecOps};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Particles per block, at least (splitting a small scene costs more in hand-offs than it
/// gains). Half of `SERIAL_BELOW` in `src/world.rs`: a scene that steps on a team has at least
/// two blocks (at 2048 it was one block up to 4095 particles on two threads, so the quick 3D silo
/// slab's 2958 spheres shared every stage but the pair forces, and ran slower on two threads than
/// on one: BENCHMARKS.md, "Small scenes").
pub(crate) const MIN_BLOCK: usize = 1024;

/// The block partition of the particles and their pairs, rebuilt with the neighbour list.
#[derive(Clone, Debug, Default)]
pub(crate) struct BlockPlan {
    /// Particle boundaries: block `t` is `particles[t]..particles[t + 1]`.
    particles: Vec<usize>,
    /// Pair boundaries: block `t` owns pairs `pairs[t]..pairs[t + 1]`.
    pairs: Vec<usize>,
    /// The cross pairs (pair indices, ascending); block `t` owns
    /// `cross[cross_lo[t]..cross_lo[t + 1]]`. Their forces go to a buffer of one entry per
    /// cross pair (not per pair: the buffer is a few per cent of the pairs).
    cross: Vec<u32>,
    /// Cross-pair boundaries per block.
    cross_lo: Vec<usize>,
    /// Per block, the indices into `cross` of the cross pairs whose non-owner particle it
    /// holds (ascending; all below the block's own pair range).
    incoming: Vec<Vec<u32>>,
    /// Number of pairs the plan was built for.
    n_pairs: usize,
    /// Where the inner cuts fall, as fractions of the total work (ascending, one per inner
    /// cut); empty: equal shares. Set by [`BlockPlan::rebalance`] from the blocks' measured
    /// times, kept across rebuilds of the plan for the same number of blocks.
    shares: Vec<f64>,
    /// Each block's work in the units of the cut (`PAIR_WEIGHT` per owned pair, 1 per
    /// particle), as cut.
    work: Vec<usize>,
    /// False until built, and again after [`BlockPlan::invalidate`].
    valid: bool,
}

impl BlockPlan {
    /// Number of blocks.
    pub fn blocks(&self) -> usize {
        self.particles.len().saturating_sub(1)
    }

    /// The particle cuts of a valid plan of more than one block for `n` particles: block `t`
    /// is `cuts[t]..cuts[t + 1]`. The kick-drift pass cuts the particles the same way, so that
    /// on a team each thread moves the particles whose forces it sums (the claims of a stage
    /// go to the same threads from step to step), and their arrays stay in that core's caches.
    pub fn cuts(&self, n: usize) -> Option<&[usize]> {
        (self.valid && self.blocks() > 1 && self.particles.last() == Some(&n))
            .then_some(&self.particles[..])
    }

    /// Moves the cuts so that the blocks would have taken equal times: `nanos[b]` is the wall
    /// time block `b`'s pass 2 took (summed over some steps), so `work[b] / nanos[b]` is the
    /// speed of the thread that ran it, and the blocks' new shares of the work are in
    /// proportion to those speeds (halfway there from the old shares, for steadiness). A
    /// two-thread step waits for its slower block; on a host whose two vCPUs run at unequal
    /// speeds the faster one thus takes more particles. The cuts change no bit (module docs),
    /// only who does what. Returns whether the cuts moved (the plan is then stale: rebuild it
    /// with [`BlockPlan::build`]).
    pub fn rebalance(&mut self, nanos: &[u64]) -> bool {
        let t = self.blocks();
        if t < 2 || nanos.len() != t || self.work.len() != t || nanos.contains(&0) {
            return false;
        }
        let speed: Vec<f64> = self
            .work
            .iter()
            .zip(nanos)
            .map(|(&w, &ns)| w as f64 / ns as f64)
            .collect();
        let sum: f64 = speed.iter().sum();
        let old: Vec<f64> = if self.shares.len() + 1 == t {
            self.shares.clone()
        } else {
            (1..t).map(|b| b as f64 / t as f64).collect()
        };
        let mut acc = 0.0;
        let mut moved = 0.0f64;
        let mut new = Vec::with_capacity(t - 1);
        for b in 0..t - 1 {
            acc += speed[b] / sum;
            // no block below a quarter of an equal share
            let lo = (b as f64 + 0.25) / t as f64;
            let hi = (b as f64 + 1.75) / t as f64;
            let x = (0.5 * (old[b] + acc)).clamp(lo, hi);
            moved = moved.max((x - old[b]).abs());
            new.push(x);
        }
        if moved < MIN_SHIFT {
            return false;
        }
        self.shares = new;
        self.valid = false;
        true
    }

    /// Number of cross pairs (the length of the buffer [`fused_forces`] needs).
    pub fn cross_pairs(&self) -> usize {
        self.cross.len()
    }

    /// Marks the plan stale: the pair list changed (a rebuild can give the same number of
    /// pairs with other members).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Whether the plan fits `n` particles, `n_pairs` pairs and `workers` threads.
    pub fn fits(&self, n: usize, n_pairs: usize, workers: usize) -> bool {
        self.valid
            && self.particles.last() == Some(&n)
            && self.n_pairs == n_pairs
            && self.blocks() == block_count(n, workers)
    }

    /// Cuts `n` particles into blocks for `workers` threads (blocks of at least
    /// [`MIN_BLOCK`] particles). `pairs` must be sorted by owner (the lower of the two local
    /// indices), as the neighbour list emits them.
    pub fn build(&mut self, n: usize, pairs: &[[u32; 2]], workers: usize) {
        self.build_blocks(n, pairs, block_count(n, workers));
    }

    /// Cuts `n` particles into `t` blocks of about equal work: a block's pass-2 cost is
    /// mostly its pairs (about 30 instructions per candidate pair and 170 more per touching
    /// one, against about 9 per particle: callgrind, BENCHMARKS.md "Threads"), and a settled
    /// bed has more pairs per particle at the bottom than at the top, so blocks of equal
    /// particle counts are unequal in work (5k bed, 2 blocks: 277 against 236 instructions per
    /// particle-step). The cut balances `PAIR_WEIGHT x owned pairs + particles`, plus, since
    /// session 16, the cross pairs it makes (all in the lower block's owner range, where each
    /// sends its group of four candidates through the scalar test and drains the queue: cut by
    /// pairs alone, block 0's pair loop was 249.5 against block 1's 236.5 instructions per
    /// particle-step at 5k; with `CROSS_HALF_WEIGHT` 243.2 against 241.8). Any cut gives the
    /// same bits (module docs); this one only evens the threads' shares.
    fn build_blocks(&mut self, n: usize, pairs: &[[u32; 2]], t: usize) {
        let t = t.clamp(1, n.max(1));
        let owner = |p: &[u32; 2]| p[0].min(p[1]) as usize;
        debug_assert!(pairs.windows(2).all(|w| owner(&w[0]) <= owner(&w[1])));
        // cost of the particles 0..i and the pairs they own, plus half the extra cost of the
        // pairs a cut at i would make cross pairs (owned below i, reaching i or above): all
        // of them are in the lower block's range (see `CROSS_HALF_WEIGHT`)
        let cost = |i: usize| {
            let owned = pairs.partition_point(|p| owner(p) < i);
            let straddling = pairs[..owned]
                .iter()
                .filter(|p| p[0].max(p[1]) as usize >= i)
                .count();
            PAIR_WEIGHT * owned + i + CROSS_HALF_WEIGHT * straddling
        };
        // no pair reaches past the last particle: the total has nothing straddling
        let total = PAIR_WEIGHT * pairs.len() + n;
        self.particles.clear();
        self.particles.push(0);
        let even = self.shares.len() + 1 != t;
        for b in 1..t {
            let target = if even {
                total * b / t
            } else {
                (total as f64 * self.shares[b - 1]) as usize
            };
            // the first i whose cost reaches the target (cost is increasing in i), kept above
            // the last cut so that no block is empty
            let (mut lo, mut hi) = (0, n);
            while lo < hi {
                let mid = (lo + hi) / 2;
                if cost(mid) < target {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            let prev = *self.particles.last().unwrap_or(&0);
            self.particles.push(lo.clamp(prev + 1, n - (t - b)));
        }
        self.particles.push(n);
        let work_to = |i: usize| PAIR_WEIGHT * pairs.partition_point(|p| owner(p) < i) + i;
        self.work.clear();
        self.work.extend(
            self.particles
                .windows(2)
                .map(|c| work_to(c[1]) - work_to(c[0])),
        );
        self.pairs.clear();
        self.pairs.extend(
            self.particles
                .iter()
                .map(|&lo| pairs.partition_point(|p| owner(p) < lo)),
        );
        self.cross.clear();
        self.cross_lo.clear();
        self.incoming.resize_with(t, Vec::new);
        self.incoming.truncate(t);
        for v in &mut self.incoming {
            v.clear();
        }
        let block_of = |i: usize| self.particles.partition_point(|&lo| lo <= i) - 1;
        for b in 0..t {
            self.cross_lo.push(self.cross.len());
            let hi = self.particles[b + 1];
            for (k, p) in pairs
                .iter()
                .enumerate()
                .take(self.pairs[b + 1])
                .skip(self.pairs[b])
            {
                let other = p[0].max(p[1]) as usize;
                if other >= hi {
                    self.incoming[block_of(other)].push(self.cross.len() as u32);
                    self.cross.push(k as u32);
                }
            }
        }
        self.cross_lo.push(self.cross.len());
        self.n_pairs = pairs.len();
        self.valid = true;
    }
}

/// The weight of an owned pair against a particle in the block cut (see
/// `BlockPlan::build_blocks`).
const PAIR_WEIGHT: usize = 16;

/// Half the extra cost, in the units of [`PAIR_WEIGHT`], of a cross pair to the block that owns
/// it in pass 2: its group of four candidates takes the scalar test and the touching pairs
/// queued before it are drained with a part-filled last batch. Half, because the cut puts the
/// extra on the lower block: the cut that evens `cost + extra` against `total - cost` is where
/// `cost + extra / 2` reaches half the total.
const CROSS_HALF_WEIGHT: usize = 5;

/// The least move of a cut, as a fraction of the total work, that [`BlockPlan::rebalance`]
/// acts on (a smaller one is within the timings' noise and would only cost a rebuild of the
/// plan).
const MIN_SHIFT: f64 = 0.01;

/// Blocks for `n` particles on `workers` threads.
fn block_count(n: usize, workers: usize) -> usize {
    (n / MIN_BLOCK).clamp(1, workers.max(1))
}

/// What [`fused_forces`] adds to a block's particles after their pairs: `(p0, force, torque)`,
/// the block's particles from `p0` on.
pub(crate) type Finish<'a, D> =
    dyn Fn(usize, &mut [<D as Dim>::Vector], &mut [<D as Dim>::AngVector]) + Sync + 'a;

/// Contact forces summed onto `force` / `torque` (which are overwritten: `m g` plus the pair
/// contributions; with `started` they already hold `m g + 0` and zero, set by the caller in an
/// earlier pass over the particles, computed as here), histories updated; then
/// `finish(p0, force, torque)` adds to each block's particles `p0..` once their pair sums are
/// done (the walls' forces). Returns the stats and the lowest index of a particle with a
/// non-finite force or torque after its pairs (before `finish`), with whether its force is
/// finite (so its torque is not). `out` is scratch of one entry per cross pair
/// ([`BlockPlan::cross_pairs`]). `side(k)`, `k < side_parts` (independent parts of work that
/// reads the particles but not the forces: the walls, one part each), runs beside the cross
/// pairs. Each pass is one stage of [`crate::team::for_parts`], one part per block (plus the
/// side parts).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fused_forces<D: Dim, L: ContactLaw<D>>(
    ctx: &PairCtx<'_, D, L>,
    plan: &BlockPlan,
    started: bool,
    pairs: &[[u32; 2]],
    history: &mut [L::History],
    out: &mut [PairForce<D>],
    force: &mut [D::Vector],
    torque: &mut [D::AngVector],
    gravity: D::Vector,
    side_parts: usize,
    side: &(dyn Fn(usize) + Sync),
    finish: &Finish<'_, D>,
    nanos: &mut [u64],
) -> (ContactStats, Option<(usize, bool)>) {
    let t = plan.blocks();
    let stats = Mutex::new(ContactStats::default());
    let note = |st: ContactStats| stats.lock().unwrap_or_else(|e| e.into_inner()).merge(&st);
    let hist = Shared::new(history);
    let simd = LinearD3::new(ctx);
    if t > 1 {
        // pass 1: the cross pairs, into the buffer; the parts of `side` as more parts
        let buf = Shared::new(out);
        // the blocks' parts on their home threads, the walls' to whoever is free
        for_parts_homed(t + side_parts, t, &|b| {
            if b >= t {
                side(b - t);
                return;
            }
            let (c0, c1) = (plan.cross_lo[b], plan.cross_lo[b + 1]);
            let (k0, k1) = (plan.pairs[b], plan.pairs[b + 1]);
            // SAFETY: blocks own disjoint pair and cross-pair ranges
            let (out, history) = unsafe { (buf.range(c0, c1), hist.range(k0, k1)) };
            let mut st = ContactStats::default();
            if let Some(kern) = &simd {
                run_cross(kern, pairs, &plan.cross[c0..c1], k0, history, out, &mut st);
                note(st);
                return;
            }
            let view = PairView::new(ctx);
            for (o, &k) in out.iter_mut().zip(&plan.cross[c0..c1]) {
                let k = k as usize;
                let [i, j] = pairs[k];
                *o = eval_pair::<D, L, false>(
                    ctx,
                    &view,
                    k,
                    i as usize,
                    j as usize,
                    &mut history[k - k0],
                    &mut st,
                )
                .unwrap_or_default();
            }
            note(st);
        });
    } else {
        for_parts_homed(side_parts, 0, side);
    }
    // pass 2: every block sums its particles
    let out_ro: &[PairForce<D>] = out;
    let mass = &ctx.p.mass;
    let bad = AtomicUsize::new(usize::MAX);
    let (fs, ts) = (Shared::new(force), Shared::new(torque));
    let timed = nanos.len() == t && t > 1;
    let clock = Shared::new(nanos);
    for_parts(t, &|b| {
        let began = timed.then(std::time::Instant::now);
        let (p0, phi) = (plan.particles[b], plan.particles[b + 1]);
        let (k_lo, k_hi) = (plan.pairs[b], plan.pairs[b + 1]);
        // SAFETY: blocks own disjoint particle and pair ranges
        let (force, torque, history) =
            unsafe { (fs.range(p0, phi), ts.range(p0, phi), hist.range(k_lo, k_hi)) };
        // force and torque of the same length: one bounds check covers both
        let nb = force.len();
        let torque = &mut torque[..nb];
        if !started {
            for (f, &m) in force.iter_mut().zip(&mass[p0..p0 + nb]) {
                *f = gravity * m + D::Vector::ZERO;
            }
            for w in torque.iter_mut() {
                *w = D::AngVector::ZERO;
            }
        }
        for &c in &plan.incoming[b] {
            let [i, j] = pairs[plan.cross[c as usize] as usize];
            let pf = &out_ro[c as usize];
            let (i, j) = (i as usize, j as usize);
            // the non-owner (higher index) is ours
            if j > i {
                force[j - p0] -= pf.force;
                torque[j - p0] += pf.torque_b;
            } else {
                force[i - p0] += pf.force;
                torque[i - p0] += pf.torque_a;
            }
        }
        let mut st = ContactStats::default();
        let (c0, c1) = (plan.cross_lo[b], plan.cross_lo[b + 1]);
        let blk = Block {
            pairs: &pairs[k_lo..k_hi],
            k_lo,
            p0,
            phi,
            history,
            cross: &out_ro[c0..c1],
            force: &mut force[..],
            torque: &mut torque[..],
        };
        // the lowest particle of the block with a non-finite force or torque: the 4-lane loop
        // checks each particle as soon as its sums are complete (while they are in cache)
        let first_bad = match &simd {
            Some(kern) => run_block(kern, blk, &mut st),
            None => {
                block_pairs(ctx, blk, &mut st);
                (0..nb).find(|&k| !(force[k].is_finite_vec() && torque[k].is_finite_vec()))
            }
        };
        if let Some(k) = first_bad {
            // the lowest particle wins; the low bit: its force is finite (so the torque is not)
            let code = 2 * (p0 + k) + usize::from(force[k].is_finite_vec());
            bad.fetch_min(code, Ordering::Relaxed);
        }
        finish(p0, &mut force[..], &mut torque[..]);
        note(st);
        if let Some(t0) = began {
            // SAFETY: one part per block, each adds to its own entry
            unsafe { *clock.at(b) += t0.elapsed().as_nanos() as u64 };
        }
    });
    let bad = match bad.into_inner() {
        usize::MAX => None,
        c => Some((c / 2, c % 2 == 1)),
    };
    let stats = stats.into_inner().unwrap_or_else(|e| e.into_inner());
    (stats, bad)
}

/// One block's own pairs (pass 2 of [`fused_forces`]) with the scalar kernel: internal pairs
/// evaluated and added onto both particles, cross pairs' buffered owner side added, in pair
/// order.
pub(crate) fn block_pairs<D: Dim, L: ContactLaw<D>>(
    ctx: &PairCtx<'_, D, L>,
    blk: Block<'_, D, L::History>,
    st: &mut ContactStats,
) {
    let Block {
        pairs,
        k_lo,
        p0,
        phi,
        history,
        cross,
        force,
        torque,
    } = blk;
    let view = PairView::new(ctx);
    let nb = force.len();
    let torque = &mut torque[..nb];
    let mut c = 0;
    for (dk, (&[i, j], h)) in pairs.iter().zip(history.iter_mut()).enumerate() {
        let k = k_lo + dk;
        let (i, j) = (i as usize, j as usize);
        if i.max(j) >= phi {
            // cross pair: evaluated in pass 1; add our (owner) side only
            let pf = &cross[c];
            c += 1;
            if i < j {
                force[i - p0] += pf.force;
                torque[i - p0] += pf.torque_a;
            } else {
                force[j - p0] -= pf.force;
                torque[j - p0] += pf.torque_b;
            }
            continue;
        }
        let Some(pf) = eval_pair::<D, L, false>(ctx, &view, k, i, j, h, st) else {
            continue;
        };
        force[i - p0] += pf.force;
        torque[i - p0] += pf.torque_a;
        force[j - p0] -= pf.force;
        torque[j - p0] += pf.torque_b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{gather, pair_forces};
    use dem_broadphase::{ContactStore, NeighborList};
    use dem_contact::{DashpotSpec, LinearParams, LinearSpringDashpot};
    use dem_core::{Material, MaterialId, ParticleSet, D3};
    use glam::DVec3;

    /// The cut weighs the pairs it makes cross pairs (their extra pass-2 cost falls on the lower
    /// block). 4096 particles, a chain of neighbour pairs `[i, i + 1]`, and in the lower half a
    /// second pair per particle reaching 2048 up, `[i, i + 2048]`: by pair counts alone (16 per
    /// pair + 1 per particle: 33 per particle below 2048, 17 above) the cut would be at 51 200 / 33
    /// = 1551; every long pair owned below a cut there straddles it, and with half their extra
    /// (5 each) the cost below `c` is about 38 c, so the cut comes near 51 200 / 38 = 1347.
    #[test]
    fn the_cut_weighs_the_cross_pairs_it_makes() {
        let n = 4096u32;
        let mut pairs: Vec<[u32; 2]> = Vec::new();
        for i in 0..n - 1 {
            pairs.push([i, i + 1]);
            if i < n / 2 {
                pairs.push([i, i + n / 2]);
            }
        }
        pairs.sort_by_key(|p| p[0].min(p[1]));
        let mut plan = BlockPlan::default();
        plan.build(n as usize, &pairs, 2);
        assert_eq!(plan.blocks(), 2);
        let cut = plan.particles[1];
        assert!((1300..1400).contains(&cut), "cut at {cut}");
        // the cross pairs are those the cut made: owned below it, reaching it or above
        let want = pairs
            .iter()
            .filter(|p| (p[0].min(p[1]) as usize) < cut && p[0].max(p[1]) as usize >= cut)
            .count();
        assert_eq!(plan.cross_pairs(), want);
    }

    /// `rebalance` moves the cut toward equal times: a chain of 4096 particles (17 units of
    /// work each), cut in two at 2048; block 0 took twice as long per unit of work as block 1,
    /// so its thread's speed is half the other's and its balanced share a third; halfway from a
    /// half, 5/12 of the work: the cut moves to about 4096 x 5/12 = 1707. Equal speeds move
    /// nothing, a missing timing moves nothing, and no block falls below a quarter of an equal
    /// share however slow its thread.
    #[test]
    fn rebalance_moves_the_cut_toward_equal_times() {
        let n = 4096u32;
        let pairs: Vec<[u32; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
        let mut plan = BlockPlan::default();
        plan.build(n as usize, &pairs, 2);
        let cut = plan.particles[1];
        assert!((2040..2056).contains(&cut), "even cut at {cut}");
        let w = plan.work.clone();
        let per = |k: f64, b: usize| (k * w[b] as f64) as u64;
        assert!(!plan.rebalance(&[per(1.0, 0), per(1.0, 1)]));
        assert!(!plan.rebalance(&[0, per(1.0, 1)]));
        assert!(plan.fits(n as usize, pairs.len(), 2));
        assert!(plan.rebalance(&[per(2.0, 0), per(1.0, 1)]));
        assert!(!plan.fits(n as usize, pairs.len(), 2));
        plan.build(n as usize, &pairs, 2);
        let cut = plan.particles[1];
        assert!((1690..1725).contains(&cut), "rebalanced cut at {cut}");
        assert_eq!(
            plan.work.iter().sum::<usize>(),
            16 * pairs.len() + n as usize
        );
        // a thread a thousand times slower: held at a quarter of an equal share (1/8)
        for _ in 0..20 {
            let w = plan.work.clone();
            plan.rebalance(&[(1000.0 * w[0] as f64) as u64, w[1] as u64]);
            plan.build(n as usize, &pairs, 2);
        }
        let cut = plan.particles[1];
        assert!((500..530).contains(&cut), "floor at {cut}");
    }

    /// The fused kernel on 1 to 5 blocks gives the bits of the buffered kernel plus gather.
    #[test]
    fn fused_matches_buffered_for_any_block_count() {
        let mat = Material::new("m", 2500.0).unwrap();
        let mut p = ParticleSet::<D3>::new();
        let mut s: u64 = 7;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..10 {
            for j in 0..10 {
                for k in 0..6 {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * 0.0019;
                    let jit = DVec3::new(rnd(), rnd(), rnd()) * 2e-4;
                    let v = DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
                    let n = p.add_ball(x + jit, v, 0.001, &mat, MaterialId(0)).unwrap();
                    p.omega[n] = DVec3::new(rnd(), rnd(), rnd()) * 10.0;
                }
            }
        }
        let mut nl = NeighborList::<D3>::new(3e-4).unwrap();
        nl.build(&p.position, &p.radius, p.len(), &p.body);
        let law = LinearSpringDashpot::new();
        let params = [LinearParams::direct(1e4, 3e3, 0.4, DashpotSpec::Restitution(0.5)).unwrap()];
        let g = DVec3::new(0.0, 0.0, -9.81);
        let run_buffered = |p: &mut ParticleSet<D3>, store: &mut ContactStore<_>| {
            let ctx = PairCtx {
                law: &law,
                params: &params,
                n_materials: 1,
                p: &*p,
                dt: 1e-5,
                overlap_limit: 0.5,
            };
            let np = store.len();
            let mut out = vec![PairForce::default(); np];
            let mut st = vec![ContactStats::default(); np.div_ceil(crate::kernels::PAIR_CHUNK)];
            let (pairs, hist) = store.pairs_and_history_mut();
            pair_forces::<D3, _, false>(&ctx, pairs, hist, &mut out, &mut st);
            let offsets = store.incidence_offsets().to_vec();
            let inc = store.incidence().to_vec();
            gather(p, g, &out, &offsets, &inc);
        };
        // one fused evaluation of `q`'s pairs in `store` on `plan`, into `force` and `torque`
        let run_fused = |q: &ParticleSet<D3>,
                         store: &mut ContactStore<_>,
                         plan: &BlockPlan,
                         out: &mut Vec<PairForce<D3>>,
                         started: bool,
                         force: &mut Vec<DVec3>,
                         torque: &mut Vec<DVec3>| {
            let ctx = PairCtx {
                law: &law,
                params: &params,
                n_materials: 1,
                p: q,
                dt: 1e-5,
                overlap_limit: 0.5,
            };
            let (pairs, hist) = store.pairs_and_history_mut();
            fused_forces(
                &ctx,
                plan,
                started,
                pairs,
                hist,
                out,
                force,
                torque,
                g,
                0,
                &|_| (),
                &|_, _, _| (),
                &mut [],
            )
        };
        let mut reference = p.clone();
        let mut ref_store = ContactStore::new();
        ref_store.sync(nl.pairs(), &p.id);
        // two evaluations, so the second sees carried tangential springs
        run_buffered(&mut reference, &mut ref_store);
        run_buffered(&mut reference, &mut ref_store);
        let mut touching = 0;
        for t in 1..=5 {
            let mut q = p.clone();
            let mut store = ContactStore::new();
            store.sync(nl.pairs(), &q.id);
            let mut plan = BlockPlan::default();
            plan.build_blocks(q.len(), store.pairs(), t);
            assert_eq!(plan.blocks(), t);
            let mut out = vec![PairForce::default(); plan.cross_pairs()];
            for pass in 0..2 {
                let mut force = std::mem::take(&mut q.force);
                let mut torque = std::mem::take(&mut q.torque);
                // the second evaluation starts from forces set beforehand (as the kick-drift
                // pass of `World` does), the first from anything
                let started = pass == 1;
                if started {
                    for (f, &m) in force.iter_mut().zip(&q.mass) {
                        *f = g * m + DVec3::ZERO;
                    }
                    torque.fill(DVec3::ZERO);
                } else {
                    force.fill(DVec3::splat(7.0));
                    torque.fill(DVec3::splat(-3.0));
                }
                let (st, bad) = run_fused(
                    &q,
                    &mut store,
                    &plan,
                    &mut out,
                    started,
                    &mut force,
                    &mut torque,
                );
                assert!(bad.is_none());
                touching = st.touching;
                q.force = force;
                q.torque = torque;
            }
            if t > 1 {
                assert!(plan.cross_pairs() > 0);
            }
            for i in 0..q.len() {
                assert_eq!(
                    q.force[i].to_array().map(f64::to_bits),
                    reference.force[i].to_array().map(f64::to_bits),
                    "{t} blocks, particle {i}"
                );
                assert_eq!(
                    q.torque[i].to_array().map(f64::to_bits),
                    reference.torque[i].to_array().map(f64::to_bits),
                    "{t} blocks, particle {i}"
                );
            }
            assert_eq!(store.history(), ref_store.history());
        }
        assert!(touching > 200, "only {touching} contacts");
        // a non-finite spin far into the list: the lowest particle with a non-finite force or
        // torque is reported, on 1 to 3 blocks (the 4-lane loop checks as it goes)
        let mut q = p.clone();
        let far = q.len() - 150;
        q.omega[far] = DVec3::new(f64::NAN, 0.0, 0.0);
        for t in 1..=3 {
            let mut r = q.clone();
            let mut store = ContactStore::new();
            store.sync(nl.pairs(), &r.id);
            let mut plan = BlockPlan::default();
            plan.build_blocks(r.len(), store.pairs(), t);
            let mut out = vec![PairForce::default(); plan.cross_pairs()];
            let mut force = std::mem::take(&mut r.force);
            let mut torque = std::mem::take(&mut r.torque);
            let (_, bad) = run_fused(
                &r,
                &mut store,
                &plan,
                &mut out,
                false,
                &mut force,
                &mut torque,
            );
            let lowest = (0..force.len())
                .find(|&i| !(force[i].is_finite() && torque[i].is_finite()))
                .expect("the spin makes a force non-finite");
            assert!(lowest <= far, "{lowest}");
            assert_eq!(bad.map(|b| b.0), Some(lowest), "{t} blocks");
        }
    }
}
