//! Errors of the integrator.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected time-stepping input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegratorError {
    /// A field out of range (wraps the core validator's message).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The requested time step exceeds the stable limit of the scene.
    #[error("time step dt = {dt:e} s is above the stable limit {limit:e} s ({reason})")]
    UnstableTimeStep {
        /// The requested step, s.
        dt: f64,
        /// The stable limit, s.
        limit: f64,
        /// Which contact or estimate sets the limit.
        reason: String,
    },
}
