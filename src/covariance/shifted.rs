//! Sylvester equations `A Y + Y Fᵀ + C = 0` of a design point's small
//! vehicle block `A` (n ≤ 16) and a fixed, block lower-triangular filter
//! `F` (the road realisation, Wk), as the multi-wheel kernel solves them
//! (`covariance::coupled`).
//!
//! Column block by column block of `F`, each a shifted solve with `A`:
//! `(A + f I) y = r` for a 1×1 block, and for a 2×2 block `M` with
//! eigenvalues `μ, μ̄` one complex solve `(A + μ I) ỹ = r̃` in the block's
//! eigenbasis (`M = V diag(μ, μ̄) V⁻¹`, fixed, so precomputed): with
//! `Ỹ = Y V⁻ᵀ`, `A Ỹ + Ỹ diag(μ, μ̄) = R V⁻ᵀ`, the second column is the
//! conjugate of the first and `Y = Ỹ Vᵀ = 2 Re(ỹ vᵀ)`. A 2×2 block with
//! real eigenvalues takes two real solves the same way; a defective one
//! (a double eigenvalue) the 2n real elimination. `A` is reduced once per
//! point to Hessenberg form `A = Q H Qᵀ` (Householder), so every shifted
//! solve is O(n²) (elimination between adjacent rows only); the
//! right-hand sides and solutions stay in the Hessenberg basis (the caller
//! maps them with [`Hessenberg::to_basis`] and [`Hessenberg::from_basis`]).

use super::small::{resize, Scratch};
use crate::linalg::solve_dense_in_place;
use num_complex::Complex64;

/// Largest block (states) the stack arrays hold.
const MAX: usize = 16;

/// How one diagonal block of `F` is solved.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shift {
    /// A 1×1 block `f`.
    Real(f64),
    /// A 2×2 block with eigenvalues `μ, μ̄`: `vinv` the first row of
    /// `V⁻¹`, `v` the first column of `V`.
    Pair {
        mu: Complex64,
        vinv: [Complex64; 2],
        v: [Complex64; 2],
    },
    /// A 2×2 block with distinct real eigenvalues `mu`: `V⁻¹` and `V`.
    Split {
        mu: [f64; 2],
        vinv: [[f64; 2]; 2],
        v: [[f64; 2]; 2],
    },
    /// A defective 2×2 block: the 2n real elimination.
    Dense,
}

/// A fixed block lower-triangular filter `F` with its blocks' shifts.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedFilter {
    n: usize,
    /// `F` row-major.
    f: Vec<f64>,
    blocks: Vec<(usize, usize)>,
    shifts: Vec<Shift>,
}

/// The eigen-decomposition of a 2×2 block `[[a, b], [c, d]]`.
fn shift_of(a: f64, b: f64, c: f64, d: f64) -> Shift {
    let half = 0.5 * (a - d);
    let disc = half * half + b * c;
    let mean = 0.5 * (a + d);
    let scale = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    if disc < 0.0 && b != 0.0 {
        // μ = mean + i ω; eigenvector (b, μ − a).
        let mu = Complex64::new(mean, (-disc).sqrt());
        let v = [Complex64::new(b, 0.0), mu - a];
        let vbar = [v[0].conj(), v[1].conj()];
        let det = v[0] * vbar[1] - vbar[0] * v[1];
        // First row of V⁻¹ for V = [v, v̄].
        let vinv = [vbar[1] / det, -vbar[0] / det];
        return Shift::Pair { mu, vinv, v };
    }
    if disc > 1e-6 * scale * scale {
        let root = disc.sqrt();
        let mu = [mean + root, mean - root];
        // Eigenvectors (b, μ − a) or, where b = 0, (μ − d, c).
        let column = |m: f64| {
            if b.abs() >= c.abs() {
                [b, m - a]
            } else {
                [m - d, c]
            }
        };
        let (p, q) = (column(mu[0]), column(mu[1]));
        let v = [[p[0], q[0]], [p[1], q[1]]];
        let det = v[0][0] * v[1][1] - v[0][1] * v[1][0];
        if det.abs() > 1e-8 * (p[0].hypot(p[1]) * q[0].hypot(q[1])) {
            let vinv = [
                [v[1][1] / det, -v[0][1] / det],
                [-v[1][0] / det, v[0][0] / det],
            ];
            return Shift::Split { mu, vinv, v };
        }
    }
    Shift::Dense
}

