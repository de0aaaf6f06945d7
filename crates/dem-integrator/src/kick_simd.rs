//! An AVX2 body for [`crate::KickDrift::run`] in 3D without orientations, with the same bits
//! as the scalar loop.
//!
//! # What it does
//! Four particles at a time, the arrays read as flat `f64` (a [`DVec3`] is three `f64`, `x, y,
//! z`, so four of them are three 256-bit registers): the leftover kick, the kick, the drift,
//! the finite test of the new positions, the two omega kicks, the displacement test against
//! the neighbour list's reference positions and the gravity start of the next force
//! evaluation. A particle's scalar `im * h` is computed four lanes at a time and spread to its
//! three components by a lane permutation (`[0 0 0 1] [1 1 2 2] [2 3 3 3]`); the squared
//! displacement, a sum across each particle's three components, gathers the squares by
//! component (two blends and a permutation each) and adds them as glam's `length_squared`
//! does, `(x x + y y) + z z`. The particles past the last multiple of four are left to the
//! scalar loop.
//!
//! # Why the bits are equal
//! Each component goes through the scalar loop's IEEE operations with the same operands
//! (`v + f * (im * h)`, `x + v * dt`, `g * m + 0`): every particle is independent of the others,
//! there is no FMA (only AVX2 is enabled, and LLVM does not contract separate multiplies and
//! adds), and the two tests compare what the scalar code compares (`|x| < inf` per component;
//! `d2 > limit` or `d2` NaN). Test `simd_kick_drift_matches_the_scalar_loop` (below) checks
//! it bit for bit, and the workspace's determinism and ledger tests run through it.
//!
//! # Dispatch
//! [`applies`] is true for `D3`, no orientation update, a CPU with AVX2, and the environment
//! variable `DEM_SIMD` not `off` (read once; the same switch as the pair kernel's in `dem`).

use dem_core::{Dim, D3};
use glam::DVec3;
use std::any::TypeId;

// the flat view below reads a DVec3 as three f64 in a row
const _: () = assert!(std::mem::size_of::<DVec3>() == 24 && std::mem::align_of::<DVec3>() == 8);

/// Whether the AVX2 paths may run: the environment variable `DEM_SIMD` is not `off` (read once per
/// process). The switch of this crate's kick-drift and of the pair kernel in `dem`, for A/B comparisons
/// in one binary; either path gives the same bits.
pub fn simd_allowed() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var("DEM_SIMD").map_or(true, |v| v != "off"))
}

/// Whether the SIMD paths may use instruction sets wider than AVX2 (AVX-512) where the CPU has
/// them: `DEM_SIMD` is neither `off` nor `avx2` (read once; `avx2` keeps every kernel on its
/// AVX2 build, for A/B comparisons in one binary).
pub fn simd_wide_allowed() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var("DEM_SIMD").map_or(true, |v| v != "off" && v != "avx2"))
}

/// Whether the AVX2 body runs a pass in dimension `D` (with `rotate` orientations).
pub(crate) fn applies<D: Dim>(rotate: bool) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !rotate
            && TypeId::of::<D>() == TypeId::of::<D3>()
            && std::is_x86_feature_detected!("avx2")
            && simd_allowed()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = rotate;
        false
    }
}

/// `s` as `3 len` flat `f64`, when `T` is [`DVec3`].
pub(crate) fn flat_mut<T: 'static>(s: &mut [T]) -> Option<&mut [f64]> {
    // SAFETY: T is DVec3, three f64 in a row (repr(C), asserted above)
    (TypeId::of::<T>() == TypeId::of::<DVec3>())
        .then(|| unsafe { std::slice::from_raw_parts_mut(s.as_mut_ptr().cast(), 3 * s.len()) })
}

