//! The sweep engine: evaluates the grid points of a study in parallel and
//! hands completed chunks, in grid order, to a sink. It knows no file format.

use crate::response::{EvalOptions, Evaluation, Evaluator};
use crate::study::{GridPoints, Study};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Mutex;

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
    /// Stable points whose outputs no route computed to [`crate::response::ACCURACY`].
    pub ill_conditioned: usize,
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
                Evaluation::IllConditioned(_) => self.ill_conditioned += 1,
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
    let chunk_range = |start: usize| start..(start + chunk_size).min(range.end);
    let workers = Workers::new(study);
    // Two buffers, reused: one is written while the other is filled, and
    // no chunk pays for fresh pages.
    let (mut current, mut next) = (Vec::new(), Vec::new());
    workers.evaluate(chunk_range(range.start), &mut current);
    while !current.is_empty() {
        let next_start = current.last().map_or(range.end, |r| r.index + 1);
        let (written, ()) = rayon::join(
            || sink(&current),
            || workers.evaluate(chunk_range(next_start), &mut next),
        );
        written?;
        summary.add(&current);
        std::mem::swap(&mut current, &mut next);
    }
    Ok(summary)
}

/// Points per parallel task: small enough that the threads finish a chunk
/// together, large enough that taking the thread's evaluator is free.
const BLOCK_POINTS: usize = 256;

/// One [`Evaluator`] per thread of the current rayon pool, kept for the
/// whole sweep so that the per-road precomputation is done once per thread.
struct Workers<'a> {
    points: GridPoints<'a>,
    options: EvalOptions,
    evaluators: Vec<Mutex<Evaluator>>,
}

impl<'a> Workers<'a> {
    fn new(study: &'a Study) -> Self {
        let options = study.options;
        Workers {
            points: study.points(),
            options,
            evaluators: (0..rayon::current_num_threads())
                .map(|_| Mutex::new(Evaluator::with_options(options)))
                .collect(),
        }
    }

    /// Evaluates the points of `range` in parallel, in order, into `out`
    /// (its allocation is reused).
    fn evaluate(&self, range: Range<usize>, out: &mut Vec<PointResult>) {
        // Every slot is overwritten below, in parallel: only a change of
        // length (the first and the last chunk) costs a serial pass.
        out.resize(
            range.len(),
            PointResult {
                index: 0,
                evaluation: Evaluation::Unstable,
            },
        );
        out.par_chunks_mut(BLOCK_POINTS)
            .enumerate()
            .for_each(|(b, block)| {
                let mut own = rayon::current_thread_index()
                    .and_then(|i| self.evaluators.get(i))
                    .and_then(|m| m.try_lock().ok());
                // A thread of another pool gets an evaluator of its own.
                let mut spare;
                let ev = match own.as_deref_mut() {
                    Some(ev) => ev,
                    None => {
                        spare = Evaluator::with_options(self.options);
                        &mut spare
                    }
                };
                let first = range.start + b * BLOCK_POINTS;
                for (i, slot) in block.iter_mut().enumerate() {
                    let index = first + i;
                    *slot = PointResult {
                        index,
                        evaluation: match self.points.design(index) {
                            Ok(design) => design.evaluate_with(ev),
                            Err(why) => Evaluation::Invalid(why.to_string()),
                        },
                    };
                }
            });
    }
}

/// The grid indices of shard `k` (1-based) of `n`: contiguous, in grid order,
/// sizes differing by at most one.
pub fn shard_range(total: usize, k: usize, n: usize) -> Range<usize> {
    let bound = |i: usize| ((total as u128 * i as u128) / n as u128) as usize;
    bound(k - 1)..bound(k)
}
