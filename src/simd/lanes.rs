//! The body of the 4-lane linear spring-dashpot pair kernel (see [`super`]), as a macro that
//! [`super`] expands once per instruction set: AVX2 ([`super::avx2`]) and AVX2 with AVX-512F
//! and AVX-512VL ([`super::avx512`]).
//!
//! Each line below is one IEEE operation of [`crate::kernels::eval_pair`] with
//! [`dem_contact::LinearSpringDashpot::compute`] and the tangential update of `dem-contact`
//! inlined (the energy terms left out: the fused path does not track energy), applied to four
//! pairs at once, in the scalar code's order. Branches are computed on every lane and chosen by
//! blends. Only `add`, `sub`, `mul`, `div`, `sqrt`, `min`, `max` and compares are used: no FMA
//! (the AVX-512 build could use it, but LLVM does not contract separate multiplies and adds
//! unless asked, and nothing here asks), no reciprocal estimates. Both builds run the same
//! 256-bit operations; what AVX-512VL gives LLVM is 32 vector registers instead of 16 and mask
//! registers for compares and blends, so the kernel spills far less (stack accesses in `flush`:
//! 140 in the AVX2 build, 62 in the AVX-512 one).

/// The kernel's functions, compiled for the target features `$feat` (a module of [`super`] per
/// instruction set: [`super::avx2`] and [`super::avx512`]).
macro_rules! lane_kernel {
    ($feat:literal) => {
use super::{
    first_non_finite, note_lanes, Block, Lanes, LinearD3, Lists, Queue, BATCH, FINAL_RUN,
    NTA_PAIRS,
};
use crate::kernels::{ContactStats, PairForce, WallForce};
use dem_contact::{CoulombCap, LinearHistory, LinearParams};
use dem_core::D3;
use glam::DVec3;
use std::arch::x86_64::*;

/// Three components of four lanes.
#[derive(Copy, Clone)]
struct V {
    x: __m256d,
    y: __m256d,
    z: __m256d,
}

#[inline]
#[target_feature(enable = $feat)]
unsafe fn splat(v: f64) -> __m256d {
    _mm256_set1_pd(v)
}

#[inline]
#[target_feature(enable = $feat)]
unsafe fn add(a: V, b: V) -> V {
    V {
        x: _mm256_add_pd(a.x, b.x),
        y: _mm256_add_pd(a.y, b.y),
        z: _mm256_add_pd(a.z, b.z),
    }
}

#[inline]
#[target_feature(enable = $feat)]
unsafe fn sub(a: V, b: V) -> V {
    V {
        x: _mm256_sub_pd(a.x, b.x),
        y: _mm256_sub_pd(a.y, b.y),
        z: _mm256_sub_pd(a.z, b.z),
    }
}

/// `a * s` per component (glam's `DVec3 * f64`).
#[inline]
#[target_feature(enable = $feat)]
unsafe fn scale(a: V, s: __m256d) -> V {
    V {
        x: _mm256_mul_pd(a.x, s),
        y: _mm256_mul_pd(a.y, s),
        z: _mm256_mul_pd(a.z, s),
    }
}

/// glam's `dot`: `(x x' + y y') + z z'`.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn dot(a: V, b: V) -> __m256d {
    _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(a.x, b.x), _mm256_mul_pd(a.y, b.y)),
        _mm256_mul_pd(a.z, b.z),
    )
}

/// glam's `cross`: `(a.y b.z - b.y a.z, a.z b.x - b.z a.x, a.x b.y - b.x a.y)`.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn cross(a: V, b: V) -> V {
    V {
        x: _mm256_sub_pd(_mm256_mul_pd(a.y, b.z), _mm256_mul_pd(b.y, a.z)),
        y: _mm256_sub_pd(_mm256_mul_pd(a.z, b.x), _mm256_mul_pd(b.z, a.x)),
        z: _mm256_sub_pd(_mm256_mul_pd(a.x, b.y), _mm256_mul_pd(b.x, a.y)),
    }
}

/// `if m { a } else { b }` per lane (`m` all ones or all zeros per lane).
#[inline]
#[target_feature(enable = $feat)]
unsafe fn pick(m: __m256d, a: V, b: V) -> V {
    V {
        x: _mm256_blendv_pd(b.x, a.x, m),
        y: _mm256_blendv_pd(b.y, a.y, m),
        z: _mm256_blendv_pd(b.z, a.z, m),
    }
}

/// Four `DVec3` (`repr(C)`: x, y, z) at `base + i[l]`, transposed to components.
///
/// Safety: every `i[l]` is in bounds of the slice starting at `base`.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn load3(base: *const DVec3, i: &[usize; 4]) -> V {
    let p = |l: usize| base.add(i[l]).cast::<f64>();
    gather3(&[p(0), p(1), p(2), p(3)])
}

/// Four `DVec3` at the pointers `p[l]`, transposed to components.
///
/// Safety: every `p[l]` points at three readable `f64`.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn gather3(p: &[*const f64; 4]) -> V {
    // (x, y) of lanes 0 and 2, and of lanes 1 and 3, in the two 128-bit halves
    let a = _mm256_insertf128_pd::<1>(
        _mm256_castpd128_pd256(_mm_loadu_pd(p[0])),
        _mm_loadu_pd(p[2]),
    );
    let b = _mm256_insertf128_pd::<1>(
        _mm256_castpd128_pd256(_mm_loadu_pd(p[1])),
        _mm_loadu_pd(p[3]),
    );
    let z01 = _mm_loadh_pd(_mm_load_sd(p[0].add(2)), p[1].add(2));
    let z23 = _mm_loadh_pd(_mm_load_sd(p[2].add(2)), p[3].add(2));
    V {
        x: _mm256_unpacklo_pd(a, b),
        y: _mm256_unpackhi_pd(a, b),
        z: _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(z01), z23),
    }
}

/// Four scalars `base[i[l]]`.
///
/// Safety: every `i[l]` is in bounds of the slice starting at `base`.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn load1(base: *const f64, i: &[usize; 4]) -> __m256d {
    let lo = _mm_loadh_pd(_mm_load_sd(base.add(i[0])), base.add(i[1]));
    let hi = _mm_loadh_pd(_mm_load_sd(base.add(i[2])), base.add(i[3]));
    _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
}

