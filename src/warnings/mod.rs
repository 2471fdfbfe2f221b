//! Warnings an engineer needs, from the files of a result directory: an
//! optimum on the edge of the grid, tire lift-off, constraints that exclude
//! everything, a schedule whose refinement gives away much of a band's
//! optimum. `run`, `merge` and `schedule` print them after their summary;
//! `regenopt report` shows them.

mod collect;
mod front;
mod liftoff;
mod schedule;
mod warning;

pub use self::collect::*;
pub use self::front::*;
pub use self::liftoff::*;
pub use self::schedule::*;
pub use self::warning::*;
