//! Errors of the walls crate.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected wall definition.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WallError {
    /// A field out of range (wraps the core validator's message).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A plane normal of zero length.
    #[error("invalid {field}: a zero-length vector has no direction")]
    ZeroLength {
        /// The field.
        field: &'static str,
    },
    /// A segment whose end points coincide.
    #[error("degenerate segment: a = b = {point:?}")]
    DegenerateSegment {
        /// The repeated point.
        point: Vec<f64>,
    },
}
