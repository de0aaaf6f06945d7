//! Errors of the contact crate.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected contact parameter. Every variant names the field and the value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContactError {
    /// A field outside its range (stiffness <= 0, friction < 0, restitution outside (0, 1],
    /// Poisson's ratio outside (-1, 0.5), a NaN, ...), reported by the `dem_core` validators.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// [`DashpotSpec::PairRestitution`](crate::DashpotSpec::PairRestitution) was used where no
    /// material pair is known (the `direct` constructors): give the restitution explicitly.
    #[error(
        "invalid damping = DashpotSpec::PairRestitution: no material pair here, \
         use DashpotSpec::Restitution(e) with directly given parameters"
    )]
    PairRestitutionUnavailable,
}
