//! # dem-walls
//!
//! Rigid boundaries that particles touch.
//!
//! * [`WallShape::Plane`] — an infinite plane (3D) or infinite line (2D) given by a point and a
//!   unit normal pointing into the particle side. One-sided: a ball behind the plane overlaps by
//!   more than its radius, which the world's overlap check reports.
//! * [`WallShape::Segment`] — a finite segment from `a` to `b`, touched from either side and at its
//!   rounded ends (the 2D line-segment wall of PFC2D; in 3D a thin rod).
//! * [`Wall`] — a shape with a material, a prescribed translation velocity, and the force and
//!   torque the particles exert on it, recorded every step (the silo's load method and every drag
//!   force read them).
//!
//! Triangle meshes (parry3d-f64), polylines (parry2d-f64), servo walls and walls fixed to dynamic
//! bodies are built on these types by the wall issue.
//!
//! ```
//! use dem_core::prelude::*;
//! use dem_walls::{Wall, WallShape};
//!
//! fn floor_overlap<D: Dim>() -> f64 {
//!     let floor = Wall::<D>::new(
//!         WallShape::plane(D::Vector::ZERO, D::up()).unwrap(),
//!         MaterialId(0),
//!     );
//!     let c = floor.shape.contact(D::up() * 0.009, 0.01).unwrap();
//!     c.overlap
//! }
//! assert!((floor_overlap::<D2>() - 0.001).abs() < 1e-15);
//! assert!((floor_overlap::<D3>() - 0.001).abs() < 1e-15);
//! ```
#![warn(missing_docs)]

mod error;
mod shape;
mod wall;

pub use error::WallError;
pub use shape::{WallContact, WallShape};
pub use wall::Wall;

/// The items most programs need.
pub mod prelude {
    pub use crate::{Wall, WallContact, WallError, WallShape};
}
