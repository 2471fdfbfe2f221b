//! Dense continuous-time Lyapunov solver.
//!
//! Solves
//!
//! ```text
//! A X + X Aᵀ + Q = 0,      Q = Qᵀ,  A Hurwitz,
//! ```
//!
//! for the symmetric stationary covariance `X` of `dx = A x dt + B dW` (with
//! `Q = B Bᵀ`).
//!
//! # Method
//!
//! Two methods share the balancing step. [`LyapunovMethod::Auto`] (the
//! default) first tries the scaled Newton iteration for the matrix sign
//! function on the balanced equation (dense, vectorisable loops: one
//! Gauss–Jordan inversion and a few matrix products per step, about 5
//! steps). Its result is accepted only with a certificate: convergence of
//! the iterates to `−I`, a bound on `tr(X_I) · ‖A_b‖_F` (where
//! `A X_I + X_I Aᵀ + I = 0`) that proves a stability margin far inside
//! [`STABILITY_TOLERANCE`] and keeps the fast path to well-conditioned
//! equations, and a relative residual of at most 1e-13 (see the private
//! `sign_iteration` module for the details). Anything else (an unstable,
//! marginal or ill-conditioned `A`) falls back to Bartels–Stewart, which
//! also gives the stability verdict. [`LyapunovSolver::last_path`] tells
//! which one produced a solution. [`LyapunovMethod::BartelsStewart`] skips
//! the fast path.
//!
//! Bartels–Stewart on a real Schur form, entirely in real arithmetic:
//!
//! 1. **Balancing.** `A_b = D⁻¹ A D` with `D` a diagonal of powers of two
//!    (LAPACK `dgebal`, scaling only, no permutations), so the scaling itself
//!    is exact. The equation becomes `A_b X_b + X_b A_bᵀ + Q_b = 0` with
//!    `Q_b = D⁻¹ Q D⁻¹` and `X = D X_b D`. This matters for physical units
//!    (stiffnesses ~1e5 next to unit kinematic entries).
//! 2. **Real Schur form** `A_b = U R Uᵀ` (`U` orthogonal, `R` upper
//!    quasi-triangular; its 2×2 diagonal blocks are in standard form, i.e.
//!    have equal diagonal entries and a complex-conjugate eigenvalue pair).
//!    Householder reduction to Hessenberg form (LAPACK `dgehd2`, the
//!    orthogonal factor then formed by backward accumulation as in
//!    `dorghr`) followed by the implicit double-shift Francis QR iteration
//!    with Ahues–Tisseur deflation and exceptional shifts (LAPACK
//!    `dlahqr`), with 2×2 blocks standardised as in LAPACK `dlanv2`. These
//!    are plain loops over column-major slices: for the small matrices of
//!    this crate faer's general-purpose routines are dominated by per-call
//!    overhead (and faer 0.24 keeps its real Schur routine crate-private;
//!    the public route, faer's Hessenberg reduction followed by its QZ
//!    iteration on the pencil `(H, I)`, gave the same accuracy but made the
//!    whole solve 4–5× slower at n = 5…14). faer's own eigenvalue routine is
//!    used as an independent cross-check in the unit tests.
//! 3. **Stability check** from the diagonal blocks of `R` (see
//!    [`STABILITY_TOLERANCE`]).
//! 4. **Triangular solve** of `R Y + Y Rᵀ + Uᵀ Q_b U = 0` (only the upper
//!    triangle of `Uᵀ Q_b U` is formed) by block back-substitution,
//!    column block by column block from the right and bottom to top within
//!    each, computing only the blocks on and above the diagonal (symmetry).
//!    Every solved block is eliminated from the remaining right-hand sides
//!    by column updates, O(n³) in total. Each block is a Sylvester system of
//!    size 1, 2 or 4, solved by Gaussian elimination with partial pivoting.
//! 5. `X = D U Y Uᵀ D`, of which only the upper triangle is computed and
//!    then mirrored (exactly symmetric).
//!
//! The stages are compiled three times, for the x86-64 baseline (SSE2),
//! with AVX2 and with AVX-512F, and the best version the CPU has is used
//! (detected once in [`LyapunovSolver::new`]). FMA is not used and no
//! reduction depends on the vector width, so all give bit-identical
//! results.
//!
//! No eigendecomposition is used at any point, so (near-)defective `A`
//! (critically damped modes) is handled without loss: the sign function is
//! defined and its Newton iteration converges for defective `A` too.
//!
//! Nothing here spawns threads, and [`LyapunovSolver::solve`] works entirely
//! in workspace allocated by [`LyapunovSolver::new`].

use faer::{Mat, MatMut, MatRef};

use super::sign_iteration::{self, SignWorkspace};
use super::Simd;

/// Which method [`LyapunovSolver::solve`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LyapunovMethod {
    /// The scaled Newton sign iteration where it certifies its own
    /// accuracy (well-conditioned, clearly stable `A`, small residual),
    /// Bartels–Stewart otherwise. See the module documentation.
    #[default]
    Auto,
    /// Always Bartels–Stewart on the real Schur form.
    BartelsStewart,
}

/// Which method produced the last solution of a [`LyapunovSolver`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LyapunovPath {
    /// The sign iteration's result was accepted.
    SignIteration,
    /// Bartels–Stewart (by choice, or because the sign iteration declined).
    BartelsStewart,
}

