//! Bartels–Stewart steps 4–5: the quasi-triangular Lyapunov solve in the
//! Schur basis and the transformation back.

use faer::MatMut;

use super::balance::{balanced_rhs, write_unbalanced};
use super::kernels::*;

multiversioned! {
    /// Steps 4–5: `Y` from `R Y + Y Rᵀ + Uᵀ Q_b U = 0`, `X = D U Y Uᵀ D`.
    /// `y` holds `Q` on entry.
    pub(super) fn transform_solve_stage(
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
pub(super) fn transform_solve(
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
pub(super) fn back_substitute(n: usize, r: &[f64], y: &mut [f64], blocks: &[usize]) {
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
pub(super) fn kron_sum(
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

/// Solves the `D × D` (`D ≤ 4`) system `m z = b` in place (`b` becomes
/// `z`) by Gaussian elimination with partial pivoting. Tiny pivots are
/// replaced by `ε·max|m|` (as in LAPACK `dlasy2`), so the result is always
/// finite.
#[inline(always)]
pub(super) fn solve_small<const D: usize>(m: &mut [[f64; D]; D], b: &mut [f64; D]) {
    crate::linalg::eliminate(
        m.as_flattened_mut(),
        D,
        b,
        crate::linalg::Pivoting {
            tiny: crate::linalg::TinyPivot::Perturb,
            last_on_ties: false,
        },
    );
}
