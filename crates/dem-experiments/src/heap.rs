//! The angle of repose of a heap: its free surface and a least-squares line on each flank.
//!
//! **Surface points.** The heap's grains are given as `(s, top)`: `s` the signed horizontal
//! distance from the heap's axis (2D: `x - x_axis`; 3D: the radial distance, signed by the side
//! of the axis the grain is on), `top` the height of the grain's highest point above the base.
//! The axis is split into bins of width `bin` (one grain size); the surface point of a bin is
//! its highest `top` at the bin's centre. Bins without a grain have no point.
//!
//! **Flanks.** The crest is the highest surface point, of height `h`. A flank is the surface
//! points on one side of the crest whose heights lie between `toe * h` and `crest * h`
//! (defaults 0.15 and 0.85: the toe, where grains roll out onto the base, and the rounded crest,
//! where the last grains land, are not part of the slope). On each flank a least-squares line
//! `height = a + b s` is fitted; its angle is `atan |b|`. The angle of repose is the mean of the
//! two flanks' angles.

use crate::error::{ExperimentError, Result};

/// Bin surface points: see the module docs. Returns `(s, height)` of each occupied bin of width
/// `bin` (m), in increasing `s`.
pub fn surface_profile(points: &[(f64, f64)], bin: f64) -> Vec<(f64, f64)> {
    let mut bins: Vec<(i64, f64)> = points
        .iter()
        .filter(|(s, h)| s.is_finite() && h.is_finite())
        .map(|&(s, h)| ((s / bin).floor() as i64, h))
        .collect();
    bins.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    bins.dedup_by_key(|b| b.0);
    bins.into_iter()
        .map(|(k, h)| ((k as f64 + 0.5) * bin, h))
        .collect()
}

/// A line `height = intercept + slope * s` fitted to one flank.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FlankLine {
    /// Height at s = 0, m.
    pub intercept: f64,
    /// dheight/ds (positive on the left flank, negative on the right).
    pub slope: f64,
    /// atan |slope|, degrees.
    pub angle_deg: f64,
    /// The s range of the points fitted, m.
    pub s_range: (f64, f64),
    /// Points fitted.
    pub points: usize,
}

/// Both flanks' fits and the mean angle.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FlankFit {
    /// The flank at s below the crest.
    pub left: FlankLine,
    /// The flank at s above the crest.
    pub right: FlankLine,
    /// Height of the crest, m.
    pub height: f64,
    /// s of the crest, m.
    pub crest_s: f64,
    /// The mean of the two flanks' angles, degrees.
    pub angle_deg: f64,
}

fn line(points: &[(f64, f64)]) -> Option<FlankLine> {
    let n = points.len() as f64;
    if points.len() < 3 {
        return None;
    }
    let (ms, mh) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (s, h)| (a + s / n, b + h / n));
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), (s, h)| {
        (a + (s - ms) * (s - ms), b + (s - ms) * (h - mh))
    });
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let smin = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let smax = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    Some(FlankLine {
        intercept: mh - slope * ms,
        slope,
        angle_deg: slope.abs().atan().to_degrees(),
        s_range: (smin, smax),
        points: points.len(),
    })
}

/// Fits both flanks of `profile` (from [`surface_profile`]) between `toe` and `crest` fractions of
/// the heap height (module docs). Fails (a run failure) when a flank has fewer than 3 points.
pub fn fit_flanks(profile: &[(f64, f64)], toe: f64, crest: f64) -> Result<FlankFit> {
    let (k, &(crest_s, height)) = profile
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .ok_or_else(|| ExperimentError::run_failed("heap: no surface points"))?;
    let band = |p: &&(f64, f64)| p.1 >= toe * height && p.1 <= crest * height;
    let left: Vec<(f64, f64)> = profile[..k].iter().filter(band).copied().collect();
    let right: Vec<(f64, f64)> = profile[k + 1..].iter().filter(band).copied().collect();
    let fail = |side: &str, n: usize| {
        ExperimentError::run_failed(format!(
            "heap: the {side} flank has {n} surface points between {toe} and {crest} of the height {height:.4} m; at least 3 are needed (a larger heap or a smaller bin)"
        ))
    };
    let l = line(&left).ok_or_else(|| fail("left", left.len()))?;
    let r = line(&right).ok_or_else(|| fail("right", right.len()))?;
    Ok(FlankFit {
        left: l,
        right: r,
        height,
        crest_s,
        angle_deg: 0.5 * (l.angle_deg + r.angle_deg),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic 2D heap of discs (radius 4 mm) stacked in columns 8 mm apart under the surface
    /// height = 0.2 - |s| tan(30 deg) plus a rounded crest, with a toe of grains lying flat out to
    /// 0.6 m: binned by one diameter, each flank's fitted angle is 30 deg within 0.5 deg (the
    /// discretisation of the columns: the top disc's top lies within one diameter below the
    /// ideal line, uniformly along the flank, so the slope is exact up to that jitter).
    #[test]
    fn synthetic_heap_gives_its_angle() {
        let r: f64 = 0.004;
        let t = 30f64.to_radians().tan();
        let mut pts = Vec::new();
        let mut s: f64 = -0.6;
        while s <= 0.6 {
            let surf = (0.2 - s.abs() * t).min(0.19).max(2.0 * r);
            // discs in a column: tops at 2r, 4r, ... below the surface
            let n = (surf / (2.0 * r)).floor() as usize;
            for k in 1..=n.max(1) {
                pts.push((s, k as f64 * 2.0 * r));
            }
            s += 2.0 * r;
        }
        let prof = surface_profile(&pts, 2.0 * r);
        let fit = fit_flanks(&prof, 0.15, 0.85).unwrap();
        for a in [fit.left.angle_deg, fit.right.angle_deg, fit.angle_deg] {
            assert!((a - 30.0).abs() < 0.5, "{fit:?}");
        }
        assert!(fit.left.slope > 0.0 && fit.right.slope < 0.0);
        assert!(fit.crest_s.abs() < 0.1);
    }

    /// Too few points on a flank is an error, not a number.
    #[test]
    fn a_flat_bed_has_no_flanks() {
        let prof = surface_profile(&[(0.0, 0.01), (0.01, 0.01), (0.02, 0.01)], 0.01);
        assert!(fit_flanks(&prof, 0.15, 0.85).is_err());
    }
}
