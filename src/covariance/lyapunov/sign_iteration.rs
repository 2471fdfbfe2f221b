//! Lyapunov solve by the scaled Newton iteration for the matrix sign
//! function: the fast path of [`super::LyapunovSolver`].
//!
//! For Hurwitz `A`, the block matrix `Z = [A, Q; 0, −Aᵀ]` has
//! `sign(Z) = [−I, 2X; 0, I]`, where `A X + X Aᵀ + Q = 0` (Roberts 1971).
//! Newton's iteration `Z ← (Z/c + c Z⁻¹)/2` keeps the block structure and
//! reads, on the blocks,
//!
//! ```text
//! A ← (A/c + c A⁻¹)/2,        Q ← (Q/c + c A⁻¹ Q A⁻ᵀ)/2,
//! ```
//!
//! so that `A_k → −I` and `Q_k → 2X`, quadratically once close. `c =
//! (‖A_k‖_F / ‖A_k⁻¹‖_F)^{1/2}` (Frobenius-norm scaling) until
//! `‖A_k + I‖_F ≤ 1e-2`, then `c = 1` so that the final convergence stays
//! quadratic (Higham, *Functions of Matrices*, §5.5; on a quarter car with
//! a fitted road, poles over eight decades, it saved two of nine
//! inversions against determinant scaling). A step costs one Gauss–Jordan
//! inversion and two matrix products, all dense vectorisable loops; once
//! `E = A_k + I` is small the inversion is replaced by the Neumann series
//! `A_k⁻¹ = −(I + E + E² + …)`, cut where the rest is below rounding. The
//! n = 14 benchmark system takes three inversions, one series step and one
//! last step.
//!
//! The iteration is only trusted where it is as good as Bartels–Stewart.
//! While scaling is on it carries a second right-hand side, `P_0 = I`,
//! whose limit is `2 X_I` with `A X_I + X_I Aᵀ + I = 0` (once scaling is
//! off, each step leaves `P` within `O(‖A_k + I‖)` of that limit, closer
//! than the bound below needs). For Hurwitz `A`, `‖X_I‖₂ ≥ 1/(2|α(A)|)`
//! (`α` the spectral abscissa), and `‖X_I‖` bounds the norm of the inverse
//! Lyapunov operator from below. A solution is accepted only if
//!
//! 1. every inversion had a nonzero, finite pivot and `A_k` reached `−I`
//!    within [`MAX_ITERATIONS`] steps (so `A` has no eigenvalue in the
//!    closed right half plane; iterates that settle elsewhere are declined
//!    at once);
//! 2. `tr(X_I) · ‖A_b‖_F ≤` [`CONDITION_LIMIT`], which implies
//!    `α(A) ≤ −‖A_b‖_F / (2 · CONDITION_LIMIT)`, far inside the stability
//!    margin of [`super::STABILITY_TOLERANCE`], and keeps the
//!    fast path to well-conditioned equations;
//! 3. its relative residual `‖A X + X Aᵀ + Q‖_F / (2‖A‖_F‖X‖_F + ‖Q‖_F)`
//!    (balanced coordinates) is at most [`RESIDUAL_LIMIT`].
//!
//! Otherwise the caller falls back to Bartels–Stewart, which also gives
//! the exact stability verdict.
//!
//! Storage: all matrices are column-major with a leading dimension `ld`,
//! `n` rounded up to a multiple of 4, the padding rows kept at zero, so
//! that every column is a whole number of vectors.

use super::balance::balanced_rhs;

/// Iteration cap: with norm scaling, the problems the certificate
/// accepts converge in 5–10 steps; needing more means eigenvalues close to
/// the imaginary axis, which Bartels–Stewart handles better.
pub(super) const MAX_ITERATIONS: usize = 16;

/// Largest accepted `tr(X_I) · ‖A_b‖_F` (see the module documentation):
/// `α(A) ≤ −5e-12 ‖A_b‖_F`, five times the stability margin. The residual
/// test guards the accuracy. Quarter cars on fitted w ≠ 2 roads (filter
/// poles over eight decades) reach 4e7–1e10 here, and on this path their
/// outputs agree with the structured kernel to 2e-13 at worst over the test
/// domain (Bartels–Stewart: 1.5e-9).
pub(super) const CONDITION_LIMIT: f64 = 1e11;

