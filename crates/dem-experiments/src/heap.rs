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
//! angles of the flanks fitted.
//!
//! **A flank too short to fit.** A line needs at least 3 points. A small 3D heap (100 gravel
//! grains binned by one grain size: 5-8 bins a flank) or a crest off the axis can leave one flank
//! with fewer; that flank is then not fitted ([`FlankFit::left`] / [`FlankFit::right`] are
//! `None`) and the angle is the other flank's, as an engineer measuring a lopsided heap reads the
//! side that has a slope. Only a profile where neither flank has 3 points is an error. A heap
//! where both flanks fit gives the same bits as before this rule (session 8).
//!
//! **Pooled radial profile (the 3D angle of repose).** In 3D the two flanks are the two
//! half-spaces `x < 0` and `x > 0`, each binned by its radial distance. [`fit_radial`] pools them
//! (`|s|`): one profile from the axis outwards, twice the grains per bin, one line beyond its
//! crest, so every flank of the conical heap is in the fit. It assumes the heap is centred on the
//! axis (the funnel's). Since session 9 it is the 3D angle of repose
//! (`ReposeOutcome::angle_deg` in `angle_of_repose`), with the two-flank fit reported beside it
//! (`two_flank_angle_of_repose_deg`): the two-flank fit of a cone depends on the plane that splits
//! it (three quick heaps signed by `x`: 27.3, 27.2, 31.5 deg; by `y`: 19.9, 22.7, 31.8) and on a
//! heap with two crests it fits one flank across the hollow between them (12.4 deg two-flank,
//! 40.0 deg radial); the radial fit of the same three heaps gave 33.9, 31.6, 34.6 deg.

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

/// The flanks' fits and the mean angle.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FlankFit {
    /// The flank at s below the crest; `None` when it has fewer than 3 points in the band.
    pub left: Option<FlankLine>,
    /// The flank at s above the crest; `None` when it has fewer than 3 points in the band.
    pub right: Option<FlankLine>,
    /// Points in the band on the left and on the right of the crest, fitted or not.
    pub band_points: (usize, usize),
    /// Height of the crest, m.
    pub height: f64,
    /// s of the crest, m.
    pub crest_s: f64,
    /// The mean of the angles of the flanks fitted (one or two), degrees.
    pub angle_deg: f64,
}

impl FlankFit {
    /// Flanks fitted: 1 or 2.
    pub fn flanks_fitted(&self) -> usize {
        self.left.is_some() as usize + self.right.is_some() as usize
    }

