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

use crate::design::PARAMETERS;
use crate::expr::Constraint;
use crate::output::{push_f64, write_atomic};
use crate::response::{Evaluation, Evaluator, Outputs, OUTPUT_NAMES};
use crate::study::{Study, StudyError};
use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Objectives
// ---------------------------------------------------------------------------

/// Whether an objective is minimised or maximised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Minimize,
    Maximize,
}

impl Sense {
    /// Parses `"minimize"` or `"maximize"` (British spellings accepted).
    pub fn parse(text: &str) -> Option<Sense> {
        match text {
            "minimize" | "minimise" => Some(Sense::Minimize),
            "maximize" | "maximise" => Some(Sense::Maximize),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Sense::Minimize => "minimize",
            Sense::Maximize => "maximize",
        }
    }

    /// The value in minimisation form (negated when maximised; `-0.0`
    /// becomes `0.0`, so that equal values have equal bits).
    #[inline]
    pub fn to_min(self, v: f64) -> f64 {
        match self {
            Sense::Minimize => v + 0.0,
            Sense::Maximize => -v + 0.0,
        }
    }
}

/// One objective: a CSV column and its sense.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Objective {
    pub column: String,
    pub sense: Sense,
}

// ---------------------------------------------------------------------------
// The exact non-dominated set
// ---------------------------------------------------------------------------

/// Order-preserving map of a finite, non-negative-zero f64 to u64.
#[inline]
fn order_key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// Positions `0..n` sorted by `value(i)` (finite, no `-0.0`), ties broken
/// by `tie(a, b)`, which must compare the exact values first; it is called
/// only within runs of positions whose cut keys (below) agree. Also returns
/// for each sorted place whether its cut key equals the previous one's
/// (false means the values differ).
///
/// The cut key is the order-preserving bit pattern of the value, offset by
/// the smallest and cut to its `64 - b` most significant varying bits,
/// where `b` bits hold a position; key and position are packed into one
/// u64 and sorted by an LSD radix sort in 11-bit digits (4 passes at
/// n = 10⁶). Exact for any input: values that agree in the cut bits are
/// ordered by `tie` (in the worst case, a comparison sort).
fn sort_positions(
    n: usize,
    value: impl Fn(usize) -> f64,
    tie: impl Fn(usize, usize) -> Ordering,
) -> (Vec<u32>, Vec<bool>) {
    assert!(n <= u32::MAX as usize, "too many points for one sort");
    let idx_bits = (usize::BITS - n.saturating_sub(1).leading_zeros()).max(1);
    let key_bits = 64 - idx_bits;
    let idx_mask = (1u64 << idx_bits) - 1;
    let keys: Vec<u64> = (0..n).map(|i| order_key(value(i))).collect();
    let (lo, hi) = keys
        .iter()
        .fold((u64::MAX, 0u64), |(a, b), &k| (a.min(k), b.max(k)));
    let shift = (64 - (lo ^ hi).leading_zeros()).saturating_sub(key_bits);
    let mut a: Vec<u64> = keys
        .iter()
        .zip(0u64..)
        .map(|(&k, i)| (((k - lo) >> shift) << idx_bits) | i)
        .collect();
    drop(keys);
    const BITS: u32 = 11;
    const BUCKETS: usize = 1 << BITS;
    const MASK: u64 = (BUCKETS - 1) as u64;
    if n >= 512 {
        let passes = key_bits.div_ceil(BITS) as usize;
        let mut hist = vec![[0u32; BUCKETS]; passes];
        for &e in &a {
            for (p, h) in hist.iter_mut().enumerate() {
                h[((e >> (idx_bits as usize + p * BITS as usize)) & MASK) as usize] += 1;
            }
        }
        let mut t = vec![0u64; n];
        for (p, h) in hist.iter_mut().enumerate() {
            if h.iter().any(|&c| c as usize == n) {
                continue; // every key has the same digit here
            }
            let mut sum = 0u32;
            for c in h.iter_mut() {
                let x = *c;
                *c = sum;
                sum += x;
            }
            let shift = idx_bits as usize + p * BITS as usize;
            for &e in &a {
                let d = ((e >> shift) & MASK) as usize;
                t[h[d] as usize] = e;
                h[d] += 1;
            }
            std::mem::swap(&mut a, &mut t);
        }
    } else {
        a.sort_unstable();
    }
    let mut order: Vec<u32> = a.iter().map(|&e| (e & idx_mask) as u32).collect();
    let mut same = vec![false; n];
    let mut s = 0;
    while s < n {
        let mut e = s + 1;
        while e < n && a[e] >> idx_bits == a[s] >> idx_bits {
            same[e] = true;
            e += 1;
        }
        if e - s > 1 {
            order[s..e].sort_unstable_by(|&x, &y| tie(x as usize, y as usize));
        }
        s = e;
    }
    (order, same)
}

/// Positions of the points in lexicographic order (objectives, then id).
fn lex_order<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I) -> Vec<u32> {
    let (order, _) = sort_positions(
        values.len() / k,
        |i| values[i * k],
        |a, b| {
            values[a * k..(a + 1) * k]
                .iter()
                .zip(&values[b * k..(b + 1) * k])
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or_else(|| id(a).cmp(&id(b)))
        },
    );
    order
}

/// An ordered set of integers in `0..m`: a 64-ary hierarchical bitset with
/// predecessor and successor queries in `O(log₆₄ m)`.
struct RankSet {
    levels: Vec<Vec<u64>>,
}

impl RankSet {
    fn new(m: usize) -> RankSet {
        let mut levels = Vec::new();
        let mut size = m.max(1);
        loop {
            let words = size.div_ceil(64);
            levels.push(vec![0u64; words]);
            if words == 1 {
                break;
            }
            size = words;
        }
        RankSet { levels }
    }

    #[inline]
    fn insert(&mut self, mut i: usize) {
        for level in &mut self.levels {
            let w = i >> 6;
            let was = level[w];
            level[w] = was | (1 << (i & 63));
            if was != 0 {
                return;
            }
            i = w;
        }
    }

    #[inline]
    fn remove(&mut self, mut i: usize) {
        for level in &mut self.levels {
            let w = i >> 6;
            level[w] &= !(1 << (i & 63));
            if level[w] != 0 {
                return;
            }
            i = w;
        }
    }

