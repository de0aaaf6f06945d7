//! What the drag programs (`bucket_2d`, `dragline_3d`) share: the check of `--drag-damping`, the
//! fidelity defaults of their millimetre flags, the highest grain under a bucket's footprint
//! (where a bucket is set down on a bed), a series' value at a drag distance and the mean of a
//! series' tail.

use crate::error::{ExperimentError, Result};
use crate::fidelity::Fidelity;
use dem::prelude::*;

/// `--drag-damping`: the PFC local damping of the drag, `0 <= alpha < 1`; otherwise a bad flag
/// (exit status 2) naming it and its value.
pub fn check_drag_damping(alpha: f64) -> Result<f64> {
    if (0.0..1.0).contains(&alpha) {
        Ok(alpha)
    } else {
        Err(ExperimentError::bad_flag(
            "--drag-damping",
            alpha,
            "must be in [0, 1)",
        ))
    }
}

/// A length flag given in mm, in m; without the flag, the default at fidelity `f` (m): `quick`,
/// `standard` or `paper`.
pub fn mm_or(f: Fidelity, flag_mm: Option<f64>, quick: f64, standard: f64, paper: f64) -> f64 {
    flag_mm.map_or(f.choose(quick, standard, paper), |x| x * 1e-3)
}

/// The highest grain top (m, along the last axis, "up"): the largest `x_up + r` of the particles
/// whose centres lie, in every horizontal axis, in `[lo, hi]` (the up components of `lo` and `hi`
/// are ignored); 0 when there is none.
pub fn highest_top<D: Dim>(p: &ParticleSet<D>, lo: D::Vector, hi: D::Vector) -> f64 {
    let up = D::N - 1;
    (0..p.len())
        .filter(|&i| (0..up).all(|k| (lo.get(k)..=hi.get(k)).contains(&p.position[i].get(k))))
        .map(|i| p.position[i].get(up) + p.radius[i])
        .fold(0.0, f64::max)
}

/// The value of the series `y` over the increasing abscissae `x` at `at`, linearly interpolated
/// between the neighbouring samples; `None` when `at` lies outside the samples (a drag that did not
/// reach it).
pub fn value_at(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let n = x.len().min(y.len());
    if n == 0 || !(x[0]..=x[n - 1]).contains(&at) {
        return None;
    }
    let k = x[..n].partition_point(|&v| v < at);
    if k == 0 {
        return Some(y[0]);
    }
    let (x0, x1) = (x[k - 1], x[k]);
    let s = if x1 > x0 { (at - x0) / (x1 - x0) } else { 1.0 };
    Some(y[k - 1] + s * (y[k] - y[k - 1]))
}

/// The mean of the last `max(1, len / 20)` values (the last 5 %), 0 for an empty series.
pub fn tail_mean(v: &[f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    let tail = (n / 20).max(1);
    v[n - tail..].iter().sum::<f64>() / tail as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_tail() {
        let x = [0.0, 0.1, 0.3];
        let y = [0.0, 1.0, 5.0];
        assert!((value_at(&x, &y, 0.2).unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(value_at(&x, &y, 0.1), Some(1.0));
        assert_eq!(value_at(&x, &y, 0.0), Some(0.0));
        assert_eq!(value_at(&x, &y, 0.31), None);
        assert_eq!(tail_mean(&[1.0, 2.0, 4.0]), 4.0);
        assert_eq!(tail_mean(&[]), 0.0);
    }

    #[test]
    fn highest_top_looks_only_under_the_footprint() {
        let mut p = ParticleSet::<D3>::new();
        let m = MaterialId(0);
        for (i, x) in [DVec3::new(0.0, 0.0, 0.1), DVec3::new(0.5, 0.0, 0.9)]
            .into_iter()
            .enumerate()
        {
            p.add_ball_with_id(ParticleId(i as u64), x, DVec3::ZERO, 0.01, 1000.0, m)
                .unwrap();
        }
        let lo = DVec3::new(-0.1, -0.1, 0.0);
        let hi = DVec3::new(0.1, 0.1, 0.0);
        assert!((highest_top(&p, lo, hi) - 0.11).abs() < 1e-15);
    }
}
