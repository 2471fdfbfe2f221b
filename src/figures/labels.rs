//! Axis labels with units, and the constraint limits a figure draws.

use crate::pareto::{column_label, column_unit, simple_limit};
use crate::rundir::RunDir;
use std::path::Path;

/// `name (unit)`; an aggregated column `<col>_mean` / `<col>_max` gets
/// `<col>`'s unit.
pub fn axis_label(name: &str) -> String {
    let base = ["_mean", "_max"]
        .iter()
        .find_map(|s| name.strip_suffix(s).filter(|b| column_unit(b).is_some()))
        .unwrap_or(name);
    match column_unit(base) {
        Some(unit) => format!("{name} ({unit})"),
        None => name.to_string(),
    }
}

/// `name — meaning (unit)` for output columns (a longer label for a
/// single plot), else [`axis_label`].
pub fn long_label(name: &str) -> String {
    if column_unit(name).is_some() && column_label(name).contains('—') {
        return column_label(name);
    }
    axis_label(name)
}

/// The simple limits (see [`crate::pareto::simple_limit`]) of the run's front selection,
/// if it is over the file `input`: `(column, value, label)`.
pub fn limits_of(run: &RunDir, input: &Path) -> Vec<(String, f64, String)> {
    let Some(sel) = &run.selection else {
        return Vec::new();
    };
    let over = run.front_input(sel);
    if !over.file_name().is_some_and(|name| input.ends_with(name)) {
        return Vec::new();
    }
    sel.constraints
        .iter()
        .filter_map(|nc| {
            let (col, v) = simple_limit(&nc.constraint, sel)?;
            Some((col, v, format!("{}: {}", nc.name, nc.constraint.text)))
        })
        .collect()
}