    /// Largest element `<= i`.
    #[inline]
    fn pred(&self, mut i: usize) -> Option<usize> {
        let mut lvl = 0;
        loop {
            let w = i >> 6;
            let bits = self.levels[lvl][w] & (u64::MAX >> (63 - (i & 63)));
            if bits != 0 {
                i = (w << 6) | (63 - bits.leading_zeros() as usize);
                break;
            }
            if w == 0 || lvl + 1 == self.levels.len() {
                return None;
            }
            i = w - 1;
            lvl += 1;
        }
        while lvl > 0 {
            lvl -= 1;
            let word = self.levels[lvl][i];
            i = (i << 6) | (63 - word.leading_zeros() as usize);
        }
        Some(i)
    }

    /// Smallest element `>= i`.
    #[inline]
    fn succ(&self, mut i: usize) -> Option<usize> {
        let mut lvl = 0;
        loop {
            let w = i >> 6;
            let level = &self.levels[lvl];
            if w >= level.len() {
                return None;
            }
            let bits = level[w] & (u64::MAX << (i & 63));
            if bits != 0 {
                i = (w << 6) | bits.trailing_zeros() as usize;
                break;
            }
            if lvl + 1 == self.levels.len() {
                return None;
            }
            i = w + 1;
            lvl += 1;
        }
        while lvl > 0 {
            lvl -= 1;
            let word = self.levels[lvl][i];
            i = (i << 6) | word.trailing_zeros() as usize;
        }
        Some(i)
    }
}

fn front_2(values: &[f64], order: &[u32]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut best = f64::INFINITY;
    for &i in order {
        let i = i as usize;
        let y = values[2 * i + 1];
        if y < best {
            best = y;
            out.push(i);
        }
    }
    out
}

fn front_3(values: &[f64], order: &[u32]) -> Vec<usize> {
    let n = order.len();
    // Dense ranks of the second objective.
    let (by_second, same) = sort_positions(
        n,
        |i| values[3 * i + 1],
        |a, b| values[3 * a + 1].total_cmp(&values[3 * b + 1]),
    );
    let mut rank = vec![0u32; n];
    let mut r = 0u32;
    for j in 1..n {
        let (prev, this) = (by_second[j - 1] as usize, by_second[j] as usize);
        // Different cut keys mean different values; equal ones are checked.
        if !same[j] || values[3 * this + 1] != values[3 * prev + 1] {
            r += 1;
        }
        rank[this] = r;
    }
    drop(by_second);
    drop(same);
    // The sweep reads ranks and third objectives in sweep order: gather
    // them first (independent loads) so the loop itself reads sequentially.
    let ranks: Vec<u32> = order.iter().map(|&i| rank[i as usize]).collect();
    drop(rank);
    let thirds: Vec<f64> = order.iter().map(|&i| values[3 * i as usize + 2]).collect();
    let m = r as usize + 1;
    let mut stair = RankSet::new(m);
    let mut third = vec![0.0f64; m];
    let mut out = Vec::new();
    for (j, (&r, &z)) in ranks.iter().zip(&thirds).enumerate() {
        let r = r as usize;
        if let Some(p) = stair.pred(r) {
            if third[p] <= z {
                continue; // an earlier front point is <= in all three
            }
        }
        let mut next = stair.succ(r);
        while let Some(s) = next {
            if third[s] < z {
                break;
            }
            stair.remove(s);
            next = stair.succ(s + 1);
        }
        stair.insert(r);
        third[r] = z;
        out.push(order[j] as usize);
    }
    out
}

fn front_k(values: &[f64], k: usize, order: &[u32]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    let mut front: Vec<f64> = Vec::new();
    let mut last_hit = 0usize;
    for &i in order {
        let i = i as usize;
        let p = &values[i * k..(i + 1) * k];
        let covers = |f: &[f64]| f.iter().zip(p).all(|(a, b)| a <= b);
        let m = out.len();
        let dominated = (last_hit < m && covers(&front[last_hit * k..(last_hit + 1) * k]))
            || (0..m).any(|j| {
                let hit = covers(&front[j * k..(j + 1) * k]);
                if hit {
                    last_hit = j;
                }
                hit
            });
        if !dominated {
            front.extend_from_slice(p);
            out.push(i);
        }
    }
    out
}

/// Positions of the non-dominated points (all objectives minimised) of
/// `values` (row-major, `k` per point), in lexicographic order of their
/// objectives then ids; `id(i)` breaks ties between exact duplicates (the
/// smallest is kept). Points with a non-finite value are never on the front.
pub fn front_positions<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: I) -> Vec<usize> {
    assert!(k >= 1, "at least one objective");
    assert_eq!(values.len() % k, 0, "values hold k per point");
    let n = values.len() / k;
    if values
        .iter()
        .any(|v| !v.is_finite() || (*v == 0.0 && v.is_sign_negative()))
    {
        // Rare: drop non-finite points, normalise -0.0, and map back.
        let keep: Vec<usize> = (0..n)
            .filter(|&i| values[i * k..(i + 1) * k].iter().all(|v| v.is_finite()))
            .collect();
        let sub: Vec<f64> = keep
            .iter()
            .flat_map(|&i| values[i * k..(i + 1) * k].iter().map(|v| v + 0.0))
            .collect();
        return front_clean(&sub, k, &|j| id(keep[j]))
            .into_iter()
            .map(|j| keep[j])
            .collect();
    }
    front_clean(values, k, &id)
}

/// [`front_positions`] of finite values without `-0.0`.
fn front_clean<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I) -> Vec<usize> {
    let n = values.len() / k;
    if k >= 2 && n >= PREFILTER_MIN_POINTS {
        if let Some(keep) = prefilter(values, k, id) {
            let sub: Vec<f64> = keep
                .iter()
                .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied())
                .collect();
            return front_sorted(&sub, k, &|j| id(keep[j]))
                .into_iter()
                .map(|j| keep[j])
                .collect();
        }
    }
    front_sorted(values, k, id)
}

