//! Errors of the clump crate.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected clump input or an impossible request. Every variant names the field and value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ClumpError {
    /// A field out of range (wraps the core validator's message).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A template without members, or with offsets and radii of different lengths.
    #[error("invalid clump template `{name}`: {reason}")]
    InvalidTemplate {
        /// The template's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A malformed distribution (fractions, sieve sizes, passing fractions).
    #[error("invalid {field}: {reason}")]
    InvalidDistribution {
        /// Which field.
        field: &'static str,
        /// What is wrong, with the values.
        reason: String,
    },
    /// The container cannot take the requested sample.
    #[error(
        "container too small: placed {placed} of {requested} clumps after {attempts} attempts \
         for the next one (container volume {container_volume:e} m^3, solids placed \
         {placed_volume:e} m^3); enlarge the container or lower the count or mass"
    )]
    ContainerTooSmall {
        /// Clumps placed before giving up.
        placed: usize,
        /// Clumps requested (or the running estimate, for a mass target).
        requested: usize,
        /// Random positions tried for the clump that did not fit.
        attempts: usize,
        /// Container volume, m^3 (2D: area x depth).
        container_volume: f64,
        /// Volume of the clumps placed, m^3.
        placed_volume: f64,
    },
    /// The analytic torque-free solution needs distinct principal moments.
    #[error("analytic Euler solution: {reason}")]
    EulerSolution {
        /// Why.
        reason: String,
    },
}
