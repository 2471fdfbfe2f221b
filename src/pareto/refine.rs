//! Refinement beyond the grid: Nelder–Mead from well-spread front points
//! over the continuous design axes.

use super::front_csv::{parse_number, FrontResult, FrontRow};
use super::nondominated::FrontSet;
use super::objective::Sense;
use super::selection::Selection;
use super::summary::RefineStats;

use crate::optim::{self, axis_simplex};
use crate::output::push_f64;
use crate::response::{Evaluation, Evaluator, Outputs};
use crate::study::Study;
use std::cell::RefCell;

/// A continuous design variable: a grid axis between its extreme values.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineAxis {
    /// Dotted parameter path (the grid column).
    pub key: String,
    pub lo: f64,
    pub hi: f64,
    /// Searched in ln(x): a log range, or positive values spanning > 1 decade.
    pub log: bool,
    /// One grid step in normalised coordinates.
    pub step: f64,
}

/// The continuous search space of a study: its axes with more than one value.
pub fn refine_axes(study: &Study) -> Vec<RefineAxis> {
    study
        .axes
        .iter()
        .filter_map(|a| {
            let lo = a.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi <= lo || hi.is_nan() || lo.is_nan() {
                return None;
            }
            let mut sorted = a.values.clone();
            sorted.sort_by(f64::total_cmp);
            sorted.dedup();
            let geometric = sorted.len() >= 3 && lo > 0.0 && {
                let r0 = sorted[1] / sorted[0];
                let d0 = sorted[1] - sorted[0];
                let ratios = sorted
                    .windows(2)
                    .all(|w| ((w[1] / w[0]) / r0 - 1.0).abs() < 1e-9);
                let diffs = sorted
                    .windows(2)
                    .all(|w| ((w[1] - w[0]) / d0 - 1.0).abs() < 1e-9);
                ratios && !diffs
            };
            let log = lo > 0.0 && (geometric || hi / lo > 10.0);
            Some(RefineAxis {
                key: a.key.clone(),
                lo,
                hi,
                log,
                step: 1.0 / (sorted.len() - 1) as f64,
            })
        })
        .collect()
}

impl RefineAxis {
    fn to_x(&self, u: f64) -> f64 {
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }

    fn to_u(&self, x: f64) -> f64 {
        if self.log {
            (x.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (x - self.lo) / (self.hi - self.lo)
        }
    }
}

/// The result of refining one front point.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// The front row it started from.
    pub start_id: u64,
    /// Start objective values (as written).
    pub start_objectives: Vec<f64>,
    /// The refined row, if a feasible design that dominates the start was
    /// found (`refined = true`, id assigned by [`apply_refinements`]).
    pub row: Option<FrontRow>,
    /// Why the search ended: "improved (...)" or why not, with argmin's
    /// termination reason of the last Nelder-Mead run.
    pub stop: String,
}

