//! Warnings an engineer needs, from the files of a result directory: an
//! optimum on the edge of the grid, tire lift-off, constraints that exclude
//! everything, a schedule whose refinement gives away much of a band's
//! optimum. `run`, `merge` and `schedule` print them after their summary;
//! `regenopt report` shows them.

mod front;
mod liftoff;
mod schedule;

pub use self::front::*;
pub use self::liftoff::*;
pub use self::schedule::*;

use crate::rundir::RunDir;
use std::fmt;

/// One warning.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// `grid-boundary`, `liftoff`, `constraints`, `schedule-loss`.
    pub kind: &'static str,
    pub text: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "warning [{}]: {}", self.kind, self.text)
    }
}

/// Every warning about the result directory `run`.
pub fn warnings(run: &RunDir) -> Result<Vec<Warning>, String> {
    let mut out = Vec::new();
    let input = run.main_input();
    if input.exists() {
        let counts = constraint_counts(run)?;
        if let Some(c) = &counts {
            out.extend(c.warning());
        }
        out.extend(boundary_warnings(run)?);
        out.extend(liftoff_warning(run)?);
    }
    if let Some(t) = &run.schedule_loss {
        out.extend(loss_warnings(t));
    }
    Ok(out)
}
