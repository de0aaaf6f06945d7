//! Velocity Verlet (kick-drift-kick) for balls.

use dem_core::{Dim, ParticleSet, VecOps};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Particles per parallel work item. Fixed, so that chunked reductions add in the same order
/// whatever the thread count (bitwise-reproducible sums).
pub const CHUNK: usize = 2048;

/// Sum of `f(i)` over `0..n`, in fixed chunks of [`CHUNK`] added in order: the same bits on any
/// number of threads.
pub fn deterministic_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            (lo..hi).map(&f).sum::<f64>()
        })
        .collect();
    parts.iter().sum()
}

/// The kick and drift stages of velocity Verlet. Stateless: the scheme needs nothing beyond the
/// particle arrays.
#[derive(Copy, Clone, Debug, Default)]
pub struct VelocityVerlet;

impl VelocityVerlet {
    /// `v += F/m h`, `omega += T/I h` for every particle (`h` is usually `dt/2`). Particles with
    /// `inv_mass = 0` (fixed) do not move.
    pub fn kick<D: Dim>(p: &mut ParticleSet<D>, h: f64) {
        let ParticleSet {
            velocity,
            omega,
            force,
            torque,
            inv_mass,
            inv_inertia,
            ..
        } = p;
        // one parallel pass for both halves (one fork-join per call, not two)
        velocity
            .par_chunks_mut(CHUNK)
            .zip(force.par_chunks(CHUNK))
            .zip(inv_mass.par_chunks(CHUNK))
            .zip(omega.par_chunks_mut(CHUNK))
            .zip(torque.par_chunks(CHUNK))
            .zip(inv_inertia.par_chunks(CHUNK))
            .for_each(|(((((v, f), im), w), t), ii)| {
                for ((v, f), im) in v.iter_mut().zip(f).zip(im) {
                    *v += *f * (*im * h);
                }
                for ((w, t), ii) in w.iter_mut().zip(t).zip(ii) {
                    *w += *t * (*ii * h);
                }
            });
    }

