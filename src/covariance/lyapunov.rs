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
//! Bartels–Stewart on a real Schur form, entirely in real arithmetic:
//!
//! 1. **Balancing.** `A_b = D⁻¹ A D` with `D` a diagonal of powers of two
//!    (LAPACK `dgebal`, scaling only, no permutations), so the scaling itself
//!    is exact. The equation becomes `A_b X_b + X_b A_bᵀ + Q_b = 0` with
//!    `Q_b = D⁻¹ Q D⁻¹` and `X = D X_b D`. This matters for physical units
//!    (stiffnesses ~1e5 next to unit kinematic entries).
//! 2. **Real Schur form** `A_b = U R Uᵀ` (`U` orthogonal, `R` upper
//!    quasi-triangular with 1×1 and 2×2 diagonal blocks). faer 0.24 keeps its
//!    real Schur routine crate-private, so the public route is used:
//!    Householder reduction to Hessenberg form `A_b = Q_h H Q_hᵀ`
//!    ([`hessenberg_in_place`]), then the real QZ iteration
//!    ([`hessenberg_to_qz`]) on the pencil `(H, I)`. QZ returns
//!    `S = Z₁ᵀ H Z₂` quasi-triangular and `T = Z₁ᵀ I Z₂` upper triangular;
//!    `T` is then orthogonal *and* triangular, i.e. `T = Σ = diag(±1)`, hence
//!    `Z₁ = Z₂ Σ` and `Z₂ᵀ H Z₂ = Σ S`. So `R = Σ S` (row sign flips, which
//!    preserve the quasi-triangular structure) and `U = Q_h Z₂`.
//! 3. **Stability check** from the diagonal blocks of `R` (see
//!    [`STABILITY_TOLERANCE`]).
//! 4. **Triangular solve** of `R Y + Y Rᵀ + Uᵀ Q_b U = 0` by block
//!    back-substitution from the bottom-right corner, computing only the
//!    blocks on and above the diagonal (symmetry). Each block is a Sylvester
//!    system of size 1, 2 or 4, solved by Gaussian elimination with partial
//!    pivoting.
//! 5. `X = D U Y Uᵀ D`, symmetrised exactly.
//!
//! No eigendecomposition is used at any point, so (near-)defective `A`
//! (critically damped modes) is handled with full backward stability.
//!
//! Everything runs sequentially (`Par::Seq`); [`LyapunovSolver::solve`] works
//! entirely in workspace allocated by [`LyapunovSolver::new`].

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::evd::ComputeEigenvectors;
use faer::linalg::gevd::qz_real::{hessenberg_to_qz, hessenberg_to_qz_scratch};
use faer::linalg::gevd::GeneralizedSchurParams;
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::{Col, Conj, Mat, MatMut, MatRef, Par};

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
    /// The QZ iteration did not reduce the Hessenberg matrix to
    /// quasi-triangular form.
    #[error("Schur decomposition failed to converge")]
    NoConvergence,
}

/// Reusable Lyapunov solver with all workspace preallocated for dimension `n`.
///
/// [`solve`](Self::solve) performs no heap allocation on success (error
/// values carrying a message do allocate their `String`).
pub struct LyapunovSolver {
    n: usize,
    /// Balanced `A`, then its Hessenberg form, then the QZ factor `S`;
    /// finally reused as a product buffer.
    h: Mat<f64>,
    /// `I`, then the QZ factor `T = diag(±1)`.
    t: Mat<f64>,
    /// Orthogonal Schur vectors `U` of the balanced matrix.
    u: Mat<f64>,
    /// Transposed Schur form: `rt[(j, i)] = R[i][j]`, so row `i` of `R` is a
    /// contiguous column.
    rt: Mat<f64>,
    /// Right-hand side / solution in the Schur basis.
    y: Mat<f64>,
    /// Product buffer.
    w: Mat<f64>,
    /// Householder factor of the Hessenberg reduction.
    householder: Mat<f64>,
    /// Balancing scale factors `D`.
    scale: Vec<f64>,
    /// Start index of every diagonal block of `R` (plus `n` as sentinel).
    blocks: Vec<usize>,
    alphar: Col<f64>,
    alphai: Col<f64>,
    beta: Col<f64>,
    mem: MemBuffer,
}

