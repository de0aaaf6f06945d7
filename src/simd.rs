//! A 4-lane pair kernel (AVX2, or AVX-512VL where the CPU has it) for 3D spheres under
//! [`LinearSpringDashpot`], with the same bits as the scalar kernel.
//!
//! # What is vectorised
//! Pass 2 of [`crate::fused`] (every block's own pairs) on the fused, non-energy-tracking path,
//! when the scene is 3D, the law is [`LinearSpringDashpot`] and there is one parameter set (one
//! material pair): the peer benchmark's case. A block's pairs are walked in order, four at a
//! time: one 4-lane distance test (the scalar kernel's first test, the same operations) tells
//! which of the four touch; the histories of those apart are reset (as the scalar kernel does)
//! and those touching are queued, both without a branch per pair (four with a cross pair among
//! them, and the last fewer than four, are tested one by one in scalar code). Every four queued
//! pairs are evaluated at once (`src/simd/lanes.rs`, built as [`avx2`] and [`avx512`]):
//! geometry, normal spring and dashpot, the tangential spring rotated into the new tangent plane, the
//! Coulomb cap (both [`dem_contact::CoulombCap`] modes, tension on or off, any dashpot), the
//! torques. Branches (stick or slip, dashpot saturating the cap, a stored spring along the
//! normal, a fixed pair) are computed on every lane and chosen by blends, except that a group
//! whose lanes all stick skips the slip arithmetic. Queued pairs are evaluated eight at a time
//! as two groups of four, both evaluated before either is added, so that the two groups' chains
//! of divisions and square roots overlap. The results are then added onto the particles one
//! pair after another in pair order, so every particle
//! receives its contributions in the order of the scalar loop. The queue is flushed early (with
//! fewer lanes) before a cross-block pair's buffered contribution is added and at the end of
//! the block, for the same reason. Queuing touching pairs only keeps the lanes busy: about half
//! of the candidate pairs of a settled bed are apart. Every 256 particles or so the queue is
//! also flushed so that the particles whose pairs are all behind (pairs are sorted by their
//! lower index) can be checked for a non-finite force or torque while still in cache, instead
//! of in a second pass over the block's arrays (`check_run`).
//!
//! Also through the lanes, since session 21: pass 1's cross-block pairs ([`run_cross`], four at a
//! time in order, into the buffer) and the contacts of plane walls ([`run_plane_wall`]: the
//! plane's geometry, then the same law lanes, [`lanes`]' `law4`, as the pairs).
//!
//! Not vectorised: the energy-tracking buffered path ([`crate::kernels::pair_forces`]), walls
//! other than planes (segments, meshes), other laws, 2D, scenes of several materials. They run
//! the scalar kernel as before.
//!
//! # Why the bits are equal
//! Every lane performs the scalar kernel's IEEE operations ([`crate::kernels::eval_pair`] with
//! the law's `compute` inlined) in the same order, with the same operands: glam's `dot` is
//! `(x x' + y y') + z z'` and its `cross` is reproduced term by term; there is no FMA (neither
//! Rust nor LLVM contracts a multiply and an add, even in the AVX-512 build, where FMA exists,
//! without being asked), no reciprocal or square-root estimate (`vdivpd` and `vsqrtpd` are
//! correctly rounded, like their scalar forms), and `min`/`max` agree with `f64::min`/`max` on
//! every non-NaN input that can occur (`f_n.max(0)` also on NaN). Addition and multiplication
//! are commutative in IEEE arithmetic, so only the order of subtractions and of association
//! matters, and that is kept. The energy terms of the law are not computed: the fused path does
//! not read them. The claim is checked by `tests.rs` (random batches against
//! [`crate::kernels::eval_pair`], bit for bit) and by the workspace's tests, which pass
//! unchanged.
//!
//! # Dispatch
//! [`LinearD3::new`] returns a kernel only when the law and dimension are the ones above
//! (checked by `TypeId`, so other scenes pay one comparison per step), the CPU has AVX2
//! (`is_x86_feature_detected!`, cached by std) and the environment variable `DEM_SIMD` is not
//! `off` (read once; for A/B comparisons in one binary). It runs the AVX-512 build ([`Isa`])
//! where the CPU has AVX-512F and AVX-512VL, unless `DEM_SIMD=avx2`; the tests compare every
//! build the CPU can run with the scalar kernel. Elsewhere, and on other architectures, the
//! scalar loop runs.

