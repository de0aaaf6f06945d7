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
//! * [`MeshGeometry`] — a 3D triangle mesh or a 2D polyline with its topology, regions and a
//!   parry bounding-volume hierarchy; [`MeshWall`] places one in the world with a pose and a
//!   rigid motion (constant, [`MotionSchedule`], or driven by a servo or a body in the `dem`
//!   crate). The contact rule at edges and vertices is in the docs of [`MeshGeometry`]'s module
//!   (one contact per particle per flat or convex region; both faces of a concave corner).
//! * [`stl`] — STL read (binary and ASCII, unit scale, validation) and write.
//! * [`bucket`] — boxes, gridded rectangles, and the 2D and 3D buckets of Coetzee & Els (2009).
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

pub mod bucket;
mod closest;
mod error;
mod mesh;
mod mesh_wall;
mod shape;
pub mod stl;
mod wall;

pub use error::WallError;
pub use mesh::{MeshContact, MeshGeometry, MeshScratch, MeshStats, FLAT_ANGLE};
pub use mesh_wall::{MeshWall, MotionSchedule, Pose};
pub use shape::{WallContact, WallShape};
pub use stl::{read_stl, read_stl_bytes, write_stl, write_stl_bytes, StlOptions};
pub use wall::Wall;

/// The items most programs need.
pub mod prelude {
    pub use crate::{
        MeshGeometry, MeshWall, MotionSchedule, StlOptions, Wall, WallContact, WallError, WallShape,
    };
}
