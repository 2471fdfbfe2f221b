//! Balancing (LAPACK `dgebal`, scaling by powers of two only) and the
//! balanced right-hand side and solution shared by both methods.

use faer::MatMut;

use super::kernels::*;

multiversioned! {
    /// Balancing; returns `‖A_b‖_F`.
    pub(super) fn balance_stage(n: usize, h: &mut [f64], scale: &mut [f64]) -> f64 {
        balance(n, h, scale);
        norm2(h)
    }
}

/// `out = Q_b = D⁻¹ sym(Q) D⁻¹` (exactly symmetric) for the `n × n` `q`
/// (leading dimension `n`), `out` with leading dimension `ld`: the
/// right-hand side of the balanced equation, for both methods.
#[inline(always)]
pub(super) fn balanced_rhs(n: usize, ld: usize, q: &[f64], scale: &[f64], out: &mut [f64]) {
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (q[i + n * j] + q[j + n * i]) / (scale[i] * scale[j]);
            out[i + ld * j] = v;
            out[j + ld * i] = v;
        }
    }
}

/// `x = D X_b D` (exactly symmetric) from the upper triangle of `X_b` in
/// `w` (column-major, leading dimension `n`).
#[inline(always)]
pub(super) fn write_unbalanced(n: usize, w: &[f64], scale: &[f64], mut x: MatMut<'_, f64>) {
    for j in 0..n {
        let value = |i: usize| {
            let v = if i <= j { w[i + n * j] } else { w[j + n * i] };
            v * (scale[i] * scale[j])
        };
        match x.as_mut().col_mut(j).try_as_col_major_mut() {
            Some(col) => {
                for (i, out) in col.as_slice_mut().iter_mut().enumerate() {
                    *out = value(i);
                }
            }
            None => {
                for i in 0..n {
                    x[(i, j)] = value(i);
                }
            }
        }
    }
}

/// Diagonal balancing `A ← D⁻¹ A D` with `D = diag(scale)` made of powers of
/// two (LAPACK `dgebal` with `JOB = 'S'`, current 2-norm variant). `a` is
/// `n × n` column-major.
#[inline(always)]
pub(super) fn balance(n: usize, a: &mut [f64], scale: &mut [f64]) {
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    const MAX_SWEEPS: usize = 100;
    scale.fill(1.0);
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    for _ in 0..MAX_SWEEPS {
        let mut noconv = false;
        for i in 0..n {
            let column = &a[n * i..n * (i + 1)];
            let mut c = norm2(column);
            let mut ca = column.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut r = scaled_row_norm(n, a, i);
            let mut ra = (0..n).fold(0.0f64, |m, k| m.max(a[i + n * k].abs()));
            if c == 0.0 || r == 0.0 {
                continue;
            }
            if !(c + ca + r + ra).is_finite() {
                return;
            }
            let mut g = r / RADIX;
            let mut f = 1.0f64;
            let s = c + r;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= FACTOR * s {
                continue;
            }
            if f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1 {
                continue;
            }
            if f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f {
                continue;
            }
            scale[i] *= f;
            noconv = true;
            let g = 1.0 / f;
            for k in 0..n {
                a[i + n * k] *= g;
            }
            for v in &mut a[n * i..n * (i + 1)] {
                *v *= f;
            }
        }
        if !noconv {
            break;
        }
    }
}

pub(super) fn scaled_row_norm(n: usize, a: &[f64], i: usize) -> f64 {
    let ssq: f64 = (0..n).map(|k| a[i + n * k] * a[i + n * k]).sum();
    if ssq.is_finite() && ssq > 1e-280 {
        ssq.sqrt()
    } else {
        scaled_norm((0..n).map(|k| a[i + n * k]))
    }
}