impl Clone for LyapunovSolver {
    fn clone(&self) -> Self {
        Self::new(self.n)
    }
}

impl std::fmt::Debug for LyapunovSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LyapunovSolver")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

fn qz_params() -> GeneralizedSchurParams {
    faer::auto!(f64)
}

/// Block size used for the Householder factor of the Hessenberg reduction
/// (same choice as faer's own `evd`).
fn householder_block_size(n: usize) -> usize {
    if n <= 1 {
        1
    } else {
        faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1)
    }
}

/// Stability verdict and scale information from the Schur step.
#[derive(Clone, Copy, Debug)]
struct SchurInfo {
    max_real_part: f64,
    norm_balanced: f64,
}

impl LyapunovSolver {
    /// Allocates a solver for `n × n` systems.
    pub fn new(n: usize) -> Self {
        let bs = householder_block_size(n);
        let par = Par::Seq;
        let req = if n <= 1 {
            StackReq::EMPTY
        } else {
            StackReq::any_of(&[
                hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default()),
                apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(
                    n - 1,
                    bs,
                    n - 1,
                ),
                hessenberg_to_qz_scratch::<f64>(n, par, qz_params()),
            ])
        };
        Self {
            n,
            h: Mat::zeros(n, n),
            t: Mat::zeros(n, n),
            u: Mat::zeros(n, n),
            rt: Mat::zeros(n, n),
            y: Mat::zeros(n, n),
            w: Mat::zeros(n, n),
            householder: Mat::zeros(bs, n.saturating_sub(1)),
            scale: vec![1.0; n],
            blocks: Vec::with_capacity(n + 1),
            alphar: Col::zeros(n),
            alphai: Col::zeros(n),
            beta: Col::zeros(n),
            mem: MemBuffer::new(req),
        }
    }

    /// Dimension `n` the solver was built for.
    pub fn dim(&self) -> usize {
        self.n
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
        if !all_finite(a) || !all_finite(q) {
            return Err(LyapunovError::NonFinite);
        }
        if n == 0 {
            return Ok(());
        }
        let info = self.schur(a)?;
        if !(info.max_real_part < -STABILITY_TOLERANCE * info.norm_balanced) {
            return Err(LyapunovError::NotStable {
                max_real_part: info.max_real_part,
            });
        }
        self.solve_from_schur(q, x);
        Ok(())
    }

    /// Balances `a` and computes the real Schur form of the balanced matrix
    /// into `self.u` / `self.rt`, the block partition into `self.blocks`.
    /// `a` must be square of size `self.n >= 1` and finite.
    fn schur(&mut self, a: MatRef<'_, f64>) -> Result<SchurInfo, LyapunovError> {
        let n = self.n;
        let par = Par::Seq;

        // 1. Balance: h = D⁻¹ A D.
        self.h.copy_from(a);
        balance(self.h.as_mut(), &mut self.scale);
        let norm_balanced = frobenius(self.h.as_ref());

        // 2. Hessenberg form and QZ on (H, I).
        if n == 1 {
            self.u[(0, 0)] = 1.0;
            self.t[(0, 0)] = 1.0;
        } else {
            let stack = MemStack::new(&mut self.mem);
            hessenberg_in_place(
                self.h.as_mut(),
                self.householder.as_mut(),
                par,
                stack,
                Default::default(),
            );
            self.u.fill(0.0);
            self.u.as_mut().diagonal_mut().fill(1.0);
            apply_block_householder_sequence_on_the_right_in_place_with_conj(
                self.h.as_ref().submatrix(1, 0, n - 1, n - 1),
                self.householder.as_ref(),
                Conj::No,
                self.u.as_mut().submatrix_mut(1, 1, n - 1, n - 1),
                par,
                stack,
            );
            for j in 0..n {
                for i in j + 2..n {
                    self.h[(i, j)] = 0.0;
                }
            }
            self.t.fill(0.0);
            self.t.as_mut().diagonal_mut().fill(1.0);
            hessenberg_to_qz(
                self.h.as_mut(),
                self.t.as_mut(),
                None,
                Some(self.u.as_mut()),
                self.alphar.as_mut(),
                self.alphai.as_mut(),
                self.beta.as_mut(),
                ComputeEigenvectors::Yes,
                par,
                qz_params(),
                stack,
            );
        }

        // 3. R = Σ S with Σ = sign(diag T); store transposed, zero below the
        //    quasi-triangular structure.
        for i in 0..n {
            let sign = if self.t[(i, i)] < 0.0 { -1.0 } else { 1.0 };
            let lo = i.saturating_sub(1);
            for j in 0..n {
                let v = if j >= lo { sign * self.h[(i, j)] } else { 0.0 };
                self.rt[(j, i)] = v;
            }
        }

        // 4. Block partition and eigenvalue real parts.
        self.blocks.clear();
        let mut max_real_part = f64::NEG_INFINITY;
        let mut i = 0;
        while i < n {
            self.blocks.push(i);
            let r = |row: usize, col: usize| self.rt[(col, row)];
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
        if !max_real_part.is_finite() {
            return Err(LyapunovError::NoConvergence);
        }
        Ok(SchurInfo {
            max_real_part,
            norm_balanced,
        })
    }

    /// Steps 4–5 of the method, given a successful [`Self::schur`].
    fn solve_from_schur(&mut self, q: MatRef<'_, f64>, mut x: MatMut<'_, f64>) {
        let n = self.n;
        // y = Q_b = D⁻¹ sym(Q) D⁻¹
        for j in 0..n {
            for i in 0..n {
                self.y[(i, j)] = 0.5 * (q[(i, j)] + q[(j, i)]) / (self.scale[i] * self.scale[j]);
            }
        }
        // y = Uᵀ Q_b U
        mul_nn(&mut self.w, &self.y, &self.u);
        mul_tn_sym(&mut self.y, &self.u, &self.w);
        // Solve R Y + Y Rᵀ = -y in place.
        self.back_substitute();
        // X_b = U Y Uᵀ, into h (free now).
        mul_nn(&mut self.w, &self.u, &self.y);
        mul_nt(&mut self.h, &self.w, &self.u);
        // X = D X_b D, exactly symmetric.
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (self.h[(i, j)] + self.h[(j, i)]) * (self.scale[i] * self.scale[j]);
                x[(i, j)] = v;
                x[(j, i)] = v;
            }
        }
    }

    /// Solves `R Y + Y Rᵀ + C = 0` where `C` is stored in `self.y` (full,
    /// symmetric) and `R` is given transposed in `self.rt`. Overwrites
    /// `self.y` with `Y` (full, symmetric).
    fn back_substitute(&mut self) {
        let n = self.n;
        let nb = self.blocks.len() - 1;
        for lb in (0..nb).rev() {
            let (l0, l1) = (self.blocks[lb], self.blocks[lb + 1]);
            let q = l1 - l0;
            for kb in (0..=lb).rev() {
                let (k0, k1) = (self.blocks[kb], self.blocks[kb + 1]);
                let p = k1 - k0;
                // Right-hand side F (column-major p×q).
                let mut f = [0.0f64; 4];
                for (cc, c) in (l0..l1).enumerate() {
                    for (ii, i) in (k0..k1).enumerate() {
                        let yc = self.y.col_as_slice(c);
                        let yi = self.y.col_as_slice(i);
                        let ri = self.rt.col_as_slice(i);
                        let rc = self.rt.col_as_slice(c);
                        let s1 = dot(&ri[k1..n], &yc[k1..n]);
                        let s2 = dot(&yi[l1..n], &rc[l1..n]);
                        f[ii + p * cc] = -yc[i] - s1 - s2;
                    }
                }
                // Small Sylvester system R_kk Y + Y R_llᵀ = F.
                let r = |row: usize, col: usize| self.rt[(col, row)];
                if p == 1 && q == 1 {
                    let mut d = r(k0, k0) + r(l0, l0);
                    if d == 0.0 {
                        d = f64::MIN_POSITIVE;
                    }
                    f[0] /= d;
                } else {
                    let dim = p * q;
                    let mut m = [[0.0f64; 4]; 4];
                    for c in 0..q {
                        for i in 0..p {
                            for c2 in 0..q {
                                for i2 in 0..p {
                                    let mut v = 0.0;
                                    if c == c2 {
                                        v += r(k0 + i, k0 + i2);
                                    }
                                    if i == i2 {
                                        v += r(l0 + c, l0 + c2);
                                    }
                                    m[i + p * c][i2 + p * c2] = v;
                                }
                            }
                        }
                    }
                    solve_small(&mut m, &mut f, dim);
                    if kb == lb {
                        // Symmetric diagonal block (p = q = 2).
                        let off = 0.5 * (f[1] + f[2]);
                        f[1] = off;
                        f[2] = off;
                    }
                }
                for (cc, c) in (l0..l1).enumerate() {
                    for (ii, i) in (k0..k1).enumerate() {
                        let v = f[ii + p * cc];
                        self.y[(i, c)] = v;
                        self.y[(c, i)] = v;
                    }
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

fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

fn frobenius(m: MatRef<'_, f64>) -> f64 {
    // Scaled sum of squares (avoids overflow for huge physical entries).
    let mut scale = 0.0f64;
    let mut ssq = 1.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)].abs();
            if v != 0.0 {
                if scale < v {
                    ssq = 1.0 + ssq * (scale / v) * (scale / v);
                    scale = v;
                } else {
                    ssq += (v / scale) * (v / scale);
                }
            }
        }
    }
    scale * ssq.sqrt()
}

