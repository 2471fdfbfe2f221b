//! Two `f64` lanes in one vector register, for evaluating two design
//! points with one instruction per operation.
//!
//! Every operation is the IEEE-754 operation of each lane (SSE2's packed
//! arithmetic rounds each lane as the scalar instruction does; nothing is
//! fused), so a lane's result has the bits the same scalar code gives.
//! On x86-64 (where SSE2 is part of the baseline) the lanes are an
//! `__m128d`; elsewhere two `f64`s, with the same results. Building with
//! `RUSTFLAGS="--cfg portable_lanes"` takes the two `f64`s on x86-64 too,
//! so that their tests run on this machine.

#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
use std::arch::x86_64::*;

/// Two `f64` lanes.
#[derive(Clone, Copy, Debug)]
pub struct F64x2(
    #[cfg(all(target_arch = "x86_64", not(portable_lanes)))] __m128d,
    #[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))] [f64; 2],
);

/// A per-lane condition from [`F64x2::le`] or [`F64x2::gt`].
#[derive(Clone, Copy, Debug)]
pub struct Mask2(
    #[cfg(all(target_arch = "x86_64", not(portable_lanes)))] __m128d,
    #[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))] [bool; 2],
);

// SAFETY (every `unsafe` block of the x86-64 lanes): the intrinsics are
// SSE2's, which every x86-64 processor has (the target's baseline).
#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
impl F64x2 {
    /// `[lo, hi]`.
    #[inline(always)]
    pub fn new(lo: f64, hi: f64) -> Self {
        unsafe { F64x2(_mm_set_pd(hi, lo)) }
    }

    /// Both lanes `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        unsafe { F64x2(_mm_set1_pd(v)) }
    }

    /// `[lane 0, lane 1]`.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 2] {
        unsafe {
            [
                _mm_cvtsd_f64(self.0),
                _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)),
            ]
        }
    }

    /// `|self|`.
    #[inline(always)]
    pub fn abs(self) -> Self {
        unsafe { F64x2(_mm_andnot_pd(_mm_set1_pd(-0.0), self.0)) }
    }

    /// `self <= o`, false where either is NaN.
    #[inline(always)]
    pub fn le(self, o: Self) -> Mask2 {
        unsafe { Mask2(_mm_cmple_pd(self.0, o.0)) }
    }

    /// `self > o`, false where either is NaN.
    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask2 {
        unsafe { Mask2(_mm_cmpgt_pd(self.0, o.0)) }
    }
}

#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
impl Mask2 {
    /// `a` in the lanes where the condition holds, `b` elsewhere.
    #[inline(always)]
    pub fn select(self, a: F64x2, b: F64x2) -> F64x2 {
        unsafe {
            F64x2(_mm_or_pd(
                _mm_and_pd(self.0, a.0),
                _mm_andnot_pd(self.0, b.0),
            ))
        }
    }

    /// False in both lanes.
    #[inline(always)]
    pub fn none() -> Self {
        unsafe { Mask2(_mm_setzero_pd()) }
    }

    /// `self` and not `o`, lane by lane.
    #[inline(always)]
    pub fn and_not(self, o: Mask2) -> Mask2 {
        unsafe { Mask2(_mm_andnot_pd(o.0, self.0)) }
    }

    /// The condition in each lane.
    #[inline(always)]
    pub fn to_array(self) -> [bool; 2] {
        let bits = unsafe { _mm_movemask_pd(self.0) };
        [bits & 1 != 0, bits & 2 != 0]
    }
}

#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
impl std::ops::Neg for F64x2 {
    type Output = F64x2;
    /// The sign flipped, as scalar negation (`-0.0` for `0.0`).
    #[inline(always)]
    fn neg(self) -> F64x2 {
        unsafe { F64x2(_mm_xor_pd(self.0, _mm_set1_pd(-0.0))) }
    }
}

#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
macro_rules! packed {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl std::ops::$trait for F64x2 {
            type Output = F64x2;
            #[inline(always)]
            fn $method(self, o: F64x2) -> F64x2 {
                unsafe { F64x2($intrinsic(self.0, o.0)) }
            }
        }
    };
}

