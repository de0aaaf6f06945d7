//! [`MeshWall`]: a mesh placed in the world by a pose, moving rigidly, with the load on it.
//!
//! `World<D, L>` stays generic over the dimension only: the geometry is stored in 3D
//! coordinates (a polyline at z = 0) and positions cross through `D::to_3d` / `D::vector`;
//! the pose's rotation becomes a 3x3 matrix by rotating the basis vectors with `D::rotate`.
//! A wall whose geometry has the wrong dimension is refused at construction.

use crate::{MeshGeometry, WallError};
use dem_core::{check_vector, Dim, MaterialId, VecOps};
use glam::{DMat3, DVec3};
use std::sync::Arc;

/// A prescribed rigid motion: piecewise-constant velocity and angular velocity in time (so a
/// piecewise-linear path), the rotation about the wall's reference point (its pose position).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct MotionSchedule<D: Dim> {
    /// `(start time s, velocity m/s, angular velocity rad/s)`, sorted by start time; before the
    /// first start the wall is still, after the last start it keeps the last velocities.
    pub segments: Vec<(f64, D::Vector, D::AngVector)>,
}

impl<D: Dim> MotionSchedule<D> {
    /// Checks that the times are finite and increasing and the velocities finite.
    pub fn new(segments: Vec<(f64, D::Vector, D::AngVector)>) -> Result<Self, WallError> {
        for (k, s) in segments.iter().enumerate() {
            dem_core::check_finite("schedule start time", s.0)?;
            check_vector("schedule velocity", s.1)?;
            check_vector("schedule angular velocity", s.2)?;
            if k > 0 && s.0 <= segments[k - 1].0 {
                return Err(dem_core::CoreError::InvalidParameter {
                    field: "schedule start time",
                    value: s.0,
                    requirement: "must increase from one segment to the next",
                }
                .into());
            }
        }
        Ok(Self { segments })
    }

    /// Velocity and angular velocity at time `t` (s).
    pub fn at(&self, t: f64) -> (D::Vector, D::AngVector) {
        match self.segments.iter().rev().find(|s| s.0 <= t) {
            Some(s) => (s.1, s.2),
            None => (D::Vector::ZERO, D::AngVector::ZERO),
        }
    }
}

/// A triangle-mesh (3D) or polyline (2D) wall.
///
/// Pose: a point `x` of the geometry's local frame is at `position + R(orientation) x` in the
/// world. Velocity field: `velocity + omega x (p - position)`. The force and torque are what
/// the particles exert on the wall during the last step (N; N m about `position`, which for a
/// wall carried by a body is the body's centre of mass).
#[derive(Clone, Debug)]
pub struct MeshWall<D: Dim> {
    /// The geometry, local frame.
    pub geometry: Arc<MeshGeometry>,
    /// Material (as for [`crate::Wall::material`]).
    pub material: MaterialId,
    /// Rigid (infinitely stiff) wall, as [`crate::Wall::rigid`]. Default false.
    pub rigid: bool,
    position: D::Vector,
    orientation: D::Rotation,
    rot: DMat3,
    /// Linear velocity of the reference point, m/s. Default zero.
    pub velocity: D::Vector,
    /// Angular velocity, rad/s. Default zero.
    pub omega: D::AngVector,
    /// A prescribed motion that sets `velocity` and `omega` from the time each step (a wall
    /// carried by a body or a servo is moved by it instead). Default none.
    pub schedule: Option<MotionSchedule<D>>,
    /// Force of the particles on the wall in the last step, N.
    pub force: D::Vector,
    /// Torque of the particles on the wall about `position` in the last step, N m.
    pub torque: D::AngVector,
    /// Contacts in the last step.
    pub contacts: usize,
}

/// A rigid frame: origin and orientation, with the rotation as a matrix.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Pose<D: Dim> {
    /// Origin in the world, m.
    pub position: D::Vector,
    /// Rotation (frame -> world) as a 3x3 matrix (2D: the rotation about z).
    pub rotation: DMat3,
}

impl<D: Dim> Pose<D> {
    /// A world point in the frame (3D coordinates, z = 0 in 2D).
    #[inline]
    pub fn to_local(&self, x: D::Vector) -> DVec3 {
        self.rotation.transpose() * D::to_3d(x - self.position)
    }
}

