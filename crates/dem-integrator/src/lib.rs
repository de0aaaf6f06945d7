//! # dem-integrator
//!
//! Time stepping of spheres, discs and rigid bodies.
//!
//! * [`VelocityVerlet`] — the kick-drift-kick form used by LAMMPS and LIGGGHTS, which has the same
//!   trajectory as PFC's central-difference scheme: `v(t+dt/2) = v(t) + F(t)/m dt/2`,
//!   `x(t+dt) = x(t) + v(t+dt/2) dt`, forces at `x(t+dt)` with the half-step velocity, then
//!   `v(t+dt) = v(t+dt/2) + F(t+dt)/m dt/2`. Second order in `dt`. The 2D rotation angle and the
//!   3D unit quaternion are advanced with the exact exponential map of the half-step spin.
//! * [`RigidBody`] — clumps and machines: the same kick-drift-kick for the centre of mass, and
//!   for rotation the world angular momentum kicked by the torque and the orientation drifted by
//!   the symmetric NO_SQUISH splitting of exact principal-axis rotations
//!   (`dem_core::Dim::free_rotation`), second order and right for asymmetric inertia.
//! * [`LocalDamping`] — PFC local damping (Coetzee & Els 2009, eq. 3), on every translational and
//!   rotational degree of freedom: `F_d = -alpha |F| sign(v)` per component.
//! * [`TimeStep`] — the stable-time-step check: a requested `dt` above the stable limit is refused
//!   with an error that names both numbers.
//!
//! The work of every force in a kick is computed exactly from the discrete velocity change
//! (`W = F . (v_before + v_after) / 2 * dt/2`), so an energy ledger built on it closes to round-off
//! for the kicks and to O(dt^2) for the springs.
//!
//! ```
//! use dem_core::prelude::*;
//! use dem_integrator::VelocityVerlet;
//!
//! fn fall<D: Dim>() -> f64 {
//!     let mat = Material::new("m", 1000.0).unwrap();
//!     let mut p = ParticleSet::<D>::new();
//!     p.add_ball(D::Vector::ZERO, D::Vector::ZERO, 0.01, &mat, MaterialId(0)).unwrap();
//!     let g = D::up() * -9.81;
//!     let dt = 1e-3;
//!     p.force[0] = g * p.mass[0];
//!     for _ in 0..1000 {
//!         VelocityVerlet::kick(&mut p, 0.5 * dt);
//!         VelocityVerlet::drift(&mut p, dt);
//!         p.force[0] = g * p.mass[0];
//!         VelocityVerlet::kick(&mut p, 0.5 * dt);
//!     }
//!     p.position[0].dot(D::up())
//! }
//! // x = -g t^2 / 2 after 1 s, exact for constant force
//! assert!((fall::<D2>() + 4.905).abs() < 1e-9);
//! assert!((fall::<D3>() + 4.905).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

mod damping;
mod error;
mod kick_simd;
mod rigid;
mod timestep;
mod verlet;

pub use damping::LocalDamping;
pub use error::IntegratorError;
pub use kick_simd::{simd_allowed, simd_wide_allowed};
pub use rigid::RigidBody;
pub use timestep::TimeStep;
pub use verlet::{
    deterministic_sum, KickDrift, KickDriftArrays, KickDriftSummary, VelocityVerlet, CHUNK,
};

/// The items most programs need.
pub mod prelude {
    pub use crate::{IntegratorError, LocalDamping, RigidBody, TimeStep, VelocityVerlet};
}
