//! # dem
//!
//! The facade of the DEM workspace: a [`World`] that wires particles ([`dem_core`]), a contact
//! law ([`dem_contact`]), the neighbour search ([`dem_broadphase`]), walls ([`dem_walls`]) and
//! time stepping ([`dem_integrator`]) into a simulation, in 2D or 3D from one source.
//!
//! | stage | crate | what it does |
//! | --- | --- | --- |
//! | storage | `dem-core` | `Dim` (D2 discs with depth, D3 spheres), SoA `ParticleSet`, materials |
//! | contact laws | `dem-contact` | linear spring-dashpot (PFC), Hertz-Mindlin, rolling resistance |
//! | neighbours | `dem-broadphase` | cell grid, Verlet list with skin, history carried by global id |
//! | walls | `dem-walls` | planes, segments, triangle meshes, polylines, STL, prescribed motion, recorded load |
//! | machines | `dem` (`machines`) | mesh contact, servo walls, rigid bodies carrying walls, ropes |
//! | stepping | `dem-integrator` | velocity Verlet, PFC local damping, stable time step, rigid bodies |
//! | clumps | `dem-clump` | templates, mass properties, generation; members wired in by [`ClumpSet`] |
//!
//! A step: half kick, drift, rebuild the neighbour list if a particle moved more than half the
//! skin, pair forces summed onto the particles block by block in a fixed order (bitwise the
//! same on any number of threads), walls, local damping, half kick. [`World::run`] keeps the
//! pool's other threads in a spinning team between the parallel stages of its steps.
//!
//! ```
//! use dem::prelude::*;
//!
//! /// A ball dropped on a floor comes to rest on it, in either dimension.
//! fn settle<D: Dim>() -> f64 {
//!     let mut mats = MaterialTable::new();
//!     let m = mats
//!         .add(Material::new("glass", 2500.0).unwrap().with_restitution(0.5).unwrap())
//!         .unwrap();
//!     let mut w = World::<D, LinearSpringDashpot>::new(
//!         LinearSpringDashpot::default(),
//!         mats,
//!         WorldConfig::default(),
//!     )
//!     .unwrap();
//!     w.add_wall(Wall::new(WallShape::plane(D::Vector::ZERO, D::up()).unwrap(), m)).unwrap();
//!     w.add_ball(D::up() * 0.02, D::Vector::ZERO, 0.01, m).unwrap();
//!     w.run(20_000).unwrap();
//!     w.particles.position[0].dot(D::up())
//! }
//! // rests at r minus the static overlap m g / k (k: particle and wall springs in series)
//! assert!((settle::<D2>() - 0.01).abs() < 1e-3);
//! assert!((settle::<D3>() - 0.01).abs() < 1e-3);
//! ```
#![warn(missing_docs)]

pub mod bench_scene;
mod clumps;
mod config;
mod error;
mod fused;
mod kernels;
mod ledger;
mod machines;
mod mesh_kernel;
mod recorder;
mod simd;
mod team;
mod world;
mod world_machines;

pub use clumps::ClumpSet;
pub use config::WorldConfig;
pub use dem_broadphase::CellOrder;
pub use error::SimulationError;
pub use ledger::EnergyLedger;
pub use machines::{
    AxisConstraint, Body, BodyMotion, BodySample, Rope, Servo, ServoTarget, WallRef,
};
pub use recorder::{LoadSample, LoadSeries};
pub use world::{
    write_atomically, MachinesState, MeshWallState, Removal, WallContactState, World, WorldState,
    CHECKPOINT_VERSION,
};
pub use world_machines::DisplacementRatio;

pub use dem_broadphase;
pub use dem_clump;
pub use dem_contact;
pub use dem_core;
pub use dem_integrator;
pub use dem_walls;

/// The items most programs need.
pub mod prelude {
    pub use crate::{ClumpSet, EnergyLedger, SimulationError, World, WorldConfig};
    pub use dem_clump::{ClumpTemplate, MassMethod, MassProperties};
    pub use dem_contact::{ContactLaw, LinearSpringDashpot};
    pub use dem_core::prelude::*;
    pub use dem_integrator::LocalDamping;
    pub use dem_walls::{Wall, WallShape};
}