impl FixedFilter {
    /// The filter `f` (row-major n×n) with its diagonal blocks `blocks`
    /// (start, size 1 or 2; block lower triangular).
    pub fn new(f: Vec<f64>, blocks: Vec<(usize, usize)>) -> FixedFilter {
        let n: usize = blocks.iter().map(|b| b.1).sum();
        let shifts = blocks
            .iter()
            .map(|&(s, size)| {
                let e = |i: usize, j: usize| f[(s + i) * n + s + j];
                if size == 1 {
                    Shift::Real(e(0, 0))
                } else {
                    shift_of(e(0, 0), e(0, 1), e(1, 0), e(1, 1))
                }
            })
            .collect();
        FixedFilter {
            n,
            f,
            blocks,
            shifts,
        }
    }

    /// `F` row-major.
    pub fn matrix(&self) -> &[f64] {
        &self.f
    }

    /// The diagonal blocks.
    pub fn blocks(&self) -> &[(usize, usize)] {
        &self.blocks
    }
}

/// `A = Q H Qᵀ` with `H` upper Hessenberg and `Q` orthogonal, for a small
/// row-major `A`; reused across points.
#[derive(Debug, Clone, Default)]
pub struct Hessenberg {
    n: usize,
    /// `H` row-major.
    h: Vec<f64>,
    /// `Q` row-major.
    q: Vec<f64>,
}

impl Hessenberg {
    /// Reduces the n×n row-major `a` (Householder reflections, as LAPACK
    /// `dgehd2`).
    pub fn reduce(&mut self, a: &[f64], n: usize) {
        self.n = n;
        resize(&mut self.h, n * n);
        resize(&mut self.q, n * n);
        let (h, q) = (&mut self.h[..n * n], &mut self.q[..n * n]);
        h.copy_from_slice(&a[..n * n]);
        q.fill(0.0);
        for i in 0..n {
            q[i * n + i] = 1.0;
        }
        let mut v = [0.0; MAX];
        for k in 0..n.saturating_sub(2) {
            let norm = (k + 1..n)
                .map(|i| h[i * n + k] * h[i * n + k])
                .sum::<f64>()
                .sqrt();
            if norm == 0.0 {
                continue;
            }
            let x0 = h[(k + 1) * n + k];
            let alpha = if x0 >= 0.0 { -norm } else { norm };
            for i in k + 1..n {
                v[i] = h[i * n + k];
            }
            v[k + 1] -= alpha;
            let vv: f64 = (k + 1..n).map(|i| v[i] * v[i]).sum();
            if vv == 0.0 {
                continue;
            }
            let beta = 2.0 / vv;
            // H ← P H (rows k+1..), H ← H P (columns k+1..), Q ← Q P.
            for j in 0..n {
                let s: f64 = (k + 1..n).map(|i| v[i] * h[i * n + j]).sum::<f64>() * beta;
                for i in k + 1..n {
                    h[i * n + j] -= s * v[i];
                }
            }
            for m in [&mut *h, &mut *q] {
                for i in 0..n {
                    let row = &mut m[i * n..(i + 1) * n];
                    let s: f64 = (k + 1..n).map(|j| row[j] * v[j]).sum::<f64>() * beta;
                    for j in k + 1..n {
                        row[j] -= s * v[j];
                    }
                }
            }
            h[(k + 1) * n + k] = alpha;
            for i in k + 2..n {
                h[i * n + k] = 0.0;
            }
        }
    }

    /// Solves `(A + μ I) x = r` in place (`r` and `x` in the original
    /// basis; `scratch` for the elimination).
    pub fn solve_shifted(&self, mu: f64, r: &mut [f64], scratch: &mut Scratch) {
        let n = self.n;
        resize(&mut scratch.m, n * n);
        resize(&mut scratch.rhs, n);
        self.to_basis(r, &mut scratch.rhs);
        self.shifted_solve(mu, &mut scratch.rhs[..n], &mut scratch.m);
        self.from_basis(&scratch.rhs, r);
    }

    /// `Qᵀ x` into `out` (x of length n).
    pub fn to_basis(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for (j, o) in out[..n].iter_mut().enumerate() {
            *o = (0..n).map(|i| self.q[i * n + j] * x[i]).sum();
        }
    }

    /// `Q x` into `out`.
    pub fn from_basis(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for (i, o) in out[..n].iter_mut().enumerate() {
            *o = (0..n).map(|j| self.q[i * n + j] * x[j]).sum();
        }
    }

