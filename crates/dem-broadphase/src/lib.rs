//! dem-broadphase: see the crate description.
#![warn(missing_docs)]