use crate::kernels::{ContactStats, PairCtx, PairForce, WallContacts, WallForce};
use dem_contact::{ContactLaw, LinearHistory, LinearParams, LinearSpringDashpot};
use dem_core::{Dim, ParticleSet, D3};
use dem_walls::{Wall, WallShape};
use glam::DVec3;
use std::any::{Any, TypeId};

#[cfg(target_arch = "x86_64")]
#[macro_use]
mod lanes;
#[cfg(test)]
mod tests;

/// The kernel compiled for AVX2 (sixteen 256-bit registers).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)] // lanes index several parallel arrays
mod avx2 {
    lane_kernel!("avx2");
}

/// The same kernel compiled with AVX-512F and AVX-512VL enabled as well: the same 256-bit
/// operations (four lanes, the same IEEE operations, so the same bits), but LLVM has 32 vector
/// registers and mask registers for the compares and blends, so far fewer spills.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)]
mod avx512 {
    lane_kernel!("avx2,avx512f,avx512vl");
}

/// The instruction set a [`LinearD3`] kernel runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// AVX2 only.
    Avx2,
    /// AVX2 with AVX-512F and AVX-512VL (32 registers; still four lanes of 256 bits).
    Avx512,
}

impl Isa {
    /// The instruction sets this CPU can run, narrowest first.
    fn available() -> Vec<Isa> {
        let mut v = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") {
                v.push(Isa::Avx2);
                if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512vl") {
                    v.push(Isa::Avx512);
                }
            }
        }
        v
    }

    /// The widest this CPU can run, unless `DEM_SIMD=avx2` asks for AVX2 only.
    fn best() -> Option<Isa> {
        let v = Self::available();
        if dem_integrator::simd_wide_allowed() {
            v.last().copied()
        } else {
            v.first().copied()
        }
    }
}

/// Whether the CPU has AVX2.
#[cfg(test)]
fn has_avx2() -> bool {
    !Isa::available().is_empty()
}

/// `s` as a slice of `U`, when `T` is `U`.
fn same_mut<T: 'static, U: 'static>(s: &mut [T]) -> Option<&mut [U]> {
    // SAFETY: T and U are the same type
    (TypeId::of::<T>() == TypeId::of::<U>())
        .then(|| unsafe { std::slice::from_raw_parts_mut(s.as_mut_ptr().cast::<U>(), s.len()) })
}

/// `s` as a slice of `U`, when `T` is `U`.
fn same_ref<T: 'static, U: 'static>(s: &[T]) -> Option<&[U]> {
    // SAFETY: T and U are the same type
    (TypeId::of::<T>() == TypeId::of::<U>())
        .then(|| unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<U>(), s.len()) })
}

/// What the 4-lane kernel reads: the particle arrays (one length), the one parameter set.
pub(crate) struct LinearD3<'a> {
    position: &'a [DVec3],
    velocity: &'a [DVec3],
    omega: &'a [DVec3],
    radius: &'a [f64],
    inv_mass: &'a [f64],
    /// Read by the wall kernel only (its effective mass).
    mass: &'a [f64],
    prm: LinearParams,
    dt: f64,
    /// As [`crate::kernels::PairView::note_above`].
    note_above: f64,
    /// The instruction set it runs with (one the CPU has).
    isa: Isa,
}

/// The results of four lanes (component arrays, lane `l` at index `l`). The hot path fills
/// only the overlap fields (the forces go straight onto the particles); the lane test reads all.
#[derive(Clone, Copy, Default)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) struct Lanes {
    /// Force on the first particle, N.
    force: [[f64; 4]; 3],
    /// Torque on the first particle, N m.
    torque_a: [[f64; 4]; 3],
    /// Torque on the second particle, N m.
    torque_b: [[f64; 4]; 3],
    /// The history to store.
    history: [[f64; 4]; 3],
    /// Overlap, distance and smaller radius, m (for the overlap note).
    overlap: [f64; 4],
    dist: [f64; 4],
    r_min: [f64; 4],
    /// Bit `l`: lane `l` touches and can move (it has a force).
    contributes: u8,
    /// Bit `l`: lane `l` may exceed the overlap limit (note it in the stats).
    note: u8,
}

impl<'a> LinearD3<'a> {
    /// The kernel for `ctx`, when it applies (see the module docs).
    pub fn new<D: Dim, L: ContactLaw<D>>(ctx: &PairCtx<'a, D, L>) -> Option<Self> {
        if dem_integrator::simd_allowed() {
            Self::for_scene(ctx)
        } else {
            None
        }
    }