    /// As [`VelocityVerlet::kick`], and returns the work (J) done during the kick by the part
    /// `extra_force` / `extra_torque` of the force and torque (already included in `p.force`
    /// and `p.torque`): `W = F_extra . (v_before + v_after) / 2 * h`, exact for the discrete kick.
    /// Used to book the energy taken out by local damping.
    pub fn kick_with_work<D: Dim>(
        p: &mut ParticleSet<D>,
        h: f64,
        extra_force: &[D::Vector],
        extra_torque: &[D::AngVector],
    ) -> f64 {
        let ParticleSet {
            velocity,
            omega,
            force,
            torque,
            inv_mass,
            inv_inertia,
            ..
        } = p;
        let lin: Vec<f64> = velocity
            .par_chunks_mut(CHUNK)
            .zip(force.par_chunks(CHUNK))
            .zip(inv_mass.par_chunks(CHUNK))
            .zip(extra_force.par_chunks(CHUNK))
            .map(|(((v, f), im), fe)| {
                let mut w = 0.0;
                for k in 0..v.len() {
                    let before = v[k];
                    v[k] += f[k] * (im[k] * h);
                    w += fe[k].dot(before + v[k]) * (0.5 * h);
                }
                w
            })
            .collect();
        let ang: Vec<f64> = omega
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks(CHUNK))
            .zip(inv_inertia.par_chunks(CHUNK))
            .zip(extra_torque.par_chunks(CHUNK))
            .map(|(((w, t), ii), te)| {
                let mut work = 0.0;
                for k in 0..w.len() {
                    let before = w[k];
                    w[k] += t[k] * (ii[k] * h);
                    work += te[k].dot(before + w[k]) * (0.5 * h);
                }
                work
            })
            .collect();
        lin.iter().sum::<f64>() + ang.iter().sum::<f64>()
    }

    /// A half kick by `h` followed by a drift by `dt`, fused into one pass over the particle
    /// arrays (the same arithmetic as [`VelocityVerlet::kick`] then [`VelocityVerlet::drift`],
    /// so the same bits). Returns the smallest index whose new position is not finite.
    pub fn kick_drift<D: Dim>(p: &mut ParticleSet<D>, h: f64, dt: f64) -> Option<usize> {
        Self::kick_drift_moved(p, 0.0, h, dt, None, 0.0, true).0
    }

    /// [`VelocityVerlet::kick_drift`], and in the same pass whether some particle ended
    /// further than `sqrt(limit_sq)` (m) from its position in `reference` (or at a non-finite
    /// position): the neighbour-list displacement test without a second pass over the
    /// positions. With `reference = None` (or one of another length) the second value is
    /// `true`. One parallel pass over fixed chunks: the same bits on any number of threads.
    ///
    /// `pre` (s), when not 0, is a half kick left over from the previous step, applied first
    /// (the same arithmetic as a separate [`VelocityVerlet::kick`] by `pre`, so the same bits,
    /// without its pass over the arrays). With `rotate = false` the orientations are left as
    /// they are (a scene of spheres whose orientation nothing reads need not integrate it).
    pub fn kick_drift_moved<D: Dim>(
        p: &mut ParticleSet<D>,
        pre: f64,
        h: f64,
        dt: f64,
        reference: Option<&[D::Vector]>,
        limit_sq: f64,
        rotate: bool,
    ) -> (Option<usize>, bool) {
        let n = p.position.len();
        let reference = reference.filter(|r| r.len() == n);
        let bad = AtomicUsize::new(usize::MAX);
        let moved = AtomicBool::new(reference.is_none());
        let step = KickDrift {
            pre,
            h,
            dt,
            limit_sq,
            rotate,
        };
        let ParticleSet {
            position,
            velocity,
            omega,
            orientation,
            force,
            torque,
            inv_mass,
            inv_inertia,
            ..
        } = p;
        position
            .par_chunks_mut(CHUNK)
            .zip(velocity.par_chunks_mut(CHUNK))
            .zip(force.par_chunks_mut(CHUNK))
            .zip(inv_mass.par_chunks(CHUNK))
            .zip(orientation.par_chunks_mut(CHUNK))
            .zip(omega.par_chunks_mut(CHUNK))
            .zip(torque.par_chunks_mut(CHUNK))
            .zip(inv_inertia.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (((((((x, v), f), im), q), w), t), ii))| {
                let r = reference.map(|r| &r[c * CHUNK..c * CHUNK + x.len()]);
                let arrays = KickDriftArrays::<D> {
                    position: x,
                    velocity: v,
                    force: f,
                    inv_mass: im,
                    orientation: q,
                    omega: w,
                    torque: t,
                    inv_inertia: ii,
                    reset: None,
                };
                let (b, far) = step.run(arrays, r);
                if far {
                    moved.store(true, Ordering::Relaxed);
                }
                if let Some(b) = b {
                    bad.fetch_min(c * CHUNK + b, Ordering::Relaxed);
                }
            });
        let bad = match bad.into_inner() {
            usize::MAX => None,
            i => Some(i),
        };
        (bad, moved.into_inner())
    }

    /// `x += v dt` and the orientation advanced by the spin over `dt`. Returns the smallest
    /// index whose new position is not finite (checked in the same pass, so the check costs no
    /// extra memory traffic), or `None`.
    pub fn drift<D: Dim>(p: &mut ParticleSet<D>, dt: f64) -> Option<usize> {
        Self::drift_with(p, dt, true)
    }

    /// [`VelocityVerlet::drift`]; with `rotate = false` the orientations are left as they are.
    pub fn drift_with<D: Dim>(p: &mut ParticleSet<D>, dt: f64, rotate: bool) -> Option<usize> {
        let ParticleSet {
            position,
            velocity,
            orientation,
            omega,
            ..
        } = p;
        let bad = AtomicUsize::new(usize::MAX);
        position
            .par_chunks_mut(CHUNK)
            .zip(velocity.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (x, v))| {
                let mut ok = true;
                for k in 0..x.len() {
                    x[k] += v[k] * dt;
                    ok &= x[k].is_finite_vec();
                }
                if !ok {
                    let first = x.iter().position(|x| !x.is_finite_vec()).unwrap_or(0);
                    bad.fetch_min(c * CHUNK + first, Ordering::Relaxed);
                }
            });
        if rotate {
            orientation
                .par_chunks_mut(CHUNK)
                .zip(omega.par_chunks(CHUNK))
                .for_each(|(q, w)| {
                    for k in 0..q.len() {
                        q[k] = D::integrate_rotation(q[k], w[k], dt);
                    }
                });
        }
        match bad.into_inner() {
            usize::MAX => None,
            i => Some(i),
        }
    }
}

