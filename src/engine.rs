//! The sweep engine: evaluates the grid points of a study in parallel and
//! hands completed chunks, in grid order, to a sink. It knows no file format.

use crate::design::Design;
use crate::response::{finish_all, EvalOptions, Evaluation, Evaluator};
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
    /// Adds one point.
    fn count(&mut self, evaluation: &Evaluation) {
        self.points += 1;
        match evaluation {
            Evaluation::Stable(_) => {}
            Evaluation::Unstable => self.unstable += 1,
            Evaluation::Invalid(_) => self.invalid += 1,
            Evaluation::IllConditioned(_) => self.ill_conditioned += 1,
        }
    }

    /// The counts of two disjoint sets of points together.
    pub fn combined(self, other: SweepSummary) -> SweepSummary {
        SweepSummary {
            points: self.points + other.points,
            unstable: self.unstable + other.unstable,
            invalid: self.invalid + other.invalid,
            ill_conditioned: self.ill_conditioned + other.ill_conditioned,
        }
    }
}

/// Evaluates `range` of the grid in chunks of `chunk_size` points, each
/// chunk in parallel on the current rayon pool, and passes every chunk to
/// `sink` in grid order. The sink of one chunk runs while the next chunk is
/// evaluated, so writing does not leave the workers idle. Results do not
/// depend on the thread count: each point is computed independently of the
/// others and of the order of work.
///
/// Nothing between two chunks is serial: the counts are taken by the
/// threads as they evaluate, the buffers are reused (first touched by the
/// threads in parallel), and work is handed out a block of
/// `BLOCK_POINTS` (256) at a time, so the threads also finish a chunk within a
/// block of each other.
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
    let (mut current, mut next) = (Chunk::default(), Chunk::default());
    workers.evaluate(chunk_range(range.start), &mut current);
    while current.len > 0 {
        let next_start = current.end;
        let (written, ()) = rayon::join(
            || sink(current.results()),
            || workers.evaluate(chunk_range(next_start), &mut next),
        );
        written?;
        summary = summary.combined(current.summary);
        std::mem::swap(&mut current, &mut next);
    }
    Ok(summary)
}

/// Points per parallel task: small enough that the threads finish a chunk
/// together, large enough that taking the thread's evaluator is free.
const BLOCK_POINTS: usize = 256;

/// A chunk's results: the first `len` of `slots` (the rest are stale
/// results kept so that a later, longer chunk need not touch fresh pages).
#[derive(Default)]
struct Chunk {
    slots: Vec<PointResult>,
    len: usize,
    /// One past the chunk's last grid index.
    end: usize,
    summary: SweepSummary,
}

impl Chunk {
    fn results(&self) -> &[PointResult] {
        &self.slots[..self.len]
    }
}

/// A thread's evaluator, made by the thread itself when it first gets work
/// (so its buffers come from that thread's allocator arena), alone on its
/// cache lines (the evaluators of two threads never share one).
#[repr(align(128))]
#[derive(Default)]
struct Slot(Mutex<Option<Evaluator>>);

/// One [`Evaluator`] per thread of the current rayon pool, kept for the
/// whole sweep so that the per-road precomputation is done once per thread.
struct Workers<'a> {
    points: GridPoints<'a>,
    options: EvalOptions,
    evaluators: Vec<Slot>,
}

impl<'a> Workers<'a> {
    fn new(study: &'a Study) -> Self {
        Workers {
            points: study.points(),
            options: study.options,
            evaluators: (0..rayon::current_num_threads())
                .map(|_| Slot::default())
                .collect(),
        }
    }

    /// Evaluates the points of `range` in parallel, in order, into `chunk`
    /// (its allocation is reused) with their counts.
    fn evaluate(&self, range: Range<usize>, chunk: &mut Chunk) {
        let n = range.len();
        if chunk.slots.len() < n {
            // Only the first chunk grows the buffer: filled in parallel, so
            // the threads share its page faults.
            let placeholder = PointResult {
                index: 0,
                evaluation: Evaluation::Unstable,
            };
            let missing = n - chunk.slots.len();
            chunk
                .slots
                .par_extend(rayon::iter::repeat_n(placeholder, missing).with_min_len(BLOCK_POINTS));
        }
        chunk.summary = chunk.slots[..n]
            .par_chunks_mut(BLOCK_POINTS)
            .with_max_len(1)
            .enumerate()
            .map(|(b, block)| self.evaluate_block(range.start + b * BLOCK_POINTS, block))
            .reduce(SweepSummary::default, SweepSummary::combined);
        chunk.len = n;
        chunk.end = range.end;
    }

