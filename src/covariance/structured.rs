//! Structured covariance kernel: a small vehicle block coupled to fixed,
//! design-independent road and weighting filters.
//!
//! The augmented state is `x = [x_v, x_f, x_w]` (vehicle, road shaping
//! filter, Wk weighting), with
//!
//! ```text
//! x_v' = A_v x_v + b_v (c_f x_f + d ξ)      (road velocity u = c_f x_f + d ξ)
//! x_f' = A_f x_f + b_f ξ                      (A_f lower triangular: a cascade)
//! x_w' = A_w x_w + b_w (c_a x_v)             (A_w block lower triangular, 2×2 blocks)
//! ```
//!
//! The road block `P_ff` and the Wk observability Gramian are solved once
//! per road (general solver). Per design point only the coupled blocks are
//! solved, in this order, each exploiting the triangular structure of the
//! fixed filters:
//!
//! 1. `P_vf`: `A_v X + X A_fᵀ + b_v gᵀ = 0`, `g = P_ff c_fᵀ + d b_f`,
//!    column by column (one n×n solve per filter state);
//! 2. `P_vv`: `A_v P + P A_vᵀ + b_v hᵀ + h b_vᵀ + d² b_v b_vᵀ = 0`,
//!    `h = P_vf c_fᵀ` (a dense n(n+1)/2 system);
//! 3. `P_wf`, then `P_wv` (block rows of A_w), and
//!    `var(a_w) = c_w P_ww c_wᵀ = 2 (P_wv c_aᵀ)·(L b_w)` with `L` the
//!    Gramian `A_wᵀ L + L A_w + c_wᵀ c_w = 0` — `P_ww` itself is never formed.
//!
//! All work arrays live in a [`Workspace`]: the per-point path allocates
//! nothing. Stability of `A_v` is decided by the Routh–Hurwitz test on its
//! characteristic polynomial; the fixed filters are stable by construction
//! (checked once).

use super::kinematic::KinematicQuarter;
use super::lyapunov::{solve_lyapunov, LyapunovError};
pub use super::small::{is_hurwitz, ROUTH_TOLERANCE};
use super::small::{resize, symmetric_lyapunov, Scratch, MAX_N};
use crate::linalg::{solve_array, solve_dense_in_place};
use crate::statespace::Siso;
use faer::Mat;
use quarter::solve_blocks_kinematic;
pub use quarter::{solve_blocks_pair, VehicleBlocks};

mod quarter;

/// The Wk filter with its precomputed Gramian product.
#[derive(Debug, Clone)]
pub(super) struct WeightingBlock {
    pub(super) n: usize,
    /// A_w row-major.
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
    /// `L b_w`.
    pub(super) lb: Vec<f64>,
    /// Start of each diagonal block and its size (1 or 2).
    pub(super) blocks: Vec<(usize, usize)>,
    /// `G` (nw×nf) stored column by column, `G_rk` at `k * nw + r`:
    /// `P_wf c_fᵀ = G (c_a P_vf)ᵀ` (see [`filter_coupling`]); empty until
    /// the road is known. By columns so that the product runs over all nw
    /// rows at once (each row's sum still in the order of k).
    coupling: Vec<f64>,
}

/// One first-order section `k` of a cascade road filter, as column k of
/// P_vf takes it: `(A_v + shift I) x_k = -b_v drive - Σ_{j<k} γ_j x_j`.
#[derive(Debug, Clone, Copy)]
struct CascadeStep {
    /// `a_kk`, the section's pole (1/s, negative).
    shift: f64,
    /// `g_k` of `g = P_ff c_fᵀ + d b_f`.
    drive: f64,
    /// `γ_k`, the section's output gain into every later section (0 for
    /// the last).
    gain: f64,
}

