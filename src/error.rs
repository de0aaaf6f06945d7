//! Errors of a simulation.

use dem_core::{CoreError, ParticleId};
use thiserror::Error;

/// Why building or stepping a [`crate::World`] failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimulationError {
    /// A rejected input value (names the field and the value).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A rejected contact-law input.
    #[error(transparent)]
    Contact(#[from] dem_contact::ContactError),
    /// A rejected neighbour-search input.
    #[error(transparent)]
    Broadphase(#[from] dem_broadphase::BroadphaseError),
    /// A rejected time step or damping.
    #[error(transparent)]
    Integrator(#[from] dem_integrator::IntegratorError),
    /// A rejected wall.
    #[error(transparent)]
    Wall(#[from] dem_walls::WallError),
    /// A rejected clump template or mass-property request.
    #[error(transparent)]
    Clump(#[from] dem_clump::ClumpError),
    /// The state went non-finite. The particle arrays hold the last finite positions (the step
    /// stops before the velocities are updated with the bad force).
    #[error("non-finite {quantity} at step {step} on particle {particle:?}")]
    NonFinite {
        /// The step that produced it (0-based count of completed steps before it).
        step: u64,
        /// The particle.
        particle: ParticleId,
        /// What went non-finite (`force`, `torque`).
        quantity: &'static str,
    },
    /// An overlap above the allowed fraction of the smaller radius: the time step is too large
    /// or the particles were placed overlapping.
    #[error(
        "overlap {overlap:e} m at step {step} between particle {particle:?} and {other} exceeds \
         {limit_fraction} x the radius {radius:e} m"
    )]
    ExcessiveOverlap {
        /// The step.
        step: u64,
        /// One particle of the contact.
        particle: ParticleId,
        /// The other body (`particle N` or `wall N`).
        other: String,
        /// The overlap, m.
        overlap: f64,
        /// The smaller radius of the contact, m.
        radius: f64,
        /// The allowed fraction.
        limit_fraction: f64,
    },
    /// A checkpoint that cannot be read or does not fit the scene.
    #[error("bad checkpoint: {0}")]
    BadCheckpoint(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// A material id used by a particle or a wall that the table does not hold.
    #[error("{what} uses material {id}, but the table holds {count} materials")]
    UnknownMaterial {
        /// Which object.
        what: String,
        /// The id.
        id: u16,
        /// Table size.
        count: usize,
    },
}
