//! Warnings about a Pareto front: optima on the edge of the grid, and
//! constraints that exclude every row.
//!
//! **Grid boundary.** For the best front row in each objective and for the
//! knee, every design axis (a grid axis that is not an operating
//! condition) with at least two values is checked: a value equal to the
//! axis's largest grid value says "extend the axis above it", equal to the
//! smallest says "extend it below" — except a smallest value of 0 (a gain,
//! damping or resistance cannot go below zero). Refined rows lie off the
//! grid and are not checked.
//!
//! **Constraints.** Every constraint is evaluated on every stable row of
//! the file the front is over; the counts are shown in the report, and
//! when no row satisfies all of them the warning gives each constraint's
//! count of rows it excludes.

use super::warning::Warning;
use crate::figures::number;
use crate::rundir::RunDir;
use crate::table::{read_header_of, stream, Layout};
use std::collections::HashMap;

/// How many rows each constraint excludes.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintCounts {
    /// The file counted (`points.csv` or `designs.csv`).
    pub input: String,
    pub rows: usize,
    pub stable: usize,
    /// (name, text, stable rows failing it).
    pub failing: Vec<(String, String, usize)>,
    /// Stable rows satisfying every constraint.
    pub feasible: usize,
}

impl ConstraintCounts {
    /// The warning when nothing is feasible.
    pub fn warning(&self) -> Option<Warning> {
        if self.feasible > 0 || self.rows == 0 {
            return None;
        }
        if self.stable == 0 {
            return Some(Warning {
                kind: "constraints",
                text: format!(
                    "no stable row in {} ({} rows): the front is empty",
                    self.input, self.rows
                ),
            });
        }
        let each: Vec<String> = self
            .failing
            .iter()
            .map(|(n, t, k)| format!("{n} ({t}) excludes {k}"))
            .collect();
        Some(Warning {
            kind: "constraints",
            text: format!(
                "the constraints exclude every row: none of the {} stable rows of {} satisfies all of them; {} of {}",
                self.stable,
                self.input,
                each.join(", "),
                self.stable
            ),
        })
    }
}

/// Per-constraint counts over the run's front input, if it has a front
/// selection with constraints.
pub fn constraint_counts(run: &RunDir) -> Result<Option<ConstraintCounts>, String> {
    let Some(sel) = &run.selection else {
        return Ok(None);
    };
    if sel.constraints.is_empty() {
        return Ok(None);
    }
    let input = run.front_input(sel);
    if !input.exists() {
        return Ok(None);
    }
    let header = read_header_of(&input)?;
    let index: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    let stable_col = Layout::of(&header).stable;
    let mut c = ConstraintCounts {
        input: sel.input.clone(),
        rows: 0,
        stable: 0,
        failing: sel
            .constraints
            .iter()
            .map(|nc| (nc.name.clone(), nc.constraint.text.clone(), 0))
            .collect(),
        feasible: 0,
    };
    stream(&input, &[], |row| {
        c.rows += 1;
        if stable_col.is_some_and(|s| !row.is_true(s)) {
            return;
        }
        c.stable += 1;
        let look = |n: &str| -> Option<f64> {
            if let Some(&i) = index.get(n) {
                let v = row.value(i);
                return v.is_finite().then_some(v);
            }
            sel.baseline_value(n.strip_prefix("baseline.")?)
        };
        let mut all = true;
        for (k, nc) in sel.constraints.iter().enumerate() {
            if !nc.constraint.holds(&look) {
                c.failing[k].2 += 1;
                all = false;
            }
        }
        c.feasible += usize::from(all);
    })?;
    Ok(Some(c))
}

/// Grid-boundary warnings for the front's optima and knee.
pub fn boundary_warnings(run: &RunDir) -> Result<Vec<Warning>, String> {
    let (Some(sel), Some(front)) = (&run.selection, &run.front) else {
        return Ok(Vec::new());
    };
    if front.is_empty() {
        return Ok(Vec::new());
    }
    let conditions: Vec<String> = run
        .conditions
        .as_ref()
        .map(|c| c.condition_axes().iter().map(|s| s.to_string()).collect())
        .unwrap_or_default();
    let axes: Vec<&String> = sel
        .design_columns
        .iter()
        .filter(|a| !conditions.contains(a) && front.column(a).is_some())
        .collect();
    // The grid range of each axis, from the file the front is over.
    let input = run.front_input(sel);
    let header = read_header_of(&input)?;
    let cols: Vec<Option<usize>> = axes
        .iter()
        .map(|a| header.iter().position(|h| h == *a))
        .collect();
    let mut range = vec![[f64::INFINITY, f64::NEG_INFINITY]; axes.len()];
    let mut two = vec![false; axes.len()];
    let wanted: Vec<usize> = cols.iter().flatten().copied().collect();
    stream(&input, &wanted, |row| {
        for (k, c) in cols.iter().enumerate() {
            if let Some(c) = c {
                let x = row.value(*c);
                if x.is_finite() {
                    two[k] |= range[k][0].is_finite() && x != range[k][0];
                    range[k] = [range[k][0].min(x), range[k][1].max(x)];
                }
            }
        }
    })?;
    let mut candidates: Vec<(String, usize)> = Vec::new();
    for (j, o) in sel.objectives.iter().enumerate() {
        if let Some(i) = run.best(j) {
            let verb = if o.sense == crate::pareto::Sense::Minimize {
                "lowest"
            } else {
                "highest"
            };
            candidates.push((format!("the {verb} {}", o.column), i));
        }
    }
    if let Some(i) = run.knee() {
        candidates.push(("the knee".into(), i));
    }
    let refined = front.column("refined");
    // (axis, upper?) -> which optima.
    let mut hits: Vec<((usize, bool), Vec<String>)> = Vec::new();
    for (what, i) in candidates {
        if refined.is_some_and(|c| front.cells[i][c] == "true") {
            continue;
        }
        for (k, a) in axes.iter().enumerate() {
            let Some(v) = front.get(i, a) else { continue };
            if !two[k] {
                continue;
            }
            let key = if v == range[k][1] {
                (k, true)
            } else if v == range[k][0] && v != 0.0 {
                (k, false)
            } else {
                continue;
            };
            match hits.iter_mut().find(|h| h.0 == key) {
                Some(h) => h.1.push(what.clone()),
                None => hits.push((key, vec![what.clone()])),
            }
        }
    }
    Ok(hits
        .into_iter()
        .map(|((k, upper), whats)| {
            let [lo, hi] = range[k];
            let (end, value, dir) = if upper { ("upper", hi, "above") } else { ("lower", lo, "below") };
            let verb = if whats.len() == 1 { "lies" } else { "lie" };
            Warning {
                kind: "grid-boundary",
                text: format!(
                    "{} {verb} at {} = {}, the {end} end of its grid ({} … {}): extend the axis {dir} {} (the optimum may lie beyond it)",
                    join_and(&whats),
                    axes[k],
                    number(value, 6),
                    number(lo, 6),
                    number(hi, 6),
                    number(value, 6)
                ),
            }
        })
        .collect())
}

fn join_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        _ => format!(
            "{} and {}",
            items[..items.len() - 1].join(", "),
            items[items.len() - 1]
        ),
    }
}