/// The four lanes of `v` as component arrays (`[x, y, z][lane]`).
#[inline]
#[target_feature(enable = $feat)]
unsafe fn comps(v: V) -> [[f64; 4]; 3] {
    let mut x = [[0.0f64; 4]; 3];
    _mm256_storeu_pd(x[0].as_mut_ptr(), v.x);
    _mm256_storeu_pd(x[1].as_mut_ptr(), v.y);
    _mm256_storeu_pd(x[2].as_mut_ptr(), v.z);
    x
}

#[cfg(test)]
#[inline]
#[target_feature(enable = $feat)]
unsafe fn store3(v: V, out: &mut [[f64; 4]; 3]) {
    _mm256_storeu_pd(out[0].as_mut_ptr(), v.x);
    _mm256_storeu_pd(out[1].as_mut_ptr(), v.y);
    _mm256_storeu_pd(out[2].as_mut_ptr(), v.z);
}

/// Which of the four pairs `pairs` touch (bit `l` for pair `l`): the scalar kernel's first test,
/// `dist2 < rsum^2` (a NaN touches), with the same operations (`d = x_j - x_i`, glam's
/// `length_squared`, `r_i + r_j`); `None`, without reading a particle, when one of the eight
/// indices is at or above `phi` (a cross pair among them).
///
/// Safety: the CPU has AVX2, and `phi` is at most the length of the particle arrays of `k`.
#[inline]
#[target_feature(enable = $feat)]
pub(super) unsafe fn touching4(k: &LinearD3<'_>, pairs: &[[u32; 2]; 4], phi: usize) -> Option<i32> {
    // all eight below phi <=> max(index, phi - 1) == phi - 1 in every u32 lane (phi >= 1: a
    // block with pairs has particles; phi <= u32::MAX + 1 as the indices are u32)
    let idx = _mm256_loadu_si256(pairs.as_ptr().cast());
    let top = _mm256_set1_epi32((phi as u32).wrapping_sub(1) as i32);
    let inside = _mm256_cmpeq_epi32(_mm256_max_epu32(idx, top), top);
    if _mm256_movemask_epi8(inside) != -1 {
        return None;
    }
    let a = pairs.map(|[i, _]| i as usize);
    let b = pairs.map(|[_, j]| j as usize);
    let d = sub(
        load3(k.position.as_ptr(), &b),
        load3(k.position.as_ptr(), &a),
    );
    let rsum = _mm256_add_pd(load1(k.radius.as_ptr(), &a), load1(k.radius.as_ptr(), &b));
    let apart = _mm256_cmp_pd::<_CMP_GE_OQ>(dot(d, d), _mm256_mul_pd(rsum, rsum));
    Some(!_mm256_movemask_pd(apart) & 0xF)
}

// `zero_apart` reads four histories as twelve f64: x, y, z of each in turn
const _: () = assert!(
    std::mem::size_of::<LinearHistory<D3>>() == 24
        && std::mem::offset_of!(LinearHistory<D3>, shear_force) == 0
);

/// Zeroes the histories `h[0..4]` of the pairs that are apart (bit `l` of `touch` clear), as
/// the scalar kernel resets a pair apart (`+0.0`, the bits of `LinearHistory::default()`), and
/// stores those touching back unchanged (and-ed with all ones), without a branch.
///
/// Safety: the CPU has AVX2; `h[0..4]` are valid for reads and writes.
#[inline]
#[target_feature(enable = $feat)]
pub(super) unsafe fn zero_apart(h: *mut LinearHistory<D3>, touch: i32) {
    let t = _mm256_set1_epi64x(i64::from(touch));
    // the lane bit of each of the twelve f64 (three per history)
    let lane_bits = [
        _mm256_setr_epi64x(1, 1, 1, 2),
        _mm256_setr_epi64x(2, 2, 4, 4),
        _mm256_setr_epi64x(4, 8, 8, 8),
    ];
    let h = h.cast::<f64>();
    for (c, &b) in lane_bits.iter().enumerate() {
        let keep = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(t, b), b));
        let p = h.add(4 * c);
        let mut v = _mm256_loadu_pd(p);
        // an empty asm hides that `v` is what is stored at `p`, else LLVM makes the and and
        // store a masked store (`vpmaskmovq`), microcoded and slow on AMD Zen
        std::arch::asm!("/* {0} */", inout(ymm_reg) v, options(pure, nomem, nostack, preserves_flags));
        _mm256_storeu_pd(p, _mm256_and_pd(v, keep));
    }
}