/// Sets at least this large are pre-filtered.
const PREFILTER_MIN_POINTS: usize = 16_384;
/// Points of the pre-filter's sample.
const PREFILTER_SAMPLE: usize = 4096;
/// Largest sample front used as pivots (a larger one means most points are
/// on the front, and the filter would not pay).
const PREFILTER_MAX_PIVOTS: usize = 128;

/// An exact pre-filter: the front of an evenly spaced sample serves as
/// pivots, and every point that a pivot precedes (dominates, or duplicates
/// with a smaller id) is dropped. Dropping such points never changes the
/// front: whatever they precede, their pivot precedes too. Returns the
/// positions kept, or None if the sample says the filter would not pay.
fn prefilter<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I) -> Option<Vec<usize>> {
    let n = values.len() / k;
    let stride = n / PREFILTER_SAMPLE;
    let sample: Vec<usize> = (0..PREFILTER_SAMPLE).map(|s| s * stride).collect();
    let sample_values: Vec<f64> = sample
        .iter()
        .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied())
        .collect();
    let mut pivots: Vec<usize> = front_sorted(&sample_values, k, &|j| id(sample[j]))
        .into_iter()
        .map(|j| sample[j])
        .collect();
    if pivots.len() > PREFILTER_MAX_PIVOTS {
        return None;
    }
    // Most dominating first: smallest coordinate sum.
    let sum = |i: usize| values[i * k..(i + 1) * k].iter().sum::<f64>();
    pivots.sort_by(|&a, &b| sum(a).total_cmp(&sum(b)));
    let pivot_values: Vec<f64> = pivots
        .iter()
        .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied())
        .collect();
    let mut keep = Vec::with_capacity(n / 16);
    let mut last = 0usize;
    for i in 0..n {
        let p = &values[i * k..(i + 1) * k];
        let precedes = |j: usize| {
            let q = &pivot_values[j * k..(j + 1) * k];
            q.iter().zip(p).all(|(a, b)| a <= b)
                && pivots[j] != i
                && (q != p || id(pivots[j]) < id(i))
        };
        if precedes(last) {
            continue;
        }
        match (0..pivots.len()).find(|&j| j != last && precedes(j)) {
            Some(j) => last = j,
            None => keep.push(i),
        }
    }
    Some(keep)
}

/// The front by a lexicographic sort and one sweep.
fn front_sorted<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I) -> Vec<usize> {
    let n = values.len() / k;
    if n == 0 {
        return Vec::new();
    }
    let order = lex_order(values, k, id);
    match k {
        1 => vec![order[0] as usize],
        2 => front_2(values, &order),
        3 => front_3(values, &order),
        _ => front_k(values, k, &order),
    }
}

/// Which rows of `points` (row-major, `k` per row, all minimised) are
/// non-dominated; of exact duplicates only the first is. The benchmark's
/// counterpart of moocore's `is_nondominated`.
pub fn nondominated_mask(points: &[f64], k: usize) -> Vec<bool> {
    let mut mask = vec![false; points.len() / k];
    for i in front_positions(points, k, |i| i as u64) {
        mask[i] = true;
    }
    mask
}

/// A set of points (minimisation form) with ids and payloads, reduced to
/// its front on demand.
#[derive(Debug, Clone)]
pub struct FrontSet<T> {
    k: usize,
    values: Vec<f64>,
    ids: Vec<u64>,
    items: Vec<T>,
}

impl<T> FrontSet<T> {
    /// An empty set of `k`-objective points.
    pub fn new(k: usize) -> FrontSet<T> {
        assert!(k >= 1, "at least one objective");
        FrontSet {
            k,
            values: Vec::new(),
            ids: Vec::new(),
            items: Vec::new(),
        }
    }

    /// The front of the given points (`values` row-major, minimisation form).
    pub fn from_points(k: usize, values: Vec<f64>, ids: Vec<u64>, items: Vec<T>) -> FrontSet<T> {
        assert_eq!(values.len(), ids.len() * k);
        assert_eq!(ids.len(), items.len());
        let mut s = FrontSet {
            k,
            values,
            ids,
            items,
        };
        s.reduce();
        s
    }

    pub fn objectives(&self) -> usize {
        self.k
    }

    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Adds a point without filtering; false (and nothing added) if a value
    /// is not finite.
    pub fn push(&mut self, values: &[f64], id: u64, item: T) -> bool {
        assert_eq!(values.len(), self.k);
        if !values.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.values.extend(values.iter().map(|v| v + 0.0));
        self.ids.push(id);
        self.items.push(item);
        true
    }

    /// Moves all points of `other` into this set, without filtering.
    pub fn append(&mut self, other: &mut FrontSet<T>) {
        assert_eq!(self.k, other.k);
        self.values.append(&mut other.values);
        self.ids.append(&mut other.ids);
        self.items.append(&mut other.items);
    }

    /// Keeps only the non-dominated points, in lexicographic order.
    pub fn reduce(&mut self) {
        let ids = &self.ids;
        let keep = front_positions(&self.values, self.k, |i| ids[i]);
        let k = self.k;
        let values: Vec<f64> = keep
            .iter()
            .flat_map(|&i| self.values[i * k..(i + 1) * k].iter().copied())
            .collect();
        let new_ids: Vec<u64> = keep.iter().map(|&i| self.ids[i]).collect();
        let mut slots: Vec<Option<T>> = std::mem::take(&mut self.items)
            .into_iter()
            .map(Some)
            .collect();
        self.items = keep
            .iter()
            .map(|&i| slots[i].take().expect("each point kept once"))
            .collect();
        self.values = values;
        self.ids = new_ids;
    }

    /// The front of the union of two sets.
    pub fn merge(mut self, mut other: FrontSet<T>) -> FrontSet<T> {
        self.append(&mut other);
        self.reduce();
        self
    }

    /// Points in order: (objective values in minimisation form, id, item).
    pub fn iter(&self) -> impl Iterator<Item = (&[f64], u64, &T)> {
        self.values
            .chunks_exact(self.k)
            .zip(&self.ids)
            .zip(&self.items)
            .map(|((v, &id), t)| (v, id, t))
    }

    /// The ids in order.
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }

    /// The payloads in order.
    pub fn into_items(self) -> Vec<T> {
        self.items
    }
}