#[inline]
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

#[inline]
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `out = a b` (all square, column-major).
fn mul_nn(out: &mut Mat<f64>, a: &Mat<f64>, b: &Mat<f64>) {
    let n = a.nrows();
    for j in 0..n {
        let o = out.col_as_slice_mut(j);
        o.fill(0.0);
        let bj = b.col_as_slice(j);
        for (k, &bkj) in bj.iter().enumerate() {
            if bkj != 0.0 {
                axpy(o, bkj, a.col_as_slice(k));
            }
        }
    }
}

/// `out = a bᵀ`.
fn mul_nt(out: &mut Mat<f64>, a: &Mat<f64>, b: &Mat<f64>) {
    let n = a.nrows();
    for j in 0..n {
        let o = out.col_as_slice_mut(j);
        o.fill(0.0);
        for k in 0..n {
            let bjk = b[(j, k)];
            if bjk != 0.0 {
                axpy(o, bjk, a.col_as_slice(k));
            }
        }
    }
}

/// `out = aᵀ b`, assuming the result is symmetric: the upper triangle is
/// computed and mirrored.
fn mul_tn_sym(out: &mut Mat<f64>, a: &Mat<f64>, b: &Mat<f64>) {
    let n = a.nrows();
    for j in 0..n {
        for i in 0..=j {
            let v = dot(a.col_as_slice(i), b.col_as_slice(j));
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
}

/// Solves the `dim × dim` (`dim ≤ 4`) system `m z = b` in place (`b`
/// becomes `z`) by Gaussian elimination with partial pivoting. Tiny pivots
/// are replaced by `ε·max|m|` (as in LAPACK `dlasy2`), so the result is
/// always finite.
fn solve_small(m: &mut [[f64; 4]; 4], b: &mut [f64; 4], dim: usize) {
    let mut mmax = 0.0f64;
    for row in m.iter().take(dim) {
        for v in row.iter().take(dim) {
            mmax = mmax.max(v.abs());
        }
    }
    let smin = (f64::EPSILON * mmax).max(f64::MIN_POSITIVE);
    for k in 0..dim {
        let mut piv = k;
        for i in k + 1..dim {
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
        for i in k + 1..dim {
            let factor = m[i][k] * inv;
            if factor != 0.0 {
                for j in k + 1..dim {
                    m[i][j] -= factor * m[k][j];
                }
                b[i] -= factor * b[k];
            }
        }
    }
    for k in (0..dim).rev() {
        let mut acc = b[k];
        for j in k + 1..dim {
            acc -= m[k][j] * b[j];
        }
        b[k] = acc / m[k][k];
    }
}

/// Diagonal balancing `A ← D⁻¹ A D` with `D = diag(scale)` made of powers of
/// two (LAPACK `dgebal` with `JOB = 'S'`, current 2-norm variant).
fn balance(mut a: MatMut<'_, f64>, scale: &mut [f64]) {
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    const MAX_SWEEPS: usize = 100;
    let n = a.nrows();
    scale.fill(1.0);
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    for _ in 0..MAX_SWEEPS {
        let mut noconv = false;
        for i in 0..n {
            let mut c = 0.0f64;
            let mut r = 0.0f64;
            let mut ca = 0.0f64;
            let mut ra = 0.0f64;
            for k in 0..n {
                let vc = a[(k, i)];
                let vr = a[(i, k)];
                c = c.hypot(vc);
                r = r.hypot(vr);
                ca = ca.max(vc.abs());
                ra = ra.max(vr.abs());
            }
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
                a[(i, k)] *= g;
            }
            for k in 0..n {
                a[(k, i)] *= f;
            }
        }
        if !noconv {
            break;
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
    if !all_finite(a) {
        return Err(LyapunovError::NonFinite);
    }
    if n == 0 {
        return Ok(f64::NEG_INFINITY);
    }
    let mut solver = LyapunovSolver::new(n);
    Ok(solver.schur(a)?.max_real_part)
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

    /// Uᵀ A_b U is the stored quasi-triangular R, U is orthogonal, and
    /// D⁻¹ A D = A_b reproduces A.
    #[test]
    fn schur_form_is_orthogonal_quasi_triangular() {
        let mut rng = Lcg(7);
        for &n in &[1usize, 2, 3, 5, 8, 14, 30, 60] {
            let mut a = random(n, &mut rng);
            // Badly scaled rows/columns to exercise the balancing.
            for i in 0..n {
                let s = 2f64.powi((i as i32 % 5) * 4 - 8);
                for k in 0..n {
                    a[(i, k)] *= s;
                    a[(k, i)] /= s;
                }
            }
            let mut solver = LyapunovSolver::new(n);
            solver.schur(a.as_ref()).unwrap();
            let d = &solver.scale;
            let ab = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
            let u = &solver.u;
            let r = Mat::from_fn(n, n, |i, j| solver.rt[(j, i)]);
            // Quasi-triangular: nothing below the subdiagonal, no two
            // consecutive subdiagonal entries.
            for j in 0..n {
                for i in j + 2..n {
                    assert_eq!(r[(i, j)], 0.0);
                }
            }
            for i in 1..n.saturating_sub(1) {
                assert!(r[(i, i - 1)] == 0.0 || r[(i + 1, i)] == 0.0);
            }
            let utu = u.transpose() * u;
            let eye = Mat::<f64>::identity(n, n);
            assert!(frobenius((&utu - &eye).as_ref()) < 1e-13 * (n as f64).max(1.0));
            let diff = u.transpose() * &ab * u - &r;
            assert!(
                frobenius(diff.as_ref()) <= 1e-14 * (n as f64) * frobenius(ab.as_ref()),
                "n = {n}: {}",
                frobenius(diff.as_ref())
            );
        }
    }

    #[test]
    fn balancing_reduces_badly_scaled_norm() {
        let mut a = Mat::from_fn(3, 3, |i, j| if i == j { -1.0 } else { 0.5 });
        a[(0, 1)] = 1e6;
        a[(1, 0)] = 1e-6;
        let before = frobenius(a.as_ref());
        let mut scale = vec![0.0; 3];
        balance(a.as_mut(), &mut scale);
        assert!(frobenius(a.as_ref()) < 1e-2 * before);
        for s in scale {
            assert_eq!(s.log2().fract(), 0.0);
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
        solve_small(&mut m, &mut b, 4);
        assert_eq!(b, [2.0, 1.0, 2.0, 2.0]);
    }
}
