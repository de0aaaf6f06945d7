//! Errors of the core crate.

use thiserror::Error;

/// A rejected input or an impossible combination. Every variant names the field and the value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A scalar input outside its allowed range.
    #[error("invalid {field} = {value}: {requirement}")]
    InvalidParameter {
        /// The name of the field, as the user knows it (`radius`, `density`, ...).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// A vector input with a non-finite component.
    #[error("invalid {field} = {value:?}: every component must be finite")]
    NonFiniteVector {
        /// The name of the field.
        field: &'static str,
        /// The rejected components.
        value: Vec<f64>,
    },
    /// A material id that the table does not hold.
    #[error("unknown material id {id} (the table holds {count} materials)")]
    UnknownMaterial {
        /// The id asked for.
        id: u16,
        /// How many materials there are.
        count: usize,
    },
    /// More materials than a `MaterialId` can address.
    #[error("too many materials: at most {max}")]
    TooManyMaterials {
        /// The limit.
        max: usize,
    },
}