/// Largest accepted relative residual of the solution.
pub(super) const RESIDUAL_LIMIT: f64 = 1e-13;

/// `‖A_k + I‖_F` below which scaling is switched off.
const UNSCALED_BELOW: f64 = 1e-2;

/// `‖A_k + I‖_F` at the start of a step below which that step is the last:
/// the error of the iterates is squared by each step, so it leaves them at
/// rounding level. `A_k⁻¹` is then `−(I + E)` with `E = A_k + I`, to
/// `O(‖E‖²)`, below rounding.
const LAST_STEP_BELOW: f64 = 1e-8;

/// `‖A_{k+1} − A_k‖_F` below which the iterates count as settled: a sign
/// iterate that moves this little is within about as much of its limit,
/// an involution `S`; `‖S + I‖_F ≥ 2` unless `S = −I`.
const SETTLED_STEP: f64 = 1e-6;

/// `‖A_k + I‖_F` below which `A_k⁻¹ = −(I + E + E²) + O(‖E‖³)` (one
/// product) replaces the inversion: `O(‖E‖³)` is then below rounding.
const SERIES_BELOW: f64 = 4e-6;

/// Why the sign iteration declined to give a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Declined {
    /// An iterate had a zero or non-finite pivot.
    Singular,
    /// `A_k` did not reach `−I` within [`MAX_ITERATIONS`] steps.
    NoConvergence,
    /// `A_k` settled on a sign other than `−I`: `A` has an eigenvalue in
    /// the right half plane.
    RightHalfPlane,
    /// `tr(X_I) · ‖A_b‖_F` exceeded [`CONDITION_LIMIT`].
    IllConditioned,
    /// The relative residual exceeded [`RESIDUAL_LIMIT`].
    Residual,
}

/// Workspace of the sign iteration for `n × n` systems.
#[derive(Clone)]
pub(super) struct SignWorkspace {
    n: usize,
    /// Leading dimension: `n` rounded up to a multiple of 4.
    ld: usize,
    /// `A_b`.
    a0: Vec<f64>,
    /// `Q_b`.
    q0: Vec<f64>,
    /// The iterate `A_k`.
    a: Vec<f64>,
    /// `A_k⁻¹`.
    inv: Vec<f64>,
    /// `A_k⁻ᵀ`.
    inv_t: Vec<f64>,
    /// The identity (padded like the others).
    identity: Vec<f64>,
    /// `A_k⁻¹ R A_k⁻ᵀ` for one block `R`.
    y: Vec<f64>,
    /// `[Q_k | P_k]`, `ld × 2n`.
    rhs: Vec<f64>,
    /// `A_k⁻¹ [Q_k | P_k]`, `ld × 2n`; later `A_b X_b`.
    w: Vec<f64>,
    /// Scratch of the inversion (pivot row and mask), `2 ld`.
    col: Vec<f64>,
    /// Row interchanges of the inversion.
    perm: Vec<usize>,
}

impl SignWorkspace {
    pub(super) fn new(n: usize) -> Self {
        let ld = n.next_multiple_of(4);
        Self {
            n,
            ld,
            a0: vec![0.0; ld * n],
            q0: vec![0.0; ld * n],
            a: vec![0.0; ld * n],
            inv: vec![0.0; ld * n],
            inv_t: vec![0.0; ld * n],
            identity: (0..ld * n)
                .map(|k| if k % ld == k / ld { 1.0 } else { 0.0 })
                .collect(),
            y: vec![0.0; ld * n],
            rhs: vec![0.0; ld * 2 * n],
            w: vec![0.0; ld * 2 * n],
            col: vec![0.0; 2 * ld],
            perm: vec![0; n],
        }
    }
}

