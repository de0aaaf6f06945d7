//! Raw geometric moments of balls, caps and their unions: `V = integral dV`,
//! `S1 = integral p dV`, `S2 = integral p p^T dV`, additive under union of disjoint parts and
//! under subtraction of a part.
//!
//! In 2D every quantity is per unit out-of-plane depth (area, m^2; `S1` in m^3; `S2` in m^4)
//! and lives in the z = 0 plane of the 3D embedding.

use crate::SymMat3;
use glam::DVec3;
use std::f64::consts::PI;

/// The moments of a region (see the module docs), about the template origin.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Moments {
    /// Volume, m^3 (2D: area, m^2).
    pub volume: f64,
    /// First moment `integral p dV`, m^4 (2D: m^3).
    pub first: DVec3,
    /// Second moment `integral p p^T dV`, m^5 (2D: m^4).
    pub second: SymMat3,
}

impl Moments {
    /// The centroid, m.
    pub fn centroid(&self) -> DVec3 {
        self.first / self.volume
    }

    /// The second moment about the centroid, `integral (p - c)(p - c)^T dV`.
    pub fn central_second(&self) -> SymMat3 {
        let c = self.centroid();
        self.second - SymMat3::outer(c, c) * self.volume
    }

    /// The moments of a region with volume `v`, `integral q dV = m1 u` and
    /// `integral q q^T dV = m2 u u^T + mt P` relative to the point `c` (P the projector onto the
    /// plane normal to `u`, within the x-y plane in 2D), moved to the origin.
    fn from_local(c: DVec3, u: DVec3, v: f64, m1: f64, m2: f64, mt: f64, planar: bool) -> Self {
        let proj = if planar {
            SymMat3::diagonal(1.0, 1.0, 0.0) - SymMat3::outer(u, u)
        } else {
            SymMat3::diagonal(1.0, 1.0, 1.0) - SymMat3::outer(u, u)
        };
        let local = SymMat3::outer(u, u) * m2 + proj * mt;
        let f = u * m1;
        Self {
            volume: v,
            first: c * v + f,
            second: SymMat3::outer(c, c) * v + SymMat3::outer(c, f) * 2.0 + local,
        }
    }

    /// A solid ball of radius `r` centred at `c`: a sphere (`planar = false`, `V = 4/3 pi r^3`,
    /// `integral q q^T = V r^2/5 I`) or a disc (`planar = true`, `A = pi r^2`,
    /// `integral q q^T = A r^2/4` in-plane).
    pub fn ball(c: DVec3, r: f64, planar: bool) -> Self {
        let (v, k) = if planar {
            (PI * r * r, 0.25)
        } else {
            (4.0 / 3.0 * PI * r * r * r, 0.2)
        };
        Self::from_local(c, DVec3::X, v, 0.0, k * v * r * r, k * v * r * r, planar)
    }

    /// The cap of the ball (centre `c`, radius `r`) beyond the plane at distance `z0` from the
    /// centre along the unit axis `u`: the points `q` of the ball with `(q - c).u >= z0`,
    /// `-r <= z0 <= r` (clamped). Exact closed forms: integrals over slices normal to `u`.
    pub fn cap(c: DVec3, r: f64, u: DVec3, z0: f64, planar: bool) -> Self {
        let z0 = z0.clamp(-r, r);
        let (v, m1, m2, mt) = if planar {
            segment_integrals(r, z0)
        } else {
            cap_integrals(r, z0)
        };
        Self::from_local(c, u, v, m1, m2, mt, planar)
    }
}

impl std::ops::Add for Moments {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            volume: self.volume + o.volume,
            first: self.first + o.first,
            second: self.second + o.second,
        }
    }
}

impl std::ops::Sub for Moments {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            volume: self.volume - o.volume,
            first: self.first - o.first,
            second: self.second - o.second,
        }
    }
}

/// Spherical cap `z in [z0, r]` of a sphere of radius `r` (slices are discs of radius
/// `a^2 = r^2 - z^2`): `(integral dV, integral z dV, integral z^2 dV, integral x^2 dV)`, from
/// `dV = pi a^2 dz` and the disc's `integral x^2 dA = pi a^4 / 4`.
fn cap_integrals(r: f64, z0: f64) -> (f64, f64, f64, f64) {
    let r2 = r * r;
    let f0 = |z: f64| PI * (r2 * z - z * z * z / 3.0);
    let f1 = |z: f64| PI * (r2 * z * z / 2.0 - z.powi(4) / 4.0);
    let f2 = |z: f64| PI * (r2 * z.powi(3) / 3.0 - z.powi(5) / 5.0);
    let ft = |z: f64| PI / 4.0 * (r2 * r2 * z - 2.0 * r2 * z.powi(3) / 3.0 + z.powi(5) / 5.0);
    (
        f0(r) - f0(z0),
        f1(r) - f1(z0),
        f2(r) - f2(z0),
        ft(r) - ft(z0),
    )
}

