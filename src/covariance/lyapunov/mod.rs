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

mod balance;
mod bartels_stewart;
mod kernels;
mod schur;
mod sign_iteration;

use self::balance::{balance_stage, write_unbalanced};
use self::bartels_stewart::transform_solve_stage;
use self::kernels::{all_finite, frobenius};
use self::schur::{francis_stage, hessenberg_stage};
use self::sign_iteration::SignWorkspace;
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
mod tests;