/// Up to `k` well-spread rows of a front: the best in the first objective,
/// then repeatedly the row farthest (in objectives scaled to [0, 1] over
/// the front) from those already taken.
pub fn spread_points(rows: &[FrontRow], senses: &[Sense], k: usize) -> Vec<usize> {
    let n = rows.len();
    if k >= n {
        return (0..n).collect();
    }
    let m = senses.len();
    let (mut lo, mut hi) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
    for r in rows {
        for j in 0..m {
            lo[j] = lo[j].min(r.objectives[j]);
            hi[j] = hi[j].max(r.objectives[j]);
        }
    }
    let scaled: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            (0..m)
                .map(|j| {
                    let s = hi[j] - lo[j];
                    if s > 0.0 {
                        (r.objectives[j] - lo[j]) / s
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let d2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut taken = vec![0usize];
    let mut nearest: Vec<f64> = scaled.iter().map(|s| d2(s, &scaled[0])).collect();
    while taken.len() < k {
        let mut best = 0;
        for i in 1..n {
            if nearest[i] > nearest[best] {
                best = i;
            }
        }
        if nearest[best] <= 0.0 {
            break;
        }
        taken.push(best);
        for i in 0..n {
            nearest[i] = nearest[i].min(d2(&scaled[i], &scaled[best]));
        }
    }
    taken.sort_unstable();
    taken
}

/// One ε-constraint problem: minimise the first objective over the
/// normalised design box, holding the other objectives at least as good as
/// the start's and every constraint satisfied.
struct Problem<'a> {
    study: &'a Study,
    selection: &'a Selection,
    axes: &'a [RefineAxis],
    start_u: Vec<f64>,
    start_x: Vec<f64>,
    /// Start objectives, minimisation form.
    start_f: Vec<f64>,
    scales: Vec<f64>,
    evaluator: RefCell<Evaluator>,
    /// Penalised (true) or extreme-barrier (false) cost.
    penalised: std::cell::Cell<bool>,
    /// The best feasible point evaluated so far that improves the first
    /// objective: (scaled first objective, normalised coordinates).
    best: RefCell<Option<(f64, Vec<f64>)>>,
}

/// Weight of the scaled violations in the penalised cost.
const PENALTY: f64 = 100.0;
/// Safety margin of the penalised cost (scaled units), so that its
/// minimiser is strictly feasible rather than a hair outside.
const MARGIN: f64 = 1e-7;

/// A design evaluated for refinement.
struct Trial {
    x: Vec<f64>,
    outputs: Outputs,
    /// Objectives, minimisation form.
    f: Vec<f64>,
    /// Sum of scaled constraint and ε violations (0 = feasible).
    violation: f64,
    /// The same with every bound tightened by [`MARGIN`].
    tight: f64,
}

impl Problem<'_> {
    fn x_of(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.axes)
            .enumerate()
            .map(|(i, (&ui, a))| {
                if ui == self.start_u[i] {
                    self.start_x[i]
                } else if ui <= 0.0 {
                    a.lo
                } else if ui >= 1.0 {
                    a.hi
                } else {
                    a.to_x(ui).clamp(a.lo, a.hi)
                }
            })
            .collect()
    }

    fn evaluate(&self, x: &[f64]) -> Option<Trial> {
        let mut design = self.study.base;
        // Fixed axes (one value) are at the base or their single value.
        for axis in &self.study.axes {
            if !self.axes.iter().any(|a| a.key == axis.key) {
                design = design.with(&axis.key, axis.values[0]).ok()?;
            }
        }
        for (a, &v) in self.axes.iter().zip(x) {
            design = design.with(&a.key, v).ok()?;
        }
        let outputs = match design.evaluate_with(&mut self.evaluator.borrow_mut()) {
            Evaluation::Stable(o) => o,
            _ => return None,
        };
        let lookup = |name: &str| -> Option<f64> {
            if let Some(v) = outputs.get(name) {
                return v.is_finite().then_some(v);
            }
            if let Some(rest) = name.strip_prefix("baseline.") {
                if !self.study.axes.iter().any(|a| a.key == name) {
                    return self.selection.baseline_value(rest);
                }
            }
            design.get(name)
        };
        let mut f = Vec::with_capacity(self.start_f.len());
        for o in &self.selection.objectives {
            let v = lookup(&o.column)?;
            f.push(o.sense.to_min(v));
        }
        let (mut violation, mut tight) = (0.0, 0.0);
        for c in &self.selection.constraints {
            let slack = c.constraint.slack(&lookup);
            let size = c.constraint.lhs.eval(&lookup).abs() + c.constraint.rhs.eval(&lookup).abs();
            let v = if slack.is_nan() {
                1.0
            } else {
                -slack / size.max(1e-300)
            };
            if slack.is_nan() || slack < 0.0 {
                violation += v;
            }
            tight += (v + MARGIN).max(0.0);
        }
        for ((fj, start), scale) in f.iter().zip(&self.start_f).zip(&self.scales).skip(1) {
            let v = (fj - start) / scale;
            if fj > start {
                violation += v;
            }
            tight += (v + MARGIN).max(0.0);
        }
        Some(Trial {
            x: x.to_vec(),
            outputs,
            f,
            violation,
            tight,
        })
    }

    /// Cost of normalised coordinates `u`: penalised, the scaled first
    /// objective plus [`PENALTY`] times the tightened violations; as an
    /// extreme barrier, the scaled first objective when feasible and more
    /// than the start's otherwise. Every feasible point that improves the
    /// first objective is recorded in `best`.
    fn cost_of(&self, u: &[f64]) -> f64 {
        let start = self.start_f[0] / self.scales[0];
        let outside: f64 = u.iter().map(|&v| (-v).max(0.0) + (v - 1.0).max(0.0)).sum();
        if outside > 0.0 {
            return start + 1e3 * (1.0 + outside);
        }
        let Some(t) = self.evaluate(&self.x_of(u)) else {
            return start + 1e7;
        };
        let f0 = t.f[0] / self.scales[0];
        if t.violation == 0.0 && t.f[0] <= self.start_f[0] {
            let mut best = self.best.borrow_mut();
            if best.as_ref().is_none_or(|(b, _)| f0 < *b) && t.f[0] < self.start_f[0] {
                *best = Some((f0, u.to_vec()));
            }
        }
        if self.penalised.get() {
            f0 + PENALTY * t.tight.min(1e6)
        } else if t.violation == 0.0 {
            f0
        } else {
            start + 1.0 + t.violation.min(1e6)
        }
    }
}