multiversioned! {
    /// Solves `A_b X_b + X_b A_bᵀ + Q_b = 0` by the sign iteration, where
    /// `a_b` is the balanced `A_b` (`n × n`, leading dimension `n`),
    /// `Q_b = D⁻¹ sym(Q) D⁻¹` with `q` the raw `Q` and `scale` the diagonal
    /// of `D`, and `norm_a = ‖A_b‖_F`. On success the upper triangle of
    /// `x_b` (leading dimension `n`) holds `X_b`; on `Err`, `x_b` is
    /// untouched.
    pub(super) fn solve_balanced(
        ws: &mut SignWorkspace,
        a_b: &[f64],
        q: &[f64],
        scale: &[f64],
        norm_a: f64,
        x_b: &mut [f64],
    ) -> Result<(), Declined> {
        load(ws, a_b, q, scale);
        iterate(ws)?;
        accept(ws, norm_a)?;
        let (n, ld) = (ws.n, ws.ld);
        for j in 0..n {
            for i in 0..=j {
                x_b[i + n * j] = 0.5 * ws.rhs[i + ld * j];
            }
        }
        Ok(())
    }
}

/// Fills `a0`, `a`, `q0` and `rhs = [Q_b | I]`.
#[inline(always)]
fn load(ws: &mut SignWorkspace, a_b: &[f64], q: &[f64], scale: &[f64]) {
    let (n, ld) = (ws.n, ws.ld);
    for j in 0..n {
        ws.a0[ld * j..ld * j + n].copy_from_slice(&a_b[n * j..n * (j + 1)]);
    }
    balanced_rhs(n, ld, q, scale, &mut ws.q0);
    ws.a.copy_from_slice(&ws.a0);
    let (qk, pk) = ws.rhs.split_at_mut(ld * n);
    qk.copy_from_slice(&ws.q0);
    pk.copy_from_slice(&ws.identity);
}

/// Runs the Newton iteration on `a` and `rhs` until `a = −I` to rounding.
///
/// `P` is only carried while scaling is on: from then on each step leaves
/// it within `O(‖A_k + I‖_F)` (relative) of its limit, already far closer
/// than the certificate needs. The last step, taken once
/// `‖A_k + I‖_F ≤ LAST_STEP_BELOW`, uses `A_k⁻¹ = −(2I + A_k) + O(‖A_k + I‖²)`
/// instead of an inversion: the neglected term is below rounding.
#[inline(always)]
fn iterate(ws: &mut SignWorkspace) -> Result<(), Declined> {
    let mut distance = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        if distance <= LAST_STEP_BELOW {
            inverse_near_minus_identity(ws, false);
            update_rhs(ws, 1.0, 1);
            return Ok(());
        }
        if distance <= SERIES_BELOW {
            inverse_near_minus_identity(ws, true);
            update_rhs(ws, 1.0, 1);
            distance = update_a(ws, 1.0).0;
            continue;
        }
        ws.inv.copy_from_slice(&ws.a);
        if !invert_in_place(ws.n, ws.ld, &mut ws.inv, &mut ws.perm, &mut ws.col) {
            return Err(Declined::Singular);
        }
        let step;
        if distance > UNSCALED_BELOW {
            // Frobenius-norm scaling: A/c and c A⁻¹ of equal norm.
            let c = (sum_of_squares(&ws.a) / sum_of_squares(&ws.inv))
                .sqrt()
                .sqrt();
            update_rhs(ws, c, 2);
            (distance, step) = update_a(ws, c);
        } else {
            update_rhs(ws, 1.0, 1);
            (distance, step) = update_a(ws, 1.0);
        }
        if !distance.is_finite() {
            return Err(Declined::Singular);
        }
        // Converged, but not to −I (whose distance would be tiny).
        if step <= SETTLED_STEP && distance > 0.5 {
            return Err(Declined::RightHalfPlane);
        }
    }
    Err(Declined::NoConvergence)
}

/// `inv = −(I + E)`, or `−(I + E + E²)` with `second_order`, where
/// `E = A_k + I`: the Neumann series of `A_k⁻¹ = −(I − E)⁻¹`.
#[inline(always)]
fn inverse_near_minus_identity(ws: &mut SignWorkspace, second_order: bool) {
    let (n, ld) = (ws.n, ws.ld);
    // inv = E = A_k + I.
    for ((v, &a), &e) in ws.inv.iter_mut().zip(&ws.a).zip(&ws.identity) {
        *v = a + e;
    }
    if second_order {
        // y = E², then inv = E + E².
        product(ld, n, n, &mut ws.y, &ws.inv, &ws.inv);
        for (v, &e2) in ws.inv.iter_mut().zip(&ws.y) {
            *v += e2;
        }
    }
    // inv = −(I + inv).
    for (v, &e) in ws.inv.iter_mut().zip(&ws.identity) {
        *v = -(*v + e);
    }
}

