//! Wall shapes and their contact with a ball.

use crate::WallError;
use dem_core::{check_vector, Dim, VecOps};
use serde::{Deserialize, Serialize};

/// Where a ball touches a wall.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct WallContact<D: Dim> {
    /// Unit normal from the ball centre towards the wall.
    pub normal: D::Vector,
    /// Overlap, m (> 0 in contact): radius minus the distance from the centre to the wall.
    pub overlap: f64,
    /// The point of the wall surface nearest to the ball centre, m.
    pub wall_point: D::Vector,
}

/// The geometry of a wall.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum WallShape<D: Dim> {
    /// Infinite plane (3D) or line (2D) through `point` with unit `normal` pointing to the side
    /// where the particles are.
    Plane {
        /// A point on the plane, m.
        point: D::Vector,
        /// Unit normal into the particle side.
        normal: D::Vector,
    },
    /// Segment from `a` to `b`, m; touched from both sides and at its ends.
    Segment {
        /// First end, m.
        a: D::Vector,
        /// Second end, m.
        b: D::Vector,
    },
}

impl<D: Dim> WallShape<D> {
    /// A plane through `point` with normal `normal` (normalised here; must not be zero).
    pub fn plane(point: D::Vector, normal: D::Vector) -> Result<Self, WallError> {
        check_vector("plane point", point)?;
        check_vector("plane normal", normal)?;
        let len = normal.length();
        if len <= 0.0 || !len.is_finite() {
            return Err(WallError::ZeroLength {
                field: "plane normal",
            });
        }
        Ok(Self::Plane {
            point,
            normal: normal / len,
        })
    }

    /// A segment from `a` to `b` (distinct points).
    pub fn segment(a: D::Vector, b: D::Vector) -> Result<Self, WallError> {
        check_vector("segment a", a)?;
        check_vector("segment b", b)?;
        if (b - a).length_squared() == 0.0 {
            return Err(WallError::DegenerateSegment { point: a.to_vec() });
        }
        Ok(Self::Segment { a, b })
    }

    /// Signed distance (m) from `x` to the wall surface (plane: negative behind it) and the
    /// nearest wall point.
    #[inline]
    pub fn distance(&self, x: D::Vector) -> (f64, D::Vector) {
        match *self {
            WallShape::Plane { point, normal } => {
                let d = (x - point).dot(normal);
                (d, x - normal * d)
            }
            WallShape::Segment { a, b } => {
                let ab = b - a;
                let t = ((x - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                let q = a + ab * t;
                ((x - q).length(), q)
            }
        }
    }

    /// The contact of a ball of radius `r` (m) centred at `x`, if it overlaps the wall.
    #[inline]
    pub fn contact(&self, x: D::Vector, r: f64) -> Option<WallContact<D>> {
        let (d, q) = self.distance(x);
        if d >= r {
            return None;
        }
        let normal = match *self {
            WallShape::Plane { normal, .. } => -normal,
            WallShape::Segment { .. } => {
                if d > 0.0 {
                    (q - x) / d
                } else {
                    // centre exactly on the segment: no direction is preferred; report none
                    return None;
                }
            }
        };
        Some(WallContact {
            normal,
            overlap: r - d,
            wall_point: q,
        })
    }

    /// Moves the shape by `delta` (m).
    pub fn translate(&mut self, delta: D::Vector) {
        match self {
            WallShape::Plane { point, .. } => *point += delta,
            WallShape::Segment { a, b } => {
                *a += delta;
                *b += delta;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{D2, D3};
    use glam::{DVec2, DVec3};

    #[test]
    fn plane_contact_3d() {
        let p = WallShape::<D3>::plane(DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0)).unwrap();
        let c = p.contact(DVec3::new(1.0, 2.0, 0.004), 0.005).unwrap();
        assert!((c.overlap - 0.001).abs() < 1e-15);
        assert_eq!(c.normal, -DVec3::Z);
        assert_eq!(c.wall_point, DVec3::new(1.0, 2.0, 0.0));
        assert!(p.contact(DVec3::new(0.0, 0.0, 0.006), 0.005).is_none());
        assert!(WallShape::<D3>::plane(DVec3::ZERO, DVec3::ZERO).is_err());
    }

    #[test]
    fn segment_contact_2d_face_and_end() {
        let s = WallShape::<D2>::segment(DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)).unwrap();
        let c = s.contact(DVec2::new(0.5, -0.009), 0.01).unwrap();
        assert!((c.overlap - 0.001).abs() < 1e-12);
        assert!((c.normal - DVec2::Y).length() < 1e-12);
        // beyond the end: contact with the end point
        let c = s.contact(DVec2::new(1.006, 0.006), 0.01).unwrap();
        let d = (0.006f64 * 0.006 * 2.0).sqrt();
        assert!((c.overlap - (0.01 - d)).abs() < 1e-12);
        assert_eq!(c.wall_point, DVec2::new(1.0, 0.0));
        assert!(WallShape::<D2>::segment(DVec2::ONE, DVec2::ONE).is_err());
        assert!(WallShape::<D2>::segment(DVec2::new(f64::NAN, 0.0), DVec2::ONE).is_err());
    }
}
