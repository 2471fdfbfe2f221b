//! The schedule's refinement loss per band: how much of each band's own
//! optimum `J*_b` the smooth, rate-limited schedule gives away,
//! `loss_b = sign · (J_b(R_b) − J*_b) / |J*_b|` (sign +1 to minimise, −1 to
//! maximise, so a positive loss is worse), written by `regenopt schedule`
//! to `DIR/schedule_loss.csv` and flagged above
//! [`SCHEDULE_LOSS_THRESHOLD`] (10 %).

use super::warning::Warning;
use crate::figures::number;
use crate::output::{push_f64, write_atomic};
use crate::schedule::{BandOutcome, Schedule};
use crate::table::Table;
use std::path::Path;

/// Fraction of a band's optimum the refinement may give away before it is
/// flagged.
pub const SCHEDULE_LOSS_THRESHOLD: f64 = 0.10;

/// The loss file's name.
pub const SCHEDULE_LOSS_FILE: &str = "schedule_loss.csv";

/// `(speed, road, band, J*_b, J_b at the refined R, loss)` per feasible band
/// (the loss NaN where the goal needs values the schedule does not keep,
/// such as `baseline.*`).
pub fn schedule_losses(s: &Schedule) -> Vec<(f64, String, [f64; 2], f64, f64, f64)> {
    let goal = &s.spec.goal;
    let mut out = Vec::new();
    for g in &s.groups {
        for row in &g.rows {
            let (BandOutcome::Feasible(opt), Some(r)) = (&row.outcome, &row.refined) else {
                continue;
            };
            let look = |n: &str| {
                if n == s.spec.variable.path {
                    Some(r.load_resistance)
                } else if n == s.spec.second_path() {
                    Some(r.other)
                } else {
                    r.outputs.get(n)
                }
            };
            let j = goal.expr.eval(&look);
            let loss = goal.sign() * (j - opt.objective) / opt.objective.abs();
            out.push((g.speed, g.road.clone(), row.band, opt.objective, j, loss));
        }
    }
    out
}

/// Writes `DIR/schedule_loss.csv` atomically.
pub fn write_schedule_losses(dir: &Path, s: &Schedule) -> Result<(), String> {
    let mut out = format!(
        "speed,road,band_lo_hz,band_hi_hz,{g}_band_opt,{g}_refined,loss_fraction\n",
        g = sanitize(&s.spec.goal.text)
    )
    .into_bytes();
    for (speed, road, band, opt, j, loss) in schedule_losses(s) {
        push_f64(&mut out, speed);
        out.push(b',');
        out.extend_from_slice(road.replace(',', ";").as_bytes());
        for v in [band[0], band[1], opt, j, loss] {
            out.push(b',');
            push_f64(&mut out, v);
        }
        out.push(b'\n');
    }
    let path = dir.join(SCHEDULE_LOSS_FILE);
    write_atomic(&path, &out).map_err(|e| format!("{}: {e}", path.display()))
}

/// A goal's text as a column-name part.
fn sanitize(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Warnings for the bands of `schedule_loss.csv` that lose more than
/// [`SCHEDULE_LOSS_THRESHOLD`].
pub fn loss_warnings(t: &Table) -> Vec<Warning> {
    let Some(loss) = t.column("loss_fraction") else {
        return Vec::new();
    };
    let bad: Vec<String> = (0..t.len())
        .filter(|&i| t.values[i][loss] > SCHEDULE_LOSS_THRESHOLD)
        .map(|i| {
            format!(
                "{}–{} Hz at {} m/s on {}: {:.1} %",
                t.cells[i][2],
                t.cells[i][3],
                t.cells[i][0],
                t.cells[i][1],
                100.0 * t.values[i][loss]
            )
        })
        .collect();
    if bad.is_empty() {
        return Vec::new();
    }
    vec![Warning {
        kind: "schedule-loss",
        text: format!(
            "the refined schedule gives away more than {} % of the per-band optimum's objective in {} band(s): {} (raise curvature_floor or max_step, or lower smoothing, to hold them closer)",
            number(100.0 * SCHEDULE_LOSS_THRESHOLD, 3),
            bad.len(),
            bad.join("; ")
        ),
    }]
}