/// Design-independent part of the augmented system, precomputed once.
#[derive(Debug, Clone)]
pub struct Environment {
    nf: usize,
    /// A_f row-major, lower triangular.
    af: Vec<f64>,
    cf: Vec<f64>,
    d: f64,
    /// `g = P_ff c_fᵀ + d b_f`.
    g: Vec<f64>,
    /// Every section's [`CascadeStep`] when every column j of A_f below
    /// the diagonal is a constant `γ_j` (a cascade of first-order
    /// sections), else None.
    cascade: Option<Vec<CascadeStep>>,
    wk: Option<WeightingBlock>,
}

/// Why an environment cannot use the structured kernel.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvironmentError {
    #[error("road filter is not lower triangular (not a cascade of first-order sections)")]
    RoadNotTriangular,
    #[error("road filter has a pole that is not in the left half-plane")]
    RoadNotStable,
    #[error("weighting filter is not block lower triangular with blocks of size <= 2")]
    WeightingNotBlockTriangular,
    #[error("fixed filter covariance: {0}")]
    Lyapunov(#[from] LyapunovError),
}

fn row_major(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    (0..n * n).map(|k| a[(k / n, k % n)]).collect()
}

/// `A P + P Aᵀ + b bᵀ = 0` for lower-triangular A (row-major) with a negative
/// diagonal, by substitution: entry (i, j), j ≤ i, needs only entries of
/// earlier rows and earlier columns of its own row. Exact for any spread of
/// pole magnitudes (a general solver's relative stability margin would
/// reject a legitimately slow pole of a wide fitted band).
fn lower_triangular_lyapunov(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut r = -b[i] * b[j];
            for k in 0..i {
                r -= a[i * n + k] * p[k * n + j];
            }
            for k in 0..j {
                r -= a[j * n + k] * p[i * n + k];
            }
            p[i * n + j] = r / (a[i * n + i] + a[j * n + j]);
            p[j * n + i] = p[i * n + j];
        }
    }
    p
}

/// Diagonal blocks of a block lower-triangular matrix (None if blocks > 2).
pub(super) fn diagonal_blocks(a: &Mat<f64>) -> Option<Vec<(usize, usize)>> {
    let n = a.nrows();
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        let size = if i + 1 < n && a[(i, i + 1)] != 0.0 {
            2
        } else {
            1
        };
        for r in i..i + size {
            if (i + size..n).any(|c| a[(r, c)] != 0.0) {
                return None;
            }
        }
        blocks.push((i, size));
        i += size;
    }
    Some(blocks)
}

impl Environment {
    /// Precomputes the fixed blocks for a road shaping filter (driven by unit
    /// white noise) and an optional weighting filter on body acceleration.
    pub fn new(road: &Siso, weighting: Option<&Siso>) -> Result<Environment, EnvironmentError> {
        let nf = road.order();
        if (0..nf).any(|i| (i + 1..nf).any(|j| road.a[(i, j)] != 0.0)) {
            return Err(EnvironmentError::RoadNotTriangular);
        }
        let af = row_major(&road.a);
        if (0..nf).any(|i| af[i * nf + i].is_nan() || af[i * nf + i] >= 0.0) {
            return Err(EnvironmentError::RoadNotStable);
        }
        let p_ff = lower_triangular_lyapunov(&af, &road.b, nf);
        let g: Vec<f64> = (0..nf)
            .map(|i| {
                (0..nf).map(|j| p_ff[i * nf + j] * road.c[j]).sum::<f64>() + road.d * road.b[i]
            })
            .collect();
        let mut wk = weighting.map(weighting_block).transpose()?;
        if let Some(w) = &mut wk {
            w.coupling = filter_coupling(w, &af, &road.c, nf);
        }
        let cascade = (0..nf)
            .all(|j| (j + 1..nf).all(|k| af[k * nf + j] == af[(j + 1).min(nf - 1) * nf + j]))
            .then(|| {
                (0..nf)
                    .map(|j| CascadeStep {
                        shift: af[j * nf + j],
                        drive: g[j],
                        gain: if j + 1 < nf {
                            af[(j + 1) * nf + j]
                        } else {
                            0.0
                        },
                    })
                    .collect()
            });
        Ok(Environment {
            nf,
            af,
            cf: road.c.clone(),
            d: road.d,
            g,
            cascade,
            wk,
        })
    }

