//! dem: facade.
#![warn(missing_docs)]
