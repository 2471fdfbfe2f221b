//! An exact pre-filter for 3-objective fronts: a grid of running minima of
//! the third objective over the first two, built from a few known points
//! (pivots), says in a few operations whether some pivot strictly
//! dominates a point. Such a point cannot be on the front, so it can be
//! dropped before the sorts; every other point is kept.

/// Running minima of the pivots' third objective over a grid of the first
/// two (all in minimisation form).
#[derive(Debug, Clone)]
pub struct DominanceGrid {
    /// The lower corner of the grid, per axis.
    lo: [f64; 2],
    /// Cells per unit, per axis.
    scale: [f64; 2],
    /// Cells along each side.
    side: usize,
    /// Row-major `side × side`: the least third objective of the pivots
    /// registered at or below-left of each cell (∞ where none is).
    min_third: Vec<f64>,
}

impl DominanceGrid {
    /// The grid of `side × side` cells over `pivots` (row-major, three
    /// finite values per point), or None if they do not span a range in
    /// both of the first two objectives.
    pub fn new(pivots: &[f64], side: usize) -> Option<DominanceGrid> {
        assert_eq!(pivots.len() % 3, 0, "three values per pivot");
        assert!(side >= 2, "at least 2 cells a side");
        let range = |axis: usize| {
            pivots
                .chunks_exact(3)
                .map(|p| p[axis])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                })
        };
        let [(lo0, hi0), (lo1, hi1)] = [range(0), range(1)];
        let scale = [side as f64 / (hi0 - lo0), side as f64 / (hi1 - lo1)];
        if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
            return None;
        }
        let mut grid = DominanceGrid {
            lo: [lo0, lo1],
            scale,
            side,
            min_third: vec![f64::INFINITY; side * side],
        };
        // A pivot is registered one cell above its own on both axes: a
        // point looked up in that cell or beyond lies in a higher cell, so
        // (the cell being monotone in the value) strictly beyond the pivot
        // on both axes, whatever the rounding.
        for p in pivots.chunks_exact(3) {
            let (Some(i), Some(j)) = (grid.cell(0, p[0]), grid.cell(1, p[1])) else {
                continue;
            };
            if i + 1 < side && j + 1 < side {
                let at = &mut grid.min_third[(i + 1) * side + j + 1];
                *at = at.min(p[2]);
            }
        }
        for i in 0..side {
            for j in 0..side {
                let mut m = grid.min_third[i * side + j];
                if i > 0 {
                    m = m.min(grid.min_third[(i - 1) * side + j]);
                }
                if j > 0 {
                    m = m.min(grid.min_third[i * side + j - 1]);
                }
                grid.min_third[i * side + j] = m;
            }
        }
        Some(grid)
    }

    /// The cell of value `v` on `axis`: non-decreasing in `v`; None below
    /// the grid (no pivot lies strictly below such a value on that axis).
    #[inline]
    fn cell(&self, axis: usize, v: f64) -> Option<usize> {
        let t = (v - self.lo[axis]) * self.scale[axis];
        // `as` saturates: a value beyond the grid falls in its last cell.
        (t >= 0.0).then(|| (t as usize).min(self.side - 1))
    }

    /// Whether a pivot strictly dominates `p` (three values, minimisation
    /// form): strictly below it on the first two objectives and not above
    /// it on the third. False means only that no pivot was found to.
    #[inline]
    pub fn dominates(&self, p: &[f64]) -> bool {
        match (self.cell(0, p[0]), self.cell(1, p[1])) {
            (Some(i), Some(j)) => p[2] >= self.min_third[i * self.side + j],
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, levels: u64, seed: u64) -> Vec<f64> {
        let mut h = seed | 1;
        (0..3 * n)
            .map(|_| {
                h ^= h << 13;
                h ^= h >> 7;
                h ^= h << 17;
                (h % levels) as f64 * 0.25 - 3.0
            })
            .collect()
    }

    #[test]
    fn a_point_is_rejected_only_if_a_pivot_strictly_dominates_it() {
        // Coarse values (ties on every axis, points equal to pivots), grids
        // of several sizes; and most points a good set of pivots dominates
        // are found.
        for (case, &(levels, side)) in [(6u64, 2usize), (40, 16), (1000, 256), (9, 256)]
            .iter()
            .enumerate()
        {
            let pivots = points(200, levels, 11 + case as u64);
            let probe = points(5000, levels, 97 + case as u64);
            let grid = DominanceGrid::new(&pivots, side).expect("a range");
            let (mut rejected, mut dominated) = (0, 0);
            for p in probe.chunks_exact(3).chain(pivots.chunks_exact(3)) {
                let strictly = pivots
                    .chunks_exact(3)
                    .any(|q| q.iter().zip(p).all(|(a, b)| a <= b) && q != p);
                let found = grid.dominates(p);
                assert!(!found || strictly, "case {case}: {p:?} rejected");
                rejected += found as usize;
                dominated += strictly as usize;
            }
            if side == 256 && levels == 1000 {
                assert!(rejected * 10 >= dominated * 8, "{rejected} of {dominated}");
            }
        }
    }

    #[test]
    fn degenerate_pivots_give_no_grid() {
        assert!(DominanceGrid::new(&[1.0, 2.0, 3.0, 1.0, 5.0, 0.0], 8).is_none());
        assert!(DominanceGrid::new(&[], 8).is_none());
    }
}
