//! Dense vector and matrix kernels on column-major slices (norms, dot
//! products, products), written so that the compiler vectorises them and no
//! reduction depends on the vector width.

use faer::MatRef;

#[inline(always)]
pub(super) fn all_finite(x: &[f64]) -> bool {
    // NaN and ±∞ are exactly the values with x · 0 ≠ 0; summing the
    // products keeps the loop branch-free (and vectorised).
    let mut acc = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for (a, &v) in acc.iter_mut().zip(c) {
            *a += v * 0.0;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for &v in chunks.remainder() {
        s += v * 0.0;
    }
    s == 0.0
}

/// Euclidean norm of the values produced by `it`, with LAPACK-style scaling
/// (no overflow or harmful underflow).
pub(super) fn scaled_norm(it: impl Iterator<Item = f64>) -> f64 {
    let mut scale = 0.0f64;
    let mut ssq = 1.0f64;
    for v in it {
        let v = v.abs();
        if v != 0.0 {
            if scale < v {
                ssq = 1.0 + ssq * (scale / v) * (scale / v);
                scale = v;
            } else {
                ssq += (v / scale) * (v / scale);
            }
        }
    }
    scale * ssq.sqrt()
}

pub(super) fn frobenius(m: MatRef<'_, f64>) -> f64 {
    scaled_norm((0..m.ncols()).flat_map(move |j| (0..m.nrows()).map(move |i| m[(i, j)])))
}

/// 2-norm of a slice: plain sum of squares when that is safe, scaled
/// otherwise.
pub(super) fn norm2(x: &[f64]) -> f64 {
    let ssq: f64 = x.iter().map(|v| v * v).sum();
    if ssq.is_finite() && ssq > 1e-280 {
        ssq.sqrt()
    } else {
        scaled_norm(x.iter().copied())
    }
}

#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    // Four independent accumulators let the compiler vectorise.
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

#[inline(always)]
pub(super) fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `out = aᵀ` (`n × n`, column-major).
#[inline(always)]
pub(super) fn transpose(n: usize, out: &mut [f64], a: &[f64]) {
    for (j, col) in a.chunks_exact(n).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            out[j + n * i] = v;
        }
    }
}

/// `out = a b` (all `n × n`, column-major). With `upper = Some(e)` only
/// rows `0..min(n, j + e)` of every column `j` are needed (a few more may be
/// computed).
///
/// Rows are done in register-resident chunks of 8 (or 4 for n < 8); the
/// last chunk overlaps the previous one instead of leaving a remainder
/// (the overlapping rows are recomputed identically).
#[inline(always)]
pub(super) fn mul_nn(n: usize, out: &mut [f64], a: &[f64], b: &[f64], upper: Option<usize>) {
    for (j, (o, bj)) in out.chunks_exact_mut(n).zip(b.chunks_exact(n)).enumerate() {
        let rows = upper.map_or(n, |e| (j + e).min(n));
        if n >= 8 {
            mul_col_chunks::<8>(n, rows, o, a, bj);
        } else if n >= 4 {
            mul_col_chunks::<4>(n, rows, o, a, bj);
        } else {
            o.fill(0.0);
            for (k, &bkj) in bj.iter().enumerate() {
                axpy(o, bkj, &a[n * k..n * (k + 1)]);
            }
        }
    }
}

/// `o = a x` for the `n × x.len()` column-major `a` (`o` of length `n`).
#[inline(always)]
pub(super) fn mul_vec(n: usize, o: &mut [f64], a: &[f64], x: &[f64]) {
    if n >= 8 {
        mul_col_chunks::<8>(n, n, o, a, x);
    } else if n >= 4 {
        mul_col_chunks::<4>(n, n, o, a, x);
    } else {
        o.fill(0.0);
        for (c, &xl) in a.chunks_exact(n).zip(x) {
            axpy(o, xl, c);
        }
    }
}

/// Rows `0..rows` (rounded up to chunks of `R`, `R ≤ n`) of `o = a bj`.
#[inline(always)]
pub(super) fn mul_col_chunks<const R: usize>(
    n: usize,
    rows: usize,
    o: &mut [f64],
    a: &[f64],
    bj: &[f64],
) {
    let mut r0 = 0;
    while r0 < rows {
        let start = r0.min(n - R);
        let mut acc = [0.0f64; R];
        for (acol, &bkj) in a.chunks_exact(n).zip(bj) {
            let ak: &[f64; R] = acol[start..start + R].try_into().unwrap();
            for l in 0..R {
                acc[l] += ak[l] * bkj;
            }
        }
        o[start..start + R].copy_from_slice(&acc);
        r0 += R;
    }
}