    /// Surface points fitted, over the flanks fitted.
    pub fn points_fitted(&self) -> usize {
        self.left.map_or(0, |l| l.points) + self.right.map_or(0, |r| r.points)
    }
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

/// Fits the flanks of `profile` (from [`surface_profile`]) between `toe` and `crest` fractions of
/// the heap height (module docs). A flank with fewer than 3 points is not fitted; fails (a run
/// failure) only when neither flank can be fitted.
pub fn fit_flanks(profile: &[(f64, f64)], toe: f64, crest: f64) -> Result<FlankFit> {
    let (k, &(crest_s, height)) = profile
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .ok_or_else(|| ExperimentError::run_failed("heap: no surface points"))?;
    let band = |p: &&(f64, f64)| p.1 >= toe * height && p.1 <= crest * height;
    let left: Vec<(f64, f64)> = profile[..k].iter().filter(band).copied().collect();
    let right: Vec<(f64, f64)> = profile[k + 1..].iter().filter(band).copied().collect();
    let (l, r) = (line(&left), line(&right));
    let angle_deg = match (l, r) {
        (Some(l), Some(r)) => 0.5 * (l.angle_deg + r.angle_deg),
        (Some(one), None) | (None, Some(one)) => one.angle_deg,
        (None, None) => {
            return Err(ExperimentError::run_failed(format!(
                "heap: neither flank can be fitted: the left has {} and the right {} surface points between {toe} and {crest} of the height {height:.4} m, and a flank needs at least 3 (a larger heap or a smaller bin)",
                left.len(),
                right.len()
            )))
        }
    };
    Ok(FlankFit {
        left: l,
        right: r,
        band_points: (left.len(), right.len()),
        height,
        crest_s,
        angle_deg,
    })
}

/// The flank of the pooled radial profile (module docs) of the surface points `(s, top)` binned
/// by `bin` (m): the line through the profile's points beyond its crest whose heights lie between
/// `toe` and `crest` of the crest's height. Fails when fewer than 3 points are in that band.
pub fn fit_radial(points: &[(f64, f64)], bin: f64, toe: f64, crest: f64) -> Result<FlankLine> {
    let pooled: Vec<(f64, f64)> = points.iter().map(|&(s, h)| (s.abs(), h)).collect();
    let fit = fit_flanks(&surface_profile(&pooled, bin), toe, crest)?;
    fit.right.ok_or_else(|| {
        ExperimentError::run_failed(format!(
            "heap: the pooled radial profile has {} surface points beyond its crest between {toe} and {crest} of the height {:.4} m; at least 3 are needed",
            fit.band_points.1, fit.height
        ))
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
        let (l, r) = (fit.left.unwrap(), fit.right.unwrap());
        for a in [l.angle_deg, r.angle_deg, fit.angle_deg] {
            assert!((a - 30.0).abs() < 0.5, "{fit:?}");
        }
        assert!(l.slope > 0.0 && r.slope < 0.0);
        assert!(fit.crest_s.abs() < 0.1);
        assert_eq!(fit.flanks_fitted(), 2);
        // both flanks fitted: the mean of the two, as before flanks could be left out
        assert_eq!(fit.angle_deg, 0.5 * (l.angle_deg + r.angle_deg));
    }

    /// A heap whose crest lies near its right edge (the right flank has 2 points in the band, as
    /// the 100-grain gravel heap of the session 7 calibration had): the left flank, an exact line
    /// at 40 deg, is fitted alone and the angle is its angle (to rounding, 1e-9 deg); the right
    /// flank is `None` and its 2 band points are reported.
    #[test]
    fn one_short_flank_gives_the_other_flanks_angle() {
        let t = 40f64.to_radians().tan();
        let bin = 0.02;
        // left flank: 8 bins rising at 40 deg to the crest at s = 0.17 (height 0.2 m)
        let mut prof: Vec<(f64, f64)> = (0..9)
            .map(|k| {
                let s = 0.01 + k as f64 * bin;
                (s, 0.2 - (0.17 - s) * t)
            })
            .collect();
        // right: two points in the band, then the toe on the base
        prof.extend([(0.19, 0.12), (0.21, 0.05), (0.23, 0.01), (0.25, 0.01)]);
        let fit = fit_flanks(&prof, 0.15, 0.85).unwrap();
        assert!(fit.right.is_none(), "{fit:?}");
        assert_eq!(fit.band_points.1, 2);
        assert_eq!(fit.flanks_fitted(), 1);
        let l = fit.left.unwrap();
        assert!(l.slope > 0.0);
        assert!((fit.angle_deg - 40.0).abs() < 1e-9, "{fit:?}");
        assert_eq!(fit.angle_deg, l.angle_deg);
        assert_eq!(fit.points_fitted(), l.points);
        // mirrored: the right flank alone
        let mirrored: Vec<(f64, f64)> = prof.iter().rev().map(|&(s, h)| (-s, h)).collect();
        let fit = fit_flanks(&mirrored, 0.15, 0.85).unwrap();
        assert!(fit.left.is_none() && fit.right.is_some(), "{fit:?}");
        assert!((fit.angle_deg - 40.0).abs() < 1e-9, "{fit:?}");
    }

    /// The pooled radial profile of a cone at 35 deg sampled on both sides of its axis: one line
    /// beyond the crest at the cone's angle (within 0.5 deg: the columns' discretisation, as in
    /// `synthetic_heap_gives_its_angle`), with the points of both sides in its bins.
    #[test]
    fn pooled_radial_profile_gives_the_cones_angle() {
        let r: f64 = 0.005;
        let t = 35f64.to_radians().tan();
        let mut pts = Vec::new();
        let mut s: f64 = -0.3;
        while s <= 0.3 {
            let surf = (0.15 - s.abs() * t).min(0.14).max(2.0 * r);
            let n = (surf / (2.0 * r)).floor() as usize;
            for k in 1..=n.max(1) {
                pts.push((s, k as f64 * 2.0 * r));
            }
            s += 2.0 * r;
        }
        let l = fit_radial(&pts, 2.0 * r, 0.15, 0.85).unwrap();
        assert!(l.slope < 0.0);
        assert!((l.angle_deg - 35.0).abs() < 0.5, "{l:?}");
        assert!(l.s_range.0 >= 0.0);
    }

    /// A crest with 2 band points on each side: neither flank fits, an error that names both
    /// counts.
    #[test]
    fn no_flank_is_an_error() {
        let prof = [
            (0.0, 0.01),
            (0.1, 0.05),
            (0.2, 0.12),
            (0.3, 0.2),
            (0.4, 0.12),
            (0.5, 0.05),
            (0.6, 0.01),
        ];
        let e = fit_flanks(&prof, 0.15, 0.85).unwrap_err();
        assert!(e.to_string().contains("left has 2 and the right 2"), "{e}");
    }

    /// Too few points on a flank is an error, not a number.
    #[test]
    fn a_flat_bed_has_no_flanks() {
        let prof = surface_profile(&[(0.0, 0.01), (0.01, 0.01), (0.02, 0.01)], 0.01);
        assert!(fit_flanks(&prof, 0.15, 0.85).is_err());
    }
}