/// `s` as `3 len` flat `f64`, when `T` is [`DVec3`].
pub(crate) fn flat<T: 'static>(s: &[T]) -> Option<&[f64]> {
    // SAFETY: as flat_mut
    (TypeId::of::<T>() == TypeId::of::<DVec3>())
        .then(|| unsafe { std::slice::from_raw_parts(s.as_ptr().cast(), 3 * s.len()) })
}

/// The arrays of one pass, flat (three `f64` per particle; `inv_mass`, `inv_inertia` and
/// `mass` one).
pub(crate) struct Flat<'a> {
    pub x: &'a mut [f64],
    pub v: &'a mut [f64],
    pub f: &'a mut [f64],
    pub w: &'a mut [f64],
    pub t: &'a mut [f64],
    pub im: &'a [f64],
    pub ii: &'a [f64],
    /// The gravity start: masses and `g`.
    pub reset: Option<(&'a [f64], DVec3)>,
    /// The reference positions of the displacement test.
    pub reference: Option<&'a [f64]>,
}

/// The pass's arrays as [`Flat`], when `D::Vector` and `D::AngVector` are [`DVec3`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn flat_arrays<'a, D: Dim>(
    x: &'a mut [D::Vector],
    v: &'a mut [D::Vector],
    f: &'a mut [D::Vector],
    w: &'a mut [D::AngVector],
    t: &'a mut [D::AngVector],
    im: &'a [f64],
    ii: &'a [f64],
    reset: Option<(&'a [f64], D::Vector)>,
    reference: Option<&'a [D::Vector]>,
) -> Option<Flat<'a>> {
    let reset = match reset {
        None => None,
        Some((m, g)) => Some((m, *(&g as &dyn std::any::Any).downcast_ref::<DVec3>()?)),
    };
    let reference = match reference {
        None => None,
        Some(r) => Some(flat(r)?),
    };
    Some(Flat {
        x: flat_mut(x)?,
        v: flat_mut(v)?,
        f: flat_mut(f)?,
        w: flat_mut(w)?,
        t: flat_mut(t)?,
        im,
        ii,
        reset,
        reference,
    })
}

/// The step's constants: see [`crate::KickDrift`].
#[derive(Clone, Copy)]
pub(crate) struct Steps {
    pub pre: f64,
    pub h: f64,
    pub dt: f64,
    pub limit_sq: f64,
}

/// What [`run`] found in the particles it ran.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Found {
    /// How many particles it ran (a multiple of four).
    pub done: usize,
    /// All their new positions are finite.
    pub ok: bool,
    /// One of them is far from its reference (or at a NaN displacement).
    pub far: bool,
    /// With a reference: the largest squared displacement, m^2 (else 0).
    pub d2_max: f64,
    /// With a reference: the largest absolute position component, m (else 0).
    pub x_max: f64,
    /// Without a reference: the largest squared velocity of the drift, m^2/s^2 (else 0).
    pub v2_max: f64,
}