    /// [`LinearD3::new`] without the `DEM_SIMD` switch.
    fn for_scene<D: Dim, L: ContactLaw<D>>(ctx: &PairCtx<'a, D, L>) -> Option<Self> {
        Self::with_isa(ctx, Isa::best()?)
    }

    /// [`LinearD3::for_scene`] with the instruction set `isa`, which the CPU must have
    /// ([`Isa::available`]).
    fn with_isa<D: Dim, L: ContactLaw<D>>(ctx: &PairCtx<'a, D, L>, isa: Isa) -> Option<Self> {
        if TypeId::of::<L>() != TypeId::of::<LinearSpringDashpot>() || ctx.params.len() != 1 {
            return None;
        }
        let p: &'a ParticleSet<D3> = (ctx.p as &'a dyn Any).downcast_ref()?;
        let prm: &LinearParams = (&ctx.params[0] as &dyn Any).downcast_ref()?;
        let n = p.position.len();
        Some(Self {
            position: &p.position[..n],
            velocity: &p.velocity[..n],
            omega: &p.omega[..n],
            radius: &p.radius[..n],
            inv_mass: &p.inv_mass[..n],
            mass: &p.mass[..n],
            prm: *prm,
            dt: ctx.dt,
            note_above: ctx.overlap_limit * (1.0 - 4.0 * f64::EPSILON),
            isa,
        })
    }

    /// Evaluates up to four pairs `(a[l], b[l])`, `l < len`, with stored springs `h[l]`; lanes
    /// from `len` on repeat lane 0 and are to be ignored.
    ///
    /// Panics if an index is out of range of the particle arrays.
    #[cfg(test)]
    fn eval(&self, a: &[usize; 4], b: &[usize; 4], h: &[DVec3; 4]) -> Lanes {
        let n = self.position.len();
        assert!(a.iter().chain(b).all(|&i| i < n), "pair index out of range");
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `with_isa`'s caller checked the CPU has `isa`; indices checked above
            // against the common length
            unsafe {
                match self.isa {
                    Isa::Avx2 => avx2::eval4(self, a, b, h),
                    Isa::Avx512 => avx512::eval4(self, a, b, h),
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = h;
            unreachable!("LinearD3 is only built on x86_64")
        }
    }
}

/// One block's pass 2 in [`crate::fused::fused_forces`]: its own pairs, in order.
pub(crate) struct Block<'b, D: Dim, H> {
    /// The block's pairs (`k_lo..k_hi` of the list), local particle indices.
    pub pairs: &'b [[u32; 2]],
    /// Index of the first of them in the pair list.
    pub k_lo: usize,
    /// The block's particles are `p0..phi`; `force` and `torque` are theirs.
    pub p0: usize,
    pub phi: usize,
    /// Histories of `pairs`.
    pub history: &'b mut [H],
    /// The buffered forces of the block's cross pairs, in pair order.
    pub cross: &'b [PairForce<D>],
    pub force: &'b mut [D::Vector],
    pub torque: &'b mut [D::AngVector],
}

