//! [`SymMat3`]: symmetric 3x3 matrices (second moments, inertia tensors) and their
//! eigen-decomposition by the cyclic Jacobi method.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};

/// A symmetric 3x3 matrix stored as its six distinct entries. Used for second moments
/// `integral of q q^T` (m^5 for a volume moment, kg m^2 for a mass moment) and inertia tensors
/// (kg m^2). In 2D the z row and column are zero for in-plane moments.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SymMat3 {
    /// Entry (x, x).
    pub xx: f64,
    /// Entry (y, y).
    pub yy: f64,
    /// Entry (z, z).
    pub zz: f64,
    /// Entry (x, y) = (y, x).
    pub xy: f64,
    /// Entry (x, z) = (z, x).
    pub xz: f64,
    /// Entry (y, z) = (z, y).
    pub yz: f64,
}

impl SymMat3 {
    /// The zero matrix.
    pub const ZERO: Self = Self {
        xx: 0.0,
        yy: 0.0,
        zz: 0.0,
        xy: 0.0,
        xz: 0.0,
        yz: 0.0,
    };

    /// `s I`.
    pub fn diagonal(x: f64, y: f64, z: f64) -> Self {
        Self {
            xx: x,
            yy: y,
            zz: z,
            ..Self::ZERO
        }
    }

    /// The outer product `a b^T + b a^T` halved (symmetrised): `a a^T` when `a == b`.
    pub fn outer(a: DVec3, b: DVec3) -> Self {
        Self {
            xx: a.x * b.x,
            yy: a.y * b.y,
            zz: a.z * b.z,
            xy: 0.5 * (a.x * b.y + a.y * b.x),
            xz: 0.5 * (a.x * b.z + a.z * b.x),
            yz: 0.5 * (a.y * b.z + a.z * b.y),
        }
    }

    /// The trace.
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// The inertia tensor `tr(C) I - C` of a central mass second moment `C = integral q q^T dm`.
    pub fn inertia_from_second_moment(&self) -> Self {
        let t = self.trace();
        Self {
            xx: t - self.xx,
            yy: t - self.yy,
            zz: t - self.zz,
            xy: -self.xy,
            xz: -self.xz,
            yz: -self.yz,
        }
    }

    /// As a glam matrix.
    pub fn to_mat3(&self) -> DMat3 {
        DMat3::from_cols(
            DVec3::new(self.xx, self.xy, self.xz),
            DVec3::new(self.xy, self.yy, self.yz),
            DVec3::new(self.xz, self.yz, self.zz),
        )
    }

    /// From a glam matrix, symmetrised.
    pub fn from_mat3(m: &DMat3) -> Self {
        let a = m.to_cols_array_2d(); // a[col][row]
        Self {
            xx: a[0][0],
            yy: a[1][1],
            zz: a[2][2],
            xy: 0.5 * (a[0][1] + a[1][0]),
            xz: 0.5 * (a[0][2] + a[2][0]),
            yz: 0.5 * (a[1][2] + a[2][1]),
        }
    }

    /// `R S R^T` for the rotation `q`.
    pub fn rotated(&self, q: DQuat) -> Self {
        let r = DMat3::from_quat(q);
        Self::from_mat3(&(r * self.to_mat3() * r.transpose()))
    }

    /// `S v`.
    pub fn mul_vec(&self, v: DVec3) -> DVec3 {
        self.to_mat3() * v
    }

