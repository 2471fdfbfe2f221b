//! Axis labels with units, and the constraint limits a figure draws.

use crate::expr::{Constraint, Expr};
use crate::pareto::{column_label, column_unit, Selection};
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

/// The column and value of a constraint's limit when it has the form
/// `column OP c`, `k * column OP c`, `column * k OP c` or `c OP column`,
/// `c` an expression of constants and `baseline.*` values.
pub fn simple_limit(c: &Constraint, selection: &Selection) -> Option<(String, f64)> {
    let constant = |e: &Expr| -> Option<f64> {
        if e.variables().iter().any(|v| !v.starts_with("baseline.")) {
            return None;
        }
        let v = e.eval(&|n: &str| selection.baseline_value(n.strip_prefix("baseline.")?));
        v.is_finite().then_some(v)
    };
    let scaled = |e: &Expr| -> Option<(String, f64)> {
        match e {
            Expr::Var(n) => Some((n.clone(), 1.0)),
            Expr::Binary(a, '*', b) => match (a.as_ref(), b.as_ref()) {
                (Expr::Var(n), Expr::Number(k)) | (Expr::Number(k), Expr::Var(n)) => {
                    Some((n.clone(), *k))
                }
                _ => None,
            },
            _ => None,
        }
    };
    let (col, k, value) = match (scaled(&c.lhs), constant(&c.rhs)) {
        (Some((n, k)), Some(v)) => (n, k, v),
        _ => {
            let (n, k) = scaled(&c.rhs)?;
            (n, k, constant(&c.lhs)?)
        }
    };
    (k != 0.0).then(|| (col, value / k))
}

/// The simple limits (see [`simple_limit`]) of the run's front selection,
/// if it is over the file `input`: `(column, value, label)`.
pub fn limits_of(run: &RunDir, input: &Path) -> Vec<(String, f64, String)> {
    let Some(sel) = &run.selection else {
        return Vec::new();
    };
    if !input.ends_with(&sel.input) {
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