    /// Number of road-filter states.
    pub fn road_order(&self) -> usize {
        self.nf
    }

    /// Whether the weighted acceleration is computed.
    pub fn has_weighting(&self) -> bool {
        self.wk.is_some()
    }
}

pub(super) fn weighting_block(w: &Siso) -> Result<WeightingBlock, EnvironmentError> {
    let n = w.order();
    let blocks = diagonal_blocks(&w.a).ok_or(EnvironmentError::WeightingNotBlockTriangular)?;
    let at = w.a.transpose().to_owned();
    let ctc = Mat::from_fn(n, n, |i, j| w.c[i] * w.c[j]);
    let l = solve_lyapunov(at.as_ref(), ctc.as_ref())?;
    let lb = (0..n)
        .map(|i| (0..n).map(|j| l[(i, j)] * w.b[j]).sum())
        .collect();
    Ok(WeightingBlock {
        n,
        a: row_major(&w.a),
        b: w.b.clone(),
        lb,
        blocks,
        coupling: Vec::new(),
    })
}

/// The design-independent map `G` (nw×nf, row-major) with
/// `P_wf c_fᵀ = G rᵀ`, `r = c_a P_vf`.
///
/// `P_wf` solves the Sylvester equation `A_w Y + Y A_fᵀ + b_w r = 0` of two
/// fixed filters whose right-hand side is the rank-one `b_w r`; it is linear
/// in the row `r`, so column j of G is `Y⁽ʲ⁾ c_fᵀ` for `r = e_j`. Solved
/// once per road, it replaces a per-point triangular solve of nw×nf
/// unknowns by one nw×nf matrix-vector product.
fn filter_coupling(w: &WeightingBlock, af: &[f64], cf: &[f64], nf: usize) -> Vec<f64> {
    let nw = w.n;
    let mut g = vec![0.0; nw * nf];
    let mut y = vec![0.0; nw * nf];
    for j in 0..nf {
        // Column k of Y⁽ʲ⁾: (A_w + a_kk I) y_k = -(b_w δ_jk + Σ_{i<k} a_ki y_i);
        // zero for k < j.
        y.fill(0.0);
        for k in j..nf {
            let mut rhs: Vec<f64> = (0..nw)
                .map(|r| {
                    let drive = if k == j { -w.b[r] } else { 0.0 };
                    drive - (j..k).map(|i| af[k * nf + i] * y[i * nw + r]).sum::<f64>()
                })
                .collect();
            block_forward_solve(w, af[k * nf + k], &mut rhs);
            y[k * nw..(k + 1) * nw].copy_from_slice(&rhs);
        }
        for r in 0..nw {
            g[j * nw + r] = (j..nf).map(|k| y[k * nw + r] * cf[k]).sum();
        }
    }
    g
}

/// Work arrays for one thread; sized on first use, reused afterwards.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// P_vf, column-major: column k at `k*n..(k+1)*n`.
    p_vf: Vec<f64>,
    /// The second quarter car's P_vf in [`solve_blocks_pair`], 4×nf.
    p_vf_pair: Vec<f64>,
    /// `P_wf c_fᵀ`, nw.
    pwf_cf: Vec<f64>,
    /// P_wv, row-major nw×n.
    p_wv: Vec<f64>,
    /// Dense elimination work.
    dense: Scratch,
    poly: Vec<f64>,
    tmp: Vec<f64>,
    /// `(n, nf, nw)` the arrays were last sized for: the buffers only
    /// grow, so the same shape again needs no check (a sweep's every point).
    sized: (usize, usize, usize),
}

