//! The sweep engine: evaluates the grid points of a study in parallel and
//! hands completed chunks, in grid order, to a sink. It knows no file format.

use crate::response::{Evaluation, Evaluator};
use crate::study::Study;
use rayon::prelude::*;
use std::ops::Range;

/// One evaluated grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// Position in grid order (its grid values are `Study::grid_values(index)`).
    pub index: usize,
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
    /// Adds the counts of a chunk of results.
    pub fn add(&mut self, chunk: &[PointResult]) {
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

/// Evaluates `range` of the grid in chunks of `chunk_size` points, each
/// chunk in parallel on the current rayon pool, and passes every chunk to
/// `sink` in grid order. The sink of one chunk runs while the next chunk is
/// evaluated, so writing does not leave the workers idle. Results do not
/// depend on the thread count: each point is computed independently of the
/// others and of the order of work.
pub fn sweep<E: Send>(
    study: &Study,
    range: Range<usize>,
    chunk_size: usize,
    mut sink: impl FnMut(&[PointResult]) -> Result<(), E> + Send,
) -> Result<SweepSummary, E> {
    let mut summary = SweepSummary::default();
    let chunk_size = chunk_size.max(1);
    let chunk_at = |start: usize| {
        (start < range.end)
            .then(|| evaluate_chunk(study, start..(start + chunk_size).min(range.end)))
    };
    let mut current = chunk_at(range.start);
    while let Some(chunk) = current {
        let next_start = chunk.last().map_or(range.end, |r| r.index + 1);
        let (written, next) = rayon::join(|| sink(&chunk), || chunk_at(next_start));
        written?;
        summary.add(&chunk);
        current = next;
    }
    Ok(summary)
}

/// Evaluates the points of `range` in parallel, in order.
fn evaluate_chunk(study: &Study, range: Range<usize>) -> Vec<PointResult> {
    let options = study.options;
    let points = study.points();
    range
        .into_par_iter()
        .map_init(
            || Evaluator::with_options(options),
            |ev, index| PointResult {
                index,
                evaluation: points.design(index).evaluate_with(ev),
            },
        )
        .collect()
}

/// The grid indices of shard `k` (1-based) of `n`: contiguous, in grid order,
/// sizes differing by at most one.
pub fn shard_range(total: usize, k: usize, n: usize) -> Range<usize> {
    let bound = |i: usize| ((total as u128 * i as u128) / n as u128) as usize;
    bound(k - 1)..bound(k)
}
