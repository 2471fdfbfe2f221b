//! Study files (TOML): schema, validation with key paths and lines, and the
//! design grid.

pub mod error;
pub mod locator;
pub mod spec;
pub mod vehicle;

pub use error::*;
pub use locator::*;
pub use spec::*;