/// Runs the first `4 floor(n / 4)` particles of `a` (`n` = `im.len()`); returns how many it ran,
/// whether all their new positions are finite, whether one of them is far from its reference,
/// and the maxima of [`Found`].
///
/// Panics if the arrays' lengths disagree (three `f64` per particle, one for `im`, `ii` and the
/// masses).
pub(crate) fn run(s: Steps, mut a: Flat<'_>) -> Found {
    let n = a.im.len();
    let n3 = 3 * n;
    assert!(
        a.x.len() == n3
            && a.v.len() == n3
            && a.f.len() == n3
            && a.w.len() == n3
            && a.t.len() == n3
            && a.ii.len() == n
            && a.reset.is_none_or(|(m, _)| m.len() == n)
            && a.reference.is_none_or(|r| r.len() == n3),
        "kick-drift arrays of different lengths"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 checked; the lengths asserted above
            let mut found = unsafe { avx2::run(s, &mut a, n / 4) };
            found.done = 4 * (n / 4);
            return found;
        }
    }
    let _ = s;
    Found {
        ok: true,
        ..Found::default()
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Flat, Found, Steps};
    use std::arch::x86_64::*;

    /// `[s0 s0 s0 s1] [s1 s1 s2 s2] [s2 s3 s3 s3]`: particle `l`'s scalar at its three
    /// components in the flat layout.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn spread(s: __m256d) -> [__m256d; 3] {
        [
            _mm256_permute4x64_pd::<0x40>(s),
            _mm256_permute4x64_pd::<0xA5>(s),
            _mm256_permute4x64_pd::<0xFE>(s),
        ]
    }

    /// Three registers (twelve `f64`) at `p`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load(p: *const f64) -> [__m256d; 3] {
        [
            _mm256_loadu_pd(p),
            _mm256_loadu_pd(p.add(4)),
            _mm256_loadu_pd(p.add(8)),
        ]
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn store(p: *mut f64, r: [__m256d; 3]) {
        _mm256_storeu_pd(p, r[0]);
        _mm256_storeu_pd(p.add(4), r[1]);
        _mm256_storeu_pd(p.add(8), r[2]);
    }

    /// `v + f * s` per component (`s` spread).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn kick(v: [__m256d; 3], f: [__m256d; 3], s: [__m256d; 3]) -> [__m256d; 3] {
        [
            _mm256_add_pd(v[0], _mm256_mul_pd(f[0], s[0])),
            _mm256_add_pd(v[1], _mm256_mul_pd(f[1], s[1])),
            _mm256_add_pd(v[2], _mm256_mul_pd(f[2], s[2])),
        ]
    }

    /// The four particles' `(x x + y y) + z z` from their squared components `q` in the flat
    /// layout (`[0x 0y 0z 1x] [1y 1z 2x 2y] [2z 3x 3y 3z]`).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn sum3(q: [__m256d; 3]) -> __m256d {
        let [q0, q1, q2] = q;
        // [0x 1x 2x 3x]: q0.0 q0.3 q1.2 q2.1
        let xs = _mm256_permute4x64_pd::<0x6C>(_mm256_blend_pd::<0b0010>(
            _mm256_blend_pd::<0b0100>(q0, q1),
            q2,
        ));
        // [0y 1y 2y 3y]: q0.1 q1.0 q1.3 q2.2
        let ys = _mm256_permute4x64_pd::<0xB1>(_mm256_blend_pd::<0b0100>(
            _mm256_blend_pd::<0b0010>(q1, q0),
            q2,
        ));
        // [0z 1z 2z 3z]: q0.2 q1.1 q2.0 q2.3
        let zs = _mm256_permute4x64_pd::<0xC6>(_mm256_blend_pd::<0b0010>(
            _mm256_blend_pd::<0b0100>(q2, q0),
            q1,
        ));
        _mm256_add_pd(_mm256_add_pd(xs, ys), zs)
    }

    /// The largest of the four lanes of `m` (all non-negative and not NaN).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn max4(m: __m256d) -> f64 {
        let mut l = [0.0; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), m);
        l[0].max(l[1]).max(l[2].max(l[3]))
    }

    /// The first `4 m` particles of `a`; returns what [`Found`] holds (`done` left 0).
    ///
    /// Safety: the CPU has AVX2; `a`'s arrays hold at least `4 m` particles (`12 m` flat).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run(s: Steps, a: &mut Flat<'_>, m: usize) -> Found {
        let (x, v, f) = (a.x.as_mut_ptr(), a.v.as_mut_ptr(), a.f.as_mut_ptr());
        let (w, t) = (a.w.as_mut_ptr(), a.t.as_mut_ptr());
        let (im, ii) = (a.im.as_ptr(), a.ii.as_ptr());
        let (pre, h, dt) = (
            _mm256_set1_pd(s.pre),
            _mm256_set1_pd(s.h),
            _mm256_set1_pd(s.dt),
        );
        let limit = _mm256_set1_pd(s.limit_sq);
        let inf = _mm256_set1_pd(f64::INFINITY);
        let sign = _mm256_set1_pd(-0.0);
        let zero = _mm256_setzero_pd();
        let g = a.reset.map(|(_, g)| {
            [
                _mm256_setr_pd(g.x, g.y, g.z, g.x),
                _mm256_setr_pd(g.y, g.z, g.x, g.y),
                _mm256_setr_pd(g.z, g.x, g.y, g.z),
            ]
        });
        let mass = a.reset.map(|(m, _)| m.as_ptr());
        let reference = a.reference.map(<[f64]>::as_ptr);
        let mut finite = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
        let mut far = zero;
        // the maxima of `Found` (NaN lanes are caught by `finite` and `far`)
        let (mut dmax, mut xmax, mut vmax) = (zero, zero, zero);
        for b in 0..m {
            let (p, o) = (4 * b, 12 * b);
            let fv = load(f.add(o));
            let tv = load(t.add(o));
            let mut vv = load(v.add(o));
            let mut wv = load(w.add(o));
            let imv = _mm256_loadu_pd(im.add(p));
            let iiv = _mm256_loadu_pd(ii.add(p));
            if s.pre != 0.0 {
                vv = kick(vv, fv, spread(_mm256_mul_pd(imv, pre)));
                wv = kick(wv, tv, spread(_mm256_mul_pd(iiv, pre)));
            }
            vv = kick(vv, fv, spread(_mm256_mul_pd(imv, h)));
            store(v.add(o), vv);
            let xv = kick(load(x.add(o)), vv, [dt; 3]);
            store(x.add(o), xv);
            if reference.is_none() {
                let v2 = sum3([
                    _mm256_mul_pd(vv[0], vv[0]),
                    _mm256_mul_pd(vv[1], vv[1]),
                    _mm256_mul_pd(vv[2], vv[2]),
                ]);
                vmax = _mm256_max_pd(vmax, v2);
            }
            for c in xv {
                let fin = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_andnot_pd(sign, c), inf);
                finite = _mm256_and_pd(finite, fin);
            }
            wv = kick(wv, tv, spread(_mm256_mul_pd(iiv, h)));
            store(w.add(o), wv);
            if let Some(r) = reference {
                let rv = load(r.add(o));
                let d = [
                    _mm256_sub_pd(xv[0], rv[0]),
                    _mm256_sub_pd(xv[1], rv[1]),
                    _mm256_sub_pd(xv[2], rv[2]),
                ];
                let d2 = sum3([
                    _mm256_mul_pd(d[0], d[0]),
                    _mm256_mul_pd(d[1], d[1]),
                    _mm256_mul_pd(d[2], d[2]),
                ]);
                let out = _mm256_or_pd(
                    _mm256_cmp_pd::<_CMP_GT_OQ>(d2, limit),
                    _mm256_cmp_pd::<_CMP_UNORD_Q>(d2, d2),
                );
                far = _mm256_or_pd(far, out);
                dmax = _mm256_max_pd(dmax, d2);
                for c in xv {
                    xmax = _mm256_max_pd(xmax, _mm256_andnot_pd(sign, c));
                }
            }
            if let (Some(g), Some(mass)) = (g, mass) {
                let ms = spread(_mm256_loadu_pd(mass.add(p)));
                let start = [
                    _mm256_add_pd(_mm256_mul_pd(g[0], ms[0]), zero),
                    _mm256_add_pd(_mm256_mul_pd(g[1], ms[1]), zero),
                    _mm256_add_pd(_mm256_mul_pd(g[2], ms[2]), zero),
                ];
                store(f.add(o), start);
                store(t.add(o), [zero; 3]);
            }
        }
        Found {
            done: 0,
            ok: _mm256_movemask_pd(finite) == 0xF,
            far: _mm256_movemask_pd(far) != 0,
            d2_max: max4(dmax),
            x_max: max4(xmax),
            v2_max: max4(vmax),
        }
    }
}
