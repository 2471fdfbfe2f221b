//! Operating conditions: grid axes (road level, speed, ...) that are not
//! design variables. A study's `[conditions]` names them, with an optional
//! duty cycle; `designs.csv` then has one row per design (the other axes),
//! aggregated over the conditions (duty-weighted mean and maximum of every
//! output column).

mod designs;
mod spec;

pub use self::designs::*;
pub use self::spec::*;
