//! Tire lift-off: the probability that the dynamic tire load pulls the
//! tire off the road, `P(F_dyn < −F_static)`. For the Gaussian stationary
//! response with `tire_load_ratio = σ(F_dyn)/F_static` it is
//! `Φ(−1/tire_load_ratio)`; the column `liftoff_probability` is used when
//! the file has it (`liftoff_probability_max`, or `tire_load_ratio_max`,
//! in `designs.csv`: the worst condition).
//!
//! Flagged above [`LIFTOFF_THRESHOLD`] = 1.35·10⁻³ = Φ(−3), the usual
//! road-holding limit `tire_load_ratio ≤ 1/3` (the dynamic load stays
//! within 3σ of the static load): the tire leaves the road more than
//! 0.135 % of the time, so a design that meets that limit is never flagged. Checked over the
//! Pareto front when there is one (the designs one would build), else over
//! every stable row.

use super::warning::Warning;
use crate::figures::number;
use crate::response::{liftoff, Distribution};
use crate::rundir::RunDir;
use crate::table::{stream, Layout};

/// Probability of lift-off above which a design is flagged: Φ(−3)
/// rounded up, i.e. `tire_load_ratio` > 1/3 (0.33337).
pub const LIFTOFF_THRESHOLD: f64 = 1.35e-3;

/// Which column gives the lift-off probability of a header: its index and
/// whether it is a probability (else a tire load ratio).
pub fn liftoff_column(header: &[String]) -> Option<(usize, bool)> {
    let find = |n: &str| header.iter().position(|h| h == n);
    find("liftoff_probability")
        .or_else(|| find("liftoff_probability_max"))
        .map(|i| (i, true))
        .or_else(|| {
            find("tire_load_ratio")
                .or_else(|| find("tire_load_ratio_max"))
                .map(|i| (i, false))
        })
}

/// The lift-off warning: over the front if there is one, else over every
/// stable row of the run's main file.
pub fn liftoff_warning(run: &RunDir) -> Result<Option<Warning>, String> {
    let mut flagged = 0usize;
    let mut total = 0usize;
    let mut worst: Option<(f64, String)> = None;
    // One row: `v` its lift-off column's value (`col` of `header`, a
    // probability if `is_p`), `cells` its cells' text.
    let mut visit =
        |header: &[String], (col, is_p): (usize, bool), v: f64, cells: &dyn Fn(usize) -> String| {
            if !v.is_finite() {
                return;
            }
            total += 1;
            // The written column's own formula when only the ratio is there.
            let p = if is_p {
                v
            } else {
                liftoff(v, Distribution::Gaussian)
            };
            if p > LIFTOFF_THRESHOLD {
                flagged += 1;
                if worst.as_ref().is_none_or(|(w, _)| p > *w) {
                    let layout = Layout::of(header);
                    let at: Vec<String> = layout
                        .axes
                        .iter()
                        .map(|&a| format!("{}={}", header[a], cells(a)))
                        .collect();
                    worst = Some((
                        p,
                        format!("{}={} at {}", header[col], number(v, 4), at.join(" ")),
                    ));
                }
            }
        };
    let what = if let Some(front) = &run.front {
        if let Some(column) = liftoff_column(&front.header) {
            for i in 0..front.len() {
                let cells = |c: usize| front.cells[i][c].clone();
                visit(&front.header, column, front.values[i][column.0], &cells);
            }
        }
        "front designs"
    } else {
        let input = run.main_input();
        let header = crate::table::read_header_of(&input)?;
        let stable = Layout::of(&header).stable;
        if let Some(column) = liftoff_column(&header) {
            stream(&input, &[column.0], |row| {
                if stable.is_some_and(|s| !row.is_true(s)) {
                    return;
                }
                let cells = |c: usize| String::from_utf8_lossy(&row.text(c)).into_owned();
                visit(&header, column, row.value(column.0), &cells);
            })?;
        }
        "stable rows"
    };
    Ok(worst.map(|(p, at)| Warning {
        kind: "liftoff",
        text: format!(
            "tire lift-off: {flagged} of {total} {what} have P(dynamic tire load < -static load) > {LIFTOFF_THRESHOLD} (worst P = {}, {at})",
            number(p, 3)
        ),
    }))
}
