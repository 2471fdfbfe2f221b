//! Study files (TOML): schema, validation with key paths and lines, and the
//! design grid.

mod actuator;
pub mod error;
pub mod grid;
pub mod locator;
mod road;
mod schema;
pub mod spec;
pub mod vehicle;

pub use error::*;
pub use grid::*;
pub use locator::*;
pub use spec::*;
