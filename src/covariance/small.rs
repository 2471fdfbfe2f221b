//! Dense kernels for the small vehicle blocks of the structured covariance
//! kernels: the stability test (Routh–Hurwitz on the characteristic
//! polynomial), exact power-of-two balancing, and the Lyapunov equation of
//! a block as one dense system in its n(n+1)/2 symmetric unknowns.

use crate::linalg::solve_dense_in_place;

/// Relative margin of the Routh–Hurwitz test (first column of the Routh
/// array of the frequency-normalised polynomial must exceed it).
pub const ROUTH_TOLERANCE: f64 = 1e-12;

/// Work arrays of [`symmetric_lyapunov`] (sized by the caller).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// Dense elimination matrix and right-hand side.
    pub m: Vec<f64>,
    pub rhs: Vec<f64>,
    /// Symmetric-unknown index map.
    pub idx: Vec<usize>,
    /// Balanced vehicle matrix.
    pub scaled: Vec<f64>,
    /// Complex elimination matrix (the shifted solves of `shifted`).
    pub complex: Vec<num_complex::Complex64>,
}

/// Solves `A P + P Aᵀ + S = 0` for symmetric P (row-major n×n), S given
/// row-major; `ws` must hold n(n+1)/2 squared, n(n+1)/2, n² and n² entries.
///
/// The n(n+1)/2 symmetric unknowns form one dense system. A is first
/// balanced, `A_b = D⁻¹ A D` with D a diagonal of powers of two (exact), so
/// that positions and velocities in physical units do not cost digits:
/// `A_b P_b + P_b A_bᵀ + D⁻¹ S D⁻¹ = 0`, `P = D P_b D`.
pub fn symmetric_lyapunov(a: &[f64], n: usize, s: &[f64], ws: &mut Scratch, p: &mut [f64]) {
    let mut d = [1.0; MAX_N];
    balance(a, n, &mut d[..n]);
    let mut count = 0;
    for i in 0..n {
        for j in i..n {
            ws.idx[i * n + j] = count;
            ws.idx[j * n + i] = count;
            count += 1;
        }
    }
    let m = &mut ws.m[..count * count];
    m.fill(0.0);
    let scaled = &mut ws.scaled[..n * n];
    for i in 0..n {
        for j in 0..n {
            scaled[i * n + j] = a[i * n + j] * d[j] / d[i];
        }
    }
    let ab = |i: usize, j: usize| scaled[i * n + j];
    let mut row = 0;
    for i in 0..n {
        for j in i..n {
            // Σ_k A_ik P_kj + Σ_k A_jk P_ik = -S_ij
            for k in 0..n {
                m[row * count + ws.idx[k * n + j]] += ab(i, k);
                m[row * count + ws.idx[i * n + k]] += ab(j, k);
            }
            ws.rhs[row] = -s[i * n + j] / (d[i] * d[j]);
            row += 1;
        }
    }
    solve_dense_in_place(m, &mut ws.rhs, count);
    for i in 0..n {
        for j in 0..n {
            p[i * n + j] = ws.rhs[ws.idx[i * n + j]] * d[i] * d[j];
        }
    }
}

/// Largest vehicle block the kernel's stack arrays hold.
pub const MAX_N: usize = 16;

/// A power of two within a factor √2 of `sqrt(x)` (x > 0 finite), from the
/// binary exponent: balancing needs no more precision than that.
fn pow2_near_sqrt(x: f64) -> f64 {
    let exponent = ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let half = exponent.div_euclid(2);
    f64::from_bits(((half + 1023) as u64) << 52)
}

/// Diagonal balancing (LAPACK gebal-style, powers of two, no permutation):
/// `d` such that rows and columns of `D⁻¹ A D` have comparable norms.
pub fn balance(a: &[f64], n: usize, d: &mut [f64]) {
    d.fill(1.0);
    // Work on |A| off the diagonal, scaled in place: powers of two keep it exact.
    let mut storage = [0.0; MAX_N * MAX_N];
    let b = &mut storage[..n * n];
    for i in 0..n {
        for j in 0..n {
            b[i * n + j] = if i == j { 0.0 } else { a[i * n + j].abs() };
        }
    }
    for _sweep in 0..4 {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).map(|j| b[j * n + i]).sum();
            let r: f64 = b[i * n..(i + 1) * n].iter().sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let f = pow2_near_sqrt(r / c);
            if f != 1.0 {
                d[i] *= f;
                for j in 0..n {
                    b[j * n + i] *= f;
                    b[i * n + j] /= f;
                }
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// Routh–Hurwitz test: every eigenvalue of the n×n row-major `a` has a
/// negative real part (with margin [`ROUTH_TOLERANCE`] after normalising
/// the polynomial's frequency scale).
pub fn is_hurwitz(a: &[f64], n: usize, poly: &mut Vec<f64>, tmp: &mut Vec<f64>) -> bool {
    if a.iter().take(n * n).any(|v| !v.is_finite()) {
        return false;
    }
    if n == 4 {
        return routh_hurwitz_4(&characteristic_polynomial_4(a));
    }
    resize(poly, 2 * (n + 1) * (n + 1));
    resize(tmp, 2 * n * n);
    // Faddeev–LeVerrier: coefficients c[0..=n] of det(sI - A), c[0] = 1.
    let (coef, table) = poly.split_at_mut(n + 1);
    let (mk, amk) = tmp.split_at_mut(n * n);
    coef[0] = 1.0;
    mk[..n * n].fill(0.0);
    for k in 1..=n {
        // M_k = A M_{k-1} + c_{k-1} I ; c_k = -tr(A M_k)/k
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|l| a[i * n + l] * mk[l * n + j]).sum();
                amk[i * n + j] = s + if i == j { coef[k - 1] } else { 0.0 };
            }
        }
        mk[..n * n].copy_from_slice(&amk[..n * n]);
        let tr: f64 = (0..n)
            .map(|i| (0..n).map(|l| a[i * n + l] * mk[l * n + i]).sum::<f64>())
            .sum();
        coef[k] = -tr / k as f64;
    }
    if coef[n] <= 0.0 {
        return false;
    }
    // Normalise s = ω t with ω = c_n^(1/n) so all coefficients are O(1).
    let omega = coef[n].powf(1.0 / n as f64);
    for (k, c) in coef.iter_mut().enumerate() {
        *c /= omega.powi(k as i32);
    }
    routh_first_column_positive(coef, table, n)
}