impl Workspace {
    #[inline]
    fn reserve(&mut self, n: usize, env: &Environment) {
        let nw = env.wk.as_ref().map_or(0, |w| w.n);
        if self.sized == (n, env.nf, nw) {
            return;
        }
        self.sized = (n, env.nf, nw);
        let nsym = n * (n + 1) / 2;
        let big = nsym.max(2 * n).max(n);
        resize(&mut self.p_vf, n * env.nf);
        resize(&mut self.p_vf_pair, 4 * env.nf);
        resize(&mut self.p_wv, nw * n);
        resize(&mut self.pwf_cf, nw);
        self.dense.reserve(n, big);
        resize(&mut self.poly, 2 * (n + 1) * (n + 1));
        resize(&mut self.tmp, n * n.max(nw));
    }
}

/// Vehicle-block covariance and the weighted-acceleration variance.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlockCovariance {
    /// P_vv, row-major n×n.
    pub p_vv: Vec<f64>,
    /// `var(a_w)`, (m/s²)²; NaN without a weighting filter.
    pub a_w_var: f64,
    /// The largest componentwise relative residual of `A P + P Aᵀ + S = 0`
    /// for P_vv where it exceeds [`MAX_RESIDUAL`] (the quarter car's
    /// kinematic solve), else 0: within the bound it is not computed.
    pub residual: f64,
    /// `[1, c1, c2, c3, c4]` of `det(sI − A_v)` when the solve took the
    /// kinematic quarter car's route (written before its stability test),
    /// else None: the route's accuracy check reads it.
    pub characteristic: Option<[f64; 5]>,
}

/// Solves the coupled covariance blocks for one vehicle.
///
/// `a_v` is the n×n vehicle matrix (row-major), `b_v` its road-velocity
/// column, `c_a` the body-acceleration row. Returns `false` (and leaves
/// `out` unspecified) when `A_v` is not Hurwitz.
pub fn solve_blocks(
    env: &Environment,
    a_v: &[f64],
    b_v: &[f64],
    c_a: &[f64],
    ws: &mut Workspace,
    out: &mut BlockCovariance,
) -> bool {
    let n = b_v.len();
    ws.reserve(n, env);
    if let Some(quarter) = KinematicQuarter::from_row_major(a_v) {
        return solve_blocks_kinematic(env, &quarter, a_v, b_v, c_a, ws, out);
    }
    out.characteristic = None;
    if !is_hurwitz(a_v, n, &mut ws.poly, &mut ws.tmp) {
        return false;
    }
    solve_p_vf(env, a_v, b_v, ws);
    // h = P_vf c_fᵀ; S = b hᵀ + h bᵀ + d² b bᵀ, into tmp (row-major n×n).
    let mut h = [0.0; MAX_N];
    let h = &mut h[..n];
    for k in 0..env.nf {
        let column = &ws.p_vf[k * n..(k + 1) * n];
        for (hi, p) in h.iter_mut().zip(column) {
            *hi += p * env.cf[k];
        }
    }
    let d2 = env.d * env.d;
    for i in 0..n {
        for j in 0..n {
            ws.tmp[i * n + j] = b_v[i] * h[j] + h[i] * b_v[j] + d2 * b_v[i] * b_v[j];
        }
    }
    if out.p_vv.len() != n * n {
        out.p_vv = vec![0.0; n * n];
    }
    symmetric_lyapunov(a_v, n, &ws.tmp, &mut ws.dense, &mut out.p_vv);
    out.residual = 0.0;
    out.a_w_var = match &env.wk {
        Some(w) => weighted_variance(env, w, a_v, b_v, c_a, &out.p_vv, ws),
        None => f64::NAN,
    };
    true
}