/// Streams points into a front with memory proportional to the front plus
/// one chunk: each chunk is reduced to its front, and chunk fronts are
/// merged into the running front whenever they outnumber it (so the total
/// work stays `O(n log n)` for 2 and 3 objectives).
#[derive(Debug)]
pub struct FrontBuilder<T> {
    chunk: usize,
    front: FrontSet<T>,
    pending: FrontSet<T>,
    buffer: FrontSet<T>,
}

impl<T> FrontBuilder<T> {
    pub fn new(k: usize, chunk: usize) -> FrontBuilder<T> {
        FrontBuilder {
            chunk: chunk.max(1),
            front: FrontSet::new(k),
            pending: FrontSet::new(k),
            buffer: FrontSet::new(k),
        }
    }

    /// Adds a point (minimisation form); false if a value is not finite.
    pub fn push(&mut self, values: &[f64], id: u64, item: T) -> bool {
        let added = self.buffer.push(values, id, item);
        if self.buffer.len() >= self.chunk {
            self.flush();
        }
        added
    }

    fn flush(&mut self) {
        self.buffer.reduce();
        self.pending.append(&mut self.buffer);
        if self.pending.len() >= self.front.len().max(self.chunk) {
            self.pending.reduce();
            self.front.append(&mut self.pending);
            self.front.reduce();
        }
    }

    /// Points currently held (front, pending chunk fronts and buffer).
    pub fn held(&self) -> usize {
        self.front.len() + self.pending.len() + self.buffer.len()
    }

    pub fn finish(mut self) -> FrontSet<T> {
        self.buffer.reduce();
        self.pending.append(&mut self.buffer);
        self.front.append(&mut self.pending);
        self.front.reduce();
        self.front
    }
}

// ---------------------------------------------------------------------------
// What to select: objectives, constraints, baseline
// ---------------------------------------------------------------------------

/// A named constraint of `[constraints]` (or a `--where`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedConstraint {
    pub name: String,
    pub constraint: Constraint,
}

/// What a front is taken over: objectives, constraints and the reference
/// (baseline) design, plus which columns are design variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    pub objectives: Vec<Objective>,
    pub constraints: Vec<NamedConstraint>,
    /// Values of the baseline design by column name (its outputs and its
    /// parameters by dotted path), if the study names one.
    pub baseline: Option<Vec<(String, f64)>>,
    /// Design-variable columns, shown in summaries.
    pub design_columns: Vec<String>,
}

/// The file `regenopt run` writes beside `pareto.csv` so that `merge` can
/// take the same front without the study file.
pub const SELECTION_FILE: &str = "pareto.toml";

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

impl Selection {
    /// The `[objectives]`, `[constraints]` and `[baseline]` of a study, or
    /// `None` if it has no `[objectives]`. Variables are the output columns
    /// and the grid columns (`baseline.*` too if the study has `[baseline]`,
    /// whose design is evaluated once here). Errors name the key and line.
    pub fn from_study(study: &Study) -> Result<Option<Selection>, StudyError> {
        let cx = study.locator();
        let sections = &study.sections;
        let Some(objectives) = &sections.objectives else {
            if sections.constraints.is_some() {
                return Err(cx.error(
                    "constraints",
                    "[constraints] select rows of a Pareto front: add an [objectives] section (e.g. a_w_rms = \"minimize\")",
                ));
            }
            return Ok(None);
        };
        let grid: Vec<&str> = study.axes.iter().map(|a| a.key.as_str()).collect();
        let is_column = |name: &str| OUTPUT_NAMES.contains(&name) || grid.contains(&name);
        let columns_hint = || {
            let mut all: Vec<&str> = OUTPUT_NAMES.to_vec();
            all.extend(&grid);
            all.join(", ")
        };
        if objectives.is_empty() {
            return Err(cx.error(
                "objectives",
                "no objectives: list output columns with \"minimize\" or \"maximize\" (e.g. a_w_rms = \"minimize\")",
            ));
        }
        let mut objs = Vec::new();
        for (column, value) in objectives {
            let key = format!("objectives.{column}");
            if !is_column(column) {
                return Err(cx.error(
                    &key,
                    format!(
                        "unknown column \"{column}\": expected an output or grid column ({})",
                        columns_hint()
                    ),
                ));
            }
            if column == "a_w_rms" && !study.options.weighted_acceleration {
                return Err(cx.error(
                    &key,
                    "a_w_rms is not computed ([outputs] weighted_acceleration = false)",
                ));
            }
            let sense = match value {
                toml::Value::String(s) => Sense::parse(s),
                _ => None,
            }
            .ok_or_else(|| {
                cx.error(
                    &key,
                    format!(
                        "expected \"minimize\" or \"maximize\", found {}",
                        value_text(value)
                    ),
                )
            })?;
            objs.push(Objective {
                column: column.clone(),
                sense,
            });
        }
        let baseline = match study.baseline()? {
            None => None,
            Some(design) => {
                let mut ev = Evaluator::with_options(study.options);
                let outputs = match design.evaluate_with(&mut ev) {
                    Evaluation::Stable(o) => o,
                    Evaluation::Unstable => return Err(cx.error(
                        "baseline",
                        "the baseline design is unstable (an eigenvalue of A has real part >= 0)",
                    )),
                    Evaluation::Invalid(why) => {
                        return Err(cx.error(
                            "baseline",
                            format!("the baseline design is not physical: {why}"),
                        ))
                    }
                    Evaluation::IllConditioned(why) => {
                        return Err(cx.error("baseline", format!("the baseline design: {why}")))
                    }
                };
                let mut values: Vec<(String, f64)> = OUTPUT_NAMES
                    .iter()
                    .zip(outputs.values())
                    .filter(|(_, v)| v.is_finite())
                    .map(|(n, v)| (n.to_string(), v))
                    .collect();
                for (p, _) in PARAMETERS {
                    if let Some(v) = design.get(p) {
                        values.push((p.to_string(), v));
                    }
                }
                Some(values)
            }
        };
        let mut constraints = Vec::new();
        if let Some(table) = &sections.constraints {
            for (name, value) in table {
                let key = format!("constraints.{name}");
                let toml::Value::String(text) = value else {
                    return Err(cx.error(
                        &key,
                        format!(
                            "expected a constraint string such as \"tire_load_ratio <= 0.333\", found {}",
                            value_text(value)
                        ),
                    ));
                };
                let constraint = parse_constraint(text, &is_column, baseline.as_deref())
                    .map_err(|m| cx.error(&key, m))?;
                constraints.push(NamedConstraint {
                    name: name.clone(),
                    constraint,
                });
            }
        }
        Ok(Some(Selection {
            objectives: objs,
            constraints,
            baseline,
            design_columns: grid.iter().map(|s| s.to_string()).collect(),
        }))
    }

