//! The sweep engine: evaluates the grid points of a study in parallel and
//! hands completed chunks, in grid order, to a sink. It knows no file format.

use crate::response::{Evaluation, Evaluator};
use crate::study::Study;
use rayon::prelude::*;
use std::ops::Range;

/// One evaluated grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// Position in grid order.
    pub index: usize,
    /// Grid values, one per axis.
    pub grid: Vec<f64>,
    pub evaluation: Evaluation,
}

/// Counts of a finished sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SweepSummary {
    pub points: usize,
    /// Points with an eigenvalue in the closed right half-plane.
    pub unstable: usize,
    /// Points whose parameters are not physical.
    pub invalid: usize,
}

impl SweepSummary {
    fn add(&mut self, chunk: &[PointResult]) {
        self.points += chunk.len();
        for r in chunk {
            match r.evaluation {
                Evaluation::Stable(_) => {}
                Evaluation::Unstable => self.unstable += 1,
                Evaluation::Invalid(_) => self.invalid += 1,
            }
        }
    }
}

/// Evaluates one grid point with a per-thread evaluator.
pub fn evaluate_point(study: &Study, index: usize, ev: &mut Evaluator) -> PointResult {
    PointResult {
        index,
        grid: study.grid_values(index),
        evaluation: study.design(index).evaluate_with(ev),
    }
}

/// Evaluates `range` of the grid in chunks of `chunk_size` points, each
/// chunk in parallel on the current rayon pool, and passes every chunk to
/// `sink` in grid order. Results do not depend on the thread count: each
/// point is computed independently and chunks are delivered in order.
pub fn sweep<E>(
    study: &Study,
    range: Range<usize>,
    chunk_size: usize,
    mut sink: impl FnMut(&[PointResult]) -> Result<(), E>,
) -> Result<SweepSummary, E> {
    let mut summary = SweepSummary::default();
    let chunk_size = chunk_size.max(1);
    let mut start = range.start;
    while start < range.end {
        let end = (start + chunk_size).min(range.end);
        let chunk: Vec<PointResult> = (start..end)
            .into_par_iter()
            .map_init(Evaluator::new, |ev, i| evaluate_point(study, i, ev))
            .collect();
        summary.add(&chunk);
        sink(&chunk)?;
        start = end;
    }
    Ok(summary)
}