/// For each 4-bit lane mask, its set lanes in ascending order (padded with 0), and their count.
const LANES: [([u32; 4], usize); 16] = {
    let mut t = [([0u32; 4], 0usize); 16];
    let mut m = 0;
    while m < 16 {
        let mut l = 0;
        while l < 4 {
            if (m >> l) & 1 == 1 {
                t[m].0[t[m].1] = l as u32;
                t[m].1 += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// Writes `dk + l` for the lanes `l` set in `touch`, in ascending order, at `out[0..]` (four
/// values are written; those past the count are to be ignored) and returns their count.
///
/// Safety: the CPU has AVX2; `out[0..4]` is valid for writes; `dk + 3` fits in a `u32`.
#[inline]
#[target_feature(enable = $feat)]
pub(super) unsafe fn push4(out: *mut u32, dk: u32, touch: i32) -> usize {
    let (lanes, count) = &LANES[(touch & 0xF) as usize];
    let v = _mm_add_epi32(
        _mm_loadu_si128(lanes.as_ptr().cast()),
        _mm_set1_epi32(dk as i32),
    );
    _mm_storeu_si128(out.cast(), v);
    *count
}

/// The results of four lanes, in registers.
#[derive(Copy, Clone)]
struct Out {
    force: V,
    torque_a: V,
    torque_b: V,
    history: V,
    overlap: __m256d,
    dist: __m256d,
    r_min: __m256d,
    /// Bit `l`: lane `l` has a force.
    contributes: i32,
    /// Bit `l`: lane `l` is to be noted in the overlap stats.
    note: i32,
}

/// The four pairs `(a[l], b[l])` with stored shear springs `hs` (lane `l`): see
/// [`super::Lanes`]. `TAG` gives each caller a copy of its own: with several callers LLVM
/// stops inlining it into them, and the hot loop then passes its vectors through memory.
///
/// Safety: every `a[l]`, `b[l]` is below the length of the particle arrays of `k` (which all
/// have one length).
#[inline]
#[target_feature(enable = $feat)]
unsafe fn core<const TAG: u8>(k: &LinearD3<'_>, a: &[usize; 4], b: &[usize; 4], hs: V) -> Out {
    let prm = &k.prm;
    let zero = _mm256_setzero_pd();
    // geometry (eval_pair)
    let pa = load3(k.position.as_ptr(), a);
    let pb = load3(k.position.as_ptr(), b);
    let d = sub(pb, pa);
    let ra = load1(k.radius.as_ptr(), a);
    let rb = load1(k.radius.as_ptr(), b);
    let rsum = _mm256_add_pd(ra, rb);
    let dist2 = dot(d, d);
    // touching unless `dist2 >= rsum^2` (a NaN touches, as in the scalar branch)
    let apart = _mm256_cmp_pd::<_CMP_GE_OQ>(dist2, _mm256_mul_pd(rsum, rsum));
    let dist = _mm256_sqrt_pd(dist2);
    let overlap = _mm256_sub_pd(rsum, dist);
    let r_min = _mm256_min_pd(ra, rb);
    let at_zero = _mm256_cmp_pd::<_CMP_EQ_OQ>(dist, zero);
    let deep = _mm256_cmp_pd::<_CMP_GE_OQ>(overlap, _mm256_mul_pd(splat(k.note_above), r_min));
    let note = _mm256_andnot_pd(apart, _mm256_or_pd(at_zero, deep));
    let ims = _mm256_add_pd(load1(k.inv_mass.as_ptr(), a), load1(k.inv_mass.as_ptr(), b));
    let fixed = _mm256_or_pd(at_zero, _mm256_cmp_pd::<_CMP_EQ_OQ>(ims, zero));
    // lanes whose tangential force is not used (apart, or skipped as fixed): when every other
    // lane sticks, the slip arithmetic below would only be blended away
    let skip = _mm256_or_pd(apart, fixed);
    let n = V {
        x: _mm256_div_pd(d.x, dist),
        y: _mm256_div_pd(d.y, dist),
        z: _mm256_div_pd(d.z, dist),
    };
    let half = _mm256_mul_pd(splat(0.5), overlap);
    let ca = _mm256_sub_pd(ra, half);
    let cb = _mm256_sub_pd(rb, half);
    let wa = load3(k.omega.as_ptr(), a);
    let wb = load3(k.omega.as_ptr(), b);
    let va = load3(k.velocity.as_ptr(), a);
    let vb = load3(k.velocity.as_ptr(), b);
    let arm = add(scale(wa, ca), scale(wb, cb));
    let rel_v = add(sub(va, vb), cross(arm, n));
    let m = _mm256_div_pd(splat(1.0), ims);
    let (force_t, spring, f_n) = law4::<TAG>(prm, k.dt, n, overlap, rel_v, m, hs, skip);
    let g = Geometry {
        n,
        f_n,
        hs,
        ca,
        cb,
        apart,
        fixed,
        overlap,
        dist,
        r_min,
        note,
    };
    finish(&g, force_t, spring)
}

/// The law of [`core`] ([`dem_contact::LinearSpringDashpot::compute`] after the geometry: the
/// normal spring and dashpot, the stored spring rotated into the tangent plane, the Coulomb
/// cap) on four lanes with unit normals `n`, overlaps, relative contact velocities `rel_v`,
/// effective masses `m` and stored springs `hs`; `skip` marks the lanes whose tangential force
/// is not used. Returns the tangential force, the new spring and the normal force magnitude.
/// Shared by the pair kernel and the wall kernel ([`wall4`]); `TAG` gives each caller a copy of
/// its own (see [`core`]).
#[allow(clippy::too_many_arguments)]
#[inline]
#[target_feature(enable = $feat)]
unsafe fn law4<const TAG: u8>(
    prm: &LinearParams,
    dt: f64,
    n: V,
    overlap: __m256d,
    rel_v: V,
    m: __m256d,
    hs: V,
    skip: __m256d,
) -> (V, V, __m256d) {
    let zero = _mm256_setzero_pd();
    // the law (LinearSpringDashpot::compute)
    let vn = dot(rel_v, n);
    let vt = sub(rel_v, scale(n, vn));
    let f_el = _mm256_mul_pd(splat(prm.kn), overlap);
    let dp = &prm.damping;
    let mut c_n = _mm256_mul_pd(m, splat(dp.gamma_normal));
    let mut c_t = _mm256_mul_pd(m, splat(dp.gamma_shear));
    if dp.ratio_normal != 0.0 || dp.ratio_shear != 0.0 {
        let rn = _mm256_sqrt_pd(_mm256_mul_pd(m, splat(prm.kn)));
        let rs = _mm256_sqrt_pd(_mm256_mul_pd(m, splat(prm.ks)));
        c_n = _mm256_add_pd(c_n, _mm256_mul_pd(splat(2.0 * dp.ratio_normal), rn));
        c_t = _mm256_add_pd(c_t, _mm256_mul_pd(splat(2.0 * dp.ratio_shear), rs));
    }
    let f_raw = _mm256_add_pd(f_el, _mm256_mul_pd(c_n, vn));
    // `f64::max(x, 0.0)`: maxpd returns its second operand (0) for a NaN, as `max` does
    let f_n = if prm.allow_tension {
        f_raw
    } else {
        _mm256_max_pd(f_raw, zero)
    };
    // rotate_into_plane(history, n)
    let p = sub(hs, scale(n, dot(hs, n)));
    let l2 = dot(p, p);
    let s2 = dot(hs, hs);
    let keep = _mm256_cmp_pd::<_CMP_GT_OQ>(l2, _mm256_mul_pd(splat(1e-24), s2));
    let before = pick(keep, scale(p, _mm256_sqrt_pd(_mm256_div_pd(s2, l2))), p);
    let trial = sub(before, scale(vt, splat(prm.ks * dt)));
    // tangential(cap, before, trial, vt, c_t, ks, mu, f_n, f_el, dt)
    let dash = scale(vt, _mm256_xor_pd(c_t, splat(-0.0)));
    let stick_force = add(trial, dash);
    let (force_t, spring) = match prm.cap {
        CoulombCap::Total => {
            let cap = _mm256_mul_pd(splat(prm.friction), _mm256_max_pd(f_n, zero));
            let cap2 = _mm256_mul_pd(cap, cap);
            let capped = stick_force;
            let c2 = dot(capped, capped);
            let stick = _mm256_cmp_pd::<_CMP_LE_OQ>(c2, cap2);
            if all_lanes(_mm256_or_pd(stick, skip)) {
                return (stick_force, trial, f_n);
            }
            let d2 = dot(dash, dash);
            let sat = _mm256_cmp_pd::<_CMP_GE_OQ>(d2, cap2);
            let some = _mm256_cmp_pd::<_CMP_GT_OQ>(d2, zero);
            let dash_capped = scale(dash, _mm256_div_pd(cap, _mm256_sqrt_pd(d2)));
            let zv = V {
                x: zero,
                y: zero,
                z: zero,
            };
            let sat_force = pick(some, dash_capped, zv);
            let scaled = scale(capped, _mm256_div_pd(cap, _mm256_sqrt_pd(c2)));
            let slip_force = pick(sat, sat_force, scaled);
            let slip_spring = pick(sat, zv, sub(scaled, dash));
            (
                pick(stick, stick_force, slip_force),
                pick(stick, trial, slip_spring),
            )
        }
        CoulombCap::Elastic => {
            let cap = _mm256_mul_pd(splat(prm.friction), _mm256_max_pd(f_el, zero));
            let c2 = dot(trial, trial);
            let stick = _mm256_cmp_pd::<_CMP_LE_OQ>(c2, _mm256_mul_pd(cap, cap));
            if all_lanes(_mm256_or_pd(stick, skip)) {
                return (stick_force, trial, f_n);
            }
            let scaled = scale(trial, _mm256_div_pd(cap, _mm256_sqrt_pd(c2)));
            (pick(stick, stick_force, scaled), pick(stick, trial, scaled))
        }
    };
    (force_t, spring, f_n)
}

/// Whether every lane of the mask `m` is set.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn all_lanes(m: __m256d) -> bool {
    _mm256_movemask_pd(m) == 0xF
}

/// What [`core`] knows of the four pairs before the tangential force, and [`finish`] needs.
#[derive(Clone, Copy)]
struct Geometry {
    n: V,
    f_n: __m256d,
    hs: V,
    ca: __m256d,
    cb: __m256d,
    apart: __m256d,
    fixed: __m256d,
    overlap: __m256d,
    dist: __m256d,
    r_min: __m256d,
    note: __m256d,
}

/// The end of [`core`] once the tangential force and the new spring are known: the pair force,
/// the torques, the history and the flags.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn finish(g: &Geometry, force_t: V, spring: V) -> Out {
    let zero = _mm256_setzero_pd();
    let force = sub(force_t, scale(g.n, g.f_n));
    // torques (eval_pair): `nf ca + rolling (= +0.0)` on a, `nf cb - 0.0` (= nf cb) on b
    let nf = cross(g.n, force);
    let ta = add(
        scale(nf, g.ca),
        V {
            x: zero,
            y: zero,
            z: zero,
        },
    );
    let tb = scale(nf, g.cb);
    // the history: zero where apart, unchanged where skipped, else the new spring
    let zv = V {
        x: zero,
        y: zero,
        z: zero,
    };
    let hist = pick(g.apart, zv, pick(g.fixed, g.hs, spring));
    let contrib = _mm256_andnot_pd(
        _mm256_or_pd(g.apart, g.fixed),
        _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
    );
    Out {
        force,
        torque_a: ta,
        torque_b: tb,
        history: hist,
        overlap: g.overlap,
        dist: g.dist,
        r_min: g.r_min,
        contributes: _mm256_movemask_pd(contrib),
        note: _mm256_movemask_pd(g.note),
    }
}

/// [`core`] with the results stored as [`Lanes`] (the form the lane test reads).
///
/// Safety: the CPU has AVX2, and every `a[l]`, `b[l]` is below the length of the particle
/// arrays of `k`.
#[cfg(test)]
#[target_feature(enable = $feat)]
pub(super) unsafe fn eval4(
    k: &LinearD3<'_>,
    a: &[usize; 4],
    b: &[usize; 4],
    h: &[DVec3; 4],
) -> Lanes {
    let o = core::<3>(k, a, b, load3(h.as_ptr(), &[0, 1, 2, 3]));
    let mut out = Lanes::default();
    store3(o.force, &mut out.force);
    store3(o.torque_a, &mut out.torque_a);
    store3(o.torque_b, &mut out.torque_b);
    store3(o.history, &mut out.history);
    _mm256_storeu_pd(out.overlap.as_mut_ptr(), o.overlap);
    _mm256_storeu_pd(out.dist.as_mut_ptr(), o.dist);
    _mm256_storeu_pd(out.r_min.as_mut_ptr(), o.r_min);
    out.contributes = o.contributes as u8;
    out.note = o.note as u8;
    out
}

/// Lane `l`'s (x, y) and z of `v` split by [`split`].
type Split = ([__m128d; 4], [f64; 4]);

/// The four lanes of `v` as (x, y) pairs and z values.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn split(v: V) -> Split {
    let t0 = _mm256_unpacklo_pd(v.x, v.y); // x0 y0 | x2 y2
    let t1 = _mm256_unpackhi_pd(v.x, v.y); // x1 y1 | x3 y3
    let mut z = [0.0; 4];
    _mm256_storeu_pd(z.as_mut_ptr(), v.z);
    (
        [
            _mm256_castpd256_pd128(t0),
            _mm256_castpd256_pd128(t1),
            _mm256_extractf128_pd::<1>(t0),
            _mm256_extractf128_pd::<1>(t1),
        ],
        z,
    )
}

/// `*p += (xy, z)` (`sub`: `-=`), component by component as glam's `+=` does.
#[inline]
#[target_feature(enable = $feat)]
unsafe fn add_to(p: *mut DVec3, v: &Split, l: usize, sub: bool) {
    let p = p.cast::<f64>();
    let old = _mm_loadu_pd(p);
    if sub {
        _mm_storeu_pd(p, _mm_sub_pd(old, v.0[l]));
        *p.add(2) -= v.1[l];
    } else {
        _mm_storeu_pd(p, _mm_add_pd(old, v.0[l]));
        *p.add(2) += v.1[l];
    }
}

/// The hot path of [`super::flush`]: evaluates the queued pairs `(a[l], b[l])`, `l < len`
/// (lanes from `len` on repeat lane 0), stores their histories at `h[l]`, adds their forces
/// and torques onto `force` and `torque` (indices minus `p0`) lane after lane, counts the
/// touching lanes in `touching`. Returns [`Lanes`] with the overlap fields set when a lane is
/// to be noted (bit set in `note`), else `None`.
///
/// Safety: the CPU has AVX2; every `a[l]`, `b[l]` is below the length of the particle arrays
/// of `k` and, minus `p0`, of `force` and `torque`; `h[l]` are valid, and lanes from `len` on
/// point at lane 0's history.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = $feat)]
pub(super) unsafe fn flush4(
    k: &LinearD3<'_>,
    a: &[usize; 4],
    b: &[usize; 4],
    h: &[*mut DVec3; 4],
    len: usize,
    force: *mut DVec3,
    torque: *mut DVec3,
    p0: usize,
    touching: &mut usize,
) -> Option<Lanes> {
    let o = eval_group::<0>(k, a, b, h);
    apply_group(&o, a, b, h, len, force, torque, p0, touching)
}

/// The first half of [`flush4`]: the histories at `h` loaded, and [`core`] on the four pairs.
/// Always inlined, and so compiled with its caller's target features (it has none of its own:
/// `#[inline(always)]` and `#[target_feature]` do not go together).
///
/// Safety: as [`flush4`].
#[inline(always)]
unsafe fn eval_group<const TAG: u8>(
    k: &LinearD3<'_>,
    a: &[usize; 4],
    b: &[usize; 4],
    h: &[*mut DVec3; 4],
) -> Out {
    // the histories by pointer
    let hp = |l: usize| h[l].cast::<f64>().cast_const();
    let hs = gather3(&[hp(0), hp(1), hp(2), hp(3)]);
    core::<TAG>(k, a, b, hs)
}

/// The second half of [`flush4`]: the histories stored, the forces and torques added lane
/// after lane, the touching lanes counted, the overlap fields returned when a lane is noted.
/// Always inlined, as [`eval_group`].
///
/// Safety: as [`flush4`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn apply_group(
    o: &Out,
    a: &[usize; 4],
    b: &[usize; 4],
    h: &[*mut DVec3; 4],
    len: usize,
    force: *mut DVec3,
    torque: *mut DVec3,
    p0: usize,
    touching: &mut usize,
) -> Option<Lanes> {
    // histories back, lanes in order (a repeated lane writes lane 0's value again)
    let hs = split(o.history);
    for l in 0..4 {
        let p = h[l].cast::<f64>();
        _mm_storeu_pd(p, hs.0[l]);
        *p.add(2) = hs.1[l];
    }
    let live = (1i32 << len) - 1;
    let contrib = o.contributes & live;
    *touching += contrib.count_ones() as usize;
    let (f, ta, tb) = (split(o.force), split(o.torque_a), split(o.torque_b));
    for l in 0..len {
        if (contrib >> l) & 1 == 0 {
            continue;
        }
        let (i, j) = (a[l] - p0, b[l] - p0);
        add_to(force.add(i), &f, l, false);
        add_to(torque.add(i), &ta, l, false);
        add_to(force.add(j), &f, l, true);
        add_to(torque.add(j), &tb, l, false);
    }
    if o.note & live == 0 {
        return None;
    }
    let mut out = Lanes {
        note: (o.note & live) as u8,
        ..Lanes::default()
    };
    _mm256_storeu_pd(out.overlap.as_mut_ptr(), o.overlap);
    _mm256_storeu_pd(out.dist.as_mut_ptr(), o.dist);
    _mm256_storeu_pd(out.r_min.as_mut_ptr(), o.r_min);
    Some(out)
}

