//! dem-walls: see the crate description.
#![warn(missing_docs)]