    /// Solves `(H + μ I) z = r` in place (complex μ and r), by elimination
    /// with partial pivoting between adjacent rows; `m` holds n² entries
    /// (only those on and above the subdiagonal are written and read).
    /// Real or complex (`T` is f64 or Complex64).
    fn shifted_solve<T: Entry>(&self, mu: T, r: &mut [T], m: &mut [T]) {
        let n = self.n;
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                m[i * n + j] = T::from(self.h[i * n + j]);
            }
            m[i * n + i] = m[i * n + i] + mu;
        }
        hessenberg_elimination(m, r, n);
    }
}

/// The entries of the shifted solves: f64 and Complex64.
trait Entry:
    Copy
    + From<f64>
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::SubAssign
    + Magnitude
{
}

impl Entry for f64 {}
impl Entry for Complex64 {}

/// Solves the upper Hessenberg `m` (row-major n×n, entries below the
/// subdiagonal never read) `m z = r` in place: partial pivoting between
/// rows k and k + 1 (only columns from k on are swapped: the left ones
/// are eliminated), then back substitution.
fn hessenberg_elimination<T: Entry>(m: &mut [T], r: &mut [T], n: usize) {
    for k in 0..n.saturating_sub(1) {
        let (top, below) = m.split_at_mut((k + 1) * n);
        let (row_k, row_k1) = (&mut top[k * n..], &mut below[..n]);
        if row_k1[k].magnitude() > row_k[k].magnitude() {
            for j in k..n {
                std::mem::swap(&mut row_k[j], &mut row_k1[j]);
            }
            r.swap(k, k + 1);
        }
        let f = row_k1[k] / row_k[k];
        for j in k + 1..n {
            let t = row_k[j];
            row_k1[j] -= f * t;
        }
        let t = r[k];
        r[k + 1] -= f * t;
    }
    for k in (0..n).rev() {
        let mut v = r[k];
        for j in k + 1..n {
            v -= m[k * n + j] * r[j];
        }
        r[k] = v / m[k * n + k];
    }
}

/// The pivoting magnitude (|x|² for a complex number: the same order).
trait Magnitude {
    fn magnitude(self) -> f64;
}

