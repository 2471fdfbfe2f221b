//! Small dense helpers for the per-point kernels and frequency responses.
//!
//! Every small dense solve in the crate goes through one Gaussian
//! elimination, [`eliminate`] (partial pivoting, row-major storage with a
//! leading dimension, the caller's storage as workspace: it allocates
//! nothing). The wrappers below give it the shapes the callers hold.

use num_complex::Complex64;
use std::ops::{Div, Mul, SubAssign};

/// A scalar [`eliminate`] works over (real or complex).
pub trait Scalar: Copy + PartialEq + Mul<Output = Self> + Div<Output = Self> + SubAssign {
    const ZERO: Self;
    const ONE: Self;
    /// The size a pivot is chosen by (`|x|`).
    fn magnitude(self) -> f64;
    /// The real number `v` as this scalar.
    fn from_real(v: f64) -> Self;
}

impl Scalar for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    #[inline(always)]
    fn magnitude(self) -> f64 {
        self.abs()
    }
    #[inline(always)]
    fn from_real(v: f64) -> f64 {
        v
    }
}

impl Scalar for Complex64 {
    const ZERO: Complex64 = Complex64::new(0.0, 0.0);
    const ONE: Complex64 = Complex64::new(1.0, 0.0);
    #[inline(always)]
    fn magnitude(self) -> f64 {
        self.norm()
    }
    #[inline(always)]
    fn from_real(v: f64) -> Complex64 {
        Complex64::new(v, 0.0)
    }
}

/// What [`eliminate`] does with a pivot that is tiny against the largest
/// entry of the matrix, `max|m|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TinyPivot {
    /// Divide by it anyway: a singular matrix yields non-finite entries
    /// (the callers' matrices are nonsingular by construction).
    Keep,
    /// Replace a pivot of magnitude below `ε·max|m|` (at least the
    /// smallest normal number) by that value, as LAPACK `dlasy2` does: the
    /// result is always finite.
    Perturb,
    /// Give up (return false) at a pivot of magnitude `≤ tol·max|m|`.
    Refuse(f64),
}

/// How [`eliminate`] pivots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pivoting {
    pub tiny: TinyPivot,
    /// Among rows of equal largest magnitude take the last, not the first
    /// (as the KKT polish of `schedule::qp` and the complex solves always
    /// have: the ±1 coefficients of constraints and kinematic rows tie
    /// often, and the golden schedule's bits depend on the choice).
    pub last_on_ties: bool,
}

impl Pivoting {
    /// First largest row, tiny pivots kept.
    pub const PLAIN: Pivoting = Pivoting {
        tiny: TinyPivot::Keep,
        last_on_ties: false,
    };
    /// The complex solves' rule (last largest row, tiny pivots kept): the
    /// harmonic and band-limited golden bits depend on it.
    pub const COMPLEX: Pivoting = Pivoting {
        tiny: TinyPivot::Keep,
        last_on_ties: true,
    };
}

/// Solves `M x = rhs` in place by Gaussian elimination with partial
/// pivoting (by default the first row of largest magnitude): `rhs`
/// (length n) becomes `x`; `m` holds the n×n matrix row-major with leading
/// dimension `ld ≥ n` (row i is `m[i·ld .. i·ld + n]`) and is overwritten
/// by its elimination. Returns false only when `pivoting.tiny` is
/// [`TinyPivot::Refuse`] and a pivot fell below its bound.
///
/// Inlined into each caller, so that the fixed sizes of the per-point
/// kernels (n = 2, 4, 8, 10) unroll with their bounds known.
#[inline(always)]
pub fn eliminate<T: Scalar>(m: &mut [T], ld: usize, rhs: &mut [T], pivoting: Pivoting) -> bool {
    eliminate_many(m, ld, &mut [rhs], pivoting)
}

