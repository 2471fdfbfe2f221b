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

/// Scratch of [`sort_positions`]: the packed keys, the radix sort's
/// second buffer and its digit histograms.
#[derive(Debug, Default)]
struct SortScratch {
    a: Vec<u64>,
    t: Vec<u64>,
    hist: Vec<[u32; BUCKETS]>,
}

/// Radix digit width of [`sort_positions`].
const BITS: u32 = 11;
const BUCKETS: usize = 1 << BITS;
const MASK: u64 = (BUCKETS - 1) as u64;

/// Positions `0..n` sorted by `value(i)` (finite, no `-0.0`), ties broken
/// by `tie(a, b)`, which must compare the exact values first; it is called
/// only within runs of positions whose cut keys (below) agree. Writes the
/// order to `order` and, for each sorted place, whether its cut key equals
/// the previous one's to `same` (false means the values differ).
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
    scratch: &mut SortScratch,
    order: &mut Vec<u32>,
    same: &mut Vec<bool>,
) {
    assert!(n <= u32::MAX as usize, "too many points for one sort");
    let idx_bits = (usize::BITS - n.saturating_sub(1).leading_zeros()).max(1);
    let key_bits = 64 - idx_bits;
    let idx_mask = (1u64 << idx_bits) - 1;
    let SortScratch { a, t, hist } = scratch;
    a.clear();
    a.extend((0..n).map(|i| order_key(value(i))));
    let (lo, hi) = a
        .iter()
        .fold((u64::MAX, 0u64), |(a, b), &k| (a.min(k), b.max(k)));
    let shift = (64 - (lo ^ hi).leading_zeros()).saturating_sub(key_bits);
    for (e, i) in a.iter_mut().zip(0u64..) {
        *e = (((*e - lo) >> shift) << idx_bits) | i;
    }
    if n >= 512 {
        let passes = key_bits.div_ceil(BITS) as usize;
        hist.clear();
        hist.resize(passes, [0u32; BUCKETS]);
        for &e in a.iter() {
            for (p, h) in hist.iter_mut().enumerate() {
                h[((e >> (idx_bits as usize + p * BITS as usize)) & MASK) as usize] += 1;
            }
        }
        // Every entry of `t` is written before it is read.
        t.resize(n, 0);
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
            for &e in a.iter() {
                let d = ((e >> shift) & MASK) as usize;
                t[h[d] as usize] = e;
                h[d] += 1;
            }
            std::mem::swap(a, t);
        }
    } else {
        a.sort_unstable();
    }
    order.clear();
    order.extend(a.iter().map(|&e| (e & idx_mask) as u32));
    same.clear();
    same.resize(n, false);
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
}

/// Positions of the points in lexicographic order (objectives, then id),
/// into `ws.order`.
fn lex_order<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I, ws: &mut Scratch) {
    sort_positions(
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
        &mut ws.sort,
        &mut ws.order,
        &mut ws.same,
    );
}

/// An ordered set of integers in `0..m`: a 64-ary hierarchical bitset with
/// predecessor and successor queries in `O(log₆₄ m)`.
#[derive(Debug, Default)]
struct RankSet {
    levels: Vec<Vec<u64>>,
}

impl RankSet {
    #[cfg(test)]
    fn new(m: usize) -> RankSet {
        let mut s = RankSet::default();
        s.reset(m);
        s
    }

