//! dem-contact: see the crate description.
#![warn(missing_docs)]