    /// Evaluates the points `first..first + block.len()` into `block`.
    fn evaluate_block(&self, first: usize, block: &mut [PointResult]) -> SweepSummary {
        let mut own = rayon::current_thread_index()
            .and_then(|i| self.evaluators.get(i))
            .and_then(|slot| slot.0.try_lock().ok());
        // A thread of another pool gets an evaluator of its own.
        let mut spare = None;
        let ev = match own.as_deref_mut() {
            Some(slot) => slot,
            None => &mut spare,
        }
        .get_or_insert_with(|| Evaluator::with_options(self.options).deferring_liftoff());
        let mut design = *self.points.base();
        // A block of quarter cars on a fitted road or with Wk goes in pairs
        // (`Design::evaluate_pair_with`, the same results as one at a time);
        // any other block, where pairing gains nothing, one point at a time.
        let paired =
            self.points.set(first, &mut design).is_ok() && design.takes_pairs(self.options);
        let summary = if paired {
            self.evaluate_pairs(first, block, ev, design)
        } else {
            self.evaluate_singles(first, block, ev, design)
        };
        // The lift-off columns the evaluator deferred, over the block's
        // independent points (at throughput, not at a point's latency).
        finish_all(block.iter_mut().map(|slot| &mut slot.evaluation));
        summary
    }

    /// The points of `block` one at a time, `design` the one to set their
    /// axes on.
    fn evaluate_singles(
        &self,
        first: usize,
        block: &mut [PointResult],
        ev: &mut Evaluator,
        mut design: Design,
    ) -> SweepSummary {
        let mut summary = SweepSummary::default();
        for (i, slot) in block.iter_mut().enumerate() {
            let index = first + i;
            let evaluation = match self.points.set(index, &mut design) {
                Ok(()) => design.evaluate_with(ev),
                Err(why) => Evaluation::Invalid(why.into_message()),
            };
            summary.count(&evaluation);
            *slot = PointResult { index, evaluation };
        }
        summary
    }

    /// The points of `block` two at a time ([`Design::evaluate_pair_with`],
    /// side by side where [`Design::pairs_with`] allows), `design` the one
    /// to start from.
    fn evaluate_pairs(
        &self,
        first: usize,
        block: &mut [PointResult],
        ev: &mut Evaluator,
        design: Design,
    ) -> SweepSummary {
        let mut summary = SweepSummary::default();
        let [mut a, mut b] = [design; 2];
        let set = |index: usize, d: &mut Design| {
            self.points
                .set(index, d)
                .map_err(|why| Evaluation::Invalid(why.into_message()))
        };
        let mut put = |slot: &mut PointResult, index: usize, evaluation: Evaluation| {
            summary.count(&evaluation);
            *slot = PointResult { index, evaluation };
        };
        for (p, pair) in block.chunks_mut(2).enumerate() {
            let index = first + 2 * p;
            let [x, y] = pair else {
                let e = set(index, &mut a).map_or_else(|e| e, |()| a.evaluate_with(ev));
                put(&mut pair[0], index, e);
                continue;
            };
            let (ra, rb) = (set(index, &mut a), set(index + 1, &mut b));
            if ra.is_ok() && rb.is_ok() {
                let [ea, eb] = Design::evaluate_pair_with([&a, &b], ev);
                put(x, index, ea);
                put(y, index + 1, eb);
            } else {
                put(x, index, ra.map_or_else(|e| e, |()| a.evaluate_with(ev)));
                put(
                    y,
                    index + 1,
                    rb.map_or_else(|e| e, |()| b.evaluate_with(ev)),
                );
            }
        }
        summary
    }
}

/// The grid indices of shard `k` (1-based) of `n`: contiguous, in grid order,
/// sizes differing by at most one.
pub fn shard_range(total: usize, k: usize, n: usize) -> Range<usize> {
    let bound = |i: usize| ((total as u128 * i as u128) / n as u128) as usize;
    bound(k - 1)..bound(k)
}