    /// A selection for any CSV with columns `header`: objectives in command
    /// line order, `--where` constraints over any column.
    pub fn for_csv(
        header: &[String],
        objectives: &[(String, Sense)],
        wheres: &[String],
    ) -> Result<Selection, String> {
        if objectives.is_empty() {
            return Err("no objectives: give at least one --min COL or --max COL".into());
        }
        let is_column = |name: &str| header.iter().any(|h| h == name);
        let mut objs: Vec<Objective> = Vec::new();
        for (column, sense) in objectives {
            let flag = match sense {
                Sense::Minimize => "--min",
                Sense::Maximize => "--max",
            };
            if !is_column(column) {
                return Err(format!(
                    "{flag} {column}: unknown column \"{column}\" (columns: {})",
                    header.join(", ")
                ));
            }
            if objs.iter().any(|o| &o.column == column) {
                return Err(format!(
                    "{flag} {column}: column given twice as an objective"
                ));
            }
            objs.push(Objective {
                column: column.clone(),
                sense: *sense,
            });
        }
        let mut constraints = Vec::new();
        for (i, text) in wheres.iter().enumerate() {
            let constraint =
                parse_constraint(text, &is_column, None).map_err(|m| format!("--where: {m}"))?;
            constraints.push(NamedConstraint {
                name: format!("where{}", i + 1),
                constraint,
            });
        }
        let design_columns = header
            .iter()
            .filter(|h| {
                !OUTPUT_NAMES.contains(&h.as_str())
                    && h.as_str() != "stable"
                    && h.as_str() != "status"
                    && h.as_str() != "refined"
                    && !objs.iter().any(|o| &o.column == *h)
            })
            .cloned()
            .collect();
        Ok(Selection {
            objectives: objs,
            constraints,
            baseline: None,
            design_columns,
        })
    }

    /// The selection as the text of `pareto.toml`.
    pub fn to_toml(&self) -> String {
        let mut t = toml::Table::new();
        t.insert(
            "design_columns".into(),
            toml::Value::Array(
                self.design_columns
                    .iter()
                    .map(|c| toml::Value::String(c.clone()))
                    .collect(),
            ),
        );
        let mut o = toml::Table::new();
        for obj in &self.objectives {
            o.insert(obj.column.clone(), obj.sense.as_str().into());
        }
        t.insert("objectives".into(), toml::Value::Table(o));
        let mut c = toml::Table::new();
        for nc in &self.constraints {
            c.insert(nc.name.clone(), nc.constraint.text.clone().into());
        }
        t.insert("constraints".into(), toml::Value::Table(c));
        if let Some(b) = &self.baseline {
            let mut bt = toml::Table::new();
            for (name, v) in b {
                bt.insert(name.clone(), toml::Value::Float(*v));
            }
            t.insert("baseline".into(), toml::Value::Table(bt));
        }
        format!(
            "# Written by regenopt: how pareto.csv was selected (read by `regenopt merge`).\n{}",
            toml::to_string(&t).expect("a selection serialises")
        )
    }

    /// Reads the text of `pareto.toml` (see [`Selection::to_toml`]).
    pub fn from_toml(text: &str, file: &str) -> Result<Selection, String> {
        let bad = |what: &str| format!("{file}: not a regenopt front selection: {what}");
        let t: toml::Table = toml::from_str(text).map_err(|e| bad(e.message()))?;
        let strings = |key: &str| -> Result<Vec<(String, String)>, String> {
            match t.get(key) {
                Some(toml::Value::Table(tab)) => tab
                    .iter()
                    .map(|(k, v)| match v {
                        toml::Value::String(s) => Ok((k.clone(), s.clone())),
                        _ => Err(bad(&format!("{key}.{k} is not a string"))),
                    })
                    .collect(),
                None => Ok(Vec::new()),
                Some(_) => Err(bad(&format!("{key} is not a table"))),
            }
        };
        let mut objectives = Vec::new();
        for (column, s) in strings("objectives")? {
            let sense = Sense::parse(&s).ok_or_else(|| bad(&format!("objectives.{column}")))?;
            objectives.push(Objective { column, sense });
        }
        if objectives.is_empty() {
            return Err(bad("no objectives"));
        }
        let baseline = match t.get("baseline") {
            Some(toml::Value::Table(tab)) => Some(
                tab.iter()
                    .map(|(k, v)| match v {
                        toml::Value::Float(f) => Ok((k.clone(), *f)),
                        toml::Value::Integer(i) => Ok((k.clone(), *i as f64)),
                        _ => Err(bad(&format!("baseline.{k} is not a number"))),
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            ),
            None => None,
            Some(_) => return Err(bad("baseline is not a table")),
        };
        let mut constraints = Vec::new();
        for (name, text) in strings("constraints")? {
            let constraint = parse_constraint(&text, &|_| true, baseline.as_deref())
                .map_err(|m| bad(&format!("constraints.{name}: {m}")))?;
            constraints.push(NamedConstraint { name, constraint });
        }
        let design_columns = match t.get("design_columns") {
            Some(toml::Value::Array(a)) => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| bad("design_columns"))
                })
                .collect::<Result<Vec<_>, _>>()?,
            _ => Vec::new(),
        };
        Ok(Selection {
            objectives,
            constraints,
            baseline,
            design_columns,
        })
    }

    /// The baseline's value of column `name`, if there is a baseline.
    pub fn baseline_value(&self, name: &str) -> Option<f64> {
        self.baseline
            .as_ref()?
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }
}

