//! The hot loops: pair forces, the deterministic gather onto particles, wall contacts.
//!
//! Pair forces are computed in parallel into a per-pair buffer and then summed per particle in
//! the fixed order of the contact store's incidence lists, so the result has the same bits on any
//! number of threads.

use dem_contact::{ContactInput, ContactLaw};
use dem_core::{Dim, ParticleId, ParticleSet, VecOps};
use dem_walls::Wall;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Pairs per parallel work item (fixed, so reductions add in a fixed order).
pub(crate) const PAIR_CHUNK: usize = 4096;

/// Force and torques of one pair for one step.
#[derive(Copy, Clone, Debug)]
pub(crate) struct PairForce<D: Dim> {
    /// Force on the first particle, N (the second gets the opposite).
    pub force: D::Vector,
    /// Torque on the first particle about its centre, N m.
    pub torque_a: D::AngVector,
    /// Torque on the second particle about its centre, N m.
    pub torque_b: D::AngVector,
}

impl<D: Dim> Default for PairForce<D> {
    fn default() -> Self {
        Self {
            force: D::Vector::ZERO,
            torque_a: D::AngVector::ZERO,
            torque_b: D::AngVector::ZERO,
        }
    }
}

/// Reductions over a chunk of contacts.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct ContactStats {
    pub elastic: f64,
    pub dashpot: f64,
    pub slip: f64,
    pub rolling: f64,
    /// Work done on the particles by moving walls, J.
    pub wall_work: f64,
    pub touching: usize,
    /// Largest overlap / smaller radius in the chunk, and the contact index where it occurs.
    pub worst_ratio: f64,
    pub worst_index: usize,
    pub worst_overlap: f64,
}

impl ContactStats {
    pub fn merge(&mut self, o: &ContactStats) {
        self.elastic += o.elastic;
        self.dashpot += o.dashpot;
        self.slip += o.slip;
        self.rolling += o.rolling;
        self.wall_work += o.wall_work;
        self.touching += o.touching;
        self.note_overlap(o.worst_ratio, o.worst_index, o.worst_overlap);
    }

    /// Keeps the largest overlap ratio, and of equal ratios the lowest contact index, so the
    /// worst contact is the same whatever order the chunks are merged in.
    #[inline(always)]
    pub fn note_overlap(&mut self, ratio: f64, index: usize, overlap: f64) {
        if ratio > self.worst_ratio || (ratio == self.worst_ratio && index < self.worst_index) {
            self.worst_ratio = ratio;
            self.worst_index = index;
            self.worst_overlap = overlap;
        }
    }
}

/// Everything the pair kernel reads.
pub(crate) struct PairCtx<'a, D: Dim, L: ContactLaw<D>> {
    pub law: &'a L,
    pub params: &'a [L::Params],
    pub n_materials: usize,
    pub p: &'a ParticleSet<D>,
    pub dt: f64,
    /// The overlap fraction above which a contact is an error
    /// ([`crate::WorldConfig::max_overlap_fraction`]): only contacts that may exceed it are
    /// noted in the stats' worst overlap (the only use of it).
    pub overlap_limit: f64,
}

/// The particle arrays the pair kernel reads, each sliced to the same length `n`: an index
/// checked against one of them is known in range for all, so the compiler keeps one bounds
/// check per particle of a pair instead of one per array. Build it inside the loop's closure
/// (not stored), so the common length stays visible to the optimiser.
pub(crate) struct PairView<'a, D: Dim, L: ContactLaw<D>> {
    pub position: &'a [D::Vector],
    pub velocity: &'a [D::Vector],
    pub omega: &'a [D::AngVector],
    pub radius: &'a [f64],
    pub inv_mass: &'a [f64],
    pub material: &'a [dem_core::MaterialId],
    /// The parameters of the only material pair, when the scene has one material (no lookup).
    pub single: Option<&'a L::Params>,
    /// `overlap_limit x (1 - 4 eps)`: a contact with `overlap >= this x r_min` may exceed the
    /// limit and is noted exactly (the factor covers the rounding of the product).
    pub note_above: f64,
}