    /// Empties the set and sizes it for `0..m`, keeping its allocations.
    fn reset(&mut self, m: usize) {
        let mut size = m.max(1);
        let mut lvl = 0;
        loop {
            let words = size.div_ceil(64);
            if lvl == self.levels.len() {
                self.levels.push(Vec::new());
            }
            let level = &mut self.levels[lvl];
            level.clear();
            level.resize(words, 0);
            lvl += 1;
            if words == 1 {
                break;
            }
            size = words;
        }
        self.levels.truncate(lvl);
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

fn front_2(values: &[f64], order: &[u32], out: &mut Vec<usize>) {
    let mut best = f64::INFINITY;
    for &i in order {
        let i = i as usize;
        let y = values[2 * i + 1];
        if y < best {
            best = y;
            out.push(i);
        }
    }
}

fn front_3(values: &[f64], ws: &mut Scratch, out: &mut Vec<usize>) {
    let Scratch {
        sort,
        order,
        same,
        by_second,
        rank,
        ranks,
        thirds,
        stair,
        third,
        ..
    } = ws;
    let n = order.len();
    // Dense ranks of the second objective.
    sort_positions(
        n,
        |i| values[3 * i + 1],
        |a, b| values[3 * a + 1].total_cmp(&values[3 * b + 1]),
        sort,
        by_second,
        same,
    );
    // Every entry of `rank` is written before it is read.
    rank.resize(n, 0);
    rank[by_second[0] as usize] = 0;
    let mut r = 0u32;
    for j in 1..n {
        let (prev, this) = (by_second[j - 1] as usize, by_second[j] as usize);
        // Different cut keys mean different values; equal ones are checked.
        if !same[j] || values[3 * this + 1] != values[3 * prev + 1] {
            r += 1;
        }
        rank[this] = r;
    }
    // The sweep reads ranks and third objectives in sweep order: gather
    // them first (independent loads) so the loop itself reads sequentially.
    ranks.clear();
    ranks.extend(order.iter().map(|&i| rank[i as usize]));
    thirds.clear();
    thirds.extend(order.iter().map(|&i| values[3 * i as usize + 2]));
    let m = r as usize + 1;
    stair.reset(m);
    // Read only where `stair` holds a rank, which is written first.
    third.resize(m, 0.0);
    for (j, (&r, &z)) in ranks.iter().zip(thirds.iter()).enumerate() {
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
}

fn front_k(values: &[f64], k: usize, order: &[u32], out: &mut Vec<usize>) {
    let mut front: Vec<f64> = Vec::new();
    let mut last_hit = 0usize;
    for &i in order {
        let i = i as usize;
        let p = &values[i * k..(i + 1) * k];
        let covers = |f: &[f64]| f.iter().zip(p).all(|(a, b)| a <= b);
        let m = front.len() / k;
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
}

/// The buffers of one front computation, kept between computations (by a
/// [`FrontBuilder`], or a caller reducing many sets) so that sorting and
/// sweeping large sets again and again does not allocate and fault in
/// fresh memory each time.
#[derive(Debug, Default)]
pub struct FrontWorkspace {
    scratch: Scratch,
    /// The positions kept by the last front computation.
    pub(super) kept: Vec<usize>,
    /// Position → place on the front (`u32::MAX`: not on it).
    pub(super) place: Vec<u32>,
    /// Destination of each kept point while a set is put in order.
    pub(super) destination: Vec<usize>,
}

/// The sorts', sweep's and pre-filter's buffers.
#[derive(Debug, Default)]
struct Scratch {
    sort: SortScratch,
    /// Lexicographic order of the points.
    order: Vec<u32>,
    same: Vec<bool>,
    /// The 3-objective sweep's order by the second objective, its dense
    /// ranks (by position and in sweep order), third objectives in sweep
    /// order, staircase and the staircase's third objectives.
    by_second: Vec<u32>,
    rank: Vec<u32>,
    ranks: Vec<u32>,
    thirds: Vec<f64>,
    stair: RankSet,
    third: Vec<f64>,
    /// The pre-filter's sample, its values, its front (the pivots), their
    /// values, the positions it keeps and their values.
    sample: Vec<usize>,
    sample_values: Vec<f64>,
    pivots: Vec<usize>,
    pivot_values: Vec<f64>,
    keep: Vec<usize>,
    kept_values: Vec<f64>,
}

/// Positions of the non-dominated points (all objectives minimised) of
/// `values` (row-major, `k` per point), in lexicographic order of their
/// objectives then ids; `id(i)` breaks ties between exact duplicates (the
/// smallest is kept). Points with a non-finite value are never on the front.
pub fn front_positions<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: I) -> Vec<usize> {
    let mut out = Vec::new();
    front_positions_with(values, k, id, &mut FrontWorkspace::default(), &mut out);
    out
}

/// [`front_positions`] into `out` (cleared first), with the buffers of `ws`.
pub fn front_positions_with<I: Fn(usize) -> u64>(
    values: &[f64],
    k: usize,
    id: I,
    ws: &mut FrontWorkspace,
    out: &mut Vec<usize>,
) {
    assert!(k >= 1, "at least one objective");
    assert_eq!(values.len() % k, 0, "values hold k per point");
    out.clear();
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
        front_clean(&sub, k, &|j| id(keep[j]), &mut ws.scratch, out);
        for j in out.iter_mut() {
            *j = keep[*j];
        }
        return;
    }
    front_clean(values, k, &id, &mut ws.scratch, out);
}

/// [`front_positions`] of finite values without `-0.0`.
fn front_clean<I: Fn(usize) -> u64>(
    values: &[f64],
    k: usize,
    id: &I,
    ws: &mut Scratch,
    out: &mut Vec<usize>,
) {
    let n = values.len() / k;
    if k >= 2 && n >= PREFILTER_MIN_POINTS && prefilter(values, k, id, ws) {
        let keep = std::mem::take(&mut ws.keep);
        let mut sub = std::mem::take(&mut ws.kept_values);
        sub.clear();
        sub.extend(
            keep.iter()
                .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied()),
        );
        front_sorted(&sub, k, &|j| id(keep[j]), ws, out);
        for j in out.iter_mut() {
            *j = keep[*j];
        }
        ws.keep = keep;
        ws.kept_values = sub;
        return;
    }
    front_sorted(values, k, id, ws, out);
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
/// front: whatever they precede, their pivot precedes too. Leaves the
/// positions kept in `ws.keep` and returns true, or returns false if the
/// sample says the filter would not pay.
fn prefilter<I: Fn(usize) -> u64>(values: &[f64], k: usize, id: &I, ws: &mut Scratch) -> bool {
    let n = values.len() / k;
    let stride = n / PREFILTER_SAMPLE;
    let mut sample = std::mem::take(&mut ws.sample);
    let mut sample_values = std::mem::take(&mut ws.sample_values);
    let mut pivots = std::mem::take(&mut ws.pivots);
    sample.clear();
    sample.extend((0..PREFILTER_SAMPLE).map(|s| s * stride));
    sample_values.clear();
    sample_values.extend(
        sample
            .iter()
            .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied()),
    );
    front_sorted(&sample_values, k, &|j| id(sample[j]), ws, &mut pivots);
    for j in pivots.iter_mut() {
        *j = sample[*j];
    }
    ws.sample = sample;
    ws.sample_values = sample_values;
    if pivots.len() > PREFILTER_MAX_PIVOTS {
        ws.pivots = pivots;
        return false;
    }
    // Most dominating first: smallest coordinate sum.
    let sum = |i: usize| values[i * k..(i + 1) * k].iter().sum::<f64>();
    pivots.sort_by(|&a, &b| sum(a).total_cmp(&sum(b)));
    let pivot_values = &mut ws.pivot_values;
    pivot_values.clear();
    pivot_values.extend(
        pivots
            .iter()
            .flat_map(|&i| values[i * k..(i + 1) * k].iter().copied()),
    );
    let keep = &mut ws.keep;
    keep.clear();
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
    ws.pivots = pivots;
    true
}

/// The front by a lexicographic sort and one sweep, into `out`.
fn front_sorted<I: Fn(usize) -> u64>(
    values: &[f64],
    k: usize,
    id: &I,
    ws: &mut Scratch,
    out: &mut Vec<usize>,
) {
    out.clear();
    if values.is_empty() {
        return;
    }
    lex_order(values, k, id, ws);
    match k {
        1 => out.push(ws.order[0] as usize),
        2 => front_2(values, &ws.order, out),
        3 => front_3(values, ws, out),
        _ => front_k(values, k, &ws.order, out),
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

#[cfg(test)]
mod tests {
    use super::super::front_set::FrontBuilder;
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
            let (mut got, mut same) = (Vec::new(), Vec::new());
            sort_positions(
                vals.len(),
                |i| vals[i],
                |a, b| vals[a].total_cmp(&vals[b]).then(a.cmp(&b)),
                &mut SortScratch::default(),
                &mut got,
                &mut same,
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

    /// The front by definition: the points no other point precedes
    /// (dominates, or duplicates with a smaller id), in lexicographic order.
    fn brute_front(values: &[f64], k: usize) -> Vec<usize> {
        let n = values.len() / k;
        let p = |i: usize| &values[i * k..(i + 1) * k];
        let precedes = |a: usize, b: usize| {
            let le = p(a).iter().zip(p(b)).all(|(x, y)| x <= y);
            le && (p(a) != p(b) || a < b)
        };
        let mut front: Vec<usize> = (0..n)
            .filter(|&b| !(0..n).any(|a| a != b && precedes(a, b)))
            .collect();
        front.sort_by(|&a, &b| {
            p(a).iter()
                .zip(p(b))
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(a.cmp(&b))
        });
        front
    }

    #[test]
    fn a_reused_workspace_gives_every_front_by_definition() {
        // One workspace and one builder through sets that grow and shrink,
        // with 2, 3 and 4 objectives, coarse values (many ties and exact
        // duplicates) and sets large enough for the pre-filter: stale
        // buffers from a larger or differently shaped set must not leak
        // into a later front.
        let mut ws = FrontWorkspace::default();
        let mut builder: FrontBuilder<usize> = FrontBuilder::new(3, 1000);
        let mut out = Vec::new();
        let mut h = 0x2545_f491_4f6c_dd1du64;
        let mut next = |levels: u64| {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h % levels) as f64
        };
        for (case, &(n, k, levels)) in [
            (20_000, 3, 400),
            (300, 3, 7),
            (17_000, 2, 1000),
            (5_000, 4, 6),
            (40, 3, 3),
            (18_000, 3, 60),
            (1, 3, 5),
        ]
        .iter()
        .enumerate()
        {
            let values: Vec<f64> = (0..n * k).map(|_| next(levels)).collect();
            let want = brute_front(&values, k);
            front_positions_with(&values, k, |i| i as u64, &mut ws, &mut out);
            assert_eq!(out, want, "case {case}: front_positions_with");
            if k == 3 {
                for i in 0..n {
                    builder.push(&values[i * k..(i + 1) * k], i as u64, i);
                }
                let got: Vec<usize> = builder.take_front().into_items();
                assert_eq!(got, want, "case {case}: FrontBuilder::take_front");
                assert_eq!(builder.held(), 0);
            }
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
