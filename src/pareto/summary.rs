//! The end-of-command summary of a front (counts, extremes, knee).

use super::front_csv::{Counts, FrontResult, FrontRow};
use super::objective::{Objective, Sense};
use super::selection::Selection;

use std::fmt;
use std::path::PathBuf;

/// One front point in a summary.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSummary {
    /// What it is ("best a_w_rms", "knee").
    pub label: String,
    pub objectives: Vec<(String, f64)>,
    pub design: Vec<(String, f64)>,
    pub refined: bool,
}

/// Refinement counts.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RefineStats {
    /// Front points refined.
    pub starts: usize,
    /// Starts for which a strictly better feasible design was found.
    pub improved: usize,
    /// Refined rows on the final front.
    pub on_front: usize,
    /// Why the other starts were not improved (argmin's reason for
    /// stopping, or the error), with how many starts each, in order of
    /// first occurrence.
    pub unimproved: Vec<(String, usize)>,
}

/// What a front computation found, for the end-of-run summary.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontSummary {
    pub counts: Counts,
    pub front: usize,
    pub objectives: Vec<Objective>,
    /// The best front point of each objective, in objective order.
    pub extremes: Vec<PointSummary>,
    /// The front point closest to the utopia point with every objective
    /// scaled to [0, 1] over the front.
    pub knee: Option<PointSummary>,
    pub refine: Option<RefineStats>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Position in `rows` of the knee: the row nearest (Euclidean) to the
/// utopia point after scaling each objective to [0, 1] over the front
/// (0 = best); the first in front order on ties.
pub fn knee_index(rows: &[FrontRow], senses: &[Sense]) -> Option<usize> {
    let k = senses.len();
    let (mut lo, mut hi) = (vec![f64::INFINITY; k], vec![f64::NEG_INFINITY; k]);
    for r in rows {
        for j in 0..k {
            let v = senses[j].to_min(r.objectives[j]);
            lo[j] = lo[j].min(v);
            hi[j] = hi[j].max(v);
        }
    }
    let dist = |r: &FrontRow| -> f64 {
        (0..k)
            .map(|j| {
                let span = hi[j] - lo[j];
                let t = if span > 0.0 {
                    (senses[j].to_min(r.objectives[j]) - lo[j]) / span
                } else {
                    0.0
                };
                t * t
            })
            .sum()
    };
    let mut best: Option<(usize, f64)> = None;
    for (i, r) in rows.iter().enumerate() {
        let d = dist(r);
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

impl FrontSummary {
    /// Summarises `result` (taken under `selection`).
    pub fn new(result: &FrontResult, selection: &Selection) -> FrontSummary {
        let senses: Vec<Sense> = selection.objectives.iter().map(|o| o.sense).collect();
        let point = |label: String, row: &FrontRow| PointSummary {
            label,
            objectives: selection
                .objectives
                .iter()
                .zip(&row.objectives)
                .map(|(o, v)| (o.column.clone(), *v))
                .collect(),
            design: selection
                .design_columns
                .iter()
                .filter_map(|c| Some((c.clone(), result.value(row, c)?)))
                .collect(),
            refined: row.refined,
        };
        let mut extremes = Vec::new();
        if !result.rows.is_empty() {
            for (j, o) in selection.objectives.iter().enumerate() {
                let mut best = 0;
                for (i, r) in result.rows.iter().enumerate() {
                    if senses[j].to_min(r.objectives[j])
                        < senses[j].to_min(result.rows[best].objectives[j])
                    {
                        best = i;
                    }
                }
                let verb = match o.sense {
                    Sense::Minimize => "lowest",
                    Sense::Maximize => "highest",
                };
                extremes.push(point(format!("{verb} {}", o.column), &result.rows[best]));
            }
        }
        let knee = knee_index(&result.rows, &senses)
            .map(|i| point("knee (nearest utopia)".into(), &result.rows[i]));
        FrontSummary {
            counts: result.counts,
            front: result.rows.len(),
            objectives: selection.objectives.clone(),
            extremes,
            knee,
            refine: None,
            files: Vec::new(),
        }
    }
}

/// A number with about 5 significant digits.
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (4 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.4e}")
    }
}

impl fmt::Display for FrontSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.counts;
        let objectives: Vec<String> = self
            .objectives
            .iter()
            .map(|o| format!("{} ({})", o.column, o.sense.as_str()))
            .collect();
        write!(
            f,
            "pareto front: {} of {} rows (excluded: {} unstable",
            self.front, c.rows, c.unstable
        )?;
        if c.missing > 0 {
            write!(f, ", {} without an objective value", c.missing)?;
        }
        writeln!(
            f,
            ", {} infeasible) over {}",
            c.infeasible,
            objectives.join(", ")
        )?;
        if let Some(r) = &self.refine {
            writeln!(
                f,
                "  refined {} front points: {} improved, {} refined rows on the front",
                r.starts, r.improved, r.on_front
            )?;
            for (why, count) in &r.unimproved {
                writeln!(f, "    {count} not improved: {why}")?;
            }
        }
        let width = self
            .extremes
            .iter()
            .chain(&self.knee)
            .map(|p| p.label.len())
            .max()
            .unwrap_or(0);
        for p in self.extremes.iter().chain(&self.knee) {
            let objs: Vec<String> = p
                .objectives
                .iter()
                .map(|(n, v)| format!("{n}={}", short(*v)))
                .collect();
            let design: Vec<String> = p
                .design
                .iter()
                .map(|(n, v)| format!("{n}={}", short(*v)))
                .collect();
            write!(f, "  {:<width$}  {}", p.label, objs.join(" "))?;
            if !design.is_empty() {
                write!(f, "  at {}", design.join(" "))?;
            }
            if p.refined {
                write!(f, " (refined)")?;
            }
            writeln!(f)?;
        }
        if !self.files.is_empty() {
            let files: Vec<String> = self.files.iter().map(|p| p.display().to_string()).collect();
            write!(f, "  -> {}", files.join(", "))?;
        }
        Ok(())
    }
}
