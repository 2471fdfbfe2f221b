//! The exact non-dominated set (see the [module documentation](super)
//! for the order and the algorithms).

use std::cmp::Ordering;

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

/// Dense ranks of the second of three objectives (equal values, equal
/// ranks), by position, and the number of distinct values.
fn second_ranks(values: &[f64]) -> (Vec<u32>, usize) {
    let n = values.len() / 3;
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
    (rank, r as usize + 1)
}

/// The 3-objective sweep over the points in lexicographic `order`, with the
/// second objective's dense ranks `rank` (of `m` distinct values).
fn front_3(values: &[f64], order: &[u32], rank: Vec<u32>, m: usize) -> Vec<usize> {
    // The sweep reads ranks and third objectives in sweep order: gather
    // them first (independent loads) so the loop itself reads sequentially.
    let ranks: Vec<u32> = order.iter().map(|&i| rank[i as usize]).collect();
    drop(rank);
    let thirds: Vec<f64> = order.iter().map(|&i| values[3 * i as usize + 2]).collect();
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
pub fn front_positions<I: Fn(usize) -> u64 + Sync>(values: &[f64], k: usize, id: I) -> Vec<usize> {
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
fn front_clean<I: Fn(usize) -> u64 + Sync>(values: &[f64], k: usize, id: &I) -> Vec<usize> {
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
fn prefilter<I: Fn(usize) -> u64 + Sync>(values: &[f64], k: usize, id: &I) -> Option<Vec<usize>> {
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
fn front_sorted<I: Fn(usize) -> u64 + Sync>(values: &[f64], k: usize, id: &I) -> Vec<usize> {
    let n = values.len() / k;
    if n == 0 {
        return Vec::new();
    }
    if k == 3 {
        // The two sorts are independent: side by side for a large set (a
        // merge of fronts runs alone; elsewhere the other half is simply
        // taken by the same thread).
        let (order, (rank, m)) = if n >= PARALLEL_SORTS_MIN_POINTS {
            rayon::join(|| lex_order(values, k, id), || second_ranks(values))
        } else {
            (lex_order(values, k, id), second_ranks(values))
        };
        return front_3(values, &order, rank, m);
    }
    let order = lex_order(values, k, id);
    match k {
        1 => vec![order[0] as usize],
        2 => front_2(values, &order),
        _ => front_k(values, k, &order),
    }
}

/// Sets at least this large sort by both orders side by side.
const PARALLEL_SORTS_MIN_POINTS: usize = 1 << 15;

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

    /// The front of the points `values` (row-major, `k` per point,
    /// minimisation form) with ids `ids`, the point at position `i` carrying
    /// `item(i)`: the set that pushing them all and reducing would give,
    /// with only the front's points copied.
    pub fn from_slices(
        k: usize,
        values: &[f64],
        ids: &[u64],
        item: impl Fn(usize) -> T,
    ) -> FrontSet<T> {
        assert_eq!(values.len(), ids.len() * k);
        let keep = front_positions(values, k, |i| ids[i]);
        FrontSet {
            k,
            // As `push` stores them: -0.0 as 0.0.
            values: keep
                .iter()
                .flat_map(|&i| values[i * k..(i + 1) * k].iter().map(|v| v + 0.0))
                .collect(),
            ids: keep.iter().map(|&i| ids[i]).collect(),
            items: keep.into_iter().map(item).collect(),
        }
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

    /// The same points with new ids and payloads, `f(id, item)` for each:
    /// `f`'s ids must be in the same order as the old ones (the set stays
    /// reduced and in order only then).
    pub fn map<U>(self, mut f: impl FnMut(u64, T) -> (u64, U)) -> FrontSet<U> {
        let (ids, items) = self
            .ids
            .into_iter()
            .zip(self.items)
            .map(|(id, item)| f(id, item))
            .unzip();
        FrontSet {
            k: self.k,
            values: self.values,
            ids,
            items,
        }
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
    fn a_large_3_objective_sweep_with_its_sorts_side_by_side_is_the_front() {
        // Past PARALLEL_SORTS_MIN_POINTS, without the pre-filter: coarse
        // values (ties in every objective, exact duplicates), checked from
        // the definition in O(n |F|): no front point is preceded by another,
        // and every other point is preceded by a front point.
        let n = PARALLEL_SORTS_MIN_POINTS + 7_000;
        // Near the plane x + y + z = 100 (a front of about a thousand).
        let mut h = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = |m: u64| {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h % m) as f64
        };
        let values: Vec<f64> = (0..n)
            .flat_map(|_| {
                let (x, y) = (next(50), next(50));
                [x, y, 100.0 - x - y + next(4)]
            })
            .collect();
        let p = |i: usize| &values[3 * i..3 * i + 3];
        let precedes = |a: usize, b: usize| {
            p(a).iter().zip(p(b)).all(|(x, y)| x <= y) && (p(a) != p(b) || a < b)
        };
        let front = front_sorted(&values, 3, &|i| i as u64);
        let mut on = vec![false; n];
        for &i in &front {
            on[i] = true;
        }
        assert!(front.len() > 10);
        for &i in &front {
            assert!(
                !front.iter().any(|&j| j != i && precedes(j, i)),
                "{i} preceded"
            );
        }
        for i in (0..n).filter(|&i| !on[i]) {
            assert!(front.iter().any(|&j| precedes(j, i)), "{i} not preceded");
        }
        let lex = |a: usize, b: usize| p(a).partial_cmp(p(b)).unwrap().then(a.cmp(&b));
        assert!(
            front.windows(2).all(|w| lex(w[0], w[1]).is_lt()),
            "in order"
        );
    }

    #[test]
    fn order_key_is_monotone() {
        let vs = [-1e300, -2.0, -1e-300, 0.0, 1e-310, 1.0, 3.5, 1e300];
        for w in vs.windows(2) {
            assert!(order_key(w[0]) < order_key(w[1]));
        }
    }
}