/// `A_v X + X A_fᵀ + b_v gᵀ = 0`, column k: `(A_v + a_kk I) x_k = -b_v g_k - Σ_{j<k} a_kj x_j`.
fn solve_p_vf(env: &Environment, a_v: &[f64], b_v: &[f64], ws: &mut Workspace) {
    let (n, nf) = (b_v.len(), env.nf);
    if n == 4 {
        let mut a = [[0.0; 4]; 4];
        for (i, row) in a.iter_mut().enumerate() {
            row.copy_from_slice(&a_v[i * 4..(i + 1) * 4]);
        }
        let b = [b_v[0], b_v[1], b_v[2], b_v[3]];
        return solve_p_vf_4(env, &b, &mut ws.p_vf[..4 * nf], |akk, r| {
            let mut m = a;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += akk;
            }
            solve_array(m, r)
        });
    }
    for k in 0..nf {
        let akk = env.af[k * nf + k];
        for i in 0..n {
            let mut r = -b_v[i] * env.g[k];
            for j in 0..k {
                r -= env.af[k * nf + j] * ws.p_vf[j * n + i];
            }
            ws.dense.rhs[i] = r;
            for c in 0..n {
                ws.dense.m[i * n + c] = a_v[i * n + c] + if i == c { akk } else { 0.0 };
            }
        }
        solve_dense_in_place(&mut ws.dense.m, &mut ws.dense.rhs, n);
        ws.p_vf[k * n..(k + 1) * n].copy_from_slice(&ws.dense.rhs[..n]);
    }
}

/// [`solve_p_vf`] for a 4-state vehicle on fixed-size arrays, with
/// `shifted(a_kk, r)` solving `(A_v + a_kk I) x = r`.
fn solve_p_vf_4(
    env: &Environment,
    b: &[f64; 4],
    p_vf: &mut [f64],
    shifted: impl Fn(f64, [f64; 4]) -> [f64; 4],
) {
    let Some(steps) = &env.cascade else {
        for k in 0..env.nf {
            let x = triangular_column(env, k, b, &p_vf[..4 * k], &shifted);
            p_vf[4 * k..4 * k + 4].copy_from_slice(&x);
        }
        return;
    };
    let mut running = [0.0; 4];
    for (step, column) in steps.iter().zip(p_vf.chunks_exact_mut(4)) {
        column.copy_from_slice(&cascade_column(step, b, &mut running, &shifted));
    }
}

/// Column k of P_vf for a cascade road filter: `(A_v + a_kk I) x_k = -b_v
/// g_k - Σ_{j<k} γ_j x_j`, the sum being the running sum `running` of the
/// earlier columns, updated here (every column of A_f below the diagonal
/// is constant), solved by `shifted`.
#[inline(always)]
fn cascade_column(
    step: &CascadeStep,
    b: &[f64; 4],
    running: &mut [f64; 4],
    shifted: impl Fn(f64, [f64; 4]) -> [f64; 4],
) -> [f64; 4] {
    let mut r = [0.0; 4];
    for (i, ri) in r.iter_mut().enumerate() {
        *ri = -b[i] * step.drive - running[i];
    }
    let x = shifted(step.shift, r);
    for i in 0..4 {
        running[i] += step.gain * x[i];
    }
    x
}

/// Column k of P_vf for any lower-triangular road filter: `(A_v + a_kk I)
/// x_k = -b_v g_k - Σ_{j<k} a_kj x_j` from the earlier columns `done` (4k
/// long, column-major), solved by `shifted`.
fn triangular_column(
    env: &Environment,
    k: usize,
    b: &[f64; 4],
    done: &[f64],
    shifted: impl Fn(f64, [f64; 4]) -> [f64; 4],
) -> [f64; 4] {
    let nf = env.nf;
    let mut coupling = [0.0; 4];
    for (j, col) in done.chunks_exact(4).enumerate() {
        let akj = env.af[k * nf + j];
        for i in 0..4 {
            coupling[i] += akj * col[i];
        }
    }
    let mut r = [0.0; 4];
    for (i, ri) in r.iter_mut().enumerate() {
        *ri = -b[i] * env.g[k] - coupling[i];
    }
    shifted(env.af[k * nf + k], r)
}

/// `P_wf c_fᵀ = G r` with `r = c_a P_vf` (`p_vf` column-major, n rows),
/// into `out[..nw]`: all rows at once, each row's sum over k in order
/// (from −0.0, as `Iterator::sum` starts, so the first term is exact).
fn filter_term(w: &WeightingBlock, c_a: &[f64], p_vf: &[f64], out: &mut [f64]) {
    let (n, nw) = (c_a.len(), w.n);
    let out = &mut out[..nw];
    out.fill(-0.0);
    for (x, g) in p_vf.chunks_exact(n).zip(w.coupling.chunks_exact(nw)) {
        let rk: f64 = c_a.iter().zip(x).map(|(c, x)| c * x).sum();
        for (o, g) in out.iter_mut().zip(g) {
            *o += g * rk;
        }
    }
}

