//! Every warning about a result directory.

use super::front::{boundary_warnings, constraint_counts};
use super::liftoff::liftoff_warning;
use super::schedule::loss_warnings;
use super::warning::Warning;
use crate::rundir::RunDir;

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
