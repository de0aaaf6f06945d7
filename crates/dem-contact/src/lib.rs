//! dem-contact: see the crate description.
#![warn(missing_docs)]

mod closed_form;
mod coulomb;
mod dashpot;
mod error;
mod law;
mod linear;

pub use closed_form::*;
pub use coulomb::CoulombCap;
pub use dashpot::{Dashpot, DashpotSpec};
pub use error::ContactError;
pub use law::{ContactInput, ContactLaw, ContactOutput};
pub use linear::{LinearHistory, LinearParams, LinearSpringDashpot};