/// Parses a constraint whose variables are columns (`is_column`) or, given a
/// baseline, `baseline.NAME` for a value the baseline has.
fn parse_constraint(
    text: &str,
    is_column: &dyn Fn(&str) -> bool,
    baseline: Option<&[(String, f64)]>,
) -> Result<Constraint, String> {
    let known = |name: &str| match name.strip_prefix("baseline.") {
        Some(rest) if !is_column(name) => {
            baseline.is_some_and(|b| b.iter().any(|(n, _)| n == rest))
        }
        _ => is_column(name),
    };
    Constraint::parse(text, known).map_err(|e| {
        let mut m = e.to_string();
        if e.message.contains("unknown column \"baseline.") {
            m.push_str(if baseline.is_none() {
                " (baseline.* needs a [baseline] section naming the reference design)"
            } else {
                " (the baseline has no such value)"
            });
        }
        m
    })
}

// ---------------------------------------------------------------------------
// Fronts of CSV files
// ---------------------------------------------------------------------------

/// Row counts of a front computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Data rows read.
    pub rows: u64,
    /// Rows with `stable = false`.
    pub unstable: u64,
    /// Stable rows with an empty or non-finite objective value.
    pub missing: u64,
    /// Rows that violate a constraint (or lack a value one needs).
    pub infeasible: u64,
    /// Feasible rows considered for the front.
    pub feasible: u64,
}

/// One row of a front.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontRow {
    /// Row number in the input (0-based, grid order for `points.csv`);
    /// refined rows get ids after the last input row.
    pub id: u64,
    /// The row's fields, as read (or, for a refined row, as formatted).
    pub record: csv::ByteRecord,
    /// Objective values as written (not negated).
    pub objectives: Vec<f64>,
    /// Whether the row comes from refinement.
    pub refined: bool,
}

/// A front: its rows (sorted by the first objective, best first; ties by the
/// others, then by row), the input header and the counts.
#[derive(Debug, Clone)]
pub struct FrontResult {
    pub header: Vec<String>,
    pub rows: Vec<FrontRow>,
    pub counts: Counts,
    /// Objective values (as written, `k` per row) of every feasible row, if
    /// the input had at most [`FrontOptions::background_limit`] rows.
    pub background: Option<Vec<f64>>,
    /// Whether the output gets a `refined` column (only when refining).
    pub refined_column: bool,
}

/// How a CSV is streamed.
#[derive(Debug, Clone, Copy)]
pub struct FrontOptions {
    /// Rows per chunk front.
    pub chunk_rows: usize,
    /// Keep all feasible points for the picture's background up to this
    /// many input rows.
    pub background_limit: u64,
}

impl Default for FrontOptions {
    fn default() -> Self {
        FrontOptions {
            chunk_rows: 65_536,
            background_limit: 100_000,
        }
    }
}

fn parse_number(field: &[u8]) -> Option<f64> {
    std::str::from_utf8(field).ok()?.trim().parse().ok()
}

/// Reads the header of a CSV file.
pub fn read_header(path: &Path) -> Result<Vec<String>, String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let h = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(h.iter().map(str::to_string).collect())
}

/// The front of the CSV file at `path` under `selection`.
pub fn front_of_csv(
    path: &Path,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    front_of_reader(
        std::io::BufReader::with_capacity(1 << 20, file),
        &path.display().to_string(),
        selection,
        options,
    )
}