#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
packed!(Add, add, _mm_add_pd);
#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
packed!(Sub, sub, _mm_sub_pd);
#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
packed!(Mul, mul, _mm_mul_pd);
#[cfg(all(target_arch = "x86_64", not(portable_lanes)))]
packed!(Div, div, _mm_div_pd);

#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
impl F64x2 {
    #[inline(always)]
    pub fn new(lo: f64, hi: f64) -> Self {
        F64x2([lo, hi])
    }
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        F64x2([v, v])
    }
    #[inline(always)]
    pub fn to_array(self) -> [f64; 2] {
        self.0
    }
    #[inline(always)]
    pub fn abs(self) -> Self {
        F64x2(self.0.map(f64::abs))
    }
    #[inline(always)]
    pub fn le(self, o: Self) -> Mask2 {
        Mask2([self.0[0] <= o.0[0], self.0[1] <= o.0[1]])
    }
    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask2 {
        Mask2([self.0[0] > o.0[0], self.0[1] > o.0[1]])
    }
}

#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
impl Mask2 {
    #[inline(always)]
    pub fn select(self, a: F64x2, b: F64x2) -> F64x2 {
        F64x2([0, 1].map(|l| if self.0[l] { a.0[l] } else { b.0[l] }))
    }
    #[inline(always)]
    pub fn none() -> Self {
        Mask2([false; 2])
    }
    #[inline(always)]
    pub fn and_not(self, o: Mask2) -> Mask2 {
        Mask2([self.0[0] && !o.0[0], self.0[1] && !o.0[1]])
    }
    #[inline(always)]
    pub fn to_array(self) -> [bool; 2] {
        self.0
    }
}

#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
impl std::ops::Neg for F64x2 {
    type Output = F64x2;
    #[inline(always)]
    fn neg(self) -> F64x2 {
        F64x2(self.0.map(|v| -v))
    }
}

#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
macro_rules! lane_wise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl std::ops::$trait for F64x2 {
            type Output = F64x2;
            #[inline(always)]
            fn $method(self, o: F64x2) -> F64x2 {
                F64x2([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
    };
}

#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
lane_wise!(Add, add, +);
#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
lane_wise!(Sub, sub, -);
#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
lane_wise!(Mul, mul, *);
#[cfg(not(all(target_arch = "x86_64", not(portable_lanes))))]
lane_wise!(Div, div, /);

#[cfg(test)]
mod tests {
    use super::*;

    /// Values where an operation's rounding, sign or NaN could differ.
    const HARD: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        1e-310,
        -3e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        0.1,
        std::f64::consts::PI,
        -7.0 / 3.0,
    ];

    /// Every operation gives each lane the scalar operation's bits
    /// (NaN as NaN), and comparisons and selections its verdict.
    #[test]
    fn each_lane_is_the_scalar_operation() {
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        for &a in &HARD {
            for &b in &HARD {
                let (x, y) = (F64x2::new(a, b), F64x2::new(b, a));
                let check = |got: F64x2, want: [f64; 2], what: &str| {
                    let got = got.to_array();
                    assert!(
                        same(got[0], want[0]) && same(got[1], want[1]),
                        "{what} of {a:e}, {b:e}: {got:?} against {want:?}"
                    );
                };
                check(x + y, [a + b, b + a], "+");
                check(x - y, [a - b, b - a], "-");
                check(x * y, [a * b, b * a], "*");
                check(x / y, [a / b, b / a], "/");
                check(-x, [-a, -b], "neg");
                check(x.abs(), [a.abs(), b.abs()], "abs");
                check(F64x2::splat(a), [a, a], "splat");
                assert_eq!(x.le(y).to_array(), [a <= b, b <= a]);
                assert_eq!(x.gt(y).to_array(), [a > b, b > a]);
                let (gt, le) = (x.gt(y), x.le(y));
                assert_eq!(gt.and_not(le).to_array(), [a > b, b > a]);
                assert_eq!(gt.and_not(gt).to_array(), [false; 2]);
                assert_eq!(Mask2::none().to_array(), [false; 2]);
                let pick = |p: f64, q: f64| if p > q { p } else { q };
                check(x.gt(y).select(x, y), [pick(a, b), pick(b, a)], "select");
            }
        }
    }
}
