//! dem-integrator: see the crate description.
#![warn(missing_docs)]
