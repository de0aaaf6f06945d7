//! Discharge-rate analysis of the silo programs: the slope of the mass in the silo between two masses (Coetzee &
//! Els 2009, section 4.2: "the final slope between 60 kg and 40 kg") and the least-squares fit of the 2D
//! Beverloo law to several openings.
//!
//! The 2D (slot) Beverloo law, per unit out-of-plane depth:
//!
//! ```text
//! W / depth = C rho_b sqrt(g) (w - k d)^(3/2)
//! ```
//!
//! with `W` the mass flow rate (kg/s), `rho_b` the bulk density (kg/m^3), `g` gravity (m/s^2), `w` the opening
//! width (m), `d` the grain size (m), and the dimensionless `C` (discharge coefficient) and `k` (empty-annulus
//! factor, in grain sizes). For a given `k` the best `C` is linear least squares; `k` is found by a bounded
//! one-dimensional search on the residual (a fine grid, then golden-section refinement).

use crate::error::{ExperimentError, Result};

/// Mass flow rate (kg/s, positive when the mass decreases) of the series `mass` (kg) over `time` (s), between
/// `hi` and `lo` (kg): minus the least-squares slope of the samples from the last one above `hi` before the
/// series first reaches `lo`, to that first sample at or below `lo` (both ends included).
///
/// The window is found from its lower end backwards so that a noisy series (the load method, whose first
/// samples can dip below `hi` in the opening transient) still gives the window of its sustained descent; the
/// least-squares slope rather than `(hi - lo) / (t_lo - t_hi)` keeps it from hanging on two samples. `None`
/// when the series never reaches `lo`, or is not above `hi` before it does.
pub fn window_flow_rate(time: &[f64], mass: &[f64], hi: f64, lo: f64) -> Option<f64> {
    let n = time.len().min(mass.len());
    let i1 = (0..n).find(|&i| mass[i] <= lo)?;
    let i0 = (0..i1).rev().find(|&i| mass[i] > hi)? + 1;
    if i1 <= i0 {
        return None;
    }
    Some(-least_squares_slope(&time[i0..=i1], &mass[i0..=i1])?)
}

/// Centred moving average of `y` over `2 half + 1` samples; near the ends the window is cut to the
/// samples there are on both sides (symmetric, so a linear series stays exactly linear: no lag).
pub fn centred_moving_average(y: &[f64], half: usize) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            y[i - h..=i + h].iter().sum::<f64>() / (2 * h + 1) as f64
        })
        .collect()
}

