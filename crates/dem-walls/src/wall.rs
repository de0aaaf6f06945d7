//! A wall: shape, material, motion, and the load on it.

use crate::WallShape;
use dem_core::{check_vector, Dim, MaterialId, VecOps};
use serde::{Deserialize, Serialize};

/// A rigid wall.
///
/// The force and torque are what the particles exert *on the wall* during the last step (N,
/// N m; torque about `torque_origin`). They are the drag force of a bucket and the wall load of
/// the silo's load method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Wall<D: Dim> {
    /// Geometry, in world coordinates at the current time.
    pub shape: WallShape<D>,
    /// Material: its stiffness combines in series with the particle's (linear law), and the
    /// pair (particle material, wall material) sets friction and restitution.
    pub material: MaterialId,
    /// Prescribed translation velocity, m/s. Default zero (a fixed wall).
    pub velocity: D::Vector,
    /// Point about which `torque` is taken, m; moves with the wall. Default the origin.
    pub torque_origin: D::Vector,
    /// Force of the particles on the wall in the last step, N.
    pub force: D::Vector,
    /// Torque of the particles on the wall about `torque_origin` in the last step, N m.
    pub torque: D::AngVector,
    /// Number of particles touching the wall in the last step.
    pub contacts: usize,
    /// A rigid wall has infinite stiffness: the contact takes the particle's own stiffness
    /// (linear) or the particle's elastic term only (Hertz). Default false: the wall material's
    /// stiffness combines in series with the particle's, as PFC walls do.
    pub rigid: bool,
}

impl<D: Dim> Wall<D> {
    /// A fixed wall.
    pub fn new(shape: WallShape<D>, material: MaterialId) -> Self {
        Self {
            shape,
            material,
            velocity: D::Vector::ZERO,
            torque_origin: D::Vector::ZERO,
            force: D::Vector::ZERO,
            torque: D::AngVector::ZERO,
            contacts: 0,
            rigid: false,
        }
    }

    /// Sets the prescribed translation velocity (m/s, finite).
    pub fn with_velocity(mut self, v: D::Vector) -> Result<Self, crate::WallError> {
        self.velocity = check_vector("wall velocity", v)?;
        Ok(self)
    }

    /// Makes the wall rigid (see [`Wall::rigid`]).
    pub fn rigid(mut self) -> Self {
        self.rigid = true;
        self
    }

    /// Advances the wall by its velocity over `dt` (s).
    pub fn advance(&mut self, dt: f64) {
        let delta = self.velocity * dt;
        if delta != D::Vector::ZERO {
            self.shape.translate(delta);
            self.torque_origin += delta;
        }
    }
}