/// The block loop of the scalar kernel (`fused_forces`, pass 2), with touching pairs queued
/// and evaluated four at a time. The pairs are read four at a time too: when none of the four
/// is a cross pair, one 4-lane test ([`touching4`], the scalar kernel's first test with
/// the same operations) tells which of them touch, the histories of those apart are zeroed
/// (as the scalar kernel does) and those touching are queued, without a branch per pair; four
/// with a cross pair among them, and the last fewer than four, are taken one by one as the
/// scalar kernel does.
///
/// Returns the lowest index (within the block) of a particle with a non-finite force or
/// torque, checked while the particle's sums are still in cache (every [`FINAL_RUN`]
/// particles, see there) rather than in a second pass over the block.
///
/// Safety: the CPU has AVX2 ([`LinearD3::new`] checked it).
#[target_feature(enable = $feat)]
pub(super) unsafe fn block_pairs(
    k: &LinearD3<'_>,
    blk: Block<'_, D3, LinearHistory<D3>>,
    st: &mut ContactStats,
) -> Option<usize> {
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
    let np = pairs.len();
    let history = &mut history[..np];
    let nb = force.len();
    let torque = &mut torque[..nb];
    let (pos, rad) = (k.position, &k.radius[..k.position.len()]);
    // an internal pair has both particles in p0..phi: in range of every array below; the
    // queue holds pair indices as u32
    assert!(phi <= pos.len() && p0 + nb == phi, "block out of range");
    assert!(u32::try_from(np).is_ok(), "too many pairs in a block");
    let mut q = Queue {
        dk: [0; BATCH + 4],
        len: 0,
    };
    let mut blk = Lists {
        pairs,
        k_lo,
        p0,
        history,
        force,
        torque,
    };
    let mut c = 0;
    let mut dk = 0;
    // particles p0..p0 + checked are checked; the first non-finite one
    let mut checked = 0;
    let mut bad = None;
    // the loop passes owner `checked + FINAL_RUN` (as a local index): check up to the owner
    let mut next_check = p0 + FINAL_RUN;
    let nta = np >= NTA_PAIRS;
    while dk < np {
        // SAFETY: dk < np = pairs.len()
        let [i0, j0] = *pairs.get_unchecked(dk);
        let owner = i0.min(j0) as usize;
        if owner >= next_check {
            check_run(k, &mut q, &mut blk, st, &mut bad, checked, owner - p0);
            checked = owner - p0;
            next_check = owner + FINAL_RUN;
        }
        if dk + 4 <= np {
            // a stream too big to stay in cache goes around it (`NTA_PAIRS`): one line of
            // pairs and three of histories every eight pairs, 128 pairs ahead
            // (every address below is within the arrays: dk + 134 < np)
            if nta && dk % 8 == 0 && dk + 135 < np {
                _mm_prefetch::<_MM_HINT_NTA>(pairs.as_ptr().add(dk + 128).cast());
                _mm_prefetch::<_MM_HINT_NTA>(blk.history.as_ptr().add(dk + 128).cast());
                _mm_prefetch::<_MM_HINT_NTA>(blk.history.as_ptr().add(dk + 131).cast());
                _mm_prefetch::<_MM_HINT_NTA>(blk.history.as_ptr().add(dk + 134).cast());
            }
            // SAFETY: dk + 4 <= np = pairs.len()
            let four = &*pairs.as_ptr().add(dk).cast::<[[u32; 2]; 4]>();
            // SAFETY: AVX2 (this function's precondition); touching4 reads the particles
            // only when all eight indices are below phi <= pos.len() = rad.len()
            if let Some(touch) = touching4(k, four, phi) {
                // SAFETY: histories dk..dk + 4 < np are the block's; q.len < BATCH (below),
                // so the four slots from q.len are in the array
                zero_apart(blk.history.as_mut_ptr().add(dk), touch);
                q.len += push4(q.dk.as_mut_ptr().add(q.len), dk as u32, touch);
                if q.len >= BATCH {
                    drain(k, &mut q, &mut blk, st, false);
                }
                dk += 4;
                continue;
            }
        }
        // one at a time: a cross pair among the next four, or fewer than four left
        let end = (dk + 4).min(np);
        for (dk, &[i, j]) in pairs.iter().enumerate().take(end).skip(dk) {
            let (i, j) = (i as usize, j as usize);
            if i.max(j) >= phi {
                // cross pair: evaluated in pass 1; earlier pairs first, then our (owner) side
                drain(k, &mut q, &mut blk, st, true);
                let pf = &cross[c];
                c += 1;
                if i < j {
                    blk.force[i - p0] += pf.force;
                    blk.torque[i - p0] += pf.torque_a;
                } else {
                    blk.force[j - p0] -= pf.force;
                    blk.torque[j - p0] += pf.torque_b;
                }
                continue;
            }
            // the scalar kernel's first test, the same operations
            // SAFETY: i, j < phi <= pos.len() = rad.len() (asserted above)
            let (d, rsum) = (
                *pos.get_unchecked(j) - *pos.get_unchecked(i),
                rad.get_unchecked(i) + rad.get_unchecked(j),
            );
            if d.length_squared() >= rsum * rsum {
                blk.history[dk] = LinearHistory::default();
                continue;
            }
            q.dk[q.len] = dk as u32;
            q.len += 1;
            if q.len >= BATCH {
                drain(k, &mut q, &mut blk, st, false);
            }
        }
        dk = end;
    }
    drain(k, &mut q, &mut blk, st, true);
    if bad.is_none() {
        bad = first_non_finite(blk.force, blk.torque, checked, nb);
    }
    bad
}

