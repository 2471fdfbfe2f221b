//! Numbers that are one design point's value ([`f64`]) or four design
//! points' values side by side ([`F64x4`], structure of arrays), behind one
//! trait ([`Real`]), so that a kernel written once over `T: Real` runs on
//! either and the four lanes do exactly what the scalar does, operation by
//! operation: the same additions, multiplications, divisions and square
//! roots in the same order (each correctly rounded, no fused multiply-add,
//! which Rust never forms on its own), and every branch of the scalar
//! code a per-lane selection. So a lane's bits are the scalar's, which is
//! what keeps results independent of how points are grouped (threads,
//! shards, machines); `covariance::kinematic`'s tests prove it over the
//! parameter domain.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Design points evaluated side by side.
pub const LANES: usize = 4;

/// A real number or a set of lanes of them (see the module doc).
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A comparison's outcome, per lane.
    type Mask: Copy;

    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    fn abs(self) -> Self;
    /// [`f64::max`] per lane (NaN loses to a number).
    fn max(self, other: Self) -> Self;
    /// `self > other` per lane (false where either is NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane (false where either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// Per lane: `yes` where `mask`, else `no`.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;
    /// Whether `mask` holds in every lane.
    fn all(mask: Self::Mask) -> bool;
    /// `a && b` per lane.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The mask that holds in every lane.
    fn always() -> Self::Mask;
    /// Partial pivoting's row exchange in column `k` of `m` (and `r`): the
    /// first row `p ≥ k` of largest `|m[p][k]|` is exchanged with row `k`,
    /// in each lane on its own.
    fn pivot<const N: usize>(m: &mut [[Self; N]; N], r: &mut [Self; N], k: usize);
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        if mask {
            yes
        } else {
            no
        }
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn always() -> bool {
        true
    }
    #[inline(always)]
    fn pivot<const N: usize>(m: &mut [[f64; N]; N], r: &mut [f64; N], k: usize) {
        let mut p = k;
        for i in k + 1..N {
            if m[i][k].abs() > m[p][k].abs() {
                p = i;
            }
        }
        m.swap(k, p);
        r.swap(k, p);
    }
}

/// Four design points' values of one quantity (one lane each).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(32))]
pub struct F64x4(pub [f64; LANES]);

impl F64x4 {
    /// Lane `l` of `points` in each.
    #[inline(always)]
    pub fn gather<P>(points: &[P; LANES], value: impl Fn(&P) -> f64) -> Self {
        F64x4([
            value(&points[0]),
            value(&points[1]),
            value(&points[2]),
            value(&points[3]),
        ])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let a = self.0;
        F64x4([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.0, o.0);
        F64x4([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }

    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> [bool; LANES] {
        let (a, b) = (self.0, o.0);
        [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $method(self, o: F64x4) -> F64x4 {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        self.map(|a| -a)
    }
}

impl Real for F64x4 {
    type Mask = [bool; LANES];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x4([v; LANES])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, f64::max)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> [bool; LANES] {
        self.test(other, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> [bool; LANES] {
        self.test(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn select(mask: [bool; LANES], yes: Self, no: Self) -> Self {
        let (y, n) = (yes.0, no.0);
        F64x4(std::array::from_fn(|l| if mask[l] { y[l] } else { n[l] }))
    }
    #[inline(always)]
    fn all(mask: [bool; LANES]) -> bool {
        mask[0] && mask[1] && mask[2] && mask[3]
    }
    #[inline(always)]
    fn and(a: [bool; LANES], b: [bool; LANES]) -> [bool; LANES] {
        [a[0] && b[0], a[1] && b[1], a[2] && b[2], a[3] && b[3]]
    }
    #[inline(always)]
    fn always() -> [bool; LANES] {
        [true; LANES]
    }
    /// The scalar's rule in each lane: the pivot row's index is kept per
    /// lane, then rows `k` and that row exchange places by selection (in a
    /// lane at most one row `i > k` is the pivot row).
    #[inline(always)]
    fn pivot<const N: usize>(m: &mut [[Self; N]; N], r: &mut [Self; N], k: usize) {
        let mut p = [k; LANES];
        for i in k + 1..N {
            for l in 0..LANES {
                if m[i][k].0[l].abs() > m[p[l]][k].0[l].abs() {
                    p[l] = i;
                }
            }
        }
        for i in k + 1..N {
            let here = std::array::from_fn(|l| p[l] == i);
            if !here.iter().any(|&h| h) {
                continue;
            }
            for c in 0..N {
                let (top, row) = (m[k][c], m[i][c]);
                m[k][c] = Self::select(here, row, top);
                m[i][c] = Self::select(here, top, row);
            }
            let (top, row) = (r[k], r[i]);
            r[k] = Self::select(here, row, top);
            r[i] = Self::select(here, top, row);
        }
    }
}

/// `M x = r` by Gaussian elimination with partial pivoting, over any
/// [`Real`]; for `f64` it is [`crate::linalg::solve_array`] operation for
/// operation (a test holds the two to the same bits).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // m[i][c] against m[k][c]: two rows at once
pub fn solve<T: Real, const N: usize>(mut m: [[T; N]; N], mut r: [T; N]) -> [T; N] {
    let one = T::splat(1.0);
    for k in 0..N {
        T::pivot(&mut m, &mut r, k);
        let inv = one / m[k][k];
        for i in k + 1..N {
            let f = m[i][k] * inv;
            for c in k + 1..N {
                m[i][c] = m[i][c] - f * m[k][c];
            }
            r[i] = r[i] - f * r[k];
        }
    }
    for k in (0..N).rev() {
        let mut v = r[k];
        for c in k + 1..N {
            v = v - m[k][c] * r[c];
        }
        r[k] = v / m[k][k];
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four lanes of the elimination are four scalar solves bit for bit,
    /// over random systems whose lanes pivot differently, with exact ties
    /// and zeros in the pivot column (first row of largest size wins).
    #[test]
    fn lane_solves_are_the_scalar_solves_bit_for_bit() {
        let mut state = 7u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..20_000 {
            let mut ms = [[[0.0; 4]; 4]; LANES];
            let mut rs = [[0.0; 4]; LANES];
            for l in 0..LANES {
                for i in 0..4 {
                    for j in 0..4 {
                        // Every third case draws from {−1, 0, 1}: ties.
                        let v = next();
                        ms[l][i][j] = if case % 3 == 0 { (v * 3.0).round() } else { v };
                    }
                    rs[l][i] = next();
                }
            }
            let m: [[F64x4; 4]; 4] = std::array::from_fn(|i| {
                std::array::from_fn(|j| F64x4(std::array::from_fn(|l| ms[l][i][j])))
            });
            let r: [F64x4; 4] = std::array::from_fn(|i| F64x4(std::array::from_fn(|l| rs[l][i])));
            let lanes = solve(m, r);
            for l in 0..LANES {
                let scalar = crate::linalg::solve_array(ms[l], rs[l]);
                let generic = solve(ms[l], rs[l]);
                for i in 0..4 {
                    assert_eq!(lanes[i].0[l].to_bits(), scalar[i].to_bits(), "case {case}");
                    assert_eq!(generic[i].to_bits(), scalar[i].to_bits(), "case {case}");
                }
            }
        }
    }
}