fn matrix<D: Dim>(q: D::Rotation) -> DMat3 {
    let col = |x, y, z| D::to_3d(D::rotate(q, D::vector(x, y, z)));
    let mut m = DMat3::from_cols(col(1.0, 0.0, 0.0), col(0.0, 1.0, 0.0), col(0.0, 0.0, 1.0));
    if D::N == 2 {
        m.z_axis = DVec3::Z;
    }
    m
}

impl<D: Dim> MeshWall<D> {
    /// A fixed mesh wall at the identity pose (local frame = world frame).
    pub fn new(geometry: Arc<MeshGeometry>, material: MaterialId) -> Result<Self, WallError> {
        if geometry.dim() != D::N {
            return Err(WallError::DimensionMismatch {
                mesh: geometry.dim(),
                world: D::N,
            });
        }
        Ok(Self {
            geometry,
            material,
            rigid: false,
            position: D::Vector::ZERO,
            orientation: <D::Rotation as dem_core::Rotation>::IDENTITY,
            rot: DMat3::IDENTITY,
            velocity: D::Vector::ZERO,
            omega: D::AngVector::ZERO,
            schedule: None,
            force: D::Vector::ZERO,
            torque: D::AngVector::ZERO,
            contacts: 0,
        })
    }

    /// Places the wall (position m, orientation local -> world).
    pub fn with_pose(
        mut self,
        position: D::Vector,
        orientation: D::Rotation,
    ) -> Result<Self, WallError> {
        check_vector("mesh wall position", position)?;
        self.set_pose(position, orientation);
        Ok(self)
    }

    /// Sets a constant velocity (m/s) and angular velocity (rad/s, about the reference point).
    pub fn with_motion(
        mut self,
        velocity: D::Vector,
        omega: D::AngVector,
    ) -> Result<Self, WallError> {
        self.velocity = check_vector("mesh wall velocity", velocity)?;
        self.omega = check_vector("mesh wall angular velocity", omega)?;
        Ok(self)
    }

    /// Sets a prescribed motion schedule.
    pub fn with_schedule(mut self, s: MotionSchedule<D>) -> Self {
        self.schedule = Some(s);
        self
    }

    /// Makes the wall rigid.
    pub fn rigid(mut self) -> Self {
        self.rigid = true;
        self
    }

    /// The frame of a pose (e.g. a body's), for point queries.
    pub fn frame(position: D::Vector, orientation: D::Rotation) -> Pose<D> {
        Pose {
            position,
            rotation: matrix::<D>(orientation),
        }
    }

    /// The reference point (local origin) in the world, m.
    pub fn position(&self) -> D::Vector {
        self.position
    }

    /// The orientation (local -> world).
    pub fn orientation(&self) -> D::Rotation {
        self.orientation
    }

    /// Moves the wall to a pose (does not change its velocities).
    pub fn set_pose(&mut self, position: D::Vector, orientation: D::Rotation) {
        self.position = position;
        self.orientation = orientation;
        self.rot = matrix::<D>(orientation);
    }

    /// A world point in the local frame (3D coordinates, z = 0 in 2D).
    #[inline]
    pub fn to_local(&self, x: D::Vector) -> DVec3 {
        self.rot.transpose() * D::to_3d(x - self.position)
    }

    /// A local vector in world coordinates.
    #[inline]
    pub fn vector_to_world(&self, v: DVec3) -> D::Vector {
        let w = self.rot * v;
        D::vector(w.x, w.y, w.z)
    }

    /// A local point in world coordinates.
    #[inline]
    pub fn point_to_world(&self, p: DVec3) -> D::Vector {
        self.position + self.vector_to_world(p)
    }

    /// Velocity of the wall's material point at world point `p`, m/s.
    #[inline]
    pub fn point_velocity(&self, p: D::Vector) -> D::Vector {
        self.velocity + D::ang_cross(self.omega, p - self.position)
    }

    /// Advances the pose over `dt` (s) with the current velocities (the schedule, if any, is
    /// read at time `t` first). Returns an upper bound on how far any point of the surface moved,
    /// m (translation plus rotation angle x bounding radius).
    pub fn advance(&mut self, t: f64, dt: f64) -> f64 {
        if let Some(s) = &self.schedule {
            let (v, w) = s.at(t);
            self.velocity = v;
            self.omega = w;
        }
        if self.velocity == D::Vector::ZERO && self.omega == D::AngVector::ZERO {
            return 0.0;
        }
        let q = D::integrate_rotation(self.orientation, self.omega, dt);
        self.set_pose(self.position + self.velocity * dt, q);
        self.velocity.length() * dt + self.omega.length() * dt * self.geometry.bounding_radius()
    }
}