/// `det(sI - A) = s⁴ + c1 s³ + c2 s² + c3 s + c4` from the sums of principal
/// minors of the 4×4 row-major A.
fn characteristic_polynomial_4(a: &[f64]) -> [f64; 5] {
    let m = |i: usize, j: usize| a[i * 4 + j];
    let minor2 = |i: usize, j: usize| m(i, i) * m(j, j) - m(i, j) * m(j, i);
    let minor3 = |i: usize, j: usize, k: usize| {
        m(i, i) * (m(j, j) * m(k, k) - m(j, k) * m(k, j))
            - m(i, j) * (m(j, i) * m(k, k) - m(j, k) * m(k, i))
            + m(i, k) * (m(j, i) * m(k, j) - m(j, j) * m(k, i))
    };
    let trace = m(0, 0) + m(1, 1) + m(2, 2) + m(3, 3);
    let c2 =
        minor2(0, 1) + minor2(0, 2) + minor2(0, 3) + minor2(1, 2) + minor2(1, 3) + minor2(2, 3);
    let c3 = minor3(0, 1, 2) + minor3(0, 1, 3) + minor3(0, 2, 3) + minor3(1, 2, 3);
    // det by cofactor expansion along row 0.
    let det = m(0, 0) * minor3(1, 2, 3) - m(0, 1) * minor3_cols(a, [1, 2, 3], [0, 2, 3])
        + m(0, 2) * minor3_cols(a, [1, 2, 3], [0, 1, 3])
        - m(0, 3) * minor3_cols(a, [1, 2, 3], [0, 1, 2]);
    [1.0, -trace, c2, -c3, det]
}

/// Determinant of the 3×3 submatrix of the 4×4 row-major `a` on `rows`×`cols`.
fn minor3_cols(a: &[f64], rows: [usize; 3], cols: [usize; 3]) -> f64 {
    let m = |r: usize, c: usize| a[rows[r] * 4 + cols[c]];
    m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
        - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0))
}

/// Routh–Hurwitz for a quartic (c[0] = 1), after normalising the frequency
/// scale so that the constant term is 1.
pub fn routh_hurwitz_4(c: &[f64; 5]) -> bool {
    if c[4].is_nan() || c[4] <= 0.0 {
        return false;
    }
    let w = c[4].sqrt().sqrt();
    let (a1, a2, a3, a4) = (c[1] / w, c[2] / (w * w), c[3] / (w * w * w), 1.0);
    let tol = ROUTH_TOLERANCE * a1.abs().max(a2.abs()).max(a3.abs()).max(1.0);
    let b1 = (a1 * a2 - a3) / a1;
    a1 > tol && b1 > tol && (b1 * a3 - a1 * a4) / b1 > tol
}

fn routh_first_column_positive(coef: &[f64], table: &mut [f64], n: usize) -> bool {
    // Rows of the Routh array, each of width w = n/2 + 1.
    let w = n / 2 + 1;
    let rows = n + 1;
    let t = &mut table[..rows * w];
    t.fill(0.0);
    for (k, &c) in coef.iter().enumerate() {
        t[(k % 2) * w + k / 2] = c;
    }
    let scale = coef.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    for r in 2..rows {
        let pivot = t[(r - 1) * w];
        if pivot <= ROUTH_TOLERANCE * scale {
            return false;
        }
        for c in 0..w - 1 {
            t[r * w + c] =
                (pivot * t[(r - 2) * w + c + 1] - t[(r - 2) * w] * t[(r - 1) * w + c + 1]) / pivot;
        }
    }
    (0..rows).all(|r| t[r * w] > ROUTH_TOLERANCE * scale)
}

/// Grows `v` to at least `len` entries (never shrinks: capacity is kept).
pub fn resize(v: &mut Vec<f64>, len: usize) {
    if v.len() < len {
        v.resize(len, 0.0);
    }
}

impl Scratch {
    /// Room for a block of `n` states and elimination systems of up to
    /// `unknowns` unknowns.
    pub fn reserve(&mut self, n: usize, unknowns: usize) {
        let big = (n * (n + 1) / 2).max(unknowns);
        resize(&mut self.m, big * big);
        resize(&mut self.rhs, big);
        resize(&mut self.scaled, n * n);
        if self.idx.len() < n * n {
            self.idx.resize(n * n, 0);
        }
    }
}