/// `R ← (R/c + c A⁻¹ R A⁻ᵀ)/2` for the first `blocks` (1 or 2) of
/// `[Q | P]`. The blocks stay symmetric only to rounding; [`accept`]
/// symmetrises the result.
#[inline(always)]
fn update_rhs(ws: &mut SignWorkspace, c: f64, blocks: usize) {
    let (n, ld) = (ws.n, ws.ld);
    let block = ld * n;
    // W = A⁻¹ [Q | P].
    product(ld, n, n * blocks, &mut ws.w, &ws.inv, &ws.rhs);
    transpose(n, ld, &mut ws.inv_t, &ws.inv);
    let (old_weight, new_weight) = (0.5 / c, 0.5 * c);
    for (wb, rb) in ws.w[..block * blocks]
        .chunks_exact(block)
        .zip(ws.rhs.chunks_exact_mut(block))
    {
        // Y = W A⁻ᵀ.
        product(ld, n, n, &mut ws.y, wb, &ws.inv_t);
        for (r, y) in rb.chunks_exact_mut(4).zip(ws.y.chunks_exact(4)) {
            for l in 0..4 {
                r[l] = r[l] * old_weight + y[l] * new_weight;
            }
        }
    }
}

/// `A ← (A/c + c A⁻¹)/2`; returns `‖A + I‖_F` and the size of the step,
/// `‖A_new − A_old‖_F`.
#[inline(always)]
fn update_a(ws: &mut SignWorkspace, c: f64) -> (f64, f64) {
    let (old_weight, new_weight) = (0.5 / c, 0.5 * c);
    // Four-lane partial sums in a fixed order: the same at every vector
    // width.
    let (mut distance, mut step) = ([0.0f64; 4], [0.0f64; 4]);
    let chunks = ws.a.chunks_exact_mut(4).zip(ws.inv.chunks_exact(4));
    for ((a, v), e) in chunks.zip(ws.identity.chunks_exact(4)) {
        for l in 0..4 {
            let new = a[l] * old_weight + v[l] * new_weight;
            let d = new + e[l];
            distance[l] += d * d;
            step[l] += (new - a[l]) * (new - a[l]);
            a[l] = new;
        }
    }
    let sum = |s: [f64; 4]| ((s[0] + s[1]) + (s[2] + s[3])).sqrt();
    (sum(distance), sum(step))
}

/// Checks the conditioning bound and the residual of `X_b = Q_∞ / 2`.
#[inline(always)]
fn accept(ws: &mut SignWorkspace, norm_a: f64) -> Result<(), Declined> {
    let (n, ld) = (ws.n, ws.ld);
    // Q_∞ exactly symmetric, from its upper triangle.
    for j in 0..n {
        for i in 0..j {
            ws.rhs[j + ld * i] = ws.rhs[i + ld * j];
        }
    }
    let (xq, xp) = ws.rhs.split_at(ld * n);
    // tr(X_I) = tr(P_∞)/2.
    let trace_xi: f64 = (0..n).map(|i| 0.5 * xp[i + ld * i]).sum();
    // Written so that NaN is declined too.
    if (trace_xi * norm_a).partial_cmp(&CONDITION_LIMIT) != Some(std::cmp::Ordering::Less) {
        return Err(Declined::IllConditioned);
    }
    // M = A_b Q_∞ = 2 A_b X_b, then R = (M + Mᵀ)/2 + Q_b (symmetric: the
    // strict upper triangle counts twice).
    product(ld, n, n, &mut ws.w, &ws.a0, xq);
    let mut r2 = 0.0;
    for j in 0..n {
        for i in 0..=j {
            let r = 0.5 * (ws.w[i + ld * j] + ws.w[j + ld * i]) + ws.q0[i + ld * j];
            r2 += if i == j { r * r } else { 2.0 * r * r };
        }
    }
    let x2 = 0.25 * sum_of_squares(xq);
    let q2 = sum_of_squares(&ws.q0);
    let denominator = 2.0 * norm_a * x2.sqrt() + q2.sqrt();
    let residual = r2.sqrt();
    if residual <= RESIDUAL_LIMIT * denominator {
        Ok(())
    } else {
        Err(Declined::Residual)
    }
}

