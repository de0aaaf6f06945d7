//! # dem-clump
//!
//! Clumps: rigid particles made of overlapping spheres (3D) or discs (2D), as PFC and
//! LIGGGHTS multisphere build them, and the paper models corn (two discs, Coetzee & Els 2009,
//! section 3.1) and gravel (one to four spheres, section 6.1).
//!
//! * [`ClumpTemplate`] — member offsets and radii in a template frame, validated.
//! * [`MassProperties`] — volume, mass, centre of mass, inertia tensor, principal moments and
//!   the principal frame (a unit quaternion in 3D from a Jacobi eigen-decomposition,
//!   [`SymMat3::eigen`]), extents, aspect ratios and sieve size. [`MassMethod::Union`] counts
//!   the overlap once: exact closed forms when no three members share a point (balls minus
//!   two-ball lenses; spherical caps and circular segments), a column quadrature with a stated
//!   error otherwise. [`MassMethod::SumOfMembers`] is PFC's sum of members.
//! * [`builtin`] — the corn tear-drop (2D) and the four gravel shapes (3D).
//! * [`generate`] — seeded sampling from shape and size distributions, random orientations,
//!   non-overlapping placement in a box or cylinder, and the sample report.
//! * [`elliptic`], [`euler`] — Jacobi elliptic functions (AGM / descending Landen) and the
//!   analytic torque-free motion of an asymmetric body (Landau & Lifshitz, Mechanics, section
//!   37), the oracle of the rigid-body integrator's tests.
//!
//! The rigid-body state and its time stepping are `dem_integrator::RigidBody`; the wiring of
//! members into a simulation (force gathering, pose sync) is in the `dem` facade.
//!
//! ```
//! use dem_clump::prelude::*;
//!
//! // two unit spheres at centre distance 1: the union counts the lens (5/12 pi) once
//! let t = ClumpTemplate::<D3>::new("pair", vec![DVec3::ZERO, DVec3::X], vec![1.0, 1.0]).unwrap();
//! let u = t.mass_properties(1.0, 1.0, MassMethod::Union).unwrap();
//! let s = t.mass_properties(1.0, 1.0, MassMethod::SumOfMembers).unwrap();
//! let pi = std::f64::consts::PI;
//! assert!((u.volume - (8.0 / 3.0 - 5.0 / 12.0) * pi).abs() < 1e-12);
//! assert!((s.volume - 8.0 / 3.0 * pi).abs() < 1e-12);
//! assert!((u.centre_of_mass.x - 0.5).abs() < 1e-12);
//! ```
#![warn(missing_docs)]

pub mod builtin;
mod clump_dim;
pub mod elliptic;
mod error;
pub mod euler;
pub mod generate;
mod mass;
mod moments;
mod sym;
mod template;
mod union;

#[cfg(test)]
mod tests;

pub use clump_dim::ClumpDim;
pub use error::ClumpError;
pub use mass::{MassAccuracy, MassMethod, MassProperties};
pub use moments::Moments;
pub use sym::SymMat3;
pub use template::ClumpTemplate;

/// The items most programs need.
pub mod prelude {
    pub use crate::generate::{
        Container, SampleReport, SampleTarget, ShapeDistribution, SizeDistribution,
    };
    pub use crate::{ClumpDim, ClumpError, ClumpTemplate, MassMethod, MassProperties, SymMat3};
    pub use dem_core::{DQuat, DVec2, DVec3, Dim, D2, D3};
}