/// The arrays one piece of a kick-drift pass updates: the same range of particles in each.
pub struct KickDriftArrays<'a, D: Dim> {
    /// Positions, m.
    pub position: &'a mut [D::Vector],
    /// Velocities, m/s.
    pub velocity: &'a mut [D::Vector],
    /// Forces, N (written only with [`KickDriftArrays::reset`]).
    pub force: &'a mut [D::Vector],
    /// Inverse masses, 1/kg.
    pub inv_mass: &'a [f64],
    /// Orientations.
    pub orientation: &'a mut [D::Rotation],
    /// Spins, rad/s.
    pub omega: &'a mut [D::AngVector],
    /// Torques, N m (written only with [`KickDriftArrays::reset`]).
    pub torque: &'a mut [D::AngVector],
    /// Inverse moments of inertia, 1/(kg m^2).
    pub inv_inertia: &'a [f64],
    /// `Some((mass, g))`: once a particle's kicks have read its force and torque, they are set
    /// to `g * mass + 0` (N, the gravity a force evaluation starts from: `mass` in kg, `g` in
    /// m/s^2) and zero, in the same pass (the caller's next force evaluation then need not
    /// stream the arrays once more to start them). `None`: force and torque are only read.
    pub reset: Option<(&'a [f64], D::Vector)>,
}

/// One kick-drift pass: `pre` (s) a half kick left over from the last step (0: none), `h` (s)
/// this step's half kick, `dt` (s) the drift, `limit_sq` (m^2) the squared displacement that
/// makes the neighbour list stale, `rotate` whether orientations are integrated. See
/// [`VelocityVerlet::kick_drift_moved`]; [`KickDrift::run`] does one piece of the pass, so a
/// caller can spread the pieces over its own threads (every particle is updated on its own:
/// the bits do not depend on the cut).
#[derive(Copy, Clone, Debug)]
pub struct KickDrift {
    /// Leftover half kick, s (0: none).
    pub pre: f64,
    /// Half kick, s.
    pub h: f64,
    /// Drift, s.
    pub dt: f64,
    /// Squared displacement limit, m^2.
    pub limit_sq: f64,
    /// Integrate the orientations.
    pub rotate: bool,
}

/// What one piece of a kick-drift pass found ([`KickDrift::run_summary`]): besides the first
/// non-finite position and the displacement test, the maxima a caller needs to bound how far
/// any particle can have moved without reading the reference positions again (`dem`'s
/// `World::run` skips the displacement test while such a bound stays below half the skin).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KickDriftSummary {
    /// The first index (within the piece) whose new position is not finite.
    pub bad: Option<usize>,
    /// Some particle ended further than `sqrt(limit_sq)` from its reference (or at a NaN
    /// displacement); false without a reference.
    pub far: bool,
    /// With a reference: the largest squared displacement from it, m^2 (0 without one).
    pub d2_max: f64,
    /// With a reference: the largest absolute component of a new position, m (0 without
    /// one).
    pub x_max: f64,
    /// Without a reference: the largest squared velocity a particle drifted with, m^2/s^2
    /// (0 with one).
    pub v2_max: f64,
}

impl KickDrift {
    /// Updates the piece `a`; `reference`, when given, holds the positions of the same
    /// particles at the last neighbour build. Returns the first index (within the piece) whose
    /// new position is not finite, and whether some particle moved further than
    /// `sqrt(limit_sq)` from its reference (or is at a non-finite position).
    #[inline]
    pub fn run<D: Dim>(
        &self,
        a: KickDriftArrays<'_, D>,
        reference: Option<&[D::Vector]>,
    ) -> (Option<usize>, bool) {
        let s = self.run_with(a, reference, true);
        (s.bad, s.far)
    }

    /// [`KickDrift::run`], returning also the maxima of [`KickDriftSummary`] (the same
    /// updates, the same bits).
    #[inline]
    pub fn run_summary<D: Dim>(
        &self,
        a: KickDriftArrays<'_, D>,
        reference: Option<&[D::Vector]>,
    ) -> KickDriftSummary {
        self.run_with(a, reference, true)
    }