    /// Largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// Eigen-decomposition by the cyclic Jacobi method (Golub & Van Loan, Matrix Computations,
    /// section 8.5): plane rotations annihilate the off-diagonal entries one at a time until
    /// they are below `1e-15` of the largest entry (quadratic convergence: 4 to 6 sweeps).
    ///
    /// Returns the eigenvalues in ascending order and the matrix whose columns are the
    /// matching unit eigenvectors, a proper rotation (determinant +1).
    pub fn eigen(&self) -> ([f64; 3], DMat3) {
        let mut a = [
            [self.xx, self.xy, self.xz],
            [self.xy, self.yy, self.yz],
            [self.xz, self.yz, self.zz],
        ];
        let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let scale = self.max_abs();
        if scale > 0.0 {
            for _sweep in 0..64 {
                let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
                if off <= 1e-15 * scale {
                    break;
                }
                for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
                    if a[p][q] == 0.0 {
                        continue;
                    }
                    // rotation angle that zeroes a[p][q] (the smaller root, |t| <= 1)
                    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for row in a.iter_mut() {
                        let (akp, akq) = (row[p], row[q]);
                        row[p] = c * akp - s * akq;
                        row[q] = s * akp + c * akq;
                    }
                    let (rp, rq) = (a[p], a[q]);
                    for k in 0..3 {
                        a[p][k] = c * rp[k] - s * rq[k];
                        a[q][k] = s * rp[k] + c * rq[k];
                    }
                    for row in v.iter_mut() {
                        let (vp, vq) = (row[p], row[q]);
                        row[p] = c * vp - s * vq;
                        row[q] = s * vp + c * vq;
                    }
                }
            }
        }
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
        let vals = [a[idx[0]][idx[0]], a[idx[1]][idx[1]], a[idx[2]][idx[2]]];
        let col = |j: usize| DVec3::new(v[0][j], v[1][j], v[2][j]);
        let (e0, e1) = (col(idx[0]).normalize(), col(idx[1]).normalize());
        // the third axis from the first two makes the frame right-handed
        let e2 = e0.cross(e1).normalize();
        (vals, DMat3::from_cols(e0, e1, e2))
    }
}

impl Add for SymMat3 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

impl Sub for SymMat3 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + o * -1.0
    }
}

impl Mul<f64> for SymMat3 {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self {
            xx: self.xx * s,
            yy: self.yy * s,
            zz: self.zz * s,
            xy: self.xy * s,
            xz: self.xz * s,
            yz: self.yz * s,
        }
    }
}

impl AddAssign for SymMat3 {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for SymMat3 {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix built as `R diag(l) R^T` must decompose back to `l` and the columns of `R`
    /// (up to sign) to round-off (1e-13 relative).
    #[test]
    fn jacobi_recovers_a_known_decomposition() {
        let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.4, 1.9);
        let l = [0.5, 2.0, 3.25];
        let s = SymMat3::diagonal(l[0], l[1], l[2]).rotated(q);
        let (vals, vecs) = s.eigen();
        let r = DMat3::from_quat(q);
        for k in 0..3 {
            assert!((vals[k] - l[k]).abs() < 1e-13 * 3.25, "{vals:?}");
            let d = vecs.col(k).dot(r.col(k)).abs();
            assert!((d - 1.0).abs() < 1e-13, "axis {k}: {d}");
        }
        assert!((vecs.determinant() - 1.0).abs() < 1e-13);
        // reconstruct
        let back = SymMat3::from_mat3(
            &(vecs * DMat3::from_diagonal(DVec3::from(vals)) * vecs.transpose()),
        );
        assert!((back - s).max_abs() < 1e-13 * 3.25);
    }

    #[test]
    fn degenerate_and_zero_matrices() {
        let (vals, vecs) = SymMat3::diagonal(2.0, 2.0, 2.0).eigen();
        assert_eq!(vals, [2.0, 2.0, 2.0]);
        assert!((vecs.determinant() - 1.0).abs() < 1e-15);
        let (vals, _) = SymMat3::ZERO.eigen();
        assert_eq!(vals, [0.0; 3]);
        // two equal eigenvalues, rotated
        let q = DQuat::from_rotation_x(0.3) * DQuat::from_rotation_z(1.1);
        let (vals, vecs) = SymMat3::diagonal(1.0, 1.0, 4.0).rotated(q).eigen();
        assert!((vals[0] - 1.0).abs() < 1e-14 && (vals[2] - 4.0).abs() < 1e-14);
        assert!((vecs.col(2).dot(q * DVec3::Z).abs() - 1.0).abs() < 1e-13);
    }
}