/// The front of CSV text read from `reader` (`name` names it in errors).
pub fn front_of_reader(
    reader: impl std::io::Read,
    name: &str,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(reader);
    let header: Vec<String> = r
        .headers()
        .map_err(|e| format!("{name}: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let index: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    let missing = |col: &str, what: &str| {
        format!(
            "{name}: no column \"{col}\" (needed by {what}); columns: {}",
            header.join(", ")
        )
    };
    let mut obj_cols = Vec::new();
    for o in &selection.objectives {
        obj_cols.push(
            *index
                .get(o.column.as_str())
                .ok_or_else(|| missing(&o.column, "an objective"))?,
        );
    }
    let baseline: HashMap<&str, f64> = selection
        .baseline
        .iter()
        .flatten()
        .map(|(n, v)| (n.as_str(), *v))
        .collect();
    for c in &selection.constraints {
        for v in c.constraint.variables() {
            let is_baseline = v
                .strip_prefix("baseline.")
                .is_some_and(|rest| baseline.contains_key(rest));
            if !index.contains_key(v) && !is_baseline {
                return Err(missing(v, &format!("constraint \"{}\"", c.constraint.text)));
            }
        }
    }
    let stable_col = index.get("stable").copied();
    let k = selection.objectives.len();
    let senses: Vec<Sense> = selection.objectives.iter().map(|o| o.sense).collect();
    let mut builder: FrontBuilder<FrontRow> = FrontBuilder::new(k, options.chunk_rows);
    let mut counts = Counts::default();
    let mut background: Option<Vec<f64>> = Some(Vec::new());
    let mut record = csv::ByteRecord::new();
    let mut user = vec![0.0; k];
    let mut minform = vec![0.0; k];
    while r
        .read_byte_record(&mut record)
        .map_err(|e| format!("{name}: {e}"))?
    {
        let id = counts.rows;
        counts.rows += 1;
        if counts.rows > options.background_limit {
            background = None;
        }
        if stable_col.is_some_and(|c| record.get(c) == Some(b"false".as_slice())) {
            counts.unstable += 1;
            continue;
        }
        let mut complete = true;
        for j in 0..k {
            match record.get(obj_cols[j]).and_then(parse_number) {
                Some(v) if v.is_finite() => {
                    user[j] = v;
                    minform[j] = senses[j].to_min(v);
                }
                _ => complete = false,
            }
        }
        if !complete {
            counts.missing += 1;
            continue;
        }
        let lookup = |var: &str| -> Option<f64> {
            match index.get(var) {
                Some(&c) => record.get(c).and_then(parse_number),
                None => baseline.get(var.strip_prefix("baseline.")?).copied(),
            }
        };
        if !selection
            .constraints
            .iter()
            .all(|c| c.constraint.holds(&lookup))
        {
            counts.infeasible += 1;
            continue;
        }
        counts.feasible += 1;
        if let Some(b) = &mut background {
            b.extend_from_slice(&user);
        }
        let row = FrontRow {
            id,
            record: record.clone(),
            objectives: user.clone(),
            refined: false,
        };
        builder.push(&minform, id, row);
    }
    Ok(FrontResult {
        header,
        rows: builder.finish().into_items(),
        counts,
        background,
        refined_column: false,
    })
}

impl FrontResult {
    /// The front as CSV text: the input header (plus `refined` if the front
    /// was refined), then the rows in order.
    pub fn to_csv(&self) -> Vec<u8> {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        let mut header = csv::ByteRecord::new();
        for h in &self.header {
            header.push_field(h.as_bytes());
        }
        if self.refined_column {
            header.push_field(b"refined");
        }
        w.write_byte_record(&header).expect("in-memory write");
        for row in &self.rows {
            if self.refined_column {
                let mut rec = row.record.clone();
                rec.push_field(if row.refined { b"true" } else { b"false" });
                w.write_byte_record(&rec).expect("in-memory write");
            } else {
                w.write_byte_record(&row.record).expect("in-memory write");
            }
        }
        w.into_inner().expect("in-memory write")
    }

    /// Index of column `name` in the header.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The number in column `name` of `row` (None if empty or absent).
    pub fn value(&self, row: &FrontRow, name: &str) -> Option<f64> {
        row.record.get(self.column(name)?).and_then(parse_number)
    }
}

// ---------------------------------------------------------------------------
// Summary
// ---------------------------------------------------------------------------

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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefineStats {
    /// Front points refined.
    pub starts: usize,
    /// Starts for which a strictly better feasible design was found.
    pub improved: usize,
    /// Refined rows on the final front.
    pub on_front: usize,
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

// ---------------------------------------------------------------------------
// Writing fronts
// ---------------------------------------------------------------------------

/// The picture's path for a front written to `csv`: its `.svg` sibling.
pub fn svg_path_for(csv: &Path) -> PathBuf {
    csv.with_extension("svg")
}

/// Writes `result` as `csv` and its picture as the `.svg` beside it, each
/// atomically (a `.partial` file renamed).
pub fn write_front(
    result: &FrontResult,
    selection: &Selection,
    csv: &Path,
    title: &str,
) -> Result<Vec<PathBuf>, String> {
    let svg = svg_path_for(csv);
    if svg == csv {
        return Err(format!(
            "{}: the front's CSV must not end in .svg (the picture is written beside it)",
            csv.display()
        ));
    }
    let picture = crate::plot::front_svg(result, selection, title)?;
    write_atomic(csv, &result.to_csv()).map_err(|e| format!("{}: {e}", csv.display()))?;
    write_atomic(&svg, picture.as_bytes()).map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(vec![csv.to_path_buf(), svg])
}

/// `regenopt pareto INPUT --min/--max ... --where ... --out FILE`: writes
/// FILE (the front rows) and FILE with extension `.svg`. Nothing is written
/// on error.
pub fn pareto_command(
    input: &Path,
    objectives: &[(String, Sense)],
    wheres: &[String],
    out: &Path,
) -> Result<FrontSummary, String> {
    let header = read_header(input)?;
    let selection = Selection::for_csv(&header, objectives, wheres)?;
    if svg_path_for(out) == out {
        return Err(format!(
            "--out {}: give the CSV's path (the picture goes to the .svg beside it)",
            out.display()
        ));
    }
    let result = front_of_csv(input, &selection, &FrontOptions::default())?;
    let title = format!("Pareto front of {}", input.display());
    let files = write_front(&result, &selection, out, &title)?;
    let mut summary = FrontSummary::new(&result, &selection);
    summary.files = files;
    Ok(summary)
}

/// The front of a finished run directory: reads `DIR/points.csv`, refines
/// `refine.1` points if asked (needs the study), and writes `DIR/pareto.toml`,
/// `DIR/pareto.csv` and `DIR/pareto.svg`.
pub fn run_front(
    dir: &Path,
    selection: &Selection,
    title: &str,
    refine: Option<(&Study, usize)>,
) -> Result<FrontSummary, String> {
    let points = dir.join("points.csv");
    let mut result = front_of_csv(&points, selection, &FrontOptions::default())?;
    let mut stats = None;
    if let Some((study, k)) = refine {
        let refinements = refine_front(study, selection, &result, k);
        stats = Some(apply_refinements(&mut result, selection, &refinements));
    }
    let toml_path = dir.join(SELECTION_FILE);
    write_atomic(&toml_path, selection.to_toml().as_bytes())
        .map_err(|e| format!("{}: {e}", toml_path.display()))?;
    let files = write_front(&result, selection, &dir.join("pareto.csv"), title)?;
    let mut summary = FrontSummary::new(&result, selection);
    summary.files = files;
    summary.refine = stats;
    Ok(summary)
}

/// The selection the shard directories share (their `pareto.toml`), if
/// they have one. Errors if some have it and some do not, or they differ.
pub fn shard_selection(dirs: &[PathBuf]) -> Result<Option<Selection>, String> {
    let mut found: Option<(String, &PathBuf)> = None;
    let mut without: Option<&PathBuf> = None;
    for dir in dirs {
        let path = dir.join(SELECTION_FILE);
        if !path.exists() {
            without = Some(dir);
            continue;
        }
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        match &found {
            None => found = Some((text, dir)),
            Some((t, d)) if *t != text => {
                return Err(format!(
                    "{} and {} select different Pareto fronts ({SELECTION_FILE} differs): were they run from the same study file?",
                    d.display(),
                    dir.display()
                ))
            }
            _ => {}
        }
    }
    match (found, without) {
        (None, _) => Ok(None),
        (Some((_, d)), Some(w)) => Err(format!(
            "{} has a Pareto front ({SELECTION_FILE}) but {} has none: were they run from the same study file?",
            d.display(),
            w.display()
        )),
        (Some((text, d)), None) => Selection::from_toml(
            &text,
            &d.join(SELECTION_FILE).display().to_string(),
        )
        .map(Some),
    }
}

// ---------------------------------------------------------------------------
// Refinement beyond the grid
// ---------------------------------------------------------------------------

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
        for (a, &v) in self.axes.iter().zip(x) {
            design.set(&a.key, v);
        }
        // Fixed axes (one value) are at the base or their single value.
        for axis in &self.study.axes {
            if !self.axes.iter().any(|a| a.key == axis.key) {
                design.set(&axis.key, axis.values[0]);
            }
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

/// The argmin view of a [`Problem`].
struct Cost<'p, 'a>(&'p Problem<'a>);

impl argmin::core::CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.0.cost_of(u))
    }
}