    /// [`KickDrift::run_summary`]; `simd = false` keeps to the scalar loop (for the tests).
    #[inline]
    fn run_with<D: Dim>(
        &self,
        a: KickDriftArrays<'_, D>,
        reference: Option<&[D::Vector]>,
        simd: bool,
    ) -> KickDriftSummary {
        let KickDriftArrays {
            position: x,
            velocity: v,
            force: f,
            inv_mass: im,
            orientation: q,
            omega: w,
            torque: t,
            inv_inertia: ii,
            reset,
        } = a;
        let (pre, h, dt) = (self.pre, self.h, self.dt);
        // One pass over the particles (each array read and written once: at 80 000
        // particles, far beyond L2, the separate loops re-read v, omega and x from memory;
        // cachegrind, BENCHMARKS.md: 10.9 -> 8.8 last-level read misses per particle-step), every
        // particle's operations in the order of the separate loops it replaces: the leftover
        // kick, then this step's kick, then the drift, for v and x, and likewise for omega.
        // The far test compares the same squared displacements (it no longer stops at the
        // first far particle; the answer is the same).
        let n = x.len();
        let (v, f, im) = (&mut v[..n], &mut f[..n], &im[..n]);
        let (w, t, ii) = (&mut w[..n], &mut t[..n], &ii[..n]);
        // the gravity start of the next force evaluation, with its operations
        let (mass, g) = reset.map_or((&[][..], D::Vector::ZERO), |(m, g)| (&m[..n], g));
        let reset = reset.is_some();
        let q = if self.rotate {
            &mut q[..n]
        } else {
            &mut q[..0]
        };
        let reference = reference.map(|r| &r[..n]);
        let mut ok = true;
        let mut far = false;
        let (mut d2_max, mut x_max, mut v2_max) = (0.0f64, 0.0f64, 0.0f64);
        // 3D without orientations: the first multiple of four particles in AVX2 lanes, the
        // same operations (`kick_simd`'s module docs); the rest below
        let mut start = 0;
        if simd && crate::kick_simd::applies::<D>(self.rotate) {
            if let Some(a) = crate::kick_simd::flat_arrays::<D>(
                x,
                v,
                f,
                w,
                t,
                im,
                ii,
                reset.then_some((mass, g)),
                reference,
            ) {
                let steps = crate::kick_simd::Steps {
                    pre,
                    h,
                    dt,
                    limit_sq: self.limit_sq,
                };
                let found = crate::kick_simd::run(steps, a);
                (start, ok, far) = (found.done, found.ok, found.far);
                (d2_max, x_max, v2_max) = (found.d2_max, found.x_max, found.v2_max);
            }
        }
        for k in start..n {
            if pre != 0.0 {
                v[k] += f[k] * (im[k] * pre);
                w[k] += t[k] * (ii[k] * pre);
            }
            v[k] += f[k] * (im[k] * h);
            x[k] += v[k] * dt;
            ok &= x[k].is_finite_vec();
            w[k] += t[k] * (ii[k] * h);
            if self.rotate {
                q[k] = D::integrate_rotation(q[k], w[k], dt);
            }
            if let Some(r) = reference {
                let d2 = (x[k] - r[k]).length_squared();
                far |= d2 > self.limit_sq || d2.is_nan();
                d2_max = d2_max.max(d2);
                for c in 0..D::Vector::COMPONENTS {
                    x_max = x_max.max(x[k].get(c).abs());
                }
            } else {
                v2_max = v2_max.max(v[k].length_squared());
            }
            if reset {
                f[k] = g * mass[k] + D::Vector::ZERO;
                t[k] = D::AngVector::ZERO;
            }
        }
        let bad = if ok {
            None
        } else {
            Some(x.iter().position(|x| !x.is_finite_vec()).unwrap_or(0))
        };
        KickDriftSummary {
            bad,
            far,
            d2_max,
            x_max,
            v2_max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{Material, MaterialId, D2, D3};
    use glam::{DVec2, DVec3};

    /// Harmonic oscillator x'' = -w^2 x integrated by kick-drift-kick: the error at a fixed
    /// time must fall as dt^2 (ratio 4 when dt halves, within 10 %).
    #[test]
    fn second_order_convergence() {
        let mat = Material::new("m", 1000.0).unwrap();
        let run = |dt: f64| {
            let mut p = ParticleSet::<D3>::new();
            p.add_ball(DVec3::X, DVec3::ZERO, 0.1, &mat, MaterialId(0))
                .unwrap();
            let k = p.mass[0] * 4.0; // w = 2 rad/s
            let steps = (1.0 / dt).round() as usize;
            p.force[0] = -p.position[0] * k;
            for _ in 0..steps {
                VelocityVerlet::kick(&mut p, 0.5 * dt);
                VelocityVerlet::drift(&mut p, dt);
                p.force[0] = -p.position[0] * k;
                VelocityVerlet::kick(&mut p, 0.5 * dt);
            }
            (p.position[0].x - 2.0f64.cos()).abs()
        };
        let e1 = run(1e-2);
        let e2 = run(5e-3);
        let ratio = e1 / e2;
        assert!(
            (ratio - 4.0).abs() < 0.4,
            "error ratio {ratio} (e1 {e1:e}, e2 {e2:e})"
        );
    }

    #[test]
    fn fused_kick_drift_gives_the_same_bits() {
        let mat = Material::new("m", 1000.0).unwrap();
        let mut a = ParticleSet::<D3>::new();
        for k in 0..5000 {
            let x = DVec3::new(k as f64 * 0.1, (k as f64).sin(), 0.0);
            a.add_ball(
                x,
                DVec3::new(0.3, -0.1, k as f64 * 1e-3),
                0.01,
                &mat,
                MaterialId(0),
            )
            .unwrap();
            a.force[k] = DVec3::new((k as f64).cos(), 0.5, -1.0);
            a.torque[k] = DVec3::new(1e-6, -2e-6, (k as f64) * 1e-9);
        }
        let mut b = a.clone();
        VelocityVerlet::kick(&mut a, 5e-4);
        assert!(VelocityVerlet::drift(&mut a, 1e-3).is_none());
        assert!(VelocityVerlet::kick_drift(&mut b, 5e-4, 1e-3).is_none());
        assert_eq!(a, b);
        b.velocity[4000].x = f64::NAN;
        assert_eq!(VelocityVerlet::kick_drift(&mut b, 5e-4, 1e-3), Some(4000));
    }

    /// The AVX2 body of `KickDrift::run` (3D, no orientations: `kick_simd`) against the scalar
    /// loop, bit for bit: every array, the first non-finite particle and the far flag, with and
    /// without the leftover kick, the gravity start and the reference positions, on values
    /// that include -0, NaN, infinities and a far particle, and a length that leaves a
    /// remainder for the scalar loop.
    #[test]
    fn simd_kick_drift_matches_the_scalar_loop() {
        let n = 4 * 50 + 3;
        // a fixed pseudo-random sequence (splitmix64) mapped to [-1, 1)
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut r = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut vecs = |scale: f64| -> Vec<DVec3> {
            (0..n)
                .map(|_| DVec3::new(r() * scale, r() * scale, r() * scale))
                .collect()
        };
        let x0 = vecs(1.0);
        let mut v0 = vecs(0.01);
        let mut f0 = vecs(10.0);
        let w0 = vecs(5.0);
        let t0 = vecs(1e-3);
        // every particle a little off its reference (below the 1e-4 m limit)
        let near: Vec<DVec3> = x0
            .iter()
            .enumerate()
            .map(|(k, x)| *x + DVec3::splat(1e-6 * (k % 7) as f64))
            .collect();
        v0[13] = DVec3::new(-0.0, 0.0, -0.0);
        f0[14] = DVec3::new(f64::NAN, 1.0, 0.0);
        v0[90] = DVec3::new(0.0, f64::INFINITY, 0.0);
        let im: Vec<f64> = (0..n).map(|k| 1.0 + (k % 5) as f64).collect();
        let ii: Vec<f64> = (0..n).map(|k| 10.0 + (k % 3) as f64).collect();
        let mass: Vec<f64> = im.iter().map(|m| 1.0 / m).collect();
        let g = DVec3::new(0.0, -0.0, -9.81);
        let bits = |a: &[DVec3]| -> Vec<[u64; 3]> {
            a.iter()
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
                .collect()
        };
        // one particle far in one component: each lane of a group of four, each component,
        // and the scalar remainder; or none
        let mut far_cases = vec![None];
        for k in [76, 77, 78, 79, n - 1] {
            far_cases.extend((0..3).map(|c| Some((k, c))));
        }
        for pre in [0.0, 5e-4] {
            for with_reset in [false, true] {
                for (with_reference, far_at) in [(false, None)]
                    .into_iter()
                    .chain(far_cases.iter().map(|&c| (true, c)))
                {
                    let mut reference = near.clone();
                    if let Some((k, c)) = far_at {
                        reference[k][c] += 2e-4;
                    }
                    for bad in [false, true] {
                        let run = |simd: bool| {
                            let (mut x, mut v, mut f) = (x0.clone(), v0.clone(), f0.clone());
                            if !bad {
                                v[90] = DVec3::ZERO;
                                f[14] = DVec3::ONE;
                            }
                            let (mut w, mut t) = (w0.clone(), t0.clone());
                            let mut q = vec![glam::DQuat::IDENTITY; n];
                            let kd = KickDrift {
                                pre,
                                h: 5e-4,
                                dt: 1e-3,
                                limit_sq: 1e-8,
                                rotate: false,
                            };
                            let out = kd.run_with::<D3>(
                                KickDriftArrays {
                                    position: &mut x,
                                    velocity: &mut v,
                                    force: &mut f,
                                    inv_mass: &im,
                                    orientation: &mut q,
                                    omega: &mut w,
                                    torque: &mut t,
                                    inv_inertia: &ii,
                                    reset: with_reset.then_some((&mass[..], g)),
                                },
                                with_reference.then_some(&reference[..]),
                                simd,
                            );
                            // the maxima, recomputed from the pass's output
                            let mut want = (0.0f64, 0.0f64, 0.0f64);
                            for k in 0..n {
                                if with_reference {
                                    want.0 = want.0.max((x[k] - reference[k]).length_squared());
                                    want.1 = want.1.max(x[k].abs().max_element());
                                } else {
                                    want.2 = want.2.max(v[k].length_squared());
                                }
                            }
                            let got = (out.d2_max, out.x_max, out.v2_max);
                            let flags = (out.bad, out.far);
                            (
                                flags,
                                got,
                                want,
                                bits(&x),
                                bits(&v),
                                bits(&f),
                                bits(&w),
                                bits(&t),
                            )
                        };
                        let (a, b) = (run(true), run(false));
                        let case = format!("pre {pre} reset {with_reset} far {far_at:?} bad {bad}");
                        // the maxima skip NaN lanes in their own ways: compared when all finite
                        assert_eq!(
                            (a.0, &a.3, &a.4, &a.5, &a.6, &a.7),
                            (b.0, &b.3, &b.4, &b.5, &b.6, &b.7),
                            "{case}"
                        );
                        if !bad {
                            assert_eq!(a.1, a.2, "{case}: the maxima (AVX2 body)");
                            assert_eq!(b.1, b.2, "{case}: the maxima (scalar loop)");
                            assert!(a.1 .0 > 0.0 || a.1 .2 > 0.0, "{case}: maxima found");
                        }
                        // a non-finite position counts as far
                        let far = far_at.is_some() || (bad && with_reference);
                        assert_eq!(a.0 .1, far, "{case}: the far flag");
                        assert_eq!(a.0 .0.is_some(), bad, "a non-finite position is found");
                    }
                }
            }
        }
    }

    #[test]
    fn kick_work_equals_kinetic_energy_change() {
        let mat = Material::new("m", 1000.0).unwrap();
        let mut p = ParticleSet::<D2>::with_depth(0.1).unwrap();
        p.add_ball(
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, -2.0),
            0.05,
            &mat,
            MaterialId(0),
        )
        .unwrap();
        p.omega[0] = 3.0;
        p.force[0] = DVec2::new(-4.0, 1.0);
        p.torque[0] = -0.02;
        let ke0 = p.kinetic_energy_translational() + p.kinetic_energy_rotational();
        let w = VelocityVerlet::kick_with_work(&mut p, 1e-3, &[DVec2::new(-4.0, 1.0)], &[-0.02]);
        let ke1 = p.kinetic_energy_translational() + p.kinetic_energy_rotational();
        assert!(
            ((ke1 - ke0) - w).abs() < 1e-15 * ke0.max(1.0),
            "{} vs {w}",
            ke1 - ke0
        );
    }

    #[test]
    fn deterministic_sum_is_thread_independent() {
        let f = |i: usize| ((i as f64) * 0.37).sin() * 1e3;
        let n = 100_000;
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| deterministic_sum(n, f));
        let b = two.install(|| deterministic_sum(n, f));
        assert_eq!(a.to_bits(), b.to_bits());
    }
}
