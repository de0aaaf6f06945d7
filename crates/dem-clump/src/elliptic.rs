//! Jacobi elliptic functions and elliptic integrals of the first kind, written for the
//! analytic torque-free solution ([`crate::euler`]).
//!
//! The parameter is `m = k^2`, `0 <= m <= 1` (Abramowitz & Stegun, chapters 16 and 17).
//!
//! * [`jacobi`] — `sn, cn, dn (u | m)` by the arithmetic-geometric mean and the descending
//!   Landen transformation (A&S 16.4): `a_0 = 1, b_0 = sqrt(1 - m), c_0 = sqrt(m)`,
//!   `a_n = (a + b)/2, b_n = sqrt(a b), c_n = (a - b)/2` until `c_N` vanishes, then
//!   `phi_N = 2^N a_N u`, `phi_{n-1} = (phi_n + asin(c_n sin(phi_n) / a_n)) / 2`,
//!   `sn = sin phi_0`, `cn = cos phi_0`, and `dn = sqrt(cn^2 + (1 - m) sn^2)` (free of the
//!   0/0 of A&S's `cos phi_0 / cos(phi_1 - phi_0)` at `u = K`).
//! * [`complete_k`] — `K(m) = pi / (2 AGM(1, sqrt(1 - m)))` (A&S 17.6).
//! * [`incomplete_f`] — `F(phi | m) = sin(phi) R_F(cos^2 phi, 1 - m sin^2 phi, 1)` with
//!   Carlson's duplication algorithm for `R_F` (Carlson 1995, Numer. Algorithms 10), extended
//!   to any `phi` by `F(phi + n pi) = F(phi) + 2 n K`.

use std::f64::consts::PI;

/// `(sn, cn, dn)(u | m)`, `0 <= m <= 1` (clamped). Relative accuracy about 1e-15 for
/// moderate `u`; the phase `2^N a_N u` loses `|u| eps` absolutely for large `|u|`.
pub fn jacobi(u: f64, m: f64) -> (f64, f64, f64) {
    let m = m.clamp(0.0, 1.0);
    if m == 0.0 {
        return (u.sin(), u.cos(), 1.0);
    }
    if m == 1.0 {
        let s = 1.0 / u.cosh();
        return (u.tanh(), s, s);
    }
    const NMAX: usize = 16;
    let mut a = [0.0f64; NMAX + 1];
    let mut c = [0.0f64; NMAX + 1];
    a[0] = 1.0;
    let mut b = (1.0 - m).sqrt();
    c[0] = m.sqrt();
    let mut n = 0;
    while n < NMAX && c[n].abs() > 1e-16 * a[n] {
        let an = 0.5 * (a[n] + b);
        c[n + 1] = 0.5 * (a[n] - b);
        b = (a[n] * b).sqrt();
        a[n + 1] = an;
        n += 1;
    }
    let mut phi = (1u64 << n) as f64 * a[n] * u;
    for k in (1..=n).rev() {
        phi = 0.5 * (phi + (c[k] * phi.sin() / a[k]).clamp(-1.0, 1.0).asin());
    }
    let (s, co) = phi.sin_cos();
    // dn^2 = cn^2 + (1 - m) sn^2: both terms >= 0, so no cancellation (the A&S ratio
    // cos(phi_0) / cos(phi_1 - phi_0) is 0/0 at u = K)
    let dn = (co * co + (1.0 - m) * s * s).sqrt();
    (s, co, dn)
}

/// The complete elliptic integral of the first kind `K(m)`, `0 <= m < 1` (infinite at 1).
pub fn complete_k(m: f64) -> f64 {
    if m >= 1.0 {
        return f64::INFINITY;
    }
    let (mut a, mut b) = (1.0f64, (1.0 - m.max(0.0)).sqrt());
    for _ in 0..64 {
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
    }
    PI / (2.0 * a)
}

/// Carlson's symmetric integral `R_F(x, y, z)` (x, y, z >= 0, at most one zero), by
/// duplication to a relative tolerance of 0.0025 and the fifth-order series (error below
/// `tol^6 / 4`, about 6e-17).
pub fn carlson_rf(x: f64, y: f64, z: f64) -> f64 {
    let (mut x, mut y, mut z) = (x, y, z);
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let l = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + l);
        y = 0.25 * (y + l);
        z = 0.25 * (z + l);
        let avg = (x + y + z) / 3.0;
        let (dx, dy, dz) = ((avg - x) / avg, (avg - y) / avg, (avg - z) / avg);
        if dx.abs().max(dy.abs()).max(dz.abs()) < 0.0025 {
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 + (e2 / 24.0 - 0.1 - 3.0 * e3 / 44.0) * e2 + e3 / 14.0) / avg.sqrt();
        }
    }
}

