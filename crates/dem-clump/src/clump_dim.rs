//! [`ClumpDim`]: what clump geometry needs of a dimension beyond [`dem_core::Dim`].

use crate::SymMat3;
use dem_core::{Dim, D2, D3};
use glam::{DMat3, DQuat, DVec2, DVec3};
use rand::{Rng, RngExt};
use std::f64::consts::PI;

/// Clump geometry in one dimension: members are discs (2D, per unit depth in the z = 0 plane
/// of the 3D embedding) or spheres (3D). Implemented by [`D2`] and [`D3`] only.
pub trait ClumpDim: Dim {
    /// True in 2D: balls are discs, moments are per unit depth and in-plane.
    const PLANAR: bool;
    /// A vector of the 3D embedding back in this dimension (z dropped in 2D).
    fn from_3d(v: DVec3) -> Self::Vector;
    /// The principal frame of a central mass second moment `C` (kg m^2, template frame):
    /// the principal moments (3D: eigenvalues of `tr(C) I - C`, ascending, so axis 1 has the
    /// smallest moment and is the long axis; 2D: the polar moment `C_xx + C_yy`), the rotation
    /// mapping the principal frame to the template frame, and the principal axes as the columns
    /// of a matrix (2D: axis 1 is the in-plane direction of the largest second moment, the long
    /// axis; axis 3 is z).
    fn principal(c: &SymMat3) -> (Self::AngVector, Self::Rotation, DMat3);
    /// The rotation matrix of an orientation.
    fn rotation_matrix(q: Self::Rotation) -> DMat3;
    /// `a` after `b`: the orientation that maps by `b`, then by `a`.
    fn compose(a: Self::Rotation, b: Self::Rotation) -> Self::Rotation;
    /// An orientation drawn uniformly: 2D an angle uniform in [0, 2 pi); 3D uniform on SO(3)
    /// (Shoemake 1992, "Uniform random rotations", Graphics Gems III: a unit quaternion from
    /// three uniform numbers).
    fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> Self::Rotation;
    /// A volume scale factor of the dimension: `f^3` in 3D, `f^2` in 2D.
    fn volume_scale(f: f64) -> f64 {
        if Self::PLANAR {
            f * f
        } else {
            f * f * f
        }
    }
}

impl ClumpDim for D2 {
    const PLANAR: bool = true;
    fn from_3d(v: DVec3) -> DVec2 {
        v.truncate()
    }
    fn principal(c: &SymMat3) -> (f64, f64, DMat3) {
        let theta = 0.5 * (2.0 * c.xy).atan2(c.xx - c.yy);
        let (s, co) = theta.sin_cos();
        let m = DMat3::from_cols(DVec3::new(co, s, 0.0), DVec3::new(-s, co, 0.0), DVec3::Z);
        (c.xx + c.yy, theta, m)
    }
    fn rotation_matrix(q: f64) -> DMat3 {
        DMat3::from_rotation_z(q)
    }
    fn compose(a: f64, b: f64) -> f64 {
        a + b
    }
    fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> f64 {
        2.0 * PI * rng.random::<f64>()
    }
}

impl ClumpDim for D3 {
    const PLANAR: bool = false;
    fn from_3d(v: DVec3) -> DVec3 {
        v
    }
    fn principal(c: &SymMat3) -> (DVec3, DQuat, DMat3) {
        let (vals, axes) = c.inertia_from_second_moment().eigen();
        let q = DQuat::from_mat3(&axes).normalize();
        (DVec3::from(vals), q, axes)
    }
    fn rotation_matrix(q: DQuat) -> DMat3 {
        DMat3::from_quat(q)
    }
    fn compose(a: DQuat, b: DQuat) -> DQuat {
        (a * b).normalize()
    }
    fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> DQuat {
        let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        let (s2, c2) = (2.0 * PI * u2).sin_cos();
        let (s3, c3) = (2.0 * PI * u3).sin_cos();
        DQuat::from_xyzw(a * s2, a * c2, b * s3, b * c3).normalize()
    }
}