/// The check of [`block_pairs`] once it reaches the pairs of (local) owner `upto`: every pair
/// owned by a particle below it is behind, so after the queued ones are flushed the particles
/// `checked..upto` have their final sums; the first non-finite one goes to `bad` (if none is
/// there yet). Out of line: the pair loop stays as tight as without the check.
///
/// Safety: as [`flush`].
#[cold]
#[inline(never)]
#[target_feature(enable = $feat)]
unsafe fn check_run(
    k: &LinearD3<'_>,
    q: &mut Queue,
    blk: &mut Lists<'_>,
    st: &mut ContactStats,
    bad: &mut Option<usize>,
    checked: usize,
    upto: usize,
) {
    drain(k, q, blk, st, true);
    if bad.is_none() {
        *bad = first_non_finite(blk.force, blk.torque, checked, upto);
    }
}

/// Evaluates the queued pairs four at a time in queue (= pair) order, adding them onto the
/// particles; with `all`, also the last one to three, else those stay queued (moved to the
/// front). Called with `all` unset only when `q.len` is `BATCH..BATCH + 4`, so its loop runs
/// `BATCH / 4` times.
///
/// Safety: as [`flush`].
#[inline]
#[target_feature(enable = $feat)]
unsafe fn drain(
    k: &LinearD3<'_>,
    q: &mut Queue,
    blk: &mut Lists<'_>,
    st: &mut ContactStats,
    all: bool,
) {
    let mut s = 0;
    while q.len - s >= 8 {
        let eight: [u32; 8] = q.dk[s..s + 8].try_into().unwrap();
        flush_two(k, &eight, blk, st);
        s += 8;
    }
    if q.len - s >= 4 {
        let four: [u32; 4] = q.dk[s..s + 4].try_into().unwrap();
        flush(k, &four, 4, blk, st);
        s += 4;
    }
    let rest = q.len - s;
    if all {
        if rest > 0 {
            let four: [u32; 4] = q.dk[s..s + 4].try_into().unwrap();
            flush(k, &four, rest, blk, st);
        }
        q.len = 0;
    } else {
        // the rest (up to three) to the front: s + 4 <= BATCH + 4
        q.dk.copy_within(s..s + 4, 0);
        q.len = rest;
    }
}