/// `Σ x²` with four-lane partial sums in a fixed order (the same at every
/// vector width); `x.len()` is a multiple of 4.
#[inline(always)]
fn sum_of_squares(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    for c in x.chunks_exact(4) {
        for l in 0..4 {
            acc[l] += c[l] * c[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// `out[:, j] = Σ_{k<n} a[:, k] · b[k, j]` for `j < m`: the product of the
/// `ld × n` column-major `a` with the `n × m` top of the column-major `b`
/// (all with leading dimension `ld`, a multiple of 4).
///
/// Leading dimensions up to 16 (n ≤ 16) have a fixed-size kernel that does
/// two columns at a time with all accumulators in registers: enough
/// independent additions to hide their latency.
#[inline(always)]
fn product(ld: usize, n: usize, m: usize, out: &mut [f64], a: &[f64], b: &[f64]) {
    match ld {
        4 => product_fixed::<4>(n, m, out, a, b),
        8 => product_fixed::<8>(n, m, out, a, b),
        12 => product_fixed::<12>(n, m, out, a, b),
        16 => product_fixed::<16>(n, m, out, a, b),
        _ => {
            // Row blocks of 16, then 8 and 4, each over all columns.
            let mut r0 = 0;
            while r0 + 16 <= ld {
                product_rows::<16>(ld, r0, n, m, out, a, b);
                r0 += 16;
            }
            if r0 + 8 <= ld {
                product_rows::<8>(ld, r0, n, m, out, a, b);
                r0 += 8;
            }
            if r0 + 4 <= ld {
                product_rows::<4>(ld, r0, n, m, out, a, b);
            }
        }
    }
}

/// Rows `r0..r0 + R` of [`product`], two columns at a time.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn product_rows<const R: usize>(
    ld: usize,
    r0: usize,
    n: usize,
    m: usize,
    out: &mut [f64],
    a: &[f64],
    b: &[f64],
) {
    let rows = |column: &[f64]| -> [f64; R] { column[r0..r0 + R].try_into().unwrap() };
    let columns = a.chunks_exact(ld).take(n);
    let mut j = 0;
    while j + 2 <= m {
        let (b0, b1) = (&b[ld * j..ld * j + n], &b[ld * (j + 1)..ld * (j + 1) + n]);
        let mut acc0 = [0.0f64; R];
        let mut acc1 = [0.0f64; R];
        for (column, (&x0, &x1)) in columns.clone().zip(b0.iter().zip(b1)) {
            let c = rows(column);
            for l in 0..R {
                acc0[l] += c[l] * x0;
                acc1[l] += c[l] * x1;
            }
        }
        out[ld * j + r0..ld * j + r0 + R].copy_from_slice(&acc0);
        out[ld * (j + 1) + r0..ld * (j + 1) + r0 + R].copy_from_slice(&acc1);
        j += 2;
    }
    if j < m {
        let bj = &b[ld * j..ld * j + n];
        let mut acc = [0.0f64; R];
        for (column, &x) in columns.zip(bj) {
            let c = rows(column);
            for l in 0..R {
                acc[l] += c[l] * x;
            }
        }
        out[ld * j + r0..ld * j + r0 + R].copy_from_slice(&acc);
    }
}

/// [`product`] for `ld = LD ≤ 16`. The same as `product_rows::<LD>` from
/// row 0, but on whole-column arrays, with no bounds check per `k`:
/// measured 4 % fewer instructions per n = 14 solve (callgrind).
#[inline(always)]
fn product_fixed<const LD: usize>(n: usize, m: usize, out: &mut [f64], a: &[f64], b: &[f64]) {
    let columns = &a.as_chunks::<LD>().0[..n];
    let outs = &mut out.as_chunks_mut::<LD>().0[..m];
    let bs = &b.as_chunks::<LD>().0[..m];
    let mut pairs = outs.chunks_exact_mut(2);
    let mut b_pairs = bs.chunks_exact(2);
    for (pair, bp) in (&mut pairs).zip(&mut b_pairs) {
        let mut acc0 = [0.0f64; LD];
        let mut acc1 = [0.0f64; LD];
        for (column, (&b0, &b1)) in columns.iter().zip(bp[0].iter().zip(&bp[1])) {
            for l in 0..LD {
                acc0[l] += column[l] * b0;
                acc1[l] += column[l] * b1;
            }
        }
        pair[0] = acc0;
        pair[1] = acc1;
    }
    if let ([last], [bl]) = (pairs.into_remainder(), b_pairs.remainder()) {
        let mut acc = [0.0f64; LD];
        for (column, &bk) in columns.iter().zip(bl) {
            for l in 0..LD {
                acc[l] += column[l] * bk;
            }
        }
        *last = acc;
    }
}

/// `out = mᵀ` for `n × n` matrices with leading dimension `ld`.
#[inline(always)]
fn transpose(n: usize, ld: usize, out: &mut [f64], m: &[f64]) {
    for (j, column) in m.chunks_exact(ld).take(n).enumerate() {
        for (o, &v) in out[j..].iter_mut().step_by(ld).zip(&column[..n]) {
            *o = v;
        }
    }
}

/// Inverts the `n × n` column-major `m` (leading dimension `ld`, padding
/// rows zero) in place by Gauss–Jordan elimination with partial pivoting;
/// returns `false` (leaving `m` garbage) at a zero, subnormal or
/// non-finite pivot.
///
/// The elimination runs on `mᵀ`, whose rows are the contiguous columns of
/// `m`: Gauss–Jordan on `mᵀ` leaves `m⁻ᵀ` in row-major order, which is
/// `m⁻¹` in column-major order. Row interchanges of `mᵀ` are undone as
/// column interchanges at the end. `scratch` has length `2 ld`.
#[inline(always)]
fn invert_in_place(
    n: usize,
    ld: usize,
    m: &mut [f64],
    perm: &mut [usize],
    scratch: &mut [f64],
) -> bool {
    let (row, keep) = scratch.split_at_mut(ld);
    for k in 0..n {
        let (p, best) = pivot(n, ld, k, m);
        if best < f64::MIN_POSITIVE || !best.is_finite() {
            return false;
        }
        perm[k] = p;
        if p != k {
            let (head, tail) = m.split_at_mut(ld * p);
            head[ld * k..ld * (k + 1)].swap_with_slice(&mut tail[..ld]);
        }
        // Pivot row k scaled, its pivot entry replaced by 1/pivot.
        let inv_pivot = 1.0 / m[k + ld * k];
        for (r, v) in row.iter_mut().zip(&mut m[ld * k..ld * (k + 1)]) {
            *v *= inv_pivot;
            *r = *v;
        }
        m[k + ld * k] = inv_pivot;
        row[k] = inv_pivot;
        // The update of entry k (an identity column being eliminated) is
        // folded into the vector loop by a 0/1 mask instead of a separate
        // scalar store: a vector load of a just-stored scalar stalls on
        // store forwarding, and per-lane conditions are not vectorised.
        match ld {
            4 => eliminate_fixed::<4>(k, m, row),
            8 => eliminate_fixed::<8>(k, m, row),
            12 => eliminate_fixed::<12>(k, m, row),
            16 => eliminate_fixed::<16>(k, m, row),
            _ => eliminate(ld, k, m, row, keep),
        }
    }
    for k in (0..n).rev() {
        let p = perm[k];
        if p != k {
            for ri in m.chunks_exact_mut(ld) {
                ri.swap(k, p);
            }
        }
    }
    true
}

/// Pivot of step `k`: the first `i ≥ k` with the largest `|mᵀ[i][k]| =
/// |m[k + ld i]|`, and that magnitude. Two interleaved searches (even and
/// odd offsets) halve the dependency chain of the comparisons.
#[inline(always)]
fn pivot(n: usize, ld: usize, k: usize, m: &[f64]) -> (usize, f64) {
    let entry = |i: usize| m[k + ld * i].abs();
    let (mut p0, mut b0) = (k, entry(k));
    let (mut p1, mut b1) = (k, -1.0);
    let mut i = k + 1;
    while i + 1 < n {
        let (v1, v0) = (entry(i), entry(i + 1));
        if v1 > b1 {
            (p1, b1) = (i, v1);
        }
        if v0 > b0 {
            (p0, b0) = (i + 1, v0);
        }
        i += 2;
    }
    if i < n {
        let v1 = entry(i);
        if v1 > b1 {
            (p1, b1) = (i, v1);
        }
    }
    // Ties go to the smaller index, as in a single left-to-right search.
    if b1 > b0 || (b1 == b0 && p1 < p0) {
        (p1, b1)
    } else {
        (p0, b0)
    }
}

/// Subtracts `f = mᵀ[i][k]` times the pivot row `row` from every row `i ≠ k`
/// of `mᵀ` (the contiguous columns of `m`), entry `k` becoming `−f·row[k]`
/// (the elimination of an identity column).
#[inline(always)]
fn eliminate(ld: usize, k: usize, m: &mut [f64], row: &[f64], keep: &mut [f64]) {
    keep.fill(1.0);
    keep[k] = 0.0;
    for (i, ri) in m.chunks_exact_mut(ld).enumerate() {
        let f = ri[k];
        if i == k || f == 0.0 {
            continue;
        }
        for (v, (r, keep)) in ri
            .chunks_exact_mut(4)
            .zip(row.chunks_exact(4).zip(keep.chunks_exact(4)))
        {
            for l in 0..4 {
                v[l] = v[l] * keep[l] - f * r[l];
            }
        }
    }
}

/// [`eliminate`] for a fixed leading dimension.
#[inline(always)]
fn eliminate_fixed<const LD: usize>(k: usize, m: &mut [f64], row: &[f64]) {
    // By value: the compiler then vectorises the update without having to
    // prove that `row` and `m` do not overlap.
    let row: [f64; LD] = row[..LD].try_into().unwrap();
    let mut keep = [1.0f64; LD];
    keep[k] = 0.0;
    let (rows, _) = m.as_chunks_mut::<LD>();
    for (i, ri) in rows.iter_mut().enumerate() {
        let f = ri[k];
        if i == k || f == 0.0 {
            continue;
        }
        for l in 0..LD {
            ri[l] = ri[l] * keep[l] - f * row[l];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_jordan_inverse() {
        // A 5 × 5 matrix whose first pivot must be exchanged.
        let n = 5;
        let ld = 8;
        let a = |i: usize, j: usize| {
            if i == j && i == 0 {
                0.0
            } else {
                ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 9.0 } else { 0.0 }
            }
        };
        let mut m = vec![0.0; ld * n];
        for j in 0..n {
            for i in 0..n {
                m[i + ld * j] = a(i, j);
            }
        }
        let mut perm = vec![0; n];
        let mut row = vec![0.0; 2 * ld];
        assert!(invert_in_place(n, ld, &mut m, &mut perm, &mut row));
        // A · A⁻¹ = I.
        for j in 0..n {
            for i in 0..n {
                let s: f64 = (0..n).map(|k| a(i, k) * m[k + ld * j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((s - e).abs() < 1e-13, "({i},{j}): {s}");
            }
            for i in n..ld {
                assert_eq!(m[i + ld * j], 0.0, "padding must stay zero");
            }
        }
    }

    #[test]
    fn singular_matrix_is_declined() {
        // Row 1 is zero, so the second pivot is exactly zero.
        let n = 3;
        let ld = 4;
        let mut m = vec![0.0; ld * n];
        for j in 0..n {
            for i in [0, 2] {
                m[i + ld * j] = (i + 1) as f64 * (j + 2) as f64 + if i == j { 1.0 } else { 0.0 };
            }
        }
        let mut perm = vec![0; n];
        let mut row = vec![0.0; 2 * ld];
        assert!(!invert_in_place(n, ld, &mut m, &mut perm, &mut row));
    }
}