/// Relative stability margin used by [`LyapunovSolver::solve`].
///
/// `A` is accepted as Hurwitz iff every eigenvalue `λ` of its real Schur form
/// satisfies `Re λ < -STABILITY_TOLERANCE · ‖A_b‖_F`, where `A_b = D⁻¹ A D` is
/// the balanced matrix (a diagonal similarity, so it has the eigenvalues of
/// `A`, and `‖A_b‖_F` is normally much smaller than `‖A‖_F` for badly scaled
/// physical models). Marginally stable systems (eigenvalues on the imaginary
/// axis, computed only to `O(ε‖A_b‖)`) are therefore rejected with
/// [`LyapunovError::NotStable`].
pub const STABILITY_TOLERANCE: f64 = 1e-12;

/// Errors of the Lyapunov solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// Shapes of `A`, `Q`, `X` (or the solver dimension) do not agree.
    #[error("matrix dimensions do not agree: {0}")]
    Dimension(String),
    /// `A` has an eigenvalue with real part `>= -STABILITY_TOLERANCE·‖A_b‖_F`.
    #[error("system matrix is not Hurwitz (max real part of eigenvalues = {max_real_part:e})")]
    NotStable {
        /// Largest real part among the computed eigenvalues of `A`.
        max_real_part: f64,
    },
    /// `A` or `Q` contains a NaN or an infinity.
    #[error("non-finite entry in input")]
    NonFinite,
    /// The QR iteration did not converge within `30·max(10, n)` iterations.
    #[error("Schur decomposition failed to converge")]
    NoConvergence,
}

/// Reusable Lyapunov solver with all workspace preallocated for dimension `n`.
///
/// [`solve`](Self::solve) performs no heap allocation (except for the
/// message `String` of a [`LyapunovError::Dimension`] error).
#[derive(Clone)]
pub struct LyapunovSolver {
    n: usize,
    /// Balanced `A`, then its Hessenberg form (Householder vectors below the
    /// subdiagonal), then the Schur form `R` with everything below its
    /// quasi-triangular structure zeroed. Column-major, leading dimension n
    /// (as are all matrices below).
    h: Vec<f64>,
    /// Orthogonal Schur vectors `U` of the balanced matrix.
    u: Vec<f64>,
    /// `Uᵀ`.
    ut: Vec<f64>,
    /// `Q` as given, then the right-hand side / solution in the Schur basis.
    y: Vec<f64>,
    /// Product buffer.
    w: Vec<f64>,
    /// Householder scalars of the Hessenberg reduction.
    tau: Vec<f64>,
    /// Length-n work vector.
    wv: Vec<f64>,
    /// Balancing scale factors `D`.
    scale: Vec<f64>,
    /// Start index of every diagonal block of `R` (plus `n` as sentinel).
    blocks: Vec<usize>,
    /// Workspace of the sign-iteration fast path.
    sign: SignWorkspace,
    /// Method used by `solve`.
    method: LyapunovMethod,
    /// Path of the last successful solve.
    last_path: Option<LyapunovPath>,
    /// Instruction-set level (detected once in `new`): the same code is
    /// compiled for the baseline, AVX2 and AVX-512F. No FMA is enabled, and
    /// no reduction depends on the vector width, so all give bit-identical
    /// results.
    simd: Simd,
}

impl std::fmt::Debug for LyapunovSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LyapunovSolver")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

/// Stability verdict and scale information from the Schur step.
#[derive(Clone, Copy, Debug)]
struct SchurInfo {
    max_real_part: f64,
    norm_balanced: f64,
}

impl LyapunovSolver {
    /// Allocates a solver for `n × n` systems ([`LyapunovMethod::Auto`]).
    pub fn new(n: usize) -> Self {
        Self::with_method(n, LyapunovMethod::Auto)
    }

    /// Allocates a solver for `n × n` systems using `method`.
    pub fn with_method(n: usize, method: LyapunovMethod) -> Self {
        Self {
            n,
            h: vec![0.0; n * n],
            u: vec![0.0; n * n],
            ut: vec![0.0; n * n],
            y: vec![0.0; n * n],
            w: vec![0.0; n * n],
            tau: vec![0.0; n],
            wv: vec![0.0; n],
            scale: vec![1.0; n],
            blocks: Vec::with_capacity(n + 1),
            sign: SignWorkspace::new(n),
            method,
            last_path: None,
            simd: Simd::detect(),
        }
    }

    /// Dimension `n` the solver was built for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Which method produced the last successful solve (`None` before the
    /// first one, and for `n = 0`).
    pub fn last_path(&self) -> Option<LyapunovPath> {
        self.last_path
    }

    /// Solves `A X + X Aᵀ + Q = 0` into `x` (`n × n`).
    ///
    /// Only the symmetric part `(Q + Qᵀ)/2` of `Q` is used, and `x` is
    /// returned exactly symmetric.
    ///
    /// Checks, in this order: shapes ([`LyapunovError::Dimension`]),
    /// finiteness of `A` and `Q` ([`LyapunovError::NonFinite`]), convergence
    /// of the Schur step ([`LyapunovError::NoConvergence`]) and stability:
    /// every eigenvalue must satisfy
    /// `Re λ < -STABILITY_TOLERANCE · ‖A_b‖_F` (see [`STABILITY_TOLERANCE`]),
    /// otherwise [`LyapunovError::NotStable`]. On error `x` is left
    /// unchanged.
    pub fn solve(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        x: MatMut<'_, f64>,
    ) -> Result<(), LyapunovError> {
        let n = self.n;
        check_shape("A", a.nrows(), a.ncols(), n)?;
        check_shape("Q", q.nrows(), q.ncols(), n)?;
        check_shape("X", x.nrows(), x.ncols(), n)?;
        copy_in(n, &mut self.h, a);
        copy_in(n, &mut self.y, q);
        if !all_finite(&self.h) || !all_finite(&self.y) {
            return Err(LyapunovError::NonFinite);
        }
        if n == 0 {
            return Ok(());
        }
        self.solve_loaded(x)
    }