/// Evaluates the queued pairs `dk[..len]` (`1 <= len <= 4`) and adds them onto the particles
/// in order.
///
/// Safety: the CPU has AVX2; the pairs are internal pairs of the block (`block_pairs` checked
/// the range) and index its histories.
#[allow(clippy::needless_range_loop)]
#[inline]
#[target_feature(enable = $feat)]
unsafe fn flush(
    k: &LinearD3<'_>,
    dk0: &[u32; 4],
    len: usize,
    blk: &mut Lists<'_>,
    st: &mut ContactStats,
) {
    let dk = [0, 1, 2, 3].map(|l| dk0[if l < len { l } else { 0 }] as usize);
    {
        // SAFETY: dk < pairs.len() = the histories' length (queued from their enumeration)
        let ab = dk.map(|dk| *blk.pairs.get_unchecked(dk));
        let a = ab.map(|[i, _]| i as usize);
        let b = ab.map(|[_, j]| j as usize);
        let hp = blk.history.as_mut_ptr();
        let h = dk.map(|dk| std::ptr::addr_of_mut!((*hp.add(dk)).shear_force));
        // SAFETY: AVX2 (precondition); the queued pairs are internal: both particles in
        // p0..phi, so in range of the particle arrays and, minus p0, of force and torque;
        // lanes from len on repeat lane 0
        let noted = flush4(
            k,
            &a,
            &b,
            &h,
            len,
            blk.force.as_mut_ptr(),
            blk.torque.as_mut_ptr(),
            blk.p0,
            &mut st.touching,
        );
        if let Some(r) = noted {
            note_lanes(st, &r, len, blk.k_lo, &dk);
        }
    }
}