impl<'a, D: Dim, L: ContactLaw<D>> PairView<'a, D, L> {
    #[inline(always)]
    pub fn new(ctx: &PairCtx<'a, D, L>) -> Self {
        let p = ctx.p;
        let n = p.position.len();
        Self {
            position: &p.position[..n],
            velocity: &p.velocity[..n],
            omega: &p.omega[..n],
            radius: &p.radius[..n],
            inv_mass: &p.inv_mass[..n],
            material: &p.material[..n],
            single: (ctx.params.len() == 1).then(|| &ctx.params[0]),
            note_above: ctx.overlap_limit * (1.0 - 4.0 * f64::EPSILON),
        }
    }
}

/// Evaluates pair `k` = (`a`, `b`): the force and torques if the two touch (and can move),
/// updating the history and the chunk stats `s`. Shared by the buffered and the fused kernels,
/// so both compute the same bits.
///
/// The stats note the overlap ratio `overlap / r_min` only of contacts that may exceed the
/// error limit: the worst of those is the worst contact whenever it exceeds the limit, which
/// is the only case the worst contact is read.
#[inline(always)]
pub(crate) fn eval_pair<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    ctx: &PairCtx<'_, D, L>,
    p: &PairView<'_, D, L>,
    k: usize,
    a: usize,
    b: usize,
    hist: &mut L::History,
    s: &mut ContactStats,
) -> Option<PairForce<D>> {
    let d = p.position[b] - p.position[a];
    let (ra, rb) = (p.radius[a], p.radius[b]);
    let rsum = ra + rb;
    let dist2 = d.length_squared();
    if dist2 >= rsum * rsum {
        *hist = L::History::default();
        return None;
    }
    let dist = dist2.sqrt();
    let overlap = rsum - dist;
    let r_min = ra.min(rb);
    if dist == 0.0 || overlap >= p.note_above * r_min {
        let ratio = if dist == 0.0 {
            f64::INFINITY
        } else {
            overlap / r_min
        };
        s.note_overlap(ratio, k, overlap);
    }
    let ims = p.inv_mass[a] + p.inv_mass[b];
    if dist == 0.0 || ims == 0.0 {
        return None;
    }
    s.touching += 1;
    // one division for the unit normal
    // (`d * (1 / dist)` saves two divisions but changes the last bit of the normal, and with
    // it the chaotic trajectory of `tests/extremes.rs::million_step_ledger_closes` enough to
    // fail its bound: left for when that test is made robust to round-off)
    let n = d / dist;
    // lever arms: a at +ca n, b at -cb n from its centre
    let ca = ra - 0.5 * overlap;
    let cb = rb - 0.5 * overlap;
    let (wa, wb) = (p.omega[a], p.omega[b]);
    // (v_a + w_a x ca n) - (v_b - w_b x cb n) = v_a - v_b + (ca w_a + cb w_b) x n
    let rel_v = p.velocity[a] - p.velocity[b] + D::ang_cross(wa * ca + wb * cb, n);
    let input = ContactInput::<D> {
        normal: n,
        overlap,
        relative_velocity: rel_v,
        relative_omega: wa - wb,
        effective_mass: 1.0 / ims,
        effective_radius: ra * rb / rsum,
        dt: ctx.dt,
    };
    let prm = match p.single {
        Some(prm) => prm,
        None => &ctx.params[p.material[a].0 as usize * ctx.n_materials + p.material[b].0 as usize],
    };
    let r = ctx.law.compute(prm, &input, hist);
    if TRACK {
        s.elastic += r.elastic_energy;
        s.dashpot += r.damping_dissipation;
        s.slip += r.slip_dissipation;
        s.rolling += r.rolling_dissipation;
    }
    // torques about the centres: ca n x F on a, (-cb n) x (-F) = cb n x F on b
    let nf = D::cross(n, r.force);
    Some(PairForce {
        force: r.force,
        torque_a: nf * ca + r.rolling_torque,
        torque_b: nf * cb - r.rolling_torque,
    })
}

/// Computes every pair force into `out`, updating histories; returns per-chunk stats in `stats`.
pub(crate) fn pair_forces<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    ctx: &PairCtx<'_, D, L>,
    pairs: &[[u32; 2]],
    history: &mut [L::History],
    out: &mut [PairForce<D>],
    stats: &mut [ContactStats],
) {
    pairs
        .par_chunks(PAIR_CHUNK)
        .zip(history.par_chunks_mut(PAIR_CHUNK))
        .zip(out.par_chunks_mut(PAIR_CHUNK))
        .zip(stats.par_iter_mut())
        .enumerate()
        .for_each(|(c, (((pc, hc), oc), st))| {
            let view = PairView::new(ctx);
            let mut s = ContactStats::default();
            for k in 0..pc.len() {
                let [a, b] = pc[k];
                oc[k] = eval_pair::<D, L, TRACK>(
                    ctx,
                    &view,
                    c * PAIR_CHUNK + k,
                    a as usize,
                    b as usize,
                    &mut hc[k],
                    &mut s,
                )
                .unwrap_or_default();
            }
            *st = s;
        });
}

