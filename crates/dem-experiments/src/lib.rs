//! dem-experiments: see the crate description.
#![warn(missing_docs)]
