//! dem-clump: see the crate description.
#![warn(missing_docs)]
