//! Pictures: a small SVG chart writer, the overview of a run, and
//! `regenopt plot` for any other view of a results CSV.

mod chart;
mod labels;
mod overview;
mod plot;

pub use self::chart::*;
pub use self::labels::*;
pub use self::overview::*;
pub use self::plot::*;