/// [`eliminate`] for several right-hand sides at once (each of length n,
/// each becoming its solution): one elimination of `m`, and on every
/// right-hand side the very operations, in the same order, that
/// [`eliminate`] applies to one, so each solution has the same bits as
/// its own solve.
#[inline(always)]
pub fn eliminate_many<T: Scalar>(
    m: &mut [T],
    ld: usize,
    rhs: &mut [&mut [T]],
    pivoting: Pivoting,
) -> bool {
    let n = rhs.first().map_or(0, |r| r.len());
    debug_assert!(rhs.iter().all(|r| r.len() == n));
    let tiny = pivoting.tiny;
    assert!(ld >= n && m.len() >= n.saturating_sub(1) * ld + n);
    let floor = match tiny {
        TinyPivot::Keep => 0.0,
        TinyPivot::Perturb | TinyPivot::Refuse(_) => {
            let mut scale = 0.0f64;
            for i in 0..n {
                for v in &m[i * ld..i * ld + n] {
                    scale = scale.max(v.magnitude());
                }
            }
            match tiny {
                TinyPivot::Refuse(tol) => tol * scale,
                _ => (f64::EPSILON * scale).max(f64::MIN_POSITIVE),
            }
        }
    };
    for k in 0..n {
        let mut p = k;
        let mut best = m[k * ld + k].magnitude();
        for i in k + 1..n {
            let v = m[i * ld + k].magnitude();
            if v > best || (pivoting.last_on_ties && v == best) {
                p = i;
                best = v;
            }
        }
        if p != k {
            // Columns before k are eliminated and never read again.
            for c in k..n {
                m.swap(k * ld + c, p * ld + c);
            }
            for r in rhs.iter_mut() {
                r.swap(k, p);
            }
        }
        let kk = k * ld + k;
        match tiny {
            TinyPivot::Keep => {}
            TinyPivot::Perturb => {
                if m[kk].magnitude() < floor {
                    m[kk] = T::from_real(floor);
                }
            }
            TinyPivot::Refuse(_) => {
                if m[kk].magnitude() <= floor {
                    return false;
                }
            }
        }
        let inv = T::ONE / m[kk];
        let split = ((k + 1) * ld).min(m.len());
        let (upper, lower) = m.split_at_mut(split);
        let pivot_row = &upper[k * ld..k * ld + n];
        for (r, row) in lower.chunks_mut(ld).take(n - k - 1).enumerate() {
            let f = row[k] * inv;
            if f == T::ZERO {
                continue;
            }
            for (v, pv) in row[k + 1..n].iter_mut().zip(&pivot_row[k + 1..n]) {
                *v -= f * *pv;
            }
            for b in rhs.iter_mut() {
                let bk = b[k];
                b[k + 1 + r] -= f * bk;
            }
        }
    }
    for b in rhs.iter_mut() {
        for k in (0..n).rev() {
            let row = &m[k * ld..k * ld + n];
            let mut v = b[k];
            for c in k + 1..n {
                v -= row[c] * b[c];
            }
            b[k] = v / row[k];
        }
    }
    true
}

/// Solves `M x = rhs` in place (`rhs` becomes `x`) for complex stack rows
/// (only the leading n = `rhs.len()` entries of the first n rows are
/// used); a singular matrix yields non-finite entries. For the small
/// systems (n ≲ 30) of frequency responses.
pub fn complex_solve_in_place<const M: usize>(m: &mut [[Complex64; M]], rhs: &mut [Complex64]) {
    eliminate(m.as_flattened_mut(), M, rhs, Pivoting::COMPLEX);
}

/// Gaussian elimination with partial pivoting on the leading n×n of `m`
/// (row-major, stride n); `rhs` becomes the solution.
pub fn solve_dense_in_place(m: &mut [f64], rhs: &mut [f64], n: usize) {
    // The sizes of the per-point kernels get a copy with the dimension
    // known at compile time (unrolled, no bounds checks).
    match n {
        4 => via_array::<4>(m, rhs),
        8 => via_array::<8>(m, rhs),
        10 => via_array::<10>(m, rhs),
        // The multi-wheel blocks' shifted solves (`covariance::coupled`).
        6 => via_array::<6>(m, rhs),
        7 => via_array::<7>(m, rhs),
        _ => {
            eliminate(&mut m[..n * n], n, &mut rhs[..n], Pivoting::PLAIN);
        }
    }
}