/// Runs `blk` with the 4-lane kernel. Returns the lowest index (within the block) of a
/// particle whose force or torque is not finite once all the block's pairs are added.
///
/// Panics if the types are not the kernel's, which cannot happen for a kernel that
/// [`LinearD3::new`] built from the same scene (it checked `D = D3` and the law, which fixes
/// `H`).
pub(crate) fn run_block<D: Dim, H: 'static>(
    k: &LinearD3<'_>,
    blk: Block<'_, D, H>,
    st: &mut ContactStats,
) -> Option<usize> {
    let (Some(history), Some(cross), Some(force), Some(torque)) = (
        same_mut::<H, LinearHistory<D3>>(blk.history),
        same_ref::<PairForce<D>, PairForce<D3>>(blk.cross),
        same_mut::<D::Vector, DVec3>(blk.force),
        same_mut::<D::AngVector, DVec3>(blk.torque),
    ) else {
        panic!("the 4-lane kernel runs a 3D linear spring-dashpot scene only");
    };
    let blk = Block::<D3, LinearHistory<D3>> {
        pairs: blk.pairs,
        k_lo: blk.k_lo,
        p0: blk.p0,
        phi: blk.phi,
        history,
        cross,
        force,
        torque,
    };
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `k` was built for an instruction set the CPU has (`LinearD3::with_isa`)
        unsafe {
            match k.isa {
                Isa::Avx2 => avx2::block_pairs(k, blk, st),
                Isa::Avx512 => avx512::block_pairs(k, blk, st),
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (blk, st);
        unreachable!("LinearD3 is only built on x86_64")
    }
}

/// Evaluates the cross pairs `ks` (indices into `pairs`, whose histories are `history[k -
/// k0]`) with the 4-lane kernel into `out` (one entry per cross pair), as pass 1 of
/// [`crate::fused::fused_forces`] does with the scalar kernel: the same bits, and the same
/// stats (touching count, worst noted overlap).
///
/// Panics if the types are not the kernel's (see [`run_block`]), if `out` and `ks` differ in
/// length, or if a pair's index or history is out of range.
pub(crate) fn run_cross<D: Dim, H: 'static>(
    k: &LinearD3<'_>,
    pairs: &[[u32; 2]],
    ks: &[u32],
    k0: usize,
    history: &mut [H],
    out: &mut [PairForce<D>],
    st: &mut ContactStats,
) {
    let (Some(history), Some(out)) = (
        same_mut::<H, LinearHistory<D3>>(history),
        same_mut::<PairForce<D>, PairForce<D3>>(out),
    ) else {
        panic!("the 4-lane kernel runs a 3D linear spring-dashpot scene only");
    };
    assert_eq!(out.len(), ks.len(), "one output per cross pair");
    let n = k.position.len();
    for &q in ks {
        let [i, j] = pairs[q as usize];
        assert!(
            (i.max(j) as usize) < n && (q as usize).wrapping_sub(k0) < history.len(),
            "cross pair {q} out of range"
        );
    }
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `k` was built for an instruction set the CPU has; indices checked above
        unsafe {
            match k.isa {
                Isa::Avx2 => avx2::cross_pairs(k, pairs, ks, k0, history, out, st),
                Isa::Avx512 => avx512::cross_pairs(k, pairs, ks, k0, history, out, st),
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (pairs, ks, k0, history, out, st);
        unreachable!("LinearD3 is only built on x86_64")
    }
}

/// The contacts of one wall with its candidates through the 4-lane wall kernel, when it
/// applies: a plane wall of a 3D scene under [`LinearSpringDashpot`] whose particles are all of
/// one material (`params` of length 1). Otherwise returns `false` and touches nothing (the
/// caller runs the scalar [`crate::kernels::wall_forces`]). Computes what `wall_forces` computes
/// without the energy ledger, into `out` (resized to one entry per candidate) and `st`, with the
/// same bits: plane walls are the walls of most bins, boxes and benchmark beds, where the
/// scalar loop took 36 ns per candidate (11 % of a one-thread step of the 5k bed).
#[allow(clippy::ptr_arg)] // `out` is resized, as a `Vec<WallForce<D3>>` (through `Any`)
pub(crate) fn run_plane_wall<D: Dim, L: ContactLaw<D>>(
    k: &LinearD3<'_>,
    params: &[L::Params],
    wall: &Wall<D>,
    wc: &mut WallContacts<L::History>,
    out: &mut Vec<WallForce<D>>,
    st: &mut ContactStats,
) -> bool {
    let Some(wall) = (wall as &dyn Any).downcast_ref::<Wall<D3>>() else {
        return false;
    };
    let WallShape::Plane { point, normal } = wall.shape else {
        return false;
    };
    let (Some([prm]), Some(history), Some(out)) = (
        same_ref::<L::Params, LinearParams>(params),
        same_mut::<L::History, LinearHistory<D3>>(&mut wc.history),
        (out as &mut dyn Any).downcast_mut::<Vec<WallForce<D3>>>(),
    ) else {
        return false;
    };
    let n = k.position.len();
    if history.len() != wc.particles.len() || wc.particles.iter().any(|&i| i as usize >= n) {
        return false;
    }
    out.clear();
    out.resize(wc.particles.len(), WallForce::none(DVec3::ZERO));
    #[cfg(target_arch = "x86_64")]
    {
        let parts = &wc.particles;
        let v = wall.velocity;
        // SAFETY: `k` was built for an instruction set the CPU has; indices and lengths
        // checked above
        unsafe {
            match k.isa {
                Isa::Avx2 => avx2::plane_wall(k, prm, point, normal, v, parts, history, out, st),
                Isa::Avx512 => {
                    avx512::plane_wall(k, prm, point, normal, v, parts, history, out, st)
                }
            }
        }
        true
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (prm, point, normal, history, out, st);
        unreachable!("LinearD3 is only built on x86_64")
    }
}

/// Particles whose sums [`block_pairs`] checks at a time: it checks a particle's force and
/// torque once every pair that adds to them is added, i.e. once the loop has passed the pairs
/// it owns (pairs are sorted by owner, the lower index, and a pair adds only to particles at
/// or above its owner), every `FINAL_RUN` particles or more, after flushing the queue.
const FINAL_RUN: usize = 256;

/// Pairs of a block from which [`block_pairs`] fetches the pair and history streams ahead with
/// `prefetchnta` (non-temporal: into the first-level cache, kept out of the others as far as
/// the CPU allows). Each pair is read once per step, so its 32 bytes need not stay cached,
/// while the particle arrays are read again in the next kick-drift and force pass. 131 072
/// pairs are 4 MiB of stream: the 80k peer bed's 336 k pairs (10.7 MB beside 12 MB of particle
/// arrays, above this machine's 16 MiB L3) take it, and it ran 1.04-1.05 times as fast on one
/// thread and 1.01-1.02 on two (interleaved pairs); the 5k and 20k beds (0.6 and 2.5 MB, whose
/// whole step stays in the L3) were within 1 % either way with it, so they do not
/// (BENCHMARKS.md, "Session 24").
const NTA_PAIRS: usize = 1 << 17;

// `first_non_finite` reads a DVec3 as three f64
const _: () = assert!(std::mem::size_of::<DVec3>() == 24);

/// The lowest `k` in `lo..hi` with a non-finite `force[k]` or `torque[k]`.
#[inline]
fn first_non_finite(force: &[DVec3], torque: &[DVec3], lo: usize, hi: usize) -> Option<usize> {
    let (f, t) = (&force[lo..hi], &torque[lo..hi]);
    // first whether all are finite, as flat f64 without an early exit (`x * 0` is zero for a
    // finite `x`, else NaN, and a NaN stays in a sum: eight independent sums; callgrind, 5k
    // bed: 15.6 -> 12.5 instructions per particle-step against `find` alone), then, only if
    // not, which
    let flat = |v: &[DVec3]| -> bool {
        // SAFETY: a DVec3 is three f64 in a row (repr(C))
        let x = unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<f64>(), 3 * v.len()) };
        let mut acc = [0.0f64; 8];
        let chunks = x.chunks_exact(8);
        let rest = chunks.remainder();
        for c in chunks {
            for l in 0..8 {
                acc[l] += c[l] * 0.0;
            }
        }
        for (l, &r) in rest.iter().enumerate() {
            acc[l] += r * 0.0;
        }
        acc.iter().all(|&a| a == 0.0)
    };
    if flat(f) & flat(t) {
        return None;
    }
    (0..f.len())
        .find(|&k| !(f[k].is_finite() && t[k].is_finite()))
        .map(|k| lo + k)
}