impl Magnitude for f64 {
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl Magnitude for Complex64 {
    fn magnitude(self) -> f64 {
        self.norm_sqr()
    }
}

/// Solves `H Y + Y Fᵀ + C = 0` (everything in the Hessenberg basis of
/// `hess`): `c` and `y` column-major n×nf, `c` overwritten.
pub fn solve_sylvester(
    hess: &Hessenberg,
    filter: &FixedFilter,
    c: &mut [f64],
    y: &mut [f64],
    scratch: &mut Scratch,
) {
    let (n, nf, f) = (hess.n, filter.n, &filter.f);
    resize(&mut scratch.m, n * n);
    if scratch.complex.len() < n * n {
        scratch.complex.resize(n * n, Complex64::new(0.0, 0.0));
    }
    for (&(start, size), shift) in filter.blocks.iter().zip(&filter.shifts) {
        // R_J = −C_J − Σ_{k<start} Y_k F_jkᵀ.
        let mut r = [[0.0; MAX]; 2];
        for (b, rb) in r.iter_mut().enumerate().take(size) {
            let j = start + b;
            for (i, v) in rb[..n].iter_mut().enumerate() {
                let mut s = -c[j * n + i];
                for k in 0..start {
                    s -= f[j * nf + k] * y[k * n + i];
                }
                *v = s;
            }
        }
        let out = &mut y[start * n..(start + size) * n];
        match *shift {
            Shift::Real(v) => {
                hess.shifted_solve(v, &mut r[0][..n], &mut scratch.m);
                out.copy_from_slice(&r[0][..n]);
            }
            Shift::Pair { mu, vinv, v } => {
                let mut z = [Complex64::new(0.0, 0.0); MAX];
                for (i, zi) in z[..n].iter_mut().enumerate() {
                    *zi = vinv[0] * r[0][i] + vinv[1] * r[1][i];
                }
                hess.shifted_solve(mu, &mut z[..n], &mut scratch.complex);
                for i in 0..n {
                    out[i] = 2.0 * (z[i] * v[0]).re;
                    out[n + i] = 2.0 * (z[i] * v[1]).re;
                }
            }
            Shift::Split { mu, vinv, v } => {
                let mut z = [[0.0; MAX]; 2];
                for (k, zk) in z.iter_mut().enumerate() {
                    for i in 0..n {
                        zk[i] = vinv[k][0] * r[0][i] + vinv[k][1] * r[1][i];
                    }
                    hess.shifted_solve(mu[k], &mut zk[..n], &mut scratch.m);
                }
                for i in 0..n {
                    out[i] = v[0][0] * z[0][i] + v[0][1] * z[1][i];
                    out[n + i] = v[1][0] * z[0][i] + v[1][1] * z[1][i];
                }
            }
            Shift::Dense => dense_block(hess, filter, start, &r, out, scratch),
        }
    }
}

/// A defective 2×2 block: `H Y_J + Y_J F_JJᵀ = R_J` as one 2n elimination.
fn dense_block(
    hess: &Hessenberg,
    filter: &FixedFilter,
    start: usize,
    r: &[[f64; MAX]; 2],
    out: &mut [f64],
    scratch: &mut Scratch,
) {
    let (n, nf) = (hess.n, filter.n);
    let unknowns = 2 * n;
    resize(&mut scratch.m, unknowns * unknowns);
    resize(&mut scratch.rhs, unknowns);
    let m = &mut scratch.m[..unknowns * unknowns];
    m.fill(0.0);
    for b in 0..2 {
        let j = start + b;
        for i in 0..n {
            let eq = b * n + i;
            scratch.rhs[eq] = r[b][i];
            for k in 0..n {
                m[eq * unknowns + b * n + k] += hess.h[i * n + k];
            }
            for d in 0..2 {
                m[eq * unknowns + d * n + i] += filter.f[j * nf + start + d];
            }
        }
    }
    solve_dense_in_place(m, &mut scratch.rhs[..unknowns], unknowns);
    out.copy_from_slice(&scratch.rhs[..unknowns]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded values in [−1, 1).
    fn values(seed: u64, count: usize) -> Vec<f64> {
        let mut s = seed;
        (0..count)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    /// The residual of `A Y + Y Fᵀ + C` for every kind of block: a complex
    /// pair, distinct real eigenvalues, a defective block, a 1×1 block.
    #[test]
    fn every_block_kind_solves_the_sylvester_equation() {
        let n = 7;
        let mut a = values(1, n * n);
        for i in 0..n {
            a[i * n + i] -= 4.0;
        }
        // F: [pair][split][defective][real], block lower triangular.
        let nf = 7;
        let mut f = vec![0.0; nf * nf];
        let set = |f: &mut Vec<f64>, i: usize, j: usize, v: f64| f[i * nf + j] = v;
        set(&mut f, 0, 0, -1.0);
        set(&mut f, 0, 1, 3.0);
        set(&mut f, 1, 0, -2.0);
        set(&mut f, 1, 1, -0.5);
        set(&mut f, 2, 2, -1.0);
        set(&mut f, 2, 3, 0.5);
        set(&mut f, 3, 2, 0.3);
        set(&mut f, 3, 3, -2.0);
        set(&mut f, 4, 4, -1.5);
        set(&mut f, 4, 5, 1.0);
        set(&mut f, 5, 5, -1.5);
        set(&mut f, 6, 6, -0.7);
        for (i, v) in values(2, 20).into_iter().enumerate() {
            let (r, c) = (2 + i % 5, i % 7);
            if c + 1 < r && (r, c) != (5, 4) {
                f[r * nf + c] = v;
            }
        }
        f[3 * nf] = 0.4;
        f[6 * nf + 2] = -0.8;
        let blocks = vec![(0, 2), (2, 2), (4, 2), (6, 1)];
        let filter = FixedFilter::new(f.clone(), blocks);
        assert!(matches!(filter.shifts[0], Shift::Pair { .. }));
        assert!(matches!(filter.shifts[1], Shift::Split { .. }));
        assert!(matches!(filter.shifts[2], Shift::Dense));
        let c0 = values(3, n * nf);
        let mut hess = Hessenberg::default();
        hess.reduce(&a, n);
        // In the Hessenberg basis: C̃ = Qᵀ C column by column.
        let mut c = vec![0.0; n * nf];
        for j in 0..nf {
            hess.to_basis(&c0[j * n..(j + 1) * n], &mut c[j * n..(j + 1) * n]);
        }
        let mut yt = vec![0.0; n * nf];
        solve_sylvester(&hess, &filter, &mut c, &mut yt, &mut Scratch::default());
        let mut y = vec![0.0; n * nf];
        for j in 0..nf {
            hess.from_basis(&yt[j * n..(j + 1) * n], &mut y[j * n..(j + 1) * n]);
        }
        for i in 0..n {
            for j in 0..nf {
                let ay: f64 = (0..n).map(|k| a[i * n + k] * y[j * n + k]).sum();
                let yf: f64 = (0..nf).map(|k| y[k * n + i] * f[j * nf + k]).sum();
                let r = ay + yf + c0[j * n + i];
                assert!(r.abs() < 1e-13, "({i}, {j}): {r:e}");
            }
        }
    }
}