/// One out-of-line copy per size (solve_array is always inlined).
#[inline(never)]
fn via_array<const N: usize>(m: &mut [f64], rhs: &mut [f64]) {
    let mut a = [[0.0; N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        row.copy_from_slice(&m[i * N..(i + 1) * N]);
    }
    let mut r = [0.0; N];
    r.copy_from_slice(&rhs[..N]);
    let x = solve_array(a, r);
    rhs[..N].copy_from_slice(&x);
}

/// Solves `m x = r` by Gaussian elimination with partial pivoting for a
/// compile-time size N: [`eliminate`] with [`Pivoting::PLAIN`] on arrays,
/// the same pivot rule and operation order (a test checks the bits).
///
/// Written out on arrays because it is the quarter-car kernel's innermost
/// solve (N = 4, several per design point): through the slice form it cost
/// about 250 instructions more per point (callgrind), a tenth of the point.
///
/// Always inlined: called, its matrix went to the callee and its solution
/// came back through memory, and in the quarter-car kernel each of those
/// loads waited on stores (the solves are a point's longest chains). The
/// larger sizes of [`solve_dense_in_place`] stay out of line in `via_array`.
#[allow(clippy::needless_range_loop)] // m[i][c] against m[k][c]: two rows at once
#[inline(always)]
pub fn solve_array<const N: usize>(mut m: [[f64; N]; N], mut r: [f64; N]) -> [f64; N] {
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if m[i][k].abs() > m[p][k].abs() {
                p = i;
            }
        }
        if N <= 4 {
            // The swap as selections on indices known after unrolling, so
            // that `m` and `r` can stay in registers: a swap at the
            // run-time index `p` kept them in memory, where the next loads
            // waited on the stores (a quarter of a white-road point).
            for i in k + 1..N {
                let take = i == p;
                let (row_k, row_i, r_k, r_i) = (m[k], m[i], r[k], r[i]);
                m[k] = if take { row_i } else { row_k };
                m[i] = if take { row_k } else { row_i };
                r[k] = if take { r_i } else { r_k };
                r[i] = if take { r_k } else { r_i };
            }
        } else {
            m.swap(k, p);
            r.swap(k, p);
        }
        let inv = 1.0 / m[k][k];
        for i in k + 1..N {
            let f = m[i][k] * inv;
            for c in k + 1..N {
                m[i][c] -= f * m[k][c];
            }
            r[i] -= f * r[k];
        }
    }
    for k in (0..N).rev() {
        let mut v = r[k];
        for c in k + 1..N {
            v -= m[k][c] * r[c];
        }
        r[k] = v / m[k][k];
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded xorshift draws, uniform on [−½, ½).
    fn centred_uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// Several right-hand sides in one elimination get the bits each gets
    /// alone (complex, pivot ties included): the band-limited route solves
    /// every road process of a node this way.
    #[test]
    fn many_right_hand_sides_are_each_solved_as_alone() {
        let mut unit = centred_uniform(0x9e37_79b9_7f4a_7c15);
        let n = 7;
        for case in 0..200 {
            let mut c = || {
                let (re, im) = (unit(), unit());
                if case % 10 == 0 {
                    Complex64::new(re.signum(), 0.0)
                } else {
                    Complex64::new(re, im)
                }
            };
            let m: Vec<Complex64> = (0..n * n).map(|_| c()).collect();
            let rhs: Vec<Vec<Complex64>> = (0..3).map(|_| (0..n).map(|_| c()).collect()).collect();
            let mut together = rhs.clone();
            let mut views: Vec<&mut [Complex64]> =
                together.iter_mut().map(|r| &mut r[..]).collect();
            eliminate_many(&mut m.clone(), n, &mut views, Pivoting::COMPLEX);
            for (k, alone) in rhs.iter().enumerate() {
                let mut alone = alone.clone();
                eliminate(&mut m.clone(), n, &mut alone, Pivoting::COMPLEX);
                let bits = |x: &[Complex64]| {
                    x.iter()
                        .map(|v| (v.re.to_bits(), v.im.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&together[k]), bits(&alone), "case {case}, rhs {k}");
            }
        }
    }

    /// The array form is the slice form bit for bit, for the sizes that
    /// swap rows by selection (2, 3, 4) and one that swaps in memory (6):
    /// pivot ties, exact zeros (a column with no pivot) and NaN included.
    #[test]
    fn solve_array_is_eliminate_on_arrays() {
        fn check<const N: usize>(seed: u64) {
            let mut unit = centred_uniform(seed);
            for case in 0..500 {
                let mut m = [[0.0; N]; N];
                for row in m.iter_mut() {
                    for v in row.iter_mut() {
                        *v = match case % 10 {
                            // Repeated magnitudes (pivot ties).
                            0 => unit().signum(),
                            // Exact zeros, a quarter of the entries.
                            1 if unit() < -0.25 => 0.0,
                            _ => unit(),
                        };
                    }
                }
                if case % 50 == 7 {
                    m[case % N][(case / 3) % N] = f64::NAN;
                }
                let r: [f64; N] = std::array::from_fn(|_| unit());
                let fast = solve_array(m, r);
                let (mut flat, mut rhs) = (m.concat(), r);
                eliminate(&mut flat, N, &mut rhs, Pivoting::PLAIN);
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&rhs), "N = {N}, case {case}");
            }
        }
        check::<2>(0x2545_f491_4f6c_dd1d);
        check::<3>(0x9e37_79b9_7f4a_7c15);
        check::<4>(0xd1b5_4a32_d192_ed03);
        check::<6>(0x8cb9_2ba7_2f3d_8dd7);
    }

    /// A fixed 5×5 system with a known solution, stored with spare columns.
    fn system(ld: usize) -> (Vec<f64>, Vec<f64>, [f64; 5]) {
        let a = [
            [0.0, 2.0, -1.0, 0.5, 3.0],
            [4.0, -1.0, 0.0, 2.0, 1.0],
            [1e-3, 0.0, 5.0, -2.0, 0.0],
            [-2.0, 3.0, 1.0, 0.0, -1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0],
        ];
        let x = [1.0, -2.0, 0.5, 3.0, -0.25];
        let mut m = vec![f64::NAN; 4 * ld + 5];
        let mut b = vec![0.0; 5];
        for i in 0..5 {
            m[i * ld..i * ld + 5].copy_from_slice(&a[i]);
            b[i] = (0..5).map(|j| a[i][j] * x[j]).sum();
        }
        (m, b, x)
    }

    #[test]
    fn solves_with_any_leading_dimension_and_never_reads_past_n() {
        for ld in [5, 7, 16] {
            let (mut m, mut b, x) = system(ld);
            assert!(eliminate(&mut m, ld, &mut b, Pivoting::PLAIN));
            for (got, want) in b.iter().zip(x) {
                assert!((got - want).abs() < 1e-14, "ld = {ld}: {b:?}");
            }
        }
    }

    #[test]
    fn complex_solve_matches_the_real_one_on_real_data_and_solves_complex_data() {
        let (m, b, _) = system(5);
        let mut real = b.clone();
        eliminate(&mut m.clone(), 5, &mut real, Pivoting::PLAIN);
        let mut cm = [[Complex64::ZERO; 8]; 5];
        for i in 0..5 {
            for j in 0..5 {
                cm[i][j] = Complex64::new(m[i * 5 + j], 0.0);
            }
        }
        let mut cb: Vec<Complex64> = b.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        complex_solve_in_place(&mut cm, &mut cb);
        for (c, r) in cb.iter().zip(&real) {
            assert!(
                (c.re - r).abs() < 1e-15 && c.im == 0.0,
                "{cb:?} vs {real:?}"
            );
        }
        // (1+j) x0 + 2 x1 = 3 + j, j x0 − x1 = −1 + j  ⇒  x = [1, 1].
        let j = Complex64::new(0.0, 1.0);
        let mut m2 = [
            [Complex64::new(1.0, 1.0), Complex64::new(2.0, 0.0)],
            [j, -Complex64::ONE],
        ];
        let mut r2 = [Complex64::new(3.0, 1.0), Complex64::new(-1.0, 1.0)];
        complex_solve_in_place(&mut m2, &mut r2);
        for v in r2 {
            assert!((v - Complex64::ONE).norm() < 1e-15, "{r2:?}");
        }
    }

    fn with(tiny: TinyPivot) -> Pivoting {
        Pivoting {
            tiny,
            ..Pivoting::PLAIN
        }
    }

    #[test]
    fn tiny_pivots_are_kept_perturbed_or_refused() {
        let singular = [1.0, 2.0, 2.0, 4.0];
        let mut b = [1.0, 1.0];
        eliminate(&mut singular.clone(), 2, &mut b, Pivoting::PLAIN);
        assert!(b.iter().any(|v| !v.is_finite()), "{b:?}");
        let mut b = [1.0, 1.0];
        assert!(eliminate(
            &mut singular.clone(),
            2,
            &mut b,
            with(TinyPivot::Perturb)
        ));
        assert!(b.iter().all(|v| v.is_finite()), "{b:?}");
        let mut b = [1.0, 1.0];
        assert!(!eliminate(
            &mut singular.clone(),
            2,
            &mut b,
            with(TinyPivot::Refuse(1e-13))
        ));
        // A small but clean pivot passes the refusal test.
        let mut b = [1.0, 2e-12];
        assert!(eliminate(
            &mut [1.0, 0.0, 0.0, 1e-12],
            2,
            &mut b,
            with(TinyPivot::Refuse(1e-13))
        ));
        assert_eq!(b, [1.0, 2.0]);
    }

    #[test]
    fn pivots_on_the_first_or_last_largest_entry() {
        // Column 0 ties between rows 1 and 2 (|−3| = |3|): the pivot row
        // ends up first.
        for (last_on_ties, first) in [(false, -3.0), (true, 3.0)] {
            let mut m = [1.0, 1.0, 1.0, -3.0, 1.0, 0.0, 3.0, 0.0, 2.0];
            let mut b = [3.0, -2.0, 5.0];
            let pivoting = Pivoting {
                last_on_ties,
                ..Pivoting::PLAIN
            };
            eliminate(&mut m, 3, &mut b, pivoting);
            assert!(b.iter().all(|v| (v - 1.0).abs() < 1e-15), "{b:?}");
            assert_eq!(m[0], first);
        }
    }
}