/// Least-squares slope of `y` against `x`; `None` with fewer than two points or all `x` equal.
pub fn least_squares_slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for i in 0..n {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
    }
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A fitted 2D Beverloo law (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BeverlooFit {
    /// Discharge coefficient C, dimensionless.
    pub c: f64,
    /// Empty-annulus factor k, in grain sizes.
    pub k: f64,
    /// Root-mean-square residual of the fit, kg/s per metre of depth.
    pub rms_residual: f64,
}

/// The 2D Beverloo flow rate per unit depth, kg/(s m): `c rho_b sqrt(g) (w - k d)^(3/2)`, zero when
/// `w <= k d`.
pub fn beverloo_2d(c: f64, k: f64, rho_b: f64, g: f64, w: f64, d: f64) -> f64 {
    c * rho_b * g.sqrt() * (w - k * d).max(0.0).powf(1.5)
}

/// Fits `C` and `k` of [`beverloo_2d`] to the flow rates per unit depth `rate` (kg/(s m)) measured at the
/// openings `w` (m), for bulk density `rho_b` (kg/m^3), gravity `g` (m/s^2) and grain size `d` (m), by least
/// squares on the rates. `k` is searched in `[0, 0.999 min(w) / d]` (every opening must stay open).
///
/// Errors: fewer than two openings, or a non-positive or non-finite input, name the field.
pub fn fit_beverloo_2d(w: &[f64], rate: &[f64], rho_b: f64, g: f64, d: f64) -> Result<BeverlooFit> {
    if w.len() != rate.len() || w.len() < 2 {
        return Err(ExperimentError::impossible(format!(
            "the Beverloo fit needs at least two openings with one rate each (openings {}, rates {})",
            w.len(),
            rate.len()
        )));
    }
    for (name, v) in [("bulk density", rho_b), ("gravity", g), ("grain size", d)]
        .into_iter()
        .chain(w.iter().map(|&x| ("opening", x)))
        .chain(rate.iter().map(|&x| ("flow rate", x)))
    {
        if !(v.is_finite() && v > 0.0) {
            return Err(ExperimentError::impossible(format!(
                "Beverloo fit: {name} = {v} must be finite and > 0"
            )));
        }
    }
    let scale = rho_b * g.sqrt();
    // best C for a given k, and the sum of squared residuals
    let solve = |k: f64| -> (f64, f64) {
        let f: Vec<f64> = w
            .iter()
            .map(|&x| (x - k * d).max(0.0).powf(1.5) * scale)
            .collect();
        let ff: f64 = f.iter().map(|x| x * x).sum();
        let fr: f64 = f.iter().zip(rate).map(|(a, b)| a * b).sum();
        let c = if ff > 0.0 { fr / ff } else { 0.0 };
        let ss = f.iter().zip(rate).map(|(a, b)| (c * a - b).powi(2)).sum();
        (c, ss)
    };
    let k_max = 0.999 * w.iter().cloned().fold(f64::INFINITY, f64::min) / d;
    let n = 2000;
    let mut best = (0usize, f64::INFINITY);
    for i in 0..=n {
        let ss = solve(k_max * i as f64 / n as f64).1;
        if ss < best.1 {
            best = (i, ss);
        }
    }
    // golden section on the bracketing grid cells
    let (mut a, mut b) = (
        k_max * best.0.saturating_sub(1) as f64 / n as f64,
        k_max * (best.0 + 1).min(n) as f64 / n as f64,
    );
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let x1 = b - phi * (b - a);
        let x2 = a + phi * (b - a);
        if solve(x1).1 <= solve(x2).1 {
            b = x2;
        } else {
            a = x1;
        }
    }
    let k = 0.5 * (a + b);
    let (c, ss) = solve(k);
    Ok(BeverlooFit {
        c,
        k,
        rms_residual: (ss / w.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A series falling linearly at 10 kg/s from 80 kg, sampled every 10 ms: the window slope between 60 and
    /// 40 kg is 10 kg/s to round-off (1e-9 relative); a flat series never reaches the window (None).
    #[test]
    fn window_slope_of_a_linear_discharge() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let m: Vec<f64> = t.iter().map(|t| (80.0 - 10.0 * t).max(0.0)).collect();
        let w = window_flow_rate(&t, &m, 60.0, 40.0).unwrap();
        assert!((w - 10.0).abs() < 1e-9, "{w}");
        assert_eq!(window_flow_rate(&t, &vec![80.0; 1000], 60.0, 40.0), None);
    }

    /// The window is that of the series itself: a series at 5 kg/s down to 60 kg then 20 kg/s gives 20 kg/s
    /// between 60 and 40 kg (the earlier slope is outside the window), to 1e-9 relative.
    #[test]
    fn window_slope_ignores_the_start() {
        let t: Vec<f64> = (0..600).map(|i| i as f64 * 0.01).collect();
        let m: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t <= 4.0 {
                    80.0 - 5.0 * t
                } else {
                    60.0 - 20.0 * (t - 4.0)
                }
            })
            .collect();
        let w = window_flow_rate(&t, &m, 60.0, 40.0).unwrap();
        assert!((w - 20.0).abs() < 1e-9, "{w}");
    }

    /// A load-method-like start: the first two samples dip below the window (50 kg, a transient) before the
    /// linear descent at 10 kg/s from 80 kg; the window is still that of the descent, 10 kg/s to 1e-9.
    #[test]
    fn window_slope_skips_an_early_dip() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let mut m: Vec<f64> = t.iter().map(|t| (80.0 - 10.0 * t).max(0.0)).collect();
        m[1] = 50.0;
        m[2] = 50.0;
        let w = window_flow_rate(&t, &m, 60.0, 40.0).unwrap();
        assert!((w - 10.0).abs() < 1e-9, "{w}");
    }

    /// The centred average keeps a linear series (to 1e-12) and takes a +-1 alternation on it down to
    /// 1/(2 half + 1) of its amplitude in the interior (half = 5: 1/11).
    #[test]
    fn centred_average_keeps_lines_and_damps_noise() {
        let y: Vec<f64> = (0..100).map(|i| 80.0 - 0.3 * i as f64).collect();
        let s = centred_moving_average(&y, 5);
        for (a, b) in y.iter().zip(&s) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        let noisy: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = centred_moving_average(&noisy, 5);
        for i in 5..95 {
            assert!(((s[i] - y[i]).abs() - 1.0 / 11.0).abs() < 1e-12, "{i}");
        }
    }

    /// Synthetic rates from the law with C = 0.58, k = 1.4, rho_b = 778 kg/m^3, d = 8 mm at five openings
    /// (30-100 mm): the fit recovers C and k to 1e-6 relative and leaves a residual below 1e-9 kg/(s m).
    #[test]
    fn beverloo_fit_recovers_known_coefficients() {
        let (c, k, rho, g, d) = (0.58, 1.4, 778.0, 9.81, 8e-3);
        let w = [0.03, 0.045, 0.06, 0.08, 0.1];
        let rate: Vec<f64> = w.iter().map(|&x| beverloo_2d(c, k, rho, g, x, d)).collect();
        let fit = fit_beverloo_2d(&w, &rate, rho, g, d).unwrap();
        assert!(((fit.c - c) / c).abs() < 1e-6, "{fit:?}");
        assert!(((fit.k - k) / k).abs() < 1e-6, "{fit:?}");
        assert!(fit.rms_residual < 1e-9, "{fit:?}");
    }

    /// One opening is not enough for two coefficients; a zero rate is refused with its name.
    #[test]
    fn beverloo_fit_refuses_bad_input() {
        assert!(fit_beverloo_2d(&[0.05], &[10.0], 778.0, 9.81, 8e-3).is_err());
        let e = fit_beverloo_2d(&[0.05, 0.08], &[10.0, 0.0], 778.0, 9.81, 8e-3).unwrap_err();
        assert!(e.to_string().contains("flow rate"), "{e}");
    }
}