/// Nelder–Mead on `problem` from `start` (normalised coordinates, the
/// simplex stepping back at the box's upper edge). Returns the best point
/// and why argmin stopped; on an argmin error, `start` and the error.
fn nelder_mead(
    problem: &Problem<'_>,
    start: &[f64],
    step: &[f64],
    iters: u64,
) -> (Vec<f64>, String) {
    let simplex = axis_simplex(start, step, Some(1.0));
    match optim::nelder_mead(|u| Ok(problem.cost_of(u)), simplex, iters) {
        Ok(m) => (m.param, m.stop),
        Err(e) => (start.to_vec(), e),
    }
}

/// Refines up to `k` well-spread front rows of a run of `study`: each by an
/// ε-constraint solve (Nelder–Mead in the continuous box of the grid's
/// axes, log-scaled where the grid is), keeping a result only if it is
/// feasible and dominates its start (equal is no improvement). Deterministic
/// and parallel over the starts.
pub fn refine_front(
    study: &Study,
    selection: &Selection,
    result: &FrontResult,
    k: usize,
) -> Vec<Refinement> {
    use rayon::prelude::*;
    let axes = refine_axes(study);
    if axes.is_empty() || k == 0 || result.rows.is_empty() {
        return Vec::new();
    }
    let senses: Vec<Sense> = selection.objectives.iter().map(|o| o.sense).collect();
    let m = senses.len();
    let mut scales = vec![0.0; m];
    for (j, s) in scales.iter_mut().enumerate() {
        let vals = result
            .rows
            .iter()
            .map(|r| senses[j].to_min(r.objectives[j]));
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let typical = result.rows[0].objectives[j].abs();
        *s = if hi > lo {
            hi - lo
        } else if typical > 0.0 {
            typical
        } else {
            1.0
        };
    }
    let starts = spread_points(&result.rows, &senses, k);
    let header = &result.header;
    starts
        .par_iter()
        .map(|&i| {
            let row = &result.rows[i];
            let start_f: Vec<f64> = (0..m)
                .map(|j| senses[j].to_min(row.objectives[j]))
                .collect();
            let none = Refinement {
                start_id: row.id,
                start_objectives: row.objectives.clone(),
                row: None,
                stop: "the start has no value on a design axis".to_string(),
            };
            let Some(start_x) = axes
                .iter()
                .map(|a| result.value(row, &a.key))
                .collect::<Option<Vec<f64>>>()
            else {
                return none;
            };
            let problem = Problem {
                study,
                selection,
                axes: &axes,
                start_u: axes.iter().zip(&start_x).map(|(a, &x)| a.to_u(x)).collect(),
                start_x: start_x.clone(),
                start_f: start_f.clone(),
                scales: scales.clone(),
                evaluator: RefCell::new(Evaluator::with_options(study.options)),
                penalised: std::cell::Cell::new(true),
                best: RefCell::new(None),
            };
            let d = axes.len() as u64;
            let step = |shrink: f64| -> Vec<f64> { axes.iter().map(|a| a.step * shrink).collect() };
            // Penalised search from the start (which sits on every
            // ε-bound at once), then a barrier polish from the best
            // feasible point found; the result is the best feasible point
            // ever evaluated.
            let mut u = problem.start_u.clone();
            let mut stop = String::new();
            for shrink in [1.0, 0.25] {
                (u, stop) = nelder_mead(&problem, &u, &step(shrink), 80 * d + 80);
            }
            problem.penalised.set(false);
            for shrink in [0.25, 0.0625] {
                let Some((_, from)) = problem.best.borrow().clone() else {
                    break;
                };
                stop = nelder_mead(&problem, &from, &step(shrink), 60 * d + 60).1;
            }
            let none = Refinement {
                stop: format!("no feasible improvement (Nelder-Mead: {stop})"),
                ..none
            };
            let Some((_, u)) = problem.best.borrow().clone() else {
                return none;
            };
            let x = problem.x_of(&u);
            let Some(trial) = problem.evaluate(&x) else {
                return none;
            };
            let dominates_or_equals = trial.f.iter().zip(&start_f).all(|(a, b)| a <= b);
            let better = trial.f.iter().zip(&start_f).any(|(a, b)| a < b);
            let in_box = x.iter().zip(&axes).all(|(v, a)| *v >= a.lo && *v <= a.hi);
            if trial.violation > 0.0 || !dominates_or_equals || !better || !in_box {
                return none;
            }
            let record = refined_record(header, &axes, &trial);
            let objectives = selection
                .objectives
                .iter()
                .map(|o| {
                    let c = header.iter().position(|h| h == &o.column);
                    c.and_then(|c| record.get(c))
                        .and_then(parse_number)
                        .unwrap_or(f64::NAN)
                })
                .collect();
            Refinement {
                start_id: row.id,
                start_objectives: row.objectives.clone(),
                row: Some(FrontRow {
                    id: 0,
                    record,
                    objectives,
                    refined: true,
                }),
                stop: format!("improved (Nelder-Mead: {stop})"),
            }
        })
        .collect()
}