/// The incomplete elliptic integral of the first kind `F(phi | m)`, the inverse of the
/// amplitude: `sn(F(phi | m) | m) = sin(phi)`. Any real `phi`; `0 <= m <= 1` (at `m = 1`,
/// `|phi| < pi/2`).
pub fn incomplete_f(phi: f64, m: f64) -> f64 {
    let n = (phi / PI).round();
    let p = phi - n * PI;
    let s = p.sin();
    let c = p.cos();
    let f = s * carlson_rf(c * c, 1.0 - m * s * s, 1.0);
    if n == 0.0 {
        f
    } else {
        f + 2.0 * n * complete_k(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values: K(1/2) = 1.8540746773013719 and K(0.9) = 2.5780921133481733
    /// (A&S Table 17.1 / DLMF 19.2); at the quarter period, sn(K/2) = 1/sqrt(1 + k'),
    /// cn(K/2) = sqrt(k'/(1 + k')), dn(K/2) = sqrt(k') with k' = sqrt(1 - m) (A&S 16.5);
    /// sn(K) = 1, cn(K) = 0, dn(K) = k'. Tolerance 1e-14.
    #[test]
    fn known_values() {
        assert!((complete_k(0.5) - 1.854_074_677_301_371_9).abs() < 1e-14);
        assert!((complete_k(0.9) - 2.578_092_113_348_173_3).abs() < 1e-14);
        assert!((complete_k(0.0) - PI / 2.0).abs() < 1e-15);
        for m in [0.1, 0.5, 0.9, 0.999] {
            let k = complete_k(m);
            let kp = (1.0 - m).sqrt();
            let (s, c, d) = jacobi(0.5 * k, m);
            assert!((s - 1.0 / (1.0 + kp).sqrt()).abs() < 1e-14, "m {m}: sn {s}");
            assert!(
                (c - (kp / (1.0 + kp)).sqrt()).abs() < 1e-14,
                "m {m}: cn {c}"
            );
            assert!((d - kp.sqrt()).abs() < 1e-14, "m {m}: dn {d}");
            let (s, c, d) = jacobi(k, m);
            assert!((s - 1.0).abs() < 1e-14 && c.abs() < 1e-13 && (d - kp).abs() < 1e-13);
            // F inverts the amplitude, and F(pi/2) = K
            assert!((incomplete_f(0.5 * PI, m) - k).abs() < 1e-13 * k);
        }
    }

    /// Limits m = 0 (sin, cos, 1) and m = 1 (tanh, sech, sech) and the identities
    /// sn^2 + cn^2 = 1, dn^2 + m sn^2 = 1, d sn/du = cn dn (central difference, h = 1e-5,
    /// error O(h^2) ~ 1e-10), and F(am(u)) = u.
    #[test]
    fn identities_and_limits() {
        let (s, c, d) = jacobi(0.7, 1e-300);
        assert!((s - 0.7f64.sin()).abs() < 1e-15 && (c - 0.7f64.cos()).abs() < 1e-15);
        assert!((d - 1.0).abs() < 1e-15);
        let (s, c, _) = jacobi(0.7, 1.0 - 1e-15);
        assert!((s - 0.7f64.tanh()).abs() < 1e-12 && (c - 1.0 / 0.7f64.cosh()).abs() < 1e-12);
        for &m in &[0.05, 0.3, 0.77, 0.98] {
            for &u in &[-3.1, -0.4, 0.0, 0.9, 2.5, 7.3] {
                let (s, c, d) = jacobi(u, m);
                assert!((s * s + c * c - 1.0).abs() < 1e-14);
                assert!((d * d + m * s * s - 1.0).abs() < 1e-14);
                let h = 1e-5;
                let ds = (jacobi(u + h, m).0 - jacobi(u - h, m).0) / (2.0 * h);
                assert!((ds - c * d).abs() < 1e-9, "m {m} u {u}: {ds} vs {}", c * d);
                let phi = s.atan2(c);
                // the amplitude is unique up to multiples of 2 pi; F(phi) matches u modulo 4K
                let k4 = 4.0 * complete_k(m);
                let diff = (incomplete_f(phi, m) - u) / k4;
                assert!((diff - diff.round()).abs() * k4 < 1e-12, "m {m} u {u}");
            }
        }
    }
}