    /// The solve once `A` is in `self.h` and `Q` in `self.y` (both finite,
    /// `n >= 1`).
    fn solve_loaded(&mut self, x: MatMut<'_, f64>) -> Result<(), LyapunovError> {
        let n = self.n;
        let norm_balanced = balance_stage(self.simd, n, &mut self.h, &mut self.scale);
        if self.method == LyapunovMethod::Auto
            && sign_iteration::solve_balanced(
                self.simd,
                &mut self.sign,
                &self.h,
                &self.y,
                &self.scale,
                norm_balanced,
                &mut self.w,
            )
            .is_ok()
        {
            write_unbalanced(n, &self.w, &self.scale, x);
            self.last_path = Some(LyapunovPath::SignIteration);
            return Ok(());
        }
        let info = self.schur_balanced(norm_balanced)?;
        // Written so that a NaN abscissa is rejected too.
        let threshold = -STABILITY_TOLERANCE * info.norm_balanced;
        if info.max_real_part.partial_cmp(&threshold) != Some(std::cmp::Ordering::Less) {
            return Err(LyapunovError::NotStable {
                max_real_part: info.max_real_part,
            });
        }
        self.solve_from_schur(x);
        self.last_path = Some(LyapunovPath::BartelsStewart);
        Ok(())
    }

    /// Balances `a` and computes the real Schur form of the balanced matrix:
    /// `self.u`, `self.h` (= R) and the block partition `self.blocks`.
    /// `a` must be square of size `self.n >= 1` and finite.
    #[cfg(test)]
    fn schur(&mut self, a: MatRef<'_, f64>) -> Result<SchurInfo, LyapunovError> {
        copy_in(self.n, &mut self.h, a);
        self.schur_loaded()
    }

    /// [`Self::schur`] with `A` already copied into `self.h`.
    fn schur_loaded(&mut self) -> Result<SchurInfo, LyapunovError> {
        let norm_balanced = balance_stage(self.simd, self.n, &mut self.h, &mut self.scale);
        self.schur_balanced(norm_balanced)
    }

    /// [`Self::schur_loaded`] with `self.h` already balanced.
    fn schur_balanced(&mut self, norm_balanced: f64) -> Result<SchurInfo, LyapunovError> {
        let n = self.n;
        hessenberg_stage(
            self.simd,
            n,
            &mut self.h,
            &mut self.tau,
            &mut self.wv,
            &mut self.u,
        );
        francis_stage(self.simd, n, &mut self.h, &mut self.u)
            .map_err(|()| LyapunovError::NoConvergence)?;

        // Zero everything below the quasi-triangular structure.
        let mut finite = true;
        for (j, col) in self.h.chunks_exact_mut(n).enumerate() {
            let (top, below) = col.split_at_mut((j + 2).min(n));
            below.fill(0.0);
            finite &= all_finite(top);
        }
        if !finite {
            return Err(LyapunovError::NoConvergence);
        }

        // Block partition and eigenvalue real parts.
        self.blocks.clear();
        let h = &self.h;
        let r = |row: usize, col: usize| h[row + n * col];
        let mut max_real_part = f64::NEG_INFINITY;
        let mut i = 0;
        while i < n {
            self.blocks.push(i);
            if i + 1 < n && r(i + 1, i) != 0.0 {
                if i + 2 < n && r(i + 2, i + 1) != 0.0 {
                    return Err(LyapunovError::NoConvergence);
                }
                let (p, b, c, d) = (r(i, i), r(i, i + 1), r(i + 1, i), r(i + 1, i + 1));
                let mean = 0.5 * (p + d);
                let half_diff = 0.5 * (p - d);
                let disc = half_diff * half_diff + b * c;
                let re = if disc >= 0.0 {
                    mean + disc.sqrt()
                } else {
                    mean
                };
                max_real_part = max_real_part.max(re);
                i += 2;
            } else {
                max_real_part = max_real_part.max(r(i, i));
                i += 1;
            }
        }
        self.blocks.push(n);
        Ok(SchurInfo {
            max_real_part,
            norm_balanced,
        })
    }

    /// Steps 4–5 of the method, given a successful [`Self::schur_loaded`]
    /// and `Q` in `self.y`.
    fn solve_from_schur(&mut self, x: MatMut<'_, f64>) {
        transform_solve_stage(
            self.simd,
            self.n,
            &self.h,
            &self.u,
            &self.scale,
            &self.blocks,
            &mut self.ut,
            &mut self.y,
            &mut self.w,
            x,
        );
    }
}

multiversioned! {
    /// Balancing; returns `‖A_b‖_F`.
    fn balance_stage(n: usize, h: &mut [f64], scale: &mut [f64]) -> f64 {
        balance(n, h, scale);
        norm2(h)
    }
}

multiversioned! {
    /// Hessenberg reduction and its orthogonal factor (into `u`).
    fn hessenberg_stage(n: usize, h: &mut [f64], tau: &mut [f64], wv: &mut [f64], u: &mut [f64]) {
        hessenberg(n, h, tau, wv);
        form_hessenberg_q(n, h, tau, u);
    }
}

multiversioned! {
    /// [`francis_qr`].
    fn francis_stage(n: usize, h: &mut [f64], u: &mut [f64]) -> Result<(), ()> {
        francis_qr::<AVX2>(n, h, u)
    }
}

