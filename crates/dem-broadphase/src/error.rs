//! Errors of the broad phase.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected broad-phase input. Every variant names the field and the value.
///
/// Mismatched slice lengths and out-of-range indices are programming errors, not user input:
/// they panic (see the `# Panics` sections) rather than appear here.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BroadphaseError {
    /// A scalar input (skin, cell size) outside its range, reported by a `dem_core` validator.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A saved state (from a checkpoint file) that is inconsistent.
    #[error("bad neighbour-list state: {0}")]
    BadState(String),
}