/// Circular segment `y in [z0, r]` of a disc of radius `r` (slices are chords of half-length
/// `a = sqrt(r^2 - y^2)`): `(area, integral y dA, integral y^2 dA, integral x^2 dA)` from
/// `dA = 2 a dy` and the chord's `integral x^2 dx = 2 a^3 / 3`.
fn segment_integrals(r: f64, z0: f64) -> (f64, f64, f64, f64) {
    let r2 = r * r;
    let a = |y: f64| (r2 - y * y).max(0.0).sqrt();
    let asin = |y: f64| (y / r).clamp(-1.0, 1.0).asin();
    // antiderivatives of 2a, 2a y, 2a y^2, 2a^3/3
    let f0 = |y: f64| y * a(y) + r2 * asin(y);
    let f1 = |y: f64| -2.0 / 3.0 * a(y).powi(3);
    let f2 = |y: f64| 2.0 * (y * (2.0 * y * y - r2) * a(y) / 8.0 + r2 * r2 / 8.0 * asin(y));
    let ft = |y: f64| {
        2.0 / 3.0 * (y * (5.0 * r2 - 2.0 * y * y) * a(y) / 8.0 + 3.0 * r2 * r2 / 8.0 * asin(y))
    };
    (
        f0(r) - f0(z0),
        f1(r) - f1(z0),
        f2(r) - f2(z0),
        ft(r) - ft(z0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A "cap" from `-r` is the whole ball: the closed forms must give the ball's moments
    /// (sphere 4/3 pi r^3 and r^2/5; disc pi r^2 and r^2/4) to round-off.
    #[test]
    fn full_cap_is_the_ball() {
        for planar in [false, true] {
            let c = DVec3::new(0.3, -0.2, if planar { 0.0 } else { 0.5 });
            let u = DVec3::new(1.0, 2.0, if planar { 0.0 } else { -0.5 }).normalize();
            let cap = Moments::cap(c, 0.7, u, -0.7, planar);
            let ball = Moments::ball(c, 0.7, planar);
            assert!((cap.volume - ball.volume).abs() < 1e-14, "{planar}");
            assert!((cap.first - ball.first).length() < 1e-14);
            assert!((cap.second - ball.second).max_abs() < 1e-14);
        }
    }

    /// Cap volume `pi h^2 (3r - h)/3` and centroid `3 (2r - h)^2 / (4 (3r - h))` from the
    /// centre (CRC Standard Mathematical Tables, spherical segment); circular segment area
    /// `r^2 (t - sin t)/2` with centroid `4 r sin^3(t/2) / (3 (t - sin t))` (t the central
    /// angle). Tolerance 1e-13 relative.
    #[test]
    fn cap_and_segment_match_handbook_formulas() {
        let (r, h) = (2.0, 0.7);
        let (v, m1, _, _) = cap_integrals(r, r - h);
        let v_ref = PI * h * h * (3.0 * r - h) / 3.0;
        let z_ref = 3.0 * (2.0 * r - h).powi(2) / (4.0 * (3.0 * r - h));
        assert!((v - v_ref).abs() < 1e-13 * v_ref);
        assert!((m1 / v - z_ref).abs() < 1e-13 * z_ref);
        let t = 2.0 * ((r - h) / r).acos();
        let (a, m1, _, _) = segment_integrals(r, r - h);
        let a_ref = r * r * (t - t.sin()) / 2.0;
        let y_ref = 4.0 * r * (t / 2.0).sin().powi(3) / (3.0 * (t - t.sin()));
        assert!((a - a_ref).abs() < 1e-13 * a_ref);
        assert!((m1 / a - y_ref).abs() < 1e-13 * y_ref);
    }

    /// Half a ball (cap from 0): sphere `integral z^2 = integral x^2 = V_half r^2 / 5`;
    /// half disc `integral y^2 = integral x^2 = A_half r^2 / 4` (by symmetry of the whole ball).
    #[test]
    fn half_ball_second_moments() {
        let (v, _, m2, mt) = cap_integrals(1.5, 0.0);
        assert!((m2 - v * 1.5 * 1.5 / 5.0).abs() < 1e-14 && (mt - m2).abs() < 1e-14);
        let (a, _, m2, mt) = segment_integrals(1.5, 0.0);
        assert!((m2 - a * 1.5 * 1.5 / 4.0).abs() < 1e-14 && (mt - m2).abs() < 1e-14);
    }
}