/// The CSV fields of a refined design under `header` (a points.csv header).
fn refined_record(header: &[String], axes: &[RefineAxis], trial: &Trial) -> csv::ByteRecord {
    let mut rec = csv::ByteRecord::new();
    let mut buf = Vec::new();
    for h in header {
        buf.clear();
        if h == "stable" {
            buf.extend_from_slice(b"true");
        } else if h == "status" {
            buf.extend_from_slice(b"ok");
        } else if let Some(i) = axes.iter().position(|a| &a.key == h) {
            push_f64(&mut buf, trial.x[i]);
        } else if let Some(v) = trial.outputs.get(h) {
            push_f64(&mut buf, v);
        }
        rec.push_field(&buf);
    }
    rec
}

/// Adds the refined rows to the front (ids after the last input row, so an
/// exact tie keeps the grid row), re-filters it and marks the output as
/// having a `refined` column.
pub fn apply_refinements(
    result: &mut FrontResult,
    selection: &Selection,
    refinements: &[Refinement],
) -> RefineStats {
    let senses: Vec<Sense> = selection.objectives.iter().map(|o| o.sense).collect();
    let k = senses.len();
    let mut set: FrontSet<FrontRow> = FrontSet::new(k);
    let mut minform = vec![0.0; k];
    let first_refined_id = result.counts.rows;
    let extra = refinements
        .iter()
        .filter_map(|r| r.row.clone())
        .zip(first_refined_id..)
        .map(|(row, id)| FrontRow { id, ..row });
    let rows = std::mem::take(&mut result.rows);
    for row in rows.into_iter().chain(extra) {
        for (m, (v, s)) in minform.iter_mut().zip(row.objectives.iter().zip(&senses)) {
            *m = s.to_min(*v);
        }
        let id = row.id;
        set.push(&minform, id, row);
    }
    set.reduce();
    result.rows = set.into_items();
    result.refined_column = true;
    let mut unimproved: Vec<(String, usize)> = Vec::new();
    for r in refinements.iter().filter(|r| r.row.is_none()) {
        match unimproved.iter_mut().find(|(why, _)| *why == r.stop) {
            Some((_, count)) => *count += 1,
            None => unimproved.push((r.stop.clone(), 1)),
        }
    }
    RefineStats {
        starts: refinements.len(),
        improved: refinements.iter().filter(|r| r.row.is_some()).count(),
        on_front: result.rows.iter().filter(|r| r.refined).count(),
        unimproved,
    }
}
