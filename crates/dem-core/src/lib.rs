//! # dem-core
//!
//! The ground floor of the DEM workspace: everything the other crates share and nothing that
//! does physics on its own.
//!
//! * [`Dim`] — one source for both dimensions. [`D2`] runs discs (PFC2D style: each disc is a
//!   cylinder of out-of-plane depth `depth`, which sets its mass and moment of inertia), [`D3`]
//!   runs spheres. Generic code written against `Dim` runs a 2D and a 3D scene in one binary.
//! * [`ParticleSet`] — structure-of-arrays storage of spheres/discs with global, stable
//!   [`ParticleId`]s (the ids survive reordering and, later, MPI domain decomposition).
//! * [`Material`], [`MaterialTable`], [`PairProperties`] — per-material and per-pair properties
//!   (the paper's corn-steel and corn-glass friction differ from corn-corn friction).
//! * [`CoreError`] and the `check_*` validators, which name the field and the value they reject.
//!
//! Units are SI throughout: metres, kilograms, seconds, newtons, radians.
//!
//! ```
//! use dem_core::prelude::*;
//!
//! fn ball_mass<D: Dim>(set: &ParticleSet<D>) -> f64 { set.mass[0] }
//!
//! let mat = Material::new("glass", 2500.0).unwrap();
//! let mut s3 = ParticleSet::<D3>::new();
//! s3.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, &mat, MaterialId(0)).unwrap();
//! let mut s2 = ParticleSet::<D2>::with_depth(0.73).unwrap();
//! s2.add_ball(DVec2::ZERO, DVec2::ZERO, 0.01, &mat, MaterialId(0)).unwrap();
//! // sphere: 4/3 pi r^3 rho; disc: pi r^2 depth rho
//! assert!((ball_mass(&s3) - 4.0 / 3.0 * std::f64::consts::PI * 1e-6 * 2500.0).abs() < 1e-12);
//! assert!((ball_mass(&s2) - std::f64::consts::PI * 1e-4 * 0.73 * 2500.0).abs() < 1e-12);
//! ```
#![warn(missing_docs)]

mod dim;
mod error;
mod material;
mod particles;
mod validate;

pub use dim::{Dim, Rotation, Rotor, Top, VecOps, D2, D3};
pub use error::CoreError;
pub use glam::{DQuat, DVec2, DVec3};
pub use material::{Material, MaterialId, MaterialTable, PairProperties};
pub use particles::{ParticleId, ParticleSet, NO_BODY};
pub use validate::{
    check_finite, check_non_negative, check_poisson, check_positive, check_range, check_vector,
};

/// The items most programs need.
pub mod prelude {
    pub use crate::{
        CoreError, DQuat, DVec2, DVec3, Dim, Material, MaterialId, MaterialTable, PairProperties,
        ParticleId, ParticleSet, Rotation, VecOps, D2, D3,
    };
}