/// Sets `force = m g + sum of pair forces`, `torque = sum of pair torques` per particle, in the
/// fixed incidence order. Returns the index of a particle whose force or torque is non-finite.
pub(crate) fn gather<D: Dim>(
    p: &mut ParticleSet<D>,
    gravity: D::Vector,
    out: &[PairForce<D>],
    offsets: &[u32],
    incidence: &[u32],
) -> Option<(usize, &'static str)> {
    const C: usize = 2048;
    let ParticleSet {
        force,
        torque,
        mass,
        ..
    } = p;
    let bad = AtomicUsize::new(usize::MAX);
    force
        .par_chunks_mut(C)
        .zip(torque.par_chunks_mut(C))
        .zip(mass.par_chunks(C))
        .enumerate()
        .for_each(|(c, ((fc, tc), mc))| {
            let mut ok = true;
            for k in 0..fc.len() {
                let i = c * C + k;
                let mut f = gravity * mc[k] + D::Vector::ZERO;
                let mut t = D::AngVector::ZERO;
                let (lo, hi) = (offsets[i] as usize, offsets[i + 1] as usize);
                for &e in &incidence[lo..hi] {
                    let pf = &out[(e >> 1) as usize];
                    if e & 1 == 0 {
                        f += pf.force;
                        t += pf.torque_a;
                    } else {
                        f -= pf.force;
                        t += pf.torque_b;
                    }
                }
                fc[k] = f;
                tc[k] = t;
                ok &= f.is_finite_vec() & t.is_finite_vec();
            }
            if !ok {
                let first = (0..fc.len())
                    .find(|&k| !(fc[k].is_finite_vec() && tc[k].is_finite_vec()))
                    .unwrap_or(0);
                bad.fetch_min(c * C + first, Ordering::Relaxed);
            }
        });
    match bad.into_inner() {
        usize::MAX => None,
        i if !p.force[i].is_finite_vec() => Some((i, "force")),
        i => Some((i, "torque")),
    }
}

/// Candidate particles of one wall and their contact histories, matched by global id.
#[derive(Clone, Debug, Default)]
pub(crate) struct WallContacts<H> {
    /// Local particle indices, sorted by global id.
    pub particles: Vec<u32>,
    /// Their global ids (sorted).
    pub ids: Vec<ParticleId>,
    pub history: Vec<H>,
    /// Wall displacement since the candidates were built, m.
    pub moved: f64,
    /// `(local index, candidate index)` of every candidate, sorted by local index (built by
    /// [`WallContacts::index_locals`]): a block of particles finds its own candidates by a
    /// binary search instead of scanning every candidate of the wall.
    pub by_local: Vec<(u32, u32)>,
}

impl<H: Copy + Default> WallContacts<H> {
    /// Rebuilds the candidate list (particles closer than `r + skin` to the wall), carrying
    /// history over by global id.
    pub fn rebuild<D: Dim>(&mut self, wall: &Wall<D>, p: &ParticleSet<D>, skin: f64) {
        let mut cand: Vec<(ParticleId, u32)> = (0..p.len())
            .filter(|&i| wall.shape.distance(p.position[i]).0 < p.radius[i] + skin)
            .map(|i| (p.id[i], i as u32))
            .collect();
        cand.sort_unstable();
        let mut history = Vec::with_capacity(cand.len());
        let mut j = 0;
        for &(id, _) in &cand {
            while j < self.ids.len() && self.ids[j] < id {
                j += 1;
            }
            if j < self.ids.len() && self.ids[j] == id {
                history.push(self.history[j]);
            } else {
                history.push(H::default());
            }
        }
        self.ids = cand.iter().map(|c| c.0).collect();
        self.particles = cand.iter().map(|c| c.1).collect();
        self.history = history;
        self.moved = 0.0;
        self.index_locals();
    }

