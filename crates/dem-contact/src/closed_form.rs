//! Closed-form results of single-contact mechanics: contact durations, peak overlaps and
//! forces, restitution, and the Rayleigh time step.
//!
//! These are plain functions of positive finite inputs; outside the stated domain they return
//! NaN or infinity rather than an error, so callers that need a diagnostic validate first.

use std::f64::consts::PI;

/// `2 (15/16)^(2/5) (2/5) B(2/5, 1/2)`: the Hertz contact duration constant, from
/// `t_c = 2 (d_max / v) int_0^1 du / sqrt(1 - u^(5/2))` and
/// `int_0^1 du / sqrt(1 - u^(5/2)) = (2/5) sqrt(pi) Gamma(2/5) / Gamma(9/10) = 1.47163759`.
/// Johnson (1985) and Thornton quote it rounded as 2.868 (verified by quadrature in the tests).
pub const HERTZ_DURATION_CONSTANT: f64 = 2.868_265_699_195_332;

/// Critical damping ratio of a linear spring-dashpot whose normal coefficient of restitution
/// (with tension allowed) is `e`, in (0, 1]: `beta = -ln e / sqrt(pi^2 + ln^2 e)`
/// (dimensionless, 0 for `e = 1`). Inverse of [`linear_restitution`].
#[inline]
pub fn damping_ratio_from_restitution(e: f64) -> f64 {
    let l = e.ln();
    -l / (PI * PI + l * l).sqrt()
}

/// Coefficient of restitution of a linear spring-dashpot with critical damping ratio `beta` in
/// [0, 1), tension allowed: `e = exp(-beta pi / sqrt(1 - beta^2))`.
#[inline]
pub fn linear_restitution(damping_ratio: f64) -> f64 {
    let b = damping_ratio;
    (-b * PI / (1.0 - b * b).sqrt()).exp()
}

/// Contact duration (s) of a linear spring-dashpot, tension allowed: half a damped period,
/// `t_c = pi / (omega_0 sqrt(1 - beta^2))`, `omega_0 = sqrt(k / m*)`; `m_eff` in kg, `k` in
/// N/m, `damping_ratio` in [0, 1).
#[inline]
pub fn linear_contact_duration(m_eff: f64, k: f64, damping_ratio: f64) -> f64 {
    let w0 = (k / m_eff).sqrt();
    PI / (w0 * (1.0 - damping_ratio * damping_ratio).sqrt())
}

/// Largest overlap (m) of a linear spring-dashpot contact that starts at zero overlap with
/// approach speed `v` (m/s), tension allowed.
///
/// Derivation: `x'' + 2 beta w0 x' + w0^2 x = 0`, `x(0) = 0`, `x'(0) = v` gives
/// `x = (v / w_d) exp(-beta w0 t) sin(w_d t)` with `w_d = w0 sqrt(1 - beta^2)`; `x' = 0` at
/// `w_d t* = arccos(beta)`, so `x_max = (v / w0) exp(-beta arccos(beta) / sqrt(1 - beta^2))`.
#[inline]
pub fn linear_max_overlap(m_eff: f64, k: f64, damping_ratio: f64, v: f64) -> f64 {
    let b = damping_ratio;
    let w0 = (k / m_eff).sqrt();
    v / w0 * (-b * b.acos() / (1.0 - b * b).sqrt()).exp()
}

/// Largest overlap (m) of an undamped Hertz impact at speed `v` (m/s):
/// `d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)` (energy balance `m* v^2 / 2 = 8/15 E*
/// sqrt(R*) d^(5/2)`; Johnson 1985, Sec. 11.4). `m_eff` kg, `r_eff` m, `e_star` Pa.
#[inline]
pub fn hertz_max_overlap(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4)
}

/// Largest normal force (N) of an undamped Hertz impact: `4/3 E* sqrt(R*) d_max^(3/2)` with
/// `d_max` from [`hertz_max_overlap`].
#[inline]
pub fn hertz_max_force(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    let d = hertz_max_overlap(m_eff, r_eff, e_star, v);
    4.0 / 3.0 * e_star * r_eff.sqrt() * d * d.sqrt()
}

/// Duration (s) of an undamped Hertz impact at speed `v` (m/s):
/// `t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)` (Johnson 1985; Thornton), the constant being
/// [`HERTZ_DURATION_CONSTANT`].
#[inline]
pub fn hertz_contact_duration(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    HERTZ_DURATION_CONSTANT * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2)
}

/// Rayleigh time step (s) of a sphere of radius `radius` (m), density `density` (kg/m^3),
/// Young's modulus `youngs` (Pa) and Poisson's ratio `poisson`:
/// `pi R sqrt(rho / G) / (0.1631 nu + 0.8766)`, `G = E / (2 (1 + nu))` (Li et al. 2005; the
/// usual Hertz-Mindlin DEM time step is a fraction, 0.1-0.3, of it).
#[inline]
pub fn rayleigh_time_step(radius: f64, density: f64, youngs: f64, poisson: f64) -> f64 {
    let g = youngs / (2.0 * (1.0 + poisson));
    PI * radius * (density / g).sqrt() / (0.1631 * poisson + 0.8766)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hertz duration constant from the analytic integral, by midpoint
    /// quadrature after the substitution u = 1 - s^2, which removes the 1/sqrt singularity at
    /// u = 1: int_0^1 du / sqrt(1 - u^(5/2)) = int_0^1 2 s / sqrt(1 - (1 - s^2)^(5/2)) ds.
    /// Tolerance 1e-7 relative.
    #[test]
    fn hertz_duration_constant_matches_integral() {
        let n = 200_000;
        let h = 1.0 / n as f64;
        let mut sum = 0.0;
        for k in 0..n {
            let s = (k as f64 + 0.5) * h;
            sum += 2.0 * s / (1.0 - (1.0 - s * s).powf(2.5)).sqrt() * h;
        }
        let c = 2.0 * (15.0f64 / 16.0).powf(0.4) * sum;
        assert!((c / HERTZ_DURATION_CONSTANT - 1.0).abs() < 1e-7, "{c}");
        assert!((HERTZ_DURATION_CONSTANT - 2.868).abs() < 5e-4);
    }

    /// Restitution <-> damping ratio round trip (tolerance 1e-14) and limits.
    #[test]
    fn restitution_round_trip() {
        for e in [1e-3, 0.1, 0.5, 0.9, 1.0] {
            let b = damping_ratio_from_restitution(e);
            assert!((linear_restitution(b) - e).abs() < 1e-14, "{e}");
        }
        assert_eq!(damping_ratio_from_restitution(1.0), 0.0);
        // undamped: max overlap v / w0, duration pi / w0
        assert!((linear_max_overlap(2.0, 8.0, 0.0, 3.0) - 1.5).abs() < 1e-15);
        assert!((linear_contact_duration(2.0, 8.0, 0.0) - PI / 2.0).abs() < 1e-15);
    }

    /// Rayleigh step (Li et al. 2005) for glass-like beads (R = 1 mm, 2500 kg/m^3, 70 GPa,
    /// nu = 0.25): 1.02328e-6 s, tolerance 1e-5 relative.
    #[test]
    fn rayleigh_formula() {
        let got = rayleigh_time_step(1e-3, 2500.0, 70e9, 0.25);
        assert!((got / 1.023_278_8e-6 - 1.0).abs() < 1e-5, "{got}");
    }
}