/// `var(a_w)` for any vehicle, by dense block-row solves.
fn weighted_variance(
    env: &Environment,
    w: &WeightingBlock,
    a_v: &[f64],
    b_v: &[f64],
    c_a: &[f64],
    p_vv: &[f64],
    ws: &mut Workspace,
) -> f64 {
    let (n, nw) = (b_v.len(), w.n);
    // P_wf c_fᵀ = G rᵀ with r = c_a P_vf (P_wf itself is never formed).
    let pwf_cf = &mut ws.pwf_cf[..nw];
    filter_term(w, c_a, &ws.p_vf[..n * env.nf], pwf_cf);
    let mut ca_p = [0.0; MAX_N];
    for (c, v) in ca_p[..n].iter_mut().enumerate() {
        *v = (0..n).map(|i| c_a[i] * p_vv[i * n + c]).sum();
    }
    // R = b_w (c_a P_vv) + (P_wf c_fᵀ) b_vᵀ, row-major nw×n, in tmp.
    for (r, (bw, pc)) in w.b.iter().zip(pwf_cf.iter()).enumerate() {
        for c in 0..n {
            ws.tmp[r * n + c] = bw * ca_p[c] + pc * b_v[c];
        }
    }
    // P_wv by block rows: A_ii Z_i + Z_i A_vᵀ = -(R_i + Σ_{j<i} A_ij Z_j).
    for &(start, size) in &w.blocks {
        let unknowns = size * n;
        let m = &mut ws.dense.m[..unknowns * unknowns];
        m.fill(0.0);
        for a in 0..size {
            let r = start + a;
            for c in 0..n {
                let eq = a * n + c;
                let mut v = -ws.tmp[r * n + c];
                for col in 0..start {
                    v -= w.a[r * nw + col] * ws.p_wv[col * n + c];
                }
                ws.dense.rhs[eq] = v;
                for b in 0..size {
                    m[eq * unknowns + b * n + c] += w.a[r * nw + start + b];
                }
                for k in 0..n {
                    m[eq * unknowns + a * n + k] += a_v[c * n + k];
                }
            }
        }
        solve_dense_in_place(m, &mut ws.dense.rhs, unknowns);
        for a in 0..size {
            for c in 0..n {
                ws.p_wv[(start + a) * n + c] = ws.dense.rhs[a * n + c];
            }
        }
    }
    // var(a_w) = 2 (P_wv c_aᵀ)·(L b_w)
    2.0 * (0..nw)
        .map(|r| (0..n).map(|c| ws.p_wv[r * n + c] * c_a[c]).sum::<f64>() * w.lb[r])
        .sum::<f64>()
}

/// Solves `(A_w + λ I) y = rhs` in place by forward substitution over the
/// diagonal blocks of the block lower-triangular A_w.
fn block_forward_solve(w: &WeightingBlock, lambda: f64, y: &mut [f64]) {
    let nw = w.n;
    for &(s, size) in &w.blocks {
        for r in s..s + size {
            for c in 0..s {
                y[r] -= w.a[r * nw + c] * y[c];
            }
        }
        if size == 1 {
            y[s] /= w.a[s * nw + s] + lambda;
        } else {
            let (a11, a12) = (w.a[s * nw + s] + lambda, w.a[s * nw + s + 1]);
            let (a21, a22) = (w.a[(s + 1) * nw + s], w.a[(s + 1) * nw + s + 1] + lambda);
            let det = a11 * a22 - a12 * a21;
            let (r1, r2) = (y[s], y[s + 1]);
            y[s] = (a22 * r1 - a12 * r2) / det;
            y[s + 1] = (a11 * r2 - a21 * r1) / det;
        }
    }
}