    /// Rebuilds [`WallContacts::by_local`] from [`WallContacts::particles`].
    pub fn index_locals(&mut self) {
        self.by_local.clear();
        self.by_local.extend(
            self.particles
                .iter()
                .enumerate()
                .map(|(k, &i)| (i, k as u32)),
        );
        self.by_local.sort_unstable();
    }

    /// The candidates `(local index, candidate index)` whose particles are in `lo..hi`, in
    /// ascending local index.
    pub fn in_range(&self, lo: usize, hi: usize) -> &[(u32, u32)] {
        let at = |x: usize| self.by_local.partition_point(|e| (e.0 as usize) < x);
        &self.by_local[at(lo)..at(hi)]
    }
}

/// Force on one particle from one wall.
#[derive(Copy, Clone, Debug)]
pub(crate) struct WallForce<D: Dim> {
    pub force: D::Vector,
    pub torque: D::AngVector,
    pub point: D::Vector,
    pub touching: bool,
}

impl<D: Dim> WallForce<D> {
    /// No contact for the candidate at `x`.
    pub(crate) fn none(x: D::Vector) -> Self {
        Self {
            force: D::Vector::ZERO,
            torque: D::AngVector::ZERO,
            point: x,
            touching: false,
        }
    }
}

/// Computes the contacts of one wall with its candidates. Sequential: a wall has few contacts
/// compared with the particle pairs, and the fixed order keeps the wall load reproducible.
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_forces<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    law: &L,
    params: &[L::Params],
    wall: &Wall<D>,
    wc: &mut WallContacts<L::History>,
    p: &ParticleSet<D>,
    dt: f64,
    out: &mut Vec<WallForce<D>>,
    stats: &mut ContactStats,
) {
    out.clear();
    for k in 0..wc.particles.len() {
        let i = wc.particles[k] as usize;
        let x = p.position[i];
        let r = p.radius[i];
        let Some(c) = wall.shape.contact(x, r) else {
            wc.history[k] = L::History::default();
            out.push(WallForce::none(x));
            continue;
        };
        let ratio = c.overlap / r;
        if ratio > stats.worst_ratio {
            stats.worst_ratio = ratio;
            stats.worst_index = k;
            stats.worst_overlap = c.overlap;
        }
        if p.inv_mass[i] == 0.0 {
            out.push(WallForce::none(x));
            continue;
        }
        stats.touching += 1;
        let lever = c.normal * (r - 0.5 * c.overlap);
        let v = p.velocity[i] + D::ang_cross(p.omega[i], lever) - wall.velocity;
        let input = ContactInput::<D> {
            normal: c.normal,
            overlap: c.overlap,
            relative_velocity: v,
            relative_omega: p.omega[i],
            effective_mass: p.mass[i],
            effective_radius: r,
            dt,
        };
        let prm = &params[p.material[i].0 as usize];
        let res = law.compute(prm, &input, &mut wc.history[k]);
        if TRACK {
            stats.elastic += res.elastic_energy;
            stats.dashpot += res.damping_dissipation;
            stats.slip += res.slip_dissipation;
            stats.rolling += res.rolling_dissipation;
            stats.wall_work += res.force.dot(wall.velocity) * dt;
        }
        out.push(WallForce {
            force: res.force,
            torque: D::cross(lever, res.force) + res.rolling_torque,
            point: x + lever,
            touching: true,
        });
    }
}

/// The contacts of every wall with its candidates: walls in parallel (each wall's own loop is
/// sequential, so its output and stats do not depend on the thread count), into `out[w]` and
/// `stats[w]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_stage<D: Dim, L: ContactLaw<D>, const TRACK: bool>(
    law: &L,
    params: &[Vec<L::Params>],
    walls: &[Wall<D>],
    contacts: &mut [WallContacts<L::History>],
    out: &mut [Vec<WallForce<D>>],
    stats: &mut [ContactStats],
    p: &ParticleSet<D>,
    dt: f64,
) {
    walls
        .par_iter()
        .zip(params.par_iter())
        .zip(contacts.par_iter_mut())
        .zip(out.par_iter_mut())
        .zip(stats.par_iter_mut())
        .for_each(|((((wall, prm), wc), o), st)| {
            *st = ContactStats::default();
            wall_forces::<D, L, TRACK>(law, prm, wall, wc, p, dt, o, st);
        });
}
