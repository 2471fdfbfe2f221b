//! Real Schur form of the balanced matrix: Householder reduction to
//! Hessenberg form and the implicit double-shift Francis QR iteration
//! (LAPACK `dgehd2`, `dorghr`, `dlahqr`, `dlanv2`).

use super::kernels::*;

multiversioned! {
    /// Hessenberg reduction and its orthogonal factor (into `u`).
    pub(super) fn hessenberg_stage(n: usize, h: &mut [f64], tau: &mut [f64], wv: &mut [f64], u: &mut [f64]) {
        hessenberg(n, h, tau, wv);
        form_hessenberg_q(n, h, tau, u);
    }
}

multiversioned! {
    /// [`francis_qr`].
    pub(super) fn francis_stage(n: usize, h: &mut [f64], u: &mut [f64]) -> Result<(), ()> {
        francis_qr::<AVX2>(n, h, u)
    }
}

/// Fortran `SIGN(x, y)`: `|x|` with the sign of `y` (`+` for `y = ±0`).
#[inline]
pub(super) fn sign(x: f64, y: f64) -> f64 {
    if y >= 0.0 || y.is_nan() {
        x.abs()
    } else {
        -x.abs()
    }
}

/// [`householder`] for a vector of fixed small length, with the normal case
/// inlined.
#[inline(always)]
pub(super) fn householder_small<const M: usize>(alpha: &mut f64, x: &mut [f64; M]) -> f64 {
    let mut xs = 0.0;
    for v in x.iter() {
        xs += v * v;
    }
    let all = *alpha * *alpha + xs;
    if xs > 1e-280 && all.is_finite() {
        let beta = -sign(all.sqrt(), *alpha);
        let tau = (beta - *alpha) / beta;
        let inv = 1.0 / (*alpha - beta);
        for v in x.iter_mut() {
            *v *= inv;
        }
        *alpha = beta;
        return tau;
    }
    householder(alpha, x)
}

/// LAPACK `dlarfg`: elementary reflector `H = I − τ v vᵀ`, `v = [1, x']`,
/// with `H [alpha; x] = [beta; 0]`. On exit `alpha = beta`, `x = x'`;
/// returns `τ`.
#[inline(never)]
pub(super) fn householder(alpha: &mut f64, x: &mut [f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    // Fast path (the normal case): plain sums of squares are safe.
    let xs: f64 = x.iter().map(|v| v * v).sum();
    let all = *alpha * *alpha + xs;
    if xs > 1e-280 && all.is_finite() {
        let beta = -sign(all.sqrt(), *alpha);
        let tau = (beta - *alpha) / beta;
        let inv = 1.0 / (*alpha - beta);
        for v in x.iter_mut() {
            *v *= inv;
        }
        *alpha = beta;
        return tau;
    }
    let mut xnorm = norm2(x);
    if xnorm == 0.0 {
        return 0.0;
    }
    let mut beta = -sign(alpha.hypot(xnorm), *alpha);
    let safmin = f64::MIN_POSITIVE / (0.5 * f64::EPSILON);
    let mut knt = 0;
    if beta.abs() < safmin {
        let rsafmn = 1.0 / safmin;
        loop {
            knt += 1;
            for v in x.iter_mut() {
                *v *= rsafmn;
            }
            beta *= rsafmn;
            *alpha *= rsafmn;
            if beta.abs() >= safmin || knt >= 20 {
                break;
            }
        }
        xnorm = norm2(x);
        beta = -sign(alpha.hypot(xnorm), *alpha);
    }
    let tau = (beta - *alpha) / beta;
    let inv = 1.0 / (*alpha - beta);
    for v in x.iter_mut() {
        *v *= inv;
    }
    for _ in 0..knt {
        beta *= safmin;
    }
    *alpha = beta;
    tau
}

/// Reduces the `n × n` column-major `h` to upper Hessenberg form by
/// Householder similarities (LAPACK `dgehd2`). The vectors `v_k` (without
/// their leading 1) are left below the subdiagonal of column `k` and the
/// scalars in `tau`; `w` is a work vector of length `n`.
#[inline(always)]
pub(super) fn hessenberg(n: usize, h: &mut [f64], tau: &mut [f64], w: &mut [f64]) {
    for k in 0..n.saturating_sub(2) {
        let (left, right) = h.split_at_mut(n * (k + 1));
        let col = &mut left[n * k + k + 1..];
        let (alpha, x) = col.split_first_mut().expect("k + 1 < n");
        let t = householder(alpha, x);
        tau[k] = t;
        if t == 0.0 {
            continue;
        }
        let beta = *alpha;
        // v = [1, x] in place.
        *alpha = 1.0;
        let v = &*col;
        // From the right on all rows: h[:, k+1..] ← h[:, k+1..] (I − τ v vᵀ).
        mul_vec(n, w, right, v);
        for (c, &vl) in right.chunks_exact_mut(n).zip(v) {
            axpy(c, -t * vl, w);
        }
        // From the left on rows k+1.., columns k+1..: h ← (I − τ v vᵀ) h.
        for c in right.chunks_exact_mut(n) {
            let c = &mut c[k + 1..];
            let s = t * dot(v, c);
            axpy(c, -s, v);
        }
        left[n * k + k + 1] = beta;
    }
}

/// Forms `U = H₀ H₁ ⋯ H_{n−3}` from the reflectors left by [`hessenberg`]
/// (LAPACK `dorghr`, backward accumulation: `H_k` only touches the trailing
/// block), then zeroes them in `h`.
#[inline(always)]
pub(super) fn form_hessenberg_q(n: usize, h: &mut [f64], tau: &[f64], u: &mut [f64]) {
    u.fill(0.0);
    for i in 0..n {
        u[i + n * i] = 1.0;
    }
    for k in (0..n.saturating_sub(2)).rev() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        // v = [1, h[k+2.., k]] on rows k+1..
        let x = &h[n * k + k + 2..n * (k + 1)];
        for c in u[n * (k + 1)..].chunks_exact_mut(n) {
            let c = &mut c[k + 1..];
            let (c0, rest) = c.split_first_mut().expect("k + 1 < n");
            let s = t * (*c0 + dot(x, rest));
            *c0 -= s;
            axpy(rest, -s, x);
        }
    }
    for k in 0..n.saturating_sub(2) {
        h[n * k + k + 2..n * (k + 1)].fill(0.0);
    }
}