/// [`flush`] of eight queued pairs as two groups of four whose [`core`]s run one after the
/// other before either group is added onto the particles (the first group first, so the sums
/// are those of two [`flush`] calls). A group's evaluation is one long chain of dependent
/// divisions and square roots; with the second group's chain issued before the first group's
/// additions, the core overlaps the two chains (interleaved pairs on the 5k bed, one thread:
/// about 8 % faster with AVX-512, 16 % with AVX2; BENCHMARKS.md, session 19). Four groups at a
/// time were slower (their code no longer inlined).
///
/// Safety: as [`flush`].
#[inline]
#[target_feature(enable = $feat)]
unsafe fn flush_two(
    k: &LinearD3<'_>,
    dk8: &[u32; 8],
    blk: &mut Lists<'_>,
    st: &mut ContactStats,
) {
    let dk = dk8.map(|d| d as usize);
    // SAFETY: as in `flush`: queued pairs index the block's pairs and histories
    let ab = dk.map(|dk| *blk.pairs.get_unchecked(dk));
    let a = ab.map(|[i, _]| i as usize);
    let b = ab.map(|[_, j]| j as usize);
    let hp = blk.history.as_mut_ptr();
    let h = dk.map(|dk| std::ptr::addr_of_mut!((*hp.add(dk)).shear_force));
    let half = |v: &[usize; 8], g: usize| -> [usize; 4] { [v[g], v[g + 1], v[g + 2], v[g + 3]] };
    let (a0, a1, b0, b1) = (half(&a, 0), half(&a, 4), half(&b, 0), half(&b, 4));
    let (h0, h1) = ([h[0], h[1], h[2], h[3]], [h[4], h[5], h[6], h[7]]);
    let o0 = eval_group::<1>(k, &a0, &b0, &h0);
    let o1 = eval_group::<2>(k, &a1, &b1, &h1);
    let (f, t, p0) = (blk.force.as_mut_ptr(), blk.torque.as_mut_ptr(), blk.p0);
    let n0 = apply_group(&o0, &a0, &b0, &h0, 4, f, t, p0, &mut st.touching);
    let n1 = apply_group(&o1, &a1, &b1, &h1, 4, f, t, p0, &mut st.touching);
    for (g, noted) in [(0, n0), (4, n1)] {
        if let Some(r) = noted {
            note_lanes(st, &r, 4, blk.k_lo, &dk[g..g + 4]);
        }
    }
}

/// Pass 1 of [`crate::fused::fused_forces`] with four lanes: the cross pairs `ks` (indices into
/// `pairs`) evaluated into `out` (entry `c` for `ks[c]`: the pair's force and torques where it
/// contributes, else zero, as the scalar loop's `eval_pair(..).unwrap_or_default()`), their
/// histories `history[ks[c] - k0]` updated, the touching ones counted and the deep overlaps
/// noted, four pairs at a time in order (a last group of fewer repeats its first pair in the
/// unused lanes, whose results are dropped).
///
/// Safety: the CPU has AVX2; both indices of every pair `ks[c]` are below the length of the
/// particle arrays of `k`; every `ks[c] - k0` is below `history.len()`; `out.len() ==
/// ks.len()`.
#[target_feature(enable = $feat)]
pub(super) unsafe fn cross_pairs(
    k: &LinearD3<'_>,
    pairs: &[[u32; 2]],
    ks: &[u32],
    k0: usize,
    history: &mut [LinearHistory<D3>],
    out: &mut [PairForce<D3>],
    st: &mut ContactStats,
) {
    let hp = history.as_mut_ptr();
    for (c0, group) in ks.chunks(4).enumerate().map(|(g, q)| (4 * g, q)) {
        let len = group.len();
        let kk: [usize; 4] = std::array::from_fn(|l| group[if l < len { l } else { 0 }] as usize);
        let a = kk.map(|q| pairs[q][0] as usize);
        let b = kk.map(|q| pairs[q][1] as usize);
        let h = kk.map(|q| std::ptr::addr_of_mut!((*hp.add(q - k0)).shear_force));
        let o = eval_group::<4>(k, &a, &b, &h);
        // histories back, lanes in order (a repeated lane writes lane 0's value again)
        let hs = split(o.history);
        for l in 0..4 {
            let p = h[l].cast::<f64>();
            _mm_storeu_pd(p, hs.0[l]);
            *p.add(2) = hs.1[l];
        }
        let live = (1i32 << len) - 1;
        let contrib = o.contributes & live;
        st.touching += contrib.count_ones() as usize;
        let (f, ta, tb) = (comps(o.force), comps(o.torque_a), comps(o.torque_b));
        let lane = |x: &[[f64; 4]; 3], l: usize| DVec3::new(x[0][l], x[1][l], x[2][l]);
        for l in 0..len {
            out[c0 + l] = if (contrib >> l) & 1 == 1 {
                PairForce {
                    force: lane(&f, l),
                    torque_a: lane(&ta, l),
                    torque_b: lane(&tb, l),
                }
            } else {
                PairForce::default()
            };
        }
        if o.note & live != 0 {
            let mut r = Lanes {
                note: (o.note & live) as u8,
                ..Lanes::default()
            };
            _mm256_storeu_pd(r.overlap.as_mut_ptr(), o.overlap);
            _mm256_storeu_pd(r.dist.as_mut_ptr(), o.dist);
            _mm256_storeu_pd(r.r_min.as_mut_ptr(), o.r_min);
            note_lanes(st, &r, len, 0, &kk);
        }
    }
}