fn nelder_mead(problem: &Problem<'_>, start: &[f64], step: &[f64], iters: u64) -> Vec<f64> {
    use argmin::core::{Executor, State};
    use argmin::solver::neldermead::NelderMead;
    let mut simplex = vec![start.to_vec()];
    for i in 0..start.len() {
        let mut v = start.to_vec();
        v[i] = if start[i] + step[i] <= 1.0 {
            start[i] + step[i]
        } else {
            start[i] - step[i]
        };
        simplex.push(v);
    }
    let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-12) else {
        return start.to_vec();
    };
    match Executor::new(Cost(problem), solver)
        .configure(|s| s.max_iters(iters))
        .run()
    {
        Ok(res) => {
            let state = res.state();
            match state.get_best_param() {
                Some(p) => p.clone(),
                None => start.to_vec(),
            }
        }
        Err(_) => start.to_vec(),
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
            for shrink in [1.0, 0.25] {
                u = nelder_mead(&problem, &u, &step(shrink), 80 * d + 80);
            }
            problem.penalised.set(false);
            for shrink in [0.25, 0.0625] {
                let Some((_, from)) = problem.best.borrow().clone() else {
                    break;
                };
                nelder_mead(&problem, &from, &step(shrink), 60 * d + 60);
            }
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
    RefineStats {
        starts: refinements.len(),
        improved: refinements.iter().filter(|r| r.row.is_some()).count(),
        on_front: result.rows.iter().filter(|r| r.refined).count(),
    }
}

// ---------------------------------------------------------------------------
// Benchmark data
// ---------------------------------------------------------------------------

/// The two point sets of the front benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchCase {
    /// Uniform in the unit cube (a front of ~10² points at n = 10⁶).
    Cube,
    /// Uniform on the simplex x+y+z = 1, each coordinate perturbed by
    /// U(−δ, δ), δ = [`SIMPLEX_NOISE`] (~80 % on the front).
    Simplex,
}

/// Perturbation of the simplex benchmark points.
pub const SIMPLEX_NOISE: f64 = 5e-4;

/// `n` seeded random 3-objective points (row-major) of `case`.
pub fn bench_points(n: usize, case: BenchCase, seed: u64) -> Vec<f64> {
    let mut state = seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        // SplitMix64, then 53 bits to (0, 1).
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(3 * n);
    for _ in 0..n {
        match case {
            BenchCase::Cube => {
                for _ in 0..3 {
                    out.push(next());
                }
            }
            BenchCase::Simplex => {
                let e = [-next().ln(), -next().ln(), -next().ln()];
                let s = e[0] + e[1] + e[2];
                for v in e {
                    out.push(v / s + SIMPLEX_NOISE * (2.0 * next() - 1.0));
                }
            }
        }
    }
    out
}

/// Times the first front of `n` points of `case` (best of `repeat`):
/// returns the front size and the seconds.
pub fn bench_front(case: BenchCase, n: usize, repeat: usize) -> (usize, f64) {
    let points = bench_points(n, case, 1);
    let mut best = f64::INFINITY;
    let mut front = 0;
    for _ in 0..repeat.max(1) {
        let t = std::time::Instant::now();
        let mask = std::hint::black_box(nondominated_mask(std::hint::black_box(&points), 3));
        best = best.min(t.elapsed().as_secs_f64());
        front = mask.iter().filter(|m| **m).count();
    }
    (front, best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rank_set_queries() {
        let mut s = RankSet::new(300_000);
        let xs = [0usize, 5, 63, 64, 4095, 4096, 200_000, 299_999];
        for &x in &xs {
            s.insert(x);
        }
        assert_eq!(s.pred(4), Some(0));
        assert_eq!(s.pred(63), Some(63));
        assert_eq!(s.pred(4094), Some(64));
        assert_eq!(s.pred(199_999), Some(4096));
        assert_eq!(s.succ(6), Some(63));
        assert_eq!(s.succ(4097), Some(200_000));
        assert_eq!(s.succ(299_999), Some(299_999));
        s.remove(0);
        assert_eq!(s.pred(4), None);
        s.remove(299_999);
        assert_eq!(s.succ(200_001), None);
        assert_eq!(s.pred(299_999), Some(200_000));
    }

    #[test]
    fn sort_positions_is_exact_with_ties_and_narrow_ranges() {
        // Values agreeing in many leading bits, an outlier stretching the
        // range, duplicates: the result must equal a comparison sort.
        for case in 0..3 {
            let vals: Vec<f64> = (0..5000u64)
                .map(|i| {
                    let h = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 20;
                    match case {
                        0 => (h % 977) as f64,
                        1 => 1000.0 + (h % 100_000) as f64 * 1e-12,
                        _ => {
                            if i == 7 {
                                1e300
                            } else {
                                (h % 5000) as f64 * 1e-9
                            }
                        }
                    }
                })
                .collect();
            let (got, same) = sort_positions(
                vals.len(),
                |i| vals[i],
                |a, b| vals[a].total_cmp(&vals[b]).then(a.cmp(&b)),
            );
            for j in 1..got.len() {
                if !same[j] {
                    assert!(vals[got[j] as usize] > vals[got[j - 1] as usize]);
                }
            }
            let mut want: Vec<u32> = (0..vals.len() as u32).collect();
            want.sort_by(|&a, &b| {
                vals[a as usize]
                    .total_cmp(&vals[b as usize])
                    .then(a.cmp(&b))
            });
            assert_eq!(got, want, "case {case}");
        }
    }

    #[test]
    fn order_key_is_monotone() {
        let vs = [-1e300, -2.0, -1e-300, 0.0, 1e-310, 1.0, 3.5, 1e300];
        for w in vs.windows(2) {
            assert!(order_key(w[0]) < order_key(w[1]));
        }
    }
}