/// Touching pairs the queue collects before it evaluates them, four at a time
/// ([`drain`]). Evaluating every four as soon as they are queued put a branch on "four are
/// queued" after every four candidates, taken about every other time with no pattern:
/// cachegrind's branch model counted 0.64 of its mispredictions per particle-step (5k bed), 60 %
/// of the step's. Evaluating in batches takes that branch once per batch (about 32 groups of
/// four candidates), and the batch's loop runs a fixed `BATCH / 4` times. The pairs are
/// evaluated in the same order, so the sums are the same bits.
const BATCH: usize = 64;

/// Touching pairs waiting for a 4-lane evaluation: indices into the block's pairs, in pair
/// order. Fewer than [`BATCH`] are held between pushes; four slots are written at once
/// ([`avx2::push4`]), so the array has room for four past `BATCH - 1`.
struct Queue {
    dk: [u32; BATCH + 4],
    len: usize,
}

/// Notes in `st` the lanes `l < len` of `r` marked in `r.note` (a lane's pair is `k_lo +
/// dk[l]` of the list), in lane order, as the scalar kernel notes its pairs in pair order.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn note_lanes(st: &mut ContactStats, r: &Lanes, len: usize, k_lo: usize, dk: &[usize]) {
    for (l, &d) in dk.iter().enumerate().take(len) {
        if (r.note >> l) & 1 != 0 {
            let ratio = if r.dist[l] == 0.0 {
                f64::INFINITY
            } else {
                r.overlap[l] / r.r_min[l]
            };
            st.note_overlap(ratio, k_lo + d, r.overlap[l]);
        }
    }
}

/// What [`flush`] reads and writes of a block: its pairs (`k_lo..` of the list) and their
/// histories, the forces and torques of its particles (from `p0` on).
struct Lists<'b> {
    pairs: &'b [[u32; 2]],
    k_lo: usize,
    p0: usize,
    history: &'b mut [LinearHistory<D3>],
    force: &'b mut [DVec3],
    torque: &'b mut [DVec3],
}
