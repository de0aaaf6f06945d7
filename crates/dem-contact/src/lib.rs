//! dem-contact: see the crate description.
#![warn(missing_docs)]

mod closed_form;
mod coulomb;
mod dashpot;
mod error;
mod hertz;
mod law;
mod linear;
mod rolling;

pub use closed_form::*;
pub use coulomb::CoulombCap;
pub use dashpot::{Dashpot, DashpotSpec};
pub use error::ContactError;
pub use hertz::{effective_shear_modulus, effective_youngs_modulus, HertzHistory, HertzMindlin, HertzParams};
pub use law::{ContactInput, ContactLaw, ContactOutput};
pub use linear::{LinearHistory, LinearParams, LinearSpringDashpot};
pub use rolling::{RollingParams, RollingResistance};