/// LAPACK `dlanv2`: Schur factorisation of a real 2×2 non-symmetric matrix
/// in standardised form,
/// `[a b; c d] = [cs −sn; sn cs] [aa bb; cc dd] [cs sn; −sn cs]`, where
/// either `cc = 0` (real eigenvalues) or `aa = dd` and `bb·cc < 0` (complex
/// pair). Returns `(aa, bb, cc, dd, cs, sn)`.
#[allow(clippy::many_single_char_names)]
pub(super) fn standardize_2x2(
    mut a: f64,
    mut b: f64,
    mut c: f64,
    mut d: f64,
) -> (f64, f64, f64, f64, f64, f64) {
    const MULTPL: f64 = 4.0;
    let eps = f64::EPSILON;
    // 2^int(log2(safmin / eps) / 2)
    let safmn2 = 2f64.powi(-485);
    let safmx2 = 1.0 / safmn2;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && sign(1.0, b) != sign(1.0, c) {
        cs = 1.0;
        sn = 0.0;
    } else {
        let mut temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * sign(1.0, b) * sign(1.0, c);
        let mut scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * eps {
            // Real eigenvalues.
            z = p + sign(scale.sqrt() * z.sqrt(), p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or (almost) equal real eigenvalues: make the diagonal
            // entries equal.
            let mut count = 0;
            let mut sigma = b + c;
            loop {
                count += 1;
                scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                    if count <= 20 {
                        continue;
                    }
                }
                if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                    if count <= 20 {
                        continue;
                    }
                }
                break;
            }
            p = 0.5 * temp;
            let mut tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sign(1.0, sigma);
            // [aa bb; cc dd] = [a b; c d] [cs −sn; sn cs]
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            // [a b; c d] = [cs sn; −sn cs] [aa bb; cc dd]
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if sign(1.0, b) == sign(1.0, c) {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = sign(sab * sac, c);
                        tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    (a, b, c, d, cs, sn)
}

/// Plane rotation of two vectors with stride: `x ← c x + s y`,
/// `y ← c y − s x` (BLAS `drot`), on `count` elements starting at `xi`,
/// `yi` with stride `inc` inside `m`.
#[inline(always)]
pub(super) fn rotate(
    m: &mut [f64],
    xi: usize,
    yi: usize,
    inc: usize,
    count: usize,
    c: f64,
    s: f64,
) {
    for t in 0..count {
        let (px, py) = (xi + t * inc, yi + t * inc);
        let (x, y) = (m[px], m[py]);
        m[px] = c * x + s * y;
        m[py] = c * y - s * x;
    }
}

/// Real Schur form of the upper Hessenberg `n × n` column-major `h` by the
/// implicit double-shift QR iteration (LAPACK `dlahqr` with `WANTT = WANTZ =
/// true`, whole matrix active). The orthogonal transformations are
/// accumulated into `z` (`z ← z Q`). On exit `h` is upper quasi-triangular
/// with standardised 2×2 blocks. `Err(())` if some eigenvalue needed more
/// than `30·max(10, n)` iterations.
#[inline(always)]
pub(super) fn francis_qr<const AVX2: bool>(
    n: usize,
    h: &mut [f64],
    z: &mut [f64],
) -> Result<(), ()> {
    const KEXSH: usize = 10;
    const DAT1: f64 = 0.75;
    const DAT2: f64 = -0.4375;
    if n <= 1 {
        return Ok(());
    }
    let at = |i: usize, j: usize| i + n * j;
    // Clear out the trash below the subdiagonal.
    for j in 0..n.saturating_sub(3) {
        h[at(j + 2, j)] = 0.0;
        h[at(j + 3, j)] = 0.0;
    }
    if n >= 3 {
        h[at(n - 1, n - 3)] = 0.0;
    }
    let safmin = f64::MIN_POSITIVE;
    let ulp = f64::EPSILON;
    let smlnum = safmin * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut kdefl = 0usize;

    // `i` is the last row of the active block.
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        let mut split = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal element.
            let mut k = i;
            while k > l {
                let hkk1 = h[at(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[at(k - 1, k - 1)].abs() + h[at(k, k)].abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h[at(k - 1, k - 2)].abs();
                    }
                    if k + 1 < n {
                        tst += h[at(k + 1, k)].abs();
                    }
                }
                // Conservative deflation criterion of Ahues & Kressner.
                if hkk1 <= ulp * tst {
                    let hk1k = h[at(k - 1, k)].abs();
                    let ab = hkk1.max(hk1k);
                    let ba = hkk1.min(hk1k);
                    let diff = (h[at(k - 1, k - 1)] - h[at(k, k)]).abs();
                    let aa = h[at(k, k)].abs().max(diff);
                    let bb = h[at(k, k)].abs().min(diff);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[at(l, l - 1)] = 0.0;
            }
            // A 1×1 or 2×2 block has split off.
            if l + 1 >= i {
                split = true;
                break;
            }
            kdefl += 1;

            // Shifts.
            let (mut h11, mut h12, mut h21, mut h22);
            if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[at(i, i - 1)].abs() + h[at(i - 1, i - 2)].abs();
                h11 = DAT1 * s + h[at(i, i)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[at(l + 1, l)].abs() + h[at(l + 2, l + 1)].abs();
                h11 = DAT1 * s + h[at(l, l)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[at(i - 1, i - 1)];
                h21 = h[at(i, i - 1)];
                h12 = h[at(i - 1, i)];
                h22 = h[at(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
            } else {
                h11 /= s;
                h21 /= s;
                h12 /= s;
                h22 /= s;
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    // Complex conjugate shifts.
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts (use only one of them).
                    let r1 = tr + rtdisc;
                    let r2 = tr - rtdisc;
                    let r = if (r1 - h22).abs() <= (r2 - h22).abs() {
                        r1 * s
                    } else {
                        r2 * s
                    };
                    (rt1r, rt2r, rt1i, rt2i) = (r, r, 0.0, 0.0);
                }
            }

            // Look for two consecutive small subdiagonal elements.
            let mut v = [0.0f64; 3];
            let mut m = i - 2;
            loop {
                let h21s0 = h[at(m + 1, m)];
                let s = (h[at(m, m)] - rt2r).abs() + rt2i.abs() + h21s0.abs();
                let h21s = h21s0 / s;
                v[0] = h21s * h[at(m, m + 1)] + (h[at(m, m)] - rt1r) * ((h[at(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[at(m, m)] + h[at(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[at(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[at(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h11 = v[0].abs()
                    * (h[at(m - 1, m - 1)].abs() + h[at(m, m)].abs() + h[at(m + 1, m + 1)].abs());
                if h00 <= ulp * h11 {
                    break;
                }
                m -= 1;
            }

            // Double-shift QR step: chase the bulge from row m to row i.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for (t, vt) in v.iter_mut().enumerate().take(nr) {
                        *vt = h[at(k + t, k - 1)];
                    }
                }
                let t1 = if nr == 3 {
                    let [alpha, x @ ..] = &mut v;
                    householder_small(alpha, x)
                } else {
                    let [alpha, x1, _] = &mut v;
                    let mut x = [*x1];
                    let t = householder_small(alpha, &mut x);
                    *x1 = x[0];
                    t
                };
                if k > m {
                    h[at(k, k - 1)] = v[0];
                    h[at(k + 1, k - 1)] = 0.0;
                    if k + 1 < i {
                        h[at(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // Instead of H(k, k−1) = −H(k, k−1), to avoid a bug when
                    // v(2) and v(3) underflow.
                    h[at(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // From the left on rows k..k+2, columns k..n.
                    left_reflect3(&mut h[at(k, k)..], n, v2, v3, t1, t2, t3);
                    // From the right on columns k..k+2, rows 0..=min(k+3, i).
                    let rows = (k + 3).min(i) + 1;
                    right_reflect3::<AVX2>(h, n, k, rows, v2, v3, t1, t2, t3);
                    right_reflect3::<AVX2>(z, n, k, n, v2, v3, t1, t2, t3);
                } else if nr == 2 {
                    for col in h[at(k, k)..].chunks_mut(n) {
                        let [e0, e1, ..] = col else { unreachable!() };
                        let sum = *e0 + v2 * *e1;
                        *e0 -= sum * t1;
                        *e1 -= sum * t2;
                    }
                    right_reflect2(h, n, k, i + 1, v2, t1, t2);
                    right_reflect2(z, n, k, n, v2, t1, t2);
                }
            }
        }
        if !split {
            return Err(());
        }
        if l + 1 == i {
            // A 2×2 block: standardise it and apply the rotation to the rest.
            let (a, b, c, d, cs, sn) = standardize_2x2(
                h[at(i - 1, i - 1)],
                h[at(i - 1, i)],
                h[at(i, i - 1)],
                h[at(i, i)],
            );
            h[at(i - 1, i - 1)] = a;
            h[at(i - 1, i)] = b;
            h[at(i, i - 1)] = c;
            h[at(i, i)] = d;
            if i + 1 < n {
                // Rows i−1, i of columns i+1..n (stride n).
                rotate(h, at(i - 1, i + 1), at(i, i + 1), n, n - i - 1, cs, sn);
            }
            // Columns i−1, i of rows 0..i−1.
            rotate(h, at(0, i - 1), at(0, i), 1, i - 1, cs, sn);
            rotate(z, at(0, i - 1), at(0, i), 1, n, cs, sn);
        }
        kdefl = 0;
        if l == 0 {
            return Ok(());
        }
        i = l - 1;
    }
}

/// `M[k..k+3, k..] ← (I − τ v vᵀ) M[k..k+3, k..]` with `v = [1, v2, v3]`,
/// `t1 = τ`, `t2 = τ v2`, `t3 = τ v3`, for `m` = the column-major matrix
/// (leading dimension `n`) from its entry `(k, k)` on, `k + 3 ≤ n`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn left_reflect3(m: &mut [f64], n: usize, v2: f64, v3: f64, t1: f64, t2: f64, t3: f64) {
    // Every chunk starts at row k of a column and has at least n − k ≥ 3
    // entries.
    #[cfg(target_arch = "x86_64")]
    let m = {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        let done = unsafe { simd::left_reflect3_sse2(m, n, [v2, v3, t1, t2, t3]) };
        let len = m.len();
        &mut m[(n * done).min(len)..]
    };
    for col in m.chunks_mut(n) {
        let [e0, e1, e2, ..] = col else {
            unreachable!()
        };
        let sum = *e0 + v2 * *e1 + v3 * *e2;
        *e0 -= sum * t1;
        *e1 -= sum * t2;
        *e2 -= sum * t3;
    }
}

/// `M[0..rows, k..k+3] ← M[0..rows, k..k+3] (I − τ v vᵀ)` with
/// `v = [1, v2, v3]`, `t1 = τ`, `t2 = τ v2`, `t3 = τ v3`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn right_reflect3<const AVX2: bool>(
    m: &mut [f64],
    n: usize,
    k: usize,
    rows: usize,
    v2: f64,
    v3: f64,
    t1: f64,
    t2: f64,
    t3: f64,
) {
    let (c0, rest) = m[n * k..].split_at_mut(n);
    let (c1, c2) = rest.split_at_mut(n);
    reflect3::<AVX2>(
        &mut c0[..rows],
        &mut c1[..rows],
        &mut c2[..rows],
        v2,
        v3,
        t1,
        t2,
        t3,
    );
}

/// `(x, y, w) ← (x, y, w) − (x + v2 y + v3 w)·(t1, t2, t3)` element-wise
/// (one Householder reflector `I − τ v vᵀ`, `v = [1, v2, v3]`, applied from
/// the right to three columns), on equally long slices. `AVX2` must only be
/// true when the CPU supports AVX2.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn reflect3<const AVX2: bool>(
    x: &mut [f64],
    y: &mut [f64],
    w: &mut [f64],
    v2: f64,
    v3: f64,
    t1: f64,
    t2: f64,
    t3: f64,
) {
    let len = x.len().min(y.len()).min(w.len());
    let (x, y, w) = (&mut x[..len], &mut y[..len], &mut w[..len]);
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    #[cfg(target_arch = "x86_64")]
    let done;
    #[cfg(target_arch = "x86_64")]
    {
        if AVX2 {
            // SAFETY: AVX2 is available (the caller's contract).
            done = unsafe { simd::reflect3_avx2(x, y, w, [v2, v3, t1, t2, t3]) };
        } else {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            done = unsafe { simd::reflect3_sse2(x, y, w, [v2, v3, t1, t2, t3]) };
        }
    }
    for ((x, y), w) in x[done..].iter_mut().zip(&mut y[done..]).zip(&mut w[done..]) {
        let sum = *x + v2 * *y + v3 * *w;
        *x -= sum * t1;
        *y -= sum * t2;
        *w -= sum * t3;
    }
}

/// Explicit vector kernels for [`reflect3`]: the compiler's own vectoriser
/// interleaves across iterations (with shuffles) or needs long trip counts
/// here, which is slow for columns of 5–60 entries. Each kernel does the
/// leading multiple of the vector width and returns how many entries it
/// did; the operations per entry are exactly those of the scalar loop, so
/// results are identical.
#[cfg(target_arch = "x86_64")]
mod simd {
    use std::arch::x86_64::*;

    /// SSE2 (part of the x86-64 baseline, so always safe to call).
    #[target_feature(enable = "sse2")]
    #[inline]
    pub(super) fn reflect3_sse2(x: &mut [f64], y: &mut [f64], w: &mut [f64], c: [f64; 5]) -> usize {
        let len = x.len().min(y.len()).min(w.len());
        let end = len - len % 2;
        let [v2, v3, t1, t2, t3] = c.map(|v| _mm_set1_pd(v));
        let (px, py, pw) = (x.as_mut_ptr(), y.as_mut_ptr(), w.as_mut_ptr());
        let mut i = 0;
        while i < end {
            // SAFETY: i + 2 <= len <= the length of each slice, and the
            // three slices are distinct (`&mut`).
            unsafe {
                let a = _mm_loadu_pd(px.add(i));
                let b = _mm_loadu_pd(py.add(i));
                let d = _mm_loadu_pd(pw.add(i));
                let s = _mm_add_pd(_mm_add_pd(a, _mm_mul_pd(v2, b)), _mm_mul_pd(v3, d));
                _mm_storeu_pd(px.add(i), _mm_sub_pd(a, _mm_mul_pd(s, t1)));
                _mm_storeu_pd(py.add(i), _mm_sub_pd(b, _mm_mul_pd(s, t2)));
                _mm_storeu_pd(pw.add(i), _mm_sub_pd(d, _mm_mul_pd(s, t3)));
            }
            i += 2;
        }
        end
    }

    /// [`super::left_reflect3`] on pairs of columns (one column per vector
    /// lane); returns how many columns it did (all but the last one if
    /// their number is odd).
    #[target_feature(enable = "sse2")]
    #[inline]
    pub(super) fn left_reflect3_sse2(m: &mut [f64], n: usize, c: [f64; 5]) -> usize {
        // Columns start at multiples of n; the last one has m.len() − n·(cols−1)
        // ≥ 3 entries.
        let cols = m.len().div_ceil(n);
        assert!(n >= 3 && m.len() >= n * (cols - 1) + 3);
        let pairs = cols / 2;
        let [v2, v3, t1, t2, t3] = c.map(|v| _mm_set1_pd(v));
        let p = m.as_mut_ptr();
        for pair in 0..pairs {
            // SAFETY: columns 2·pair and 2·pair + 1 < cols, and rows 0..3 of
            // every column are inside `m` (asserted above).
            unsafe {
                let p0 = p.add(2 * pair * n);
                let p1 = p0.add(n);
                let a = _mm_loadh_pd(_mm_load_sd(p0), p1);
                let b = _mm_loadh_pd(_mm_load_sd(p0.add(1)), p1.add(1));
                let d = _mm_loadh_pd(_mm_load_sd(p0.add(2)), p1.add(2));
                let s = _mm_add_pd(_mm_add_pd(a, _mm_mul_pd(v2, b)), _mm_mul_pd(v3, d));
                let a = _mm_sub_pd(a, _mm_mul_pd(s, t1));
                let b = _mm_sub_pd(b, _mm_mul_pd(s, t2));
                let d = _mm_sub_pd(d, _mm_mul_pd(s, t3));
                _mm_storel_pd(p0, a);
                _mm_storeh_pd(p1, a);
                _mm_storel_pd(p0.add(1), b);
                _mm_storeh_pd(p1.add(1), b);
                _mm_storel_pd(p0.add(2), d);
                _mm_storeh_pd(p1.add(2), d);
            }
        }
        2 * pairs
    }

    /// AVX2 (AVX suffices; no FMA so that results match the other paths).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn reflect3_avx2(
        x: &mut [f64],
        y: &mut [f64],
        w: &mut [f64],
        c: [f64; 5],
    ) -> usize {
        let len = x.len().min(y.len()).min(w.len());
        let end4 = len - len % 4;
        let [v2, v3, t1, t2, t3] = c.map(|v| _mm256_set1_pd(v));
        let (px, py, pw) = (x.as_mut_ptr(), y.as_mut_ptr(), w.as_mut_ptr());
        let mut i = 0;
        while i < end4 {
            // SAFETY: i + 4 <= len <= the length of each slice, and the
            // three slices are distinct (`&mut`).
            unsafe {
                let a = _mm256_loadu_pd(px.add(i));
                let b = _mm256_loadu_pd(py.add(i));
                let d = _mm256_loadu_pd(pw.add(i));
                let s = _mm256_add_pd(_mm256_add_pd(a, _mm256_mul_pd(v2, b)), _mm256_mul_pd(v3, d));
                _mm256_storeu_pd(px.add(i), _mm256_sub_pd(a, _mm256_mul_pd(s, t1)));
                _mm256_storeu_pd(py.add(i), _mm256_sub_pd(b, _mm256_mul_pd(s, t2)));
                _mm256_storeu_pd(pw.add(i), _mm256_sub_pd(d, _mm256_mul_pd(s, t3)));
            }
            i += 4;
        }
        let tail = len - end4;
        if tail >= 2 {
            let (a, b, d) = (&mut x[end4..], &mut y[end4..], &mut w[end4..]);
            end4 + reflect3_sse2(a, b, d, c)
        } else {
            end4
        }
    }
}

/// Two-column version of [`right_reflect3`] (rare: once per sweep).
#[inline(always)]
pub(super) fn right_reflect2(
    m: &mut [f64],
    n: usize,
    k: usize,
    rows: usize,
    v2: f64,
    t1: f64,
    t2: f64,
) {
    let (c0, c1) = m[n * k..].split_at_mut(n);
    for (x, y) in c0[..rows].iter_mut().zip(&mut c1[..rows]) {
        let sum = *x + v2 * *y;
        *x -= sum * t1;
        *y -= sum * t2;
    }
}