/// Four contacts of the particles `idx[l]` with a plane wall through `point` with unit normal
/// `normal` (towards the particles' side), moving at `wv`, with stored springs `hs`: the scalar
/// `wall_forces` with the plane's `WallShape::contact` and the law inlined, its operations in
/// its order (`d = (x - point) . normal`, apart when `d >= r`, contact normal `-normal`,
/// overlap `r - d`, lever `-normal (r - overlap / 2)`, relative velocity `(v + w x lever) -
/// wv`, effective mass `m`). Returns the force, the torque `lever x F + 0`, the contact point
/// `x + lever`, the new history (zero apart, unchanged for a fixed particle), the overlap
/// ratio `overlap / r`, the overlap, and the masks of the lanes that touch and that contribute.
///
/// Safety: the CPU has AVX2, and every `idx[l]` is below the length of the particle arrays of
/// `k`.
#[allow(clippy::too_many_arguments)]
#[inline]
#[target_feature(enable = $feat)]
unsafe fn wall4(
    k: &LinearD3<'_>,
    prm: &LinearParams,
    idx: &[usize; 4],
    point: DVec3,
    normal: DVec3,
    wv: DVec3,
    hs: V,
) -> WallOut {
    let zero = _mm256_setzero_pd();
    let sp = |v: DVec3| V {
        x: splat(v.x),
        y: splat(v.y),
        z: splat(v.z),
    };
    let x = load3(k.position.as_ptr(), idx);
    let r = load1(k.radius.as_ptr(), idx);
    let d = dot(sub(x, sp(point)), sp(normal));
    // apart unless `d < r` (a NaN touches, as in the scalar branch)
    let apart = _mm256_cmp_pd::<_CMP_GE_OQ>(d, r);
    let n = sp(-normal);
    let overlap = _mm256_sub_pd(r, d);
    let fixed = _mm256_cmp_pd::<_CMP_EQ_OQ>(load1(k.inv_mass.as_ptr(), idx), zero);
    let skip = _mm256_or_pd(apart, fixed);
    let lever = scale(n, _mm256_sub_pd(r, _mm256_mul_pd(splat(0.5), overlap)));
    let w = load3(k.omega.as_ptr(), idx);
    let rel_v = sub(add(load3(k.velocity.as_ptr(), idx), cross(w, lever)), sp(wv));
    let m = load1(k.mass.as_ptr(), idx);
    let (force_t, spring, f_n) = law4::<9>(prm, k.dt, n, overlap, rel_v, m, hs, skip);
    let force = sub(force_t, scale(n, f_n));
    let zv = V {
        x: zero,
        y: zero,
        z: zero,
    };
    let contrib = _mm256_andnot_pd(skip, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
    WallOut {
        force,
        torque: add(cross(lever, force), zv),
        point: add(x, lever),
        x,
        history: pick(apart, zv, pick(fixed, hs, spring)),
        ratio: _mm256_div_pd(overlap, r),
        overlap,
        touching: !_mm256_movemask_pd(apart) & 0xF,
        contributes: _mm256_movemask_pd(contrib),
    }
}

/// The results of [`wall4`], in registers.
#[derive(Copy, Clone)]
struct WallOut {
    force: V,
    torque: V,
    point: V,
    /// The particles' centres (the point of a lane without a force).
    x: V,
    history: V,
    ratio: __m256d,
    overlap: __m256d,
    touching: i32,
    contributes: i32,
}

/// The contacts of a plane wall (through `point`, unit normal `normal`, velocity `wv`, law
/// parameters `prm`) with its candidates `particles` (candidate `c` is the particle
/// `particles[c]`, its spring `history[c]`), four at a time in candidate order, into `out`
/// (one entry per candidate), as the scalar `wall_forces` does without the energy ledger: the
/// same bits, the same touching count and the same worst overlap (every touching candidate
/// noted, in candidate order).
///
/// Safety: the CPU has AVX2; every `particles[c]` is below the length of the particle arrays of
/// `k`; `history` and `out` have the length of `particles`.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = $feat)]
pub(super) unsafe fn plane_wall(
    k: &LinearD3<'_>,
    prm: &LinearParams,
    point: DVec3,
    normal: DVec3,
    wv: DVec3,
    particles: &[u32],
    history: &mut [LinearHistory<D3>],
    out: &mut [WallForce<D3>],
    st: &mut ContactStats,
) {
    let hp = history.as_mut_ptr();
    for (c0, group) in particles.chunks(4).enumerate().map(|(g, q)| (4 * g, q)) {
        let len = group.len();
        let lane = |l: usize| if l < len { l } else { 0 };
        let idx: [usize; 4] = std::array::from_fn(|l| group[lane(l)] as usize);
        let h: [*mut f64; 4] =
            std::array::from_fn(|l| std::ptr::addr_of_mut!((*hp.add(c0 + lane(l))).shear_force).cast());
        let hs = gather3(&[h[0].cast_const(), h[1].cast_const(), h[2].cast_const(), h[3].cast_const()]);
        let o = wall4(k, prm, &idx, point, normal, wv, hs);
        let hist = split(o.history);
        for l in 0..len {
            _mm_storeu_pd(h[l], hist.0[l]);
            *h[l].add(2) = hist.1[l];
        }
        let live = (1i32 << len) - 1;
        let contrib = o.contributes & live;
        st.touching += contrib.count_ones() as usize;
        let at = |x: &[[f64; 4]; 3], l: usize| DVec3::new(x[0][l], x[1][l], x[2][l]);
        let (f, t, pt, xs) = (comps(o.force), comps(o.torque), comps(o.point), comps(o.x));
        let (mut ratio, mut overlap) = ([0.0f64; 4], [0.0f64; 4]);
        _mm256_storeu_pd(ratio.as_mut_ptr(), o.ratio);
        _mm256_storeu_pd(overlap.as_mut_ptr(), o.overlap);
        for l in 0..len {
            if (o.touching >> l) & 1 == 1 {
                st.note_overlap(ratio[l], c0 + l, overlap[l]);
            }
            out[c0 + l] = if (contrib >> l) & 1 == 1 {
                WallForce {
                    force: at(&f, l),
                    torque: at(&t, l),
                    point: at(&pt, l),
                    touching: true,
                }
            } else {
                WallForce::none(at(&xs, l))
            };
        }
    }
}
    };
}
