//! Small dense helpers for the per-point kernels and frequency responses.

use num_complex::Complex64;

/// Solves `M x = rhs` in place (`rhs` becomes `x`) by Gaussian elimination
/// with partial pivoting. Intended for the small systems (n ≲ 30) of
/// frequency responses; a singular matrix yields non-finite entries. The
/// rows of `m` may be longer than `rhs` (fixed-size stack rows): only the
/// leading n entries are used.
pub fn complex_solve_in_place<R: AsRef<[Complex64]> + AsMut<[Complex64]>>(
    m: &mut [R],
    rhs: &mut [Complex64],
) {
    let n = rhs.len();
    for k in 0..n {
        let pivot = (k..n)
            .max_by(|&i, &j| m[i].as_ref()[k].norm().total_cmp(&m[j].as_ref()[k].norm()))
            .unwrap_or(k);
        m.swap(k, pivot);
        rhs.swap(k, pivot);
        let inv = Complex64::new(1.0, 0.0) / m[k].as_ref()[k];
        for i in k + 1..n {
            let factor = m[i].as_ref()[k] * inv;
            if factor == Complex64::new(0.0, 0.0) {
                continue;
            }
            let (upper, lower) = m.split_at_mut(i);
            let pivot_row = &upper[k].as_ref()[k..n];
            for (mij, mkj) in lower[0].as_mut()[k..n].iter_mut().zip(pivot_row) {
                *mij -= factor * mkj;
            }
            let rk = rhs[k];
            rhs[i] -= factor * rk;
        }
    }
    for k in (0..n).rev() {
        let row = m[k].as_ref();
        let mut acc = rhs[k];
        for j in k + 1..n {
            acc -= row[j] * rhs[j];
        }
        rhs[k] = acc / row[k];
    }
}

/// Gaussian elimination with partial pivoting on the leading n×n of `m`
/// (row-major, stride n); `rhs` becomes the solution.
pub fn solve_dense_in_place(m: &mut [f64], rhs: &mut [f64], n: usize) {
    // The sizes of the quarter-car kernels get a copy with the dimension
    // known at compile time (unrolled, no bounds checks).
    match n {
        4 => via_array::<4>(m, rhs),
        8 => via_array::<8>(m, rhs),
        10 => via_array::<10>(m, rhs),
        _ => elimination_dyn(m, rhs, n),
    }
}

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
/// compile-time size N.
// Rows i and k of one array are read and written together: index loops are clearer.
#[allow(clippy::needless_range_loop)]
pub fn solve_array<const N: usize>(mut m: [[f64; N]; N], mut r: [f64; N]) -> [f64; N] {
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if m[i][k].abs() > m[p][k].abs() {
                p = i;
            }
        }
        m.swap(k, p);
        r.swap(k, p);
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

#[inline(always)]
fn elimination_dyn(m: &mut [f64], rhs: &mut [f64], n: usize) {
    for k in 0..n {
        let mut p = k;
        for i in k + 1..n {
            if m[i * n + k].abs() > m[p * n + k].abs() {
                p = i;
            }
        }
        if p != k {
            for c in 0..n {
                m.swap(k * n + c, p * n + c);
            }
            rhs.swap(k, p);
        }
        let inv = 1.0 / m[k * n + k];
        for i in k + 1..n {
            let f = m[i * n + k] * inv;
            if f != 0.0 {
                for c in k + 1..n {
                    m[i * n + c] -= f * m[k * n + c];
                }
                rhs[i] -= f * rhs[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut v = rhs[k];
        for c in k + 1..n {
            v -= m[k * n + c] * rhs[c];
        }
        rhs[k] = v / m[k * n + k];
    }
}