multiversioned! {
    /// Steps 4–5: `Y` from `R Y + Y Rᵀ + Uᵀ Q_b U = 0`, `X = D U Y Uᵀ D`.
    /// `y` holds `Q` on entry.
    fn transform_solve_stage(
        n: usize,
        r: &[f64],
        u: &[f64],
        scale: &[f64],
        blocks: &[usize],
        ut: &mut [f64],
        y: &mut [f64],
        w: &mut [f64],
        x: MatMut<'_, f64>,
    ) {
        transform_solve(n, r, u, scale, blocks, ut, y, w, x)
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn transform_solve(
    n: usize,
    r: &[f64],
    u: &[f64],
    scale: &[f64],
    blocks: &[usize],
    ut: &mut [f64],
    y: &mut [f64],
    w: &mut [f64],
    x: MatMut<'_, f64>,
) {
    balanced_rhs(n, n, y, scale, w);
    transpose(n, ut, u);
    // w = Uᵀ (Q_b U), upper triangle and first subdiagonal only (what the
    // back substitution reads).
    mul_nn(n, y, w, u, None);
    mul_nn(n, w, ut, y, Some(2));
    // Solve R Y + Y Rᵀ = -w, into w (full, symmetric).
    back_substitute(n, r, w, blocks);
    // X_b = (U Y) Uᵀ, upper triangle only.
    mul_nn(n, y, u, w, None);
    mul_nn(n, w, y, ut, Some(1));
    write_unbalanced(n, w, scale, x);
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
fn write_unbalanced(n: usize, w: &[f64], scale: &[f64], mut x: MatMut<'_, f64>) {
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

/// Solves `R Y + Y Rᵀ + C = 0` for the symmetric `Y`, where `R` (`r`,
/// column-major) is upper quasi-triangular with diagonal blocks starting at
/// `blocks` (plus `n` as sentinel) and `C` is symmetric, given in `y` by
/// its upper triangle and first subdiagonal. Overwrites `y` with `Y`
/// (full, symmetric).
///
/// Column blocks `L` are solved from the right. With
/// `F_kL = −C_kL − Σ_{j>l} (R_kj Y_jL + Y_kj R_Ljᵀ)` for all `k ≤ l` (two
/// column updates per `j`, every `Y_·j` being known and stored above the
/// diagonal), the blocks of column `L` are then found bottom to top from
/// `R_kk Y_kL + Y_kL R_llᵀ = F_kL − Σ_{k<j≤l} R_kj Y_jL`, each solved block
/// being eliminated from the right-hand sides above it by one column
/// update. `F` overwrites `C` in place and `Y` overwrites `F`; O(n³) in
/// total.
#[inline(always)]
fn back_substitute(n: usize, r: &[f64], y: &mut [f64], blocks: &[usize]) {
    let rr = |row: usize, column: usize| r[row + n * column];
    for lb in (0..blocks.len() - 1).rev() {
        let (l0, l1) = (blocks[lb], blocks[lb + 1]);
        let q = l1 - l0;
        {
            let (known, later) = y.split_at_mut(n * l1);
            for c in l0..l1 {
                let f = &mut known[n * c..n * c + l1];
                for v in f.iter_mut() {
                    *v = -*v;
                }
                for (j, (yj, rj)) in later
                    .chunks_exact(n)
                    .zip(r[n * l1..].chunks_exact(n))
                    .enumerate()
                {
                    let rcj = rj[c];
                    let ycj = yj[c];
                    let _ = j;
                    for ((fi, &yij), &rij) in f.iter_mut().zip(&yj[..l1]).zip(&rj[..l1]) {
                        *fi -= rcj * yij + ycj * rij;
                    }
                }
            }
        }
        for kb in (0..=lb).rev() {
            let (k0, k1) = (blocks[kb], blocks[kb + 1]);
            let p = k1 - k0;
            let mut f = [0.0f64; 4];
            for cc in 0..q {
                for ii in 0..p {
                    f[ii + p * cc] = y[k0 + ii + n * (l0 + cc)];
                }
            }
            if p == 1 && q == 1 {
                let mut d = rr(k0, k0) + rr(l0, l0);
                if d == 0.0 {
                    d = f64::MIN_POSITIVE;
                }
                f[0] /= d;
            } else if p == 2 && q == 2 {
                let mut m = [[0.0f64; 4]; 4];
                kron_sum(
                    &mut m,
                    |i, i2| rr(k0 + i, k0 + i2),
                    |c, c2| rr(l0 + c, l0 + c2),
                );
                solve_small(&mut m, &mut f);
                if kb == lb {
                    // Symmetric diagonal block.
                    let off = 0.5 * (f[1] + f[2]);
                    f[1] = off;
                    f[2] = off;
                }
            } else {
                // (I_q ⊗ R_kk + R_ll ⊗ I_p) with p·q = 2.
                let mut m = [[0.0f64; 2]; 2];
                let mut g = [f[0], f[1]];
                if p == 2 {
                    let d = rr(l0, l0);
                    m = [
                        [rr(k0, k0) + d, rr(k0, k0 + 1)],
                        [rr(k0 + 1, k0), rr(k0 + 1, k0 + 1) + d],
                    ];
                } else {
                    let d = rr(k0, k0);
                    m[0] = [rr(l0, l0) + d, rr(l0, l0 + 1)];
                    m[1] = [rr(l0 + 1, l0), rr(l0 + 1, l0 + 1) + d];
                }
                solve_small(&mut m, &mut g);
                f[0] = g[0];
                f[1] = g[1];
            }
            for cc in 0..q {
                let col = &mut y[n * (l0 + cc)..n * (l0 + cc + 1)];
                for ii in 0..p {
                    let z = f[ii + p * cc];
                    col[k0 + ii] = z;
                    // F[0..k0, c] −= R[0..k0, i] z
                    axpy(&mut col[..k0], -z, &r[n * (k0 + ii)..n * (k0 + ii) + k0]);
                }
            }
        }
    }
    // Mirror the upper triangle.
    for j in 0..n {
        for i in 0..j {
            y[j + n * i] = y[i + n * j];
        }
    }
}

/// `m[i + p c][i2 + p c2] = δ_{c c2} a(i, i2) + δ_{i i2} b(c, c2)` for
/// `p = q = 2` (the Kronecker sum `I ⊗ A + B ⊗ I`).
#[inline(always)]
fn kron_sum(
    m: &mut [[f64; 4]; 4],
    a: impl Fn(usize, usize) -> f64,
    b: impl Fn(usize, usize) -> f64,
) {
    for c in 0..2 {
        for i in 0..2 {
            for c2 in 0..2 {
                for i2 in 0..2 {
                    let mut v = 0.0;
                    if c == c2 {
                        v += a(i, i2);
                    }
                    if i == i2 {
                        v += b(c, c2);
                    }
                    m[i + 2 * c][i2 + 2 * c2] = v;
                }
            }
        }
    }
}

fn check_shape(name: &str, rows: usize, cols: usize, n: usize) -> Result<(), LyapunovError> {
    if rows != n || cols != n {
        return Err(LyapunovError::Dimension(format!(
            "{name} is {rows}x{cols}, expected {n}x{n}"
        )));
    }
    Ok(())
}

/// Copies `a` (`n × n`) into the column-major `dst`.
#[inline]
fn copy_in(n: usize, dst: &mut [f64], a: MatRef<'_, f64>) {
    if n == 0 {
        return;
    }
    for (j, d) in dst.chunks_exact_mut(n).enumerate() {
        match a.col(j).try_as_col_major() {
            Some(col) => d.copy_from_slice(col.as_slice()),
            None => {
                for (i, v) in d.iter_mut().enumerate() {
                    *v = a[(i, j)];
                }
            }
        }
    }
}

#[inline(always)]
fn all_finite(x: &[f64]) -> bool {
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
fn scaled_norm(it: impl Iterator<Item = f64>) -> f64 {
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

fn frobenius(m: MatRef<'_, f64>) -> f64 {
    scaled_norm((0..m.ncols()).flat_map(move |j| (0..m.nrows()).map(move |i| m[(i, j)])))
}

/// 2-norm of a slice: plain sum of squares when that is safe, scaled
/// otherwise.
fn norm2(x: &[f64]) -> f64 {
    let ssq: f64 = x.iter().map(|v| v * v).sum();
    if ssq.is_finite() && ssq > 1e-280 {
        ssq.sqrt()
    } else {
        scaled_norm(x.iter().copied())
    }
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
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
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `out = aᵀ` (`n × n`, column-major).
#[inline(always)]
fn transpose(n: usize, out: &mut [f64], a: &[f64]) {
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
fn mul_nn(n: usize, out: &mut [f64], a: &[f64], b: &[f64], upper: Option<usize>) {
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
fn mul_vec(n: usize, o: &mut [f64], a: &[f64], x: &[f64]) {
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
fn mul_col_chunks<const R: usize>(n: usize, rows: usize, o: &mut [f64], a: &[f64], bj: &[f64]) {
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

/// Solves the `D × D` (`D ≤ 4`) system `m z = b` in place (`b` becomes
/// `z`) by Gaussian elimination with partial pivoting. Tiny pivots are
/// replaced by `ε·max|m|` (as in LAPACK `dlasy2`), so the result is always
/// finite.
#[inline(always)]
fn solve_small<const D: usize>(m: &mut [[f64; D]; D], b: &mut [f64; D]) {
    let mut mmax = 0.0f64;
    for row in m.iter() {
        for v in row.iter() {
            mmax = mmax.max(v.abs());
        }
    }
    let smin = (f64::EPSILON * mmax).max(f64::MIN_POSITIVE);
    for k in 0..D {
        let mut piv = k;
        for i in k + 1..D {
            if m[i][k].abs() > m[piv][k].abs() {
                piv = i;
            }
        }
        if piv != k {
            m.swap(k, piv);
            b.swap(k, piv);
        }
        if m[k][k].abs() < smin {
            m[k][k] = smin;
        }
        let inv = 1.0 / m[k][k];
        for i in k + 1..D {
            let factor = m[i][k] * inv;
            if factor != 0.0 {
                let row_k = m[k];
                for (mij, mkj) in m[i][k + 1..].iter_mut().zip(&row_k[k + 1..]) {
                    *mij -= factor * mkj;
                }
                b[i] -= factor * b[k];
            }
        }
    }
    for k in (0..D).rev() {
        let mut acc = b[k];
        for j in k + 1..D {
            acc -= m[k][j] * b[j];
        }
        b[k] = acc / m[k][k];
    }
}

/// Diagonal balancing `A ← D⁻¹ A D` with `D = diag(scale)` made of powers of
/// two (LAPACK `dgebal` with `JOB = 'S'`, current 2-norm variant). `a` is
/// `n × n` column-major.
#[inline(always)]
fn balance(n: usize, a: &mut [f64], scale: &mut [f64]) {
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

fn scaled_row_norm(n: usize, a: &[f64], i: usize) -> f64 {
    let ssq: f64 = (0..n).map(|k| a[i + n * k] * a[i + n * k]).sum();
    if ssq.is_finite() && ssq > 1e-280 {
        ssq.sqrt()
    } else {
        scaled_norm((0..n).map(|k| a[i + n * k]))
    }
}

/// Fortran `SIGN(x, y)`: `|x|` with the sign of `y` (`+` for `y = ±0`).
#[inline]
fn sign(x: f64, y: f64) -> f64 {
    if y >= 0.0 || y.is_nan() {
        x.abs()
    } else {
        -x.abs()
    }
}

/// [`householder`] for a vector of fixed small length, with the normal case
/// inlined.
#[inline(always)]
fn householder_small<const M: usize>(alpha: &mut f64, x: &mut [f64; M]) -> f64 {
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
fn householder(alpha: &mut f64, x: &mut [f64]) -> f64 {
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
fn hessenberg(n: usize, h: &mut [f64], tau: &mut [f64], w: &mut [f64]) {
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
fn form_hessenberg_q(n: usize, h: &mut [f64], tau: &[f64], u: &mut [f64]) {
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
fn standardize_2x2(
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
fn rotate(m: &mut [f64], xi: usize, yi: usize, inc: usize, count: usize, c: f64, s: f64) {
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
fn francis_qr<const AVX2: bool>(n: usize, h: &mut [f64], z: &mut [f64]) -> Result<(), ()> {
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
fn left_reflect3(m: &mut [f64], n: usize, v2: f64, v3: f64, t1: f64, t2: f64, t3: f64) {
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
fn right_reflect3<const AVX2: bool>(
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
fn reflect3<const AVX2: bool>(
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
fn right_reflect2(m: &mut [f64], n: usize, k: usize, rows: usize, v2: f64, t1: f64, t2: f64) {
    let (c0, c1) = m[n * k..].split_at_mut(n);
    for (x, y) in c0[..rows].iter_mut().zip(&mut c1[..rows]) {
        let sum = *x + v2 * *y;
        *x -= sum * t1;
        *y -= sum * t2;
    }
}

/// Solves `A X + X Aᵀ + Q = 0` (convenience wrapper; allocates a
/// [`LyapunovSolver`] and the result).
pub fn solve_lyapunov(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, LyapunovError> {
    let n = a.nrows();
    let mut solver = LyapunovSolver::new(n);
    let mut x = Mat::zeros(n, n);
    solver.solve(a, q, x.as_mut())?;
    Ok(x)
}

/// Spectral abscissa `max Re λ(A)`, computed from the real Schur form of the
/// balanced matrix (the same route as [`LyapunovSolver::solve`]).
/// Returns `-∞` for a `0 × 0` matrix.
pub fn spectral_abscissa(a: MatRef<'_, f64>) -> Result<f64, LyapunovError> {
    let n = a.nrows();
    check_shape("A", a.nrows(), a.ncols(), n)?;
    let mut solver = LyapunovSolver::new(n);
    copy_in(n, &mut solver.h, a);
    if !all_finite(&solver.h) {
        return Err(LyapunovError::NonFinite);
    }
    if n == 0 {
        return Ok(f64::NEG_INFINITY);
    }
    Ok(solver.schur_loaded()?.max_real_part)
}

/// Relative residual `‖A X + X Aᵀ + Q‖_F / (2 ‖A‖_F ‖X‖_F + ‖Q‖_F)`
/// (0 when the denominator vanishes). Returns NaN on mismatched shapes.
pub fn relative_residual(a: MatRef<'_, f64>, x: MatRef<'_, f64>, q: MatRef<'_, f64>) -> f64 {
    let n = a.nrows();
    let square = |m: MatRef<'_, f64>| m.nrows() == n && m.ncols() == n;
    if !(square(a) && square(x) && square(q)) {
        return f64::NAN;
    }
    let mut res = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            let mut s = q[(i, j)];
            for k in 0..n {
                s += a[(i, k)] * x[(k, j)] + x[(i, k)] * a[(j, k)];
            }
            res[(i, j)] = s;
        }
    }
    let denom = 2.0 * frobenius(a) * frobenius(x) + frobenius(q);
    let num = frobenius(res.as_ref());
    if denom == 0.0 {
        if num == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        num / denom
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::complex::Complex;

    /// Deterministic pseudo-random numbers in [-1, 1) (no dev-dependency
    /// needed inside the library).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn random(n: usize, rng: &mut Lcg) -> Mat<f64> {
        Mat::from_fn(n, n, |_, _| rng.next())
    }

    fn to_mat(n: usize, v: &[f64]) -> Mat<f64> {
        Mat::from_fn(n, n, |i, j| v[i + n * j])
    }

    /// Eigenvalues read off the computed Schur form.
    fn schur_eigenvalues(solver: &LyapunovSolver) -> Vec<Complex<f64>> {
        let n = solver.n;
        let r = |i: usize, j: usize| solver.h[i + n * j];
        let mut out = Vec::new();
        for w in solver.blocks.windows(2) {
            let k = w[0];
            if w[1] - k == 1 {
                out.push(Complex::new(r(k, k), 0.0));
            } else {
                let im = (r(k, k + 1) * r(k + 1, k)).abs().sqrt();
                out.push(Complex::new(r(k, k), im));
                out.push(Complex::new(r(k, k), -im));
            }
        }
        out
    }

    /// Checks `Uᵀ A_b U = R` (R quasi-triangular with standardised 2×2
    /// blocks), `UᵀU = I`, and that `A_b = D⁻¹ A D`; returns the solver.
    fn check_schur(a: &Mat<f64>) -> LyapunovSolver {
        let n = a.nrows();
        let mut solver = LyapunovSolver::new(n);
        solver.schur(a.as_ref()).unwrap();
        let d = &solver.scale;
        for &s in d {
            assert_eq!(s.log2().fract(), 0.0, "scale factors are powers of two");
        }
        let ab = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
        let u = to_mat(n, &solver.u);
        let r = Mat::from_fn(n, n, |i, j| solver.h[i + n * j]);
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(r[(i, j)], 0.0);
            }
        }
        for w in solver.blocks.windows(2) {
            let k = w[0];
            if w[1] - k == 2 {
                assert_eq!(r[(k, k)], r[(k + 1, k + 1)], "2×2 block not standardised");
                assert!(
                    r[(k, k + 1)] * r[(k + 1, k)] < 0.0,
                    "2×2 block with real eigenvalues"
                );
            } else if k + 1 < n {
                assert_eq!(r[(k + 1, k)], 0.0);
            }
        }
        let utu = u.transpose() * &u;
        let eye = Mat::<f64>::identity(n, n);
        let orth = frobenius((&utu - &eye).as_ref());
        assert!(
            orth < 1e-14 * (n as f64).max(1.0),
            "n = {n}: ‖UᵀU − I‖ = {orth:e}"
        );
        let diff = u.transpose() * &ab * &u - &r;
        let nab = frobenius(ab.as_ref()).max(f64::MIN_POSITIVE);
        assert!(
            frobenius(diff.as_ref()) <= 1e-14 * (n as f64) * nab,
            "n = {n}: ‖UᵀAU − R‖/‖A‖ = {:e}",
            frobenius(diff.as_ref()) / nab
        );
        solver
    }

    #[test]
    fn schur_form_of_random_badly_scaled_matrices() {
        let mut rng = Lcg(7);
        for &n in &[1usize, 2, 3, 4, 5, 8, 13, 14, 30, 60, 100] {
            for _ in 0..3 {
                let mut a = random(n, &mut rng);
                // Badly scaled rows/columns to exercise the balancing.
                for i in 0..n {
                    let s = 2f64.powi((i as i32 % 5) * 4 - 8);
                    for k in 0..n {
                        a[(i, k)] *= s;
                        a[(k, i)] /= s;
                    }
                }
                check_schur(&a);
            }
        }
    }

    #[test]
    fn schur_form_of_structured_matrices() {
        let mut cases: Vec<Mat<f64>> = vec![
            Mat::zeros(4, 4),
            Mat::identity(5, 5),
            Mat::from_fn(6, 6, |i, j| if j == i + 1 { 1.0 } else { 0.0 }), // nilpotent
            Mat::from_fn(6, 6, |i, j| if j >= i { 1.0 + (i + j) as f64 } else { 0.0 }),
            Mat::from_fn(5, 5, |i, j| if i == j { -1.0 } else { 1e-300 }),
            Mat::from_fn(4, 4, |i, j| {
                [
                    [0., 1., 0., 0.],
                    [-1., 0., 0., 0.],
                    [0., 0., 0., 2.],
                    [0., 0., -2., 0.],
                ][i][j]
            }),
        ];
        // Cyclic permutations: all eigenvalues on the unit circle; standard
        // shifts stall and the exceptional shifts are needed.
        for n in 2..=9 {
            cases.push(Mat::from_fn(
                n,
                n,
                |i, j| if i == (j + 1) % n { 1.0 } else { 0.0 },
            ));
        }
        // Symmetric tridiagonal (real spectrum, many 2×2 splits).
        cases.push(Mat::from_fn(12, 12, |i, j| {
            if i == j {
                2.0
            } else if i.abs_diff(j) == 1 {
                -1.0
            } else {
                0.0
            }
        }));
        for a in &cases {
            let solver = check_schur(a);
            // Defective eigenvalues are only determined to ~ε^(1/m).
            compare_with_faer_eigenvalues(a, &solver, 1e-6 * frobenius(a.as_ref()).max(1.0));
        }
    }

    /// Matches the Schur form's eigenvalues one to one with faer's
    /// `eigenvalues()`, each within `tol`; returns faer's.
    fn compare_with_faer_eigenvalues(
        a: &Mat<f64>,
        solver: &LyapunovSolver,
        tol: f64,
    ) -> Vec<faer::c64> {
        let mine = schur_eigenvalues(solver);
        let reference = a.eigenvalues().unwrap();
        assert_eq!(mine.len(), reference.len());
        let mut used = vec![false; reference.len()];
        for z in &mine {
            let (best, dist) = reference
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, w)| (k, (z - w).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            used[best] = true;
            assert!(
                dist <= tol,
                "eigenvalue {z} vs {} (tolerance {tol:e})",
                reference[best]
            );
        }
        reference
    }

    #[test]
    fn eigenvalues_agree_with_faer() {
        let mut rng = Lcg(11);
        for &n in &[2usize, 3, 5, 8, 14, 30, 60] {
            let a = random(n, &mut rng);
            let mut solver = LyapunovSolver::new(n);
            solver.schur(a.as_ref()).unwrap();
            let reference = compare_with_faer_eigenvalues(&a, &solver, 1e-10 * n as f64);
            let abscissa = spectral_abscissa(a.as_ref()).unwrap();
            let expected = reference
                .iter()
                .map(|z| z.re)
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((abscissa - expected).abs() <= 1e-10 * (n as f64));
        }
    }

    #[test]
    fn standardize_2x2_cases() {
        let cases = [
            (1.0, 2.0, 0.0, 3.0),
            (1.0, 0.0, 2.0, 3.0),
            (1.0, 2.0, -3.0, 1.0),
            (1.0, 2.0, 3.0, 4.0),
            (-1.0, 5.0, -0.1, 2.0),
            (0.0, 1.0, -1.0, 0.0),
            (2.0, 1e-20, 1e-20, 2.0),
            (1.0, 1.0, -1e-17, 1.0),
            (3.0, -4.0, 1e-12, -2.0),
        ];
        for &(a, b, c, d) in &cases {
            let (aa, bb, cc, dd, cs, sn) = standardize_2x2(a, b, c, d);
            assert!((cs * cs + sn * sn - 1.0).abs() < 1e-15);
            // [a b; c d] = [cs −sn; sn cs] [aa bb; cc dd] [cs sn; −sn cs]
            let g = [[cs, -sn], [sn, cs]];
            let t = [[aa, bb], [cc, dd]];
            let mut rec = [[0.0; 2]; 2];
            for (i, row) in rec.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    for k in 0..2 {
                        for l in 0..2 {
                            *v += g[i][k] * t[k][l] * g[j][l];
                        }
                    }
                }
            }
            let orig = [[a, b], [c, d]];
            let scale = a.abs() + b.abs() + c.abs() + d.abs();
            for i in 0..2 {
                for j in 0..2 {
                    assert!(
                        (rec[i][j] - orig[i][j]).abs() <= 4e-16 * scale,
                        "{orig:?} → {t:?}"
                    );
                }
            }
            assert!(cc == 0.0 || (aa == dd && bb * cc < 0.0), "{orig:?} → {t:?}");
        }
    }

    #[test]
    fn balancing_reduces_badly_scaled_norm() {
        let n = 3;
        let mut a = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.5 });
        a[(0, 1)] = 1e6;
        a[(1, 0)] = 1e-6;
        let mut v: Vec<f64> = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
        let before = norm2(&v);
        let mut scale = vec![0.0; n];
        balance(n, &mut v, &mut scale);
        assert!(norm2(&v) < 1e-2 * before);
        for (k, &x) in v.iter().enumerate() {
            let (i, j) = (k % n, k / n);
            assert_eq!(
                x,
                a[(i, j)] * scale[j] / scale[i],
                "exact power-of-two scaling"
            );
        }
    }

    #[test]
    fn norms_and_reflectors_at_extreme_scales() {
        for &s in &[1e-300, 1e-200, 1e-160, 1.0, 1e150, 1e300] {
            let x = [3.0 * s, 4.0 * s];
            assert!((norm2(&x) / (5.0 * s) - 1.0).abs() < 1e-15, "scale {s}");
            for &alpha0 in &[2.0 * s, -2.0 * s, 0.0] {
                let orig = [alpha0, 3.0 * s, -4.0 * s];
                let mut alpha = alpha0;
                let mut tail = [orig[1], orig[2]];
                let tau = householder(&mut alpha, &mut tail);
                // Apply H = I − τ v vᵀ, v = [1, tail], to the original vector.
                let v = [1.0, tail[0], tail[1]];
                let vx: f64 = v.iter().zip(&orig).map(|(a, b)| a * b).sum();
                let hx: Vec<f64> = (0..3).map(|k| orig[k] - tau * v[k] * vx).collect();
                let norm = scaled_norm(orig.iter().copied());
                assert!((hx[0] - alpha).abs() <= 1e-15 * norm, "scale {s}");
                assert!(hx[1].abs() <= 1e-15 * norm && hx[2].abs() <= 1e-15 * norm);
                assert!((alpha.abs() / norm - 1.0).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn all_instruction_set_levels_agree_bitwise() {
        let mut rng = Lcg(5);
        for &n in &[1usize, 2, 3, 4, 5, 7, 8, 13, 14, 30] {
            let mut a = random(n, &mut rng);
            for i in 0..n {
                a[(i, i)] -= n as f64;
            }
            let b = random(n, &mut rng);
            let q = &b * b.transpose();
            for method in [LyapunovMethod::Auto, LyapunovMethod::BartelsStewart] {
                let solve_at = |simd: Simd| {
                    let mut solver = LyapunovSolver::with_method(n, method);
                    solver.simd = simd;
                    let mut x = Mat::zeros(n, n);
                    solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
                    x
                };
                let x0 = solve_at(Simd::Baseline);
                let levels: &[Simd] = match Simd::detect() {
                    Simd::Avx512 => &[Simd::Avx2, Simd::Avx512],
                    Simd::Avx2 => &[Simd::Avx2],
                    Simd::Baseline => &[],
                };
                for &level in levels {
                    let x1 = solve_at(level);
                    for j in 0..n {
                        for i in 0..n {
                            assert_eq!(
                                x0[(i, j)].to_bits(),
                                x1[(i, j)].to_bits(),
                                "n = {n}, {method:?}, {level:?}"
                            );
                        }
                    }
                }
                assert!(relative_residual(a.as_ref(), x0.as_ref(), q.as_ref()) < 1e-14);
            }
        }
    }

    #[test]
    fn small_solver_pivots() {
        let mut m = [[0.0; 4]; 4];
        m[0] = [0.0, 1.0, 0.0, 0.0];
        m[1] = [1.0, 0.0, 0.0, 0.0];
        m[2] = [0.0, 0.0, 0.0, 2.0];
        m[3] = [0.0, 0.0, 3.0, 0.0];
        let mut b = [1.0, 2.0, 4.0, 6.0];
        solve_small(&mut m, &mut b);
        assert_eq!(b, [2.0, 1.0, 2.0, 2.0]);
    }
}
