//! Pareto fronts of design studies: the exact non-dominated set, streamed
//! over a results CSV in chunks, under constraints, with a summary, a
//! picture and an optional refinement beyond the grid.
//!
//! # Dominance
//! Every objective is brought to minimisation form (a maximised column is
//! negated). Point `a` dominates `b` when it is no worse in every objective
//! and strictly better in one. Exact duplicates in objective space are kept
//! once: the one with the smallest id (the first row in grid order). Both
//! rules together are the strict partial order
//! `a ≺ b ⇔ a dominates b, or a == b and id(a) < id(b)`, and the front is
//! its set of minimal elements. Minimal elements of a union are the minimal
//! elements of the union of the parts' minimal elements, so fronts can be
//! computed per chunk and merged in any grouping and order
//! ([`FrontSet::merge`] is associative and commutative), and the result is
//! one well-defined set, reported in one well-defined order: lexicographic
//! in the objectives (minimisation form, first objective first), then by id.
//!
//! # Algorithms
//! All paths first sort the points lexicographically (an LSD radix sort on
//! the first objective's bits, ties resolved by comparison). In that order
//! no point can be dominated by a later one, so a point is on the front iff
//! no earlier *front* point is `≤` it in every objective.
//! * 1 objective: the first point.
//! * 2 objectives: one scan keeping the best second objective so far.
//! * 3 objectives: Kung's dimension sweep. The front so far, projected on
//!   objectives 2 and 3, is kept as a staircase (increasing in objective 2,
//!   strictly decreasing in 3) in an ordered set over the ranks of objective
//!   2: a 64-ary hierarchical bitset with predecessor/successor queries in
//!   `O(log₆₄ n)`. Each point costs one predecessor query; a front point is
//!   inserted once and removed at most once. `O(n log n)` in all, dominated
//!   by the two radix sorts.
//! * 4 or more: each point, in lexicographic order, is compared with the
//!   front so far (`O(n · |front| · k)`; correct, not asymptotically optimal).
//!
//! Sets of 16 384 points or more are first reduced by an exact pre-filter:
//! the front of an evenly spaced 4096-point sample serves as pivots, and a
//! point a pivot precedes is dropped (it cannot be on the front). When the
//! sample's front is large (most points non-dominated) the filter is skipped.

mod bench;
mod command;
mod front_csv;
mod grid;
mod limits;
mod nondominated;
mod objective;
mod parallel_csv;
mod parquet_front;
mod plot;
mod refine;
mod selection;
mod summary;

pub use self::bench::*;
pub use self::command::*;
pub use self::front_csv::*;
pub use self::limits::*;
pub use self::nondominated::*;
pub use self::objective::*;
pub use self::parallel_csv::{front_of_bytes, front_of_file};
pub use self::parquet_front::front_of_parquet;
pub use self::plot::{column_label, column_unit, front_svg};
pub use self::refine::*;
pub use self::selection::*;
pub use self::summary::*;
