//! Structured covariance kernel for a vehicle block with several road
//! inputs (the blocks of the multi-wheel models, `model::wheels::modal`),
//! driven by a fixed, design-independent road realisation, with the
//! ISO 2631 Wk filter on one acceleration.
//!
//! The augmented state is `[x, r, x_w]` (vehicle block, road, Wk):
//!
//! ```text
//! x'   = A x + E r + B D w,        E = B C + e Wᵀ     (u = C r + D w)
//! r'   = F r + G w                  (F block lower triangular, fixed)
//! x_w' = A_w x_w + b_w (c·x + α W·r)
//! ```
//!
//! `u` are the block's wheel velocities, `w` unit white noise. The
//! rank-one terms in the road's warp row `W` appear where one state of the
//! block was eliminated with the warp invariant `g·x + W·r = 0` (a rigid
//! body on four wheels cannot take the road's warp; see `model::wheels`):
//! `x_k = −(Σ_{j≠k} g_j x_j + W·r)/g_k`, so `e = −A_{·k}/g_k` and
//! `α = −c_k/g_k`. Without the invariant `e = 0`, `α = 0`.
//!
//! Design-independent, once per road ([`FixedRoad::new`]): `P_rr`, the
//! products `H = C P_rr + D Gᵀ`, `D Dᵀ`, `W P_rr`, and the Wk coupling:
//! `P_wr` solves `A_w Y + Y Fᵀ + b_w y₀ᵀ = 0`, linear in the row
//! `y₀ = c X + α W P_rr`, so `Y Cᵀ` and `Y Wᵀ` are fixed linear maps of it.
//! Per design point, in this order:
//!
//! 1. `X = P_xr`: `A X + X Fᵀ + B H + e (W P_rr) = 0`, column block by
//!    column block of `F`, one shifted solve each with `A` in Hessenberg
//!    form (`covariance::shifted`);
//! 2. `P = P_xx`: `A P + P Aᵀ + E Xᵀ + X Eᵀ + B D Dᵀ Bᵀ = 0` by the
//!    certified general solver ([`LyapunovSolver`], which also decides
//!    stability), its residual checked;
//! 3. `Z = P_wx`: `A_w Z + Z Aᵀ + b_w (c P + α W Xᵀ) + Y Eᵀ = 0` by block
//!    rows of `A_w` (the same shifted solves), and `var(a_w) = 2 (L b_w)·(Z cᵀ + α Y Wᵀ)` with `L`
//!    the Wk observability Gramian (`P_ww` itself is never formed);
//! 4. the eliminated state's rows restored from `P`, `X` and `P_rr`.
//!
//! Every per-point array lives in a [`CoupledWork`]: a warm solve
//! allocates nothing.

use super::lyapunov::{LyapunovError, LyapunovSolver};
use super::shifted::{solve_sylvester, FixedFilter, Hessenberg};
use super::small::{resize, Scratch, MAX_N};
use super::structured::{diagonal_blocks, weighting_block, EnvironmentError, WeightingBlock};
use crate::linalg::solve_dense_in_place;
use crate::statespace::Siso;
use faer::{MatMut, MatRef};

/// Componentwise relative residual of the block's Lyapunov solve above
/// which the result is withheld (the caller takes the general route): a
/// guard against a failed solve. The solver's certificate bounds the
/// normwise residual (1e-13); per entry, entries that nearly cancel reach
/// a few 1e-11 on healthy solves (measured on the benchmark cases).
pub const MAX_BLOCK_RESIDUAL: f64 = 1e-8;

/// The road's warp row and its fixed products.
#[derive(Debug, Clone)]
struct Warp {
    /// `W` over the road states.
    row: Vec<f64>,
    /// `W P_rr`.
    omega: Vec<f64>,
    /// `W P_rr Wᵀ`.
    var: f64,
}

/// Wk with its fixed coupling to the road.
#[derive(Debug, Clone)]
struct Weighting {
    block: WeightingBlock,
    filter: FixedFilter,
    /// `Y⁽ʲ⁾ Cᵀ` for `y₀ = e_j`: index `(j nw + a) m + c`.
    gu: Vec<f64>,
    /// `Y⁽ʲ⁾ Wᵀ`: index `j nw + a` (empty without a warp row).
    gw: Vec<f64>,
}

/// The design-independent part of a block's augmented system.
#[derive(Debug, Clone)]
pub struct FixedRoad {
    nr: usize,
    m: usize,
    /// `F` (block lower triangular) with its blocks' shifts.
    filter: FixedFilter,
    /// `C` row-major m×nr.
    cu: Vec<f64>,
    /// `H = C P_rr + D Gᵀ`, row-major m×nr.
    h: Vec<f64>,
    /// `D Dᵀ`, row-major m×m.
    dd: Vec<f64>,
    warp: Option<Warp>,
    wk: Option<Weighting>,
    quasi: Option<QuasiStatic>,
}

/// The quasi-static term of a road fit's low-frequency deficit: the
/// road-velocity variance `deficit` the fit misses, per unit process, at
/// zero frequency: the block's response to a constant unit velocity of
/// each process (the Padé block holding the lag `τ u` a delay leaves).
#[derive(Debug, Clone)]
struct QuasiStatic {
    deficit: f64,
    /// Per process: the wheel velocities `C r₀ + D` (m) and the warp
    /// `W r₀` at zero frequency, `r₀ = −F⁻¹ G` of the unit realisation.
    wheels: Vec<f64>,
    warp: Vec<f64>,
}

/// A row-major copy of `a`.
fn row_major(a: MatRef<'_, f64>) -> Vec<f64> {
    let (r, c) = (a.nrows(), a.ncols());
    (0..r * c).map(|k| a[(k / c, k % c)]).collect()
}

/// `A₁ Y + Y A₂ᵀ + C = 0` for block lower-triangular `A₁` (n₁, blocks
/// `b1`) and `A₂` (n₂, `b2`), row-major, by block substitution: block
/// (I, J) needs only blocks above it in its column and left of it in its
/// row. Y is row-major n₁×n₂. For the fixed filters, once per road.
fn block_lower_sylvester(
    a1: &[f64],
    b1: &[(usize, usize)],
    a2: &[f64],
    b2: &[(usize, usize)],
    c: &[f64],
) -> Vec<f64> {
    let n1: usize = b1.iter().map(|b| b.1).sum();
    let n2: usize = b2.iter().map(|b| b.1).sum();
    let mut y = vec![0.0; n1 * n2];
    for &(i0, si) in b1 {
        for &(j0, sj) in b2 {
            let unknowns = si * sj;
            let mut m = [0.0; 16];
            let mut rhs = [0.0; 4];
            for a in 0..si {
                for b in 0..sj {
                    let (i, j) = (i0 + a, j0 + b);
                    let mut r = -c[i * n2 + j];
                    for k in 0..i0 {
                        r -= a1[i * n1 + k] * y[k * n2 + j];
                    }
                    for k in 0..j0 {
                        r -= y[i * n2 + k] * a2[j * n2 + k];
                    }
                    let eq = a * sj + b;
                    rhs[eq] = r;
                    for cc in 0..si {
                        m[eq * unknowns + cc * sj + b] += a1[i * n1 + i0 + cc];
                    }
                    for d in 0..sj {
                        m[eq * unknowns + a * sj + d] += a2[j * n2 + j0 + d];
                    }
                }
            }
            solve_dense_in_place(
                &mut m[..unknowns * unknowns],
                &mut rhs[..unknowns],
                unknowns,
            );
            for a in 0..si {
                for b in 0..sj {
                    y[(i0 + a) * n2 + j0 + b] = rhs[a * sj + b];
                }
            }
        }
    }
    y
}

impl FixedRoad {
    /// Precomputes a block's road: `r' = F r + G w`, wheel velocities
    /// `u = C r + D w` (`cu`, `du`), the warp row `W` over the road states
    /// where the block has the warp invariant, and Wk if `weighting`.
    pub fn new(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        cu: MatRef<'_, f64>,
        du: MatRef<'_, f64>,
        warp: Option<&[f64]>,
        weighting: Option<&Siso>,
    ) -> Result<FixedRoad, EnvironmentError> {
        let (nr, m, p) = (f.nrows(), cu.nrows(), g.ncols());
        let blocks = diagonal_blocks(&f.to_owned()).ok_or(EnvironmentError::RoadNotTriangular)?;
        let fr = row_major(f);
        if !blocks_stable(&fr, nr, &blocks) {
            return Err(EnvironmentError::RoadNotStable);
        }
        let gg: Vec<f64> = (0..nr * nr)
            .map(|k| (0..p).map(|q| g[(k / nr, q)] * g[(k % nr, q)]).sum())
            .collect();
        let prr = block_lower_sylvester(&fr, &blocks, &fr, &blocks, &gg);
        let cu_rm = row_major(cu);
        let h = (0..m * nr)
            .map(|k| {
                let (c, j) = (k / nr, k % nr);
                let cp: f64 = (0..nr).map(|l| cu_rm[c * nr + l] * prr[l * nr + j]).sum();
                cp + (0..p).map(|q| du[(c, q)] * g[(j, q)]).sum::<f64>()
            })
            .collect();
        let dd = (0..m * m)
            .map(|k| (0..p).map(|q| du[(k / m, q)] * du[(k % m, q)]).sum())
            .collect();
        let warp = warp.map(|row| {
            let omega: Vec<f64> = (0..nr)
                .map(|j| (0..nr).map(|l| row[l] * prr[l * nr + j]).sum())
                .collect();
            let var = omega.iter().zip(row).map(|(o, w)| o * w).sum();
            Warp {
                row: row.to_vec(),
                omega,
                var,
            }
        });
        let mut road = FixedRoad {
            nr,
            m,
            filter: FixedFilter::new(fr, blocks),
            cu: cu_rm,
            h,
            dd,
            warp,
            wk: None,
            quasi: None,
        };
        if let Some(w) = weighting {
            road.wk = Some(road.weighting(weighting_block(w)?));
        }
        Ok(road)
    }

    /// Wk's fixed coupling to this road (see the module docs).
    fn weighting(&self, block: WeightingBlock) -> Weighting {
        let (nr, m, nw) = (self.nr, self.m, block.n);
        let mut gu = vec![0.0; nr * nw * m];
        let mut gw = vec![0.0; if self.warp.is_some() { nr * nw } else { 0 }];
        for j in 0..nr {
            let c: Vec<f64> = (0..nw * nr)
                .map(|k| if k % nr == j { block.b[k / nr] } else { 0.0 })
                .collect();
            let y = block_lower_sylvester(
                &block.a,
                &block.blocks,
                self.filter.matrix(),
                self.filter.blocks(),
                &c,
            );
            for a in 0..nw {
                for cc in 0..m {
                    gu[(j * nw + a) * m + cc] =
                        (0..nr).map(|l| y[a * nr + l] * self.cu[cc * nr + l]).sum();
                }
                if let Some(w) = &self.warp {
                    gw[j * nw + a] = (0..nr).map(|l| y[a * nr + l] * w.row[l]).sum();
                }
            }
        }
        let filter = FixedFilter::new(block.a.clone(), block.blocks.clone());
        Weighting {
            block,
            filter,
            gu,
            gw,
        }
    }

    /// Adds the quasi-static term of a low-frequency deficit `deficit`
    /// ((m/s)² per process) with the unit-velocity realisation
    /// `f, g, cu, du` and its warp row (see [`QuasiStatic`]).
    pub fn with_quasi_static(
        mut self,
        deficit: f64,
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        cu: MatRef<'_, f64>,
        du: MatRef<'_, f64>,
        warp: Option<&[f64]>,
    ) -> FixedRoad {
        let (nr, p, m) = (f.nrows(), g.ncols(), cu.nrows());
        // r₀ = −F⁻¹ G, column by column.
        let mut wheels = vec![0.0; p * m];
        let mut held = vec![0.0; p];
        for q in 0..p {
            let mut fm = row_major(f);
            let mut r: Vec<f64> = (0..nr).map(|i| -g[(i, q)]).collect();
            if nr > 0 {
                solve_dense_in_place(&mut fm, &mut r, nr);
            }
            for c in 0..m {
                wheels[q * m + c] = (0..nr).map(|j| cu[(c, j)] * r[j]).sum::<f64>() + du[(c, q)];
            }
            if let Some(w) = warp {
                held[q] = (0..nr).map(|j| w[j] * r[j]).sum();
            }
        }
        self.quasi = Some(QuasiStatic {
            deficit,
            wheels,
            warp: held,
        });
        self
    }
}

/// Whether every diagonal block of the block lower-triangular `f` has its
/// eigenvalues in the open left half-plane.
fn blocks_stable(f: &[f64], n: usize, blocks: &[(usize, usize)]) -> bool {
    blocks.iter().all(|&(s, size)| {
        let a = |i: usize, j: usize| f[(s + i) * n + s + j];
        if size == 1 {
            a(0, 0) < 0.0
        } else {
            let trace = a(0, 0) + a(1, 1);
            let det = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
            trace < 0.0 && det > 0.0
        }
    })
}

/// One block of a multi-wheel model at a design point (row-major, over
/// the block's states before any elimination).
#[derive(Debug, Clone, Copy)]
pub struct BlockSystem<'a> {
    /// `A`, n×n.
    pub a: &'a [f64],
    /// Wheel-velocity input matrix `B`, n×m.
    pub b: &'a [f64],
    /// The acceleration Wk weights, a row over the states.
    pub accel: &'a [f64],
    /// The warp invariant `g` over the states and the state it eliminates.
    pub warp: Option<(&'a [f64], usize)>,
}

/// Why a block was not solved.
#[derive(Debug, Clone, PartialEq)]
pub enum BlockFailure {
    /// `A` (after the elimination) is not Hurwitz, or the solver failed.
    Lyapunov(LyapunovError),
    /// The Lyapunov solve's residual exceeds [`MAX_BLOCK_RESIDUAL`].
    Inaccurate(f64),
}

/// The block's state covariance and its share of the Wk variance.
#[derive(Debug, Clone, Default)]
pub struct BlockSolution {
    /// Covariance of the block's states (all of them), row-major.
    pub p: Vec<f64>,
    /// Its contribution to `var(a_w)`, (m/s²)²; NaN without Wk.
    pub a_w_var: f64,
}

/// Work arrays of [`solve_block`]; sized on first use.
#[derive(Debug, Clone, Default)]
pub struct CoupledWork {
    /// Reduced `A` (n×n), `B` (n×m), `c`, `e`, and the elimination `t`.
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    e: Vec<f64>,
    t: Vec<f64>,
    /// `X` column-major n×nr; the right-hand sides, the same shape.
    x: Vec<f64>,
    rhs: Vec<f64>,
    /// `Q` and `P`, row-major n×n.
    q: Vec<f64>,
    p: Vec<f64>,
    /// `C Xᵀ` (m×n), `W Xᵀ` (n).
    k: Vec<f64>,
    kappa: Vec<f64>,
    /// `Z̃ᵀ` column-major n×nw (first `X̃`) and its right-hand side.
    z: Vec<f64>,
    rz: Vec<f64>,
    dense: Scratch,
    /// Lyapunov solvers by block size.
    solvers: Vec<LyapunovSolver>,
    /// `A = Q H Qᵀ`, and `Qᵀ B` (n×m row-major), `Qᵀ e`, `Qᵀ c`, a vector.
    hess: Hessenberg,
    bt: Vec<f64>,
    et: Vec<f64>,
    ct: Vec<f64>,
    v: Vec<f64>,
}

impl CoupledWork {
    fn reserve(&mut self, n: usize, m: usize, nr: usize, nw: usize) {
        for (v, len) in [
            (&mut self.a, n * n),
            (&mut self.b, n * m),
            (&mut self.c, n),
            (&mut self.e, n),
            (&mut self.t, n),
            (&mut self.x, n * nr),
            (&mut self.rhs, n * nr.max(nw).max(1)),
            (&mut self.q, n * n),
            (&mut self.p, n * n),
            (&mut self.k, m * n),
            (&mut self.kappa, n),
            (&mut self.z, n * nw.max(nr)),
            (&mut self.rz, n * nw),
            (&mut self.bt, n * m),
            (&mut self.et, n),
            (&mut self.ct, n),
            (&mut self.v, n),
        ] {
            resize(v, len);
        }
        self.dense.reserve(n, 2 * n);
    }
}

impl CoupledWork {
    /// The Hessenberg form of the reduced `A`, and `Qᵀ B`, `Qᵀ e`, `Qᵀ c`.
    fn transform(&mut self, n: usize, m: usize) {
        self.hess.reduce(&self.a, n);
        for c in 0..m {
            for i in 0..n {
                self.v[i] = self.b[i * m + c];
            }
            self.hess.to_basis(&self.v, &mut self.rhs);
            for i in 0..n {
                self.bt[i * m + c] = self.rhs[i];
            }
        }
        self.hess.to_basis(&self.e, &mut self.et);
        self.hess.to_basis(&self.c, &mut self.ct);
    }

    /// `A P + P Aᵀ + Q = 0` for the reduced `A` and `Q` in `ws`, into
    /// `ws.p` (P is symmetric: its row- and column-major forms agree).
    fn lyapunov(&mut self, n: usize) -> Result<(), LyapunovError> {
        let slot = match self.solvers.iter().position(|s| s.dim() == n) {
            Some(k) => k,
            None => {
                self.solvers.push(LyapunovSolver::new(n));
                self.solvers.len() - 1
            }
        };
        let a = MatRef::from_row_major_slice(&self.a[..n * n], n, n);
        let q = MatRef::from_row_major_slice(&self.q[..n * n], n, n);
        let x = MatMut::from_column_major_slice_mut(&mut self.p[..n * n], n, n);
        self.solvers[slot].solve(a, q, x)
    }
}

/// Solves the block's covariance (see the module docs) into `out`.
pub fn solve_block(
    road: &FixedRoad,
    sys: &BlockSystem<'_>,
    ws: &mut CoupledWork,
    out: &mut BlockSolution,
) -> Result<(), BlockFailure> {
    let full = sys.accel.len();
    let n = full - usize::from(sys.warp.is_some());
    debug_assert!(n <= MAX_N && sys.b.len() == full * road.m);
    let nw = road.wk.as_ref().map_or(0, |w| w.block.n);
    ws.reserve(n, road.m, road.nr, nw);
    let alpha = reduce(sys, road.m, ws);
    ws.transform(n, road.m);
    solve_cross(road, n, ws);
    lyapunov_rhs(road, n, ws);
    ws.lyapunov(n).map_err(BlockFailure::Lyapunov)?;
    let residual = residual(&ws.a[..n * n], &ws.p[..n * n], &ws.q[..n * n], n);
    if residual > MAX_BLOCK_RESIDUAL {
        return Err(BlockFailure::Inaccurate(residual));
    }
    out.a_w_var = match &road.wk {
        Some(w) => weighted_variance(road, w, n, alpha, ws),
        None => f64::NAN,
    };
    expand(road, sys, n, ws, out);
    if let Some(q) = &road.quasi {
        add_quasi_static(q, sys, road.m, n, ws, out);
    }
    Ok(())
}

/// Adds `deficit · x xᵀ` per process to `out.p`, `x` the block's
/// zero-frequency response to the process's unit velocity:
/// `A x = −(B u₀ + e W r₀)` in the reduced states, the eliminated state
/// restored from the invariant.
fn add_quasi_static(
    q: &QuasiStatic,
    sys: &BlockSystem<'_>,
    m: usize,
    n: usize,
    ws: &mut CoupledWork,
    out: &mut BlockSolution,
) {
    let full = sys.accel.len();
    for (p, u) in q.wheels.chunks_exact(m).enumerate() {
        for i in 0..n {
            ws.v[i] = -((0..m).map(|c| ws.b[i * m + c] * u[c]).sum::<f64>() + ws.e[i] * q.warp[p]);
        }
        ws.hess.solve_shifted(0.0, &mut ws.v[..n], &mut ws.dense);
        let mut x = [0.0; MAX_N];
        match sys.warp {
            Some((g, k)) => {
                let kept = |i: usize| if i < k { i } else { i + 1 };
                let mut xk = -q.warp[p] / g[k];
                for j in 0..n {
                    x[kept(j)] = ws.v[j];
                    xk += ws.t[j] * ws.v[j];
                }
                x[k] = xk;
            }
            None => x[..n].copy_from_slice(&ws.v[..n]),
        }
        for i in 0..full {
            for j in 0..full {
                out.p[i * full + j] += x[i] * x[j] * q.deficit;
            }
        }
    }
}

/// The reduced `A`, `B`, `c`, `e` into `ws` (the warp state eliminated, if
/// any); returns `α`.
fn reduce(sys: &BlockSystem<'_>, m: usize, ws: &mut CoupledWork) -> f64 {
    let full = sys.accel.len();
    let Some((g, k)) = sys.warp else {
        ws.a[..full * full].copy_from_slice(sys.a);
        ws.b[..full * m].copy_from_slice(sys.b);
        ws.c[..full].copy_from_slice(sys.accel);
        ws.e[..full].fill(0.0);
        return 0.0;
    };
    let n = full - 1;
    let kept = |i: usize| if i < k { i } else { i + 1 };
    for j in 0..n {
        ws.t[j] = -g[kept(j)] / g[k];
    }
    for i in 0..n {
        let row = &sys.a[kept(i) * full..(kept(i) + 1) * full];
        for j in 0..n {
            ws.a[i * n + j] = row[kept(j)] + row[k] * ws.t[j];
        }
        ws.b[i * m..(i + 1) * m].copy_from_slice(&sys.b[kept(i) * m..(kept(i) + 1) * m]);
        ws.e[i] = -row[k] / g[k];
        ws.c[i] = sys.accel[kept(i)] + sys.accel[k] * ws.t[i];
    }
    -sys.accel[k] / g[k]
}

/// Step 1: `X` into `ws.x` (solved in the Hessenberg basis: `C̃ = Qᵀ C`
/// from `Qᵀ B` and `Qᵀ e`, then `X = Q X̃`), then `K = C Xᵀ` and
/// `κ = W Xᵀ`.
fn solve_cross(road: &FixedRoad, n: usize, ws: &mut CoupledWork) {
    let (m, nr) = (road.m, road.nr);
    for j in 0..nr {
        for i in 0..n {
            let mut v: f64 = (0..m).map(|c| ws.bt[i * m + c] * road.h[c * nr + j]).sum();
            if let Some(w) = &road.warp {
                v += ws.et[i] * w.omega[j];
            }
            ws.rhs[j * n + i] = v;
        }
    }
    solve_sylvester(
        &ws.hess,
        &road.filter,
        &mut ws.rhs,
        &mut ws.z,
        &mut ws.dense,
    );
    for j in 0..nr {
        ws.hess
            .from_basis(&ws.z[j * n..(j + 1) * n], &mut ws.x[j * n..(j + 1) * n]);
    }
    for c in 0..m {
        for i in 0..n {
            ws.k[c * n + i] = (0..nr).map(|j| road.cu[c * nr + j] * ws.x[j * n + i]).sum();
        }
    }
    for i in 0..n {
        ws.kappa[i] = match &road.warp {
            Some(w) => (0..nr).map(|j| w.row[j] * ws.x[j * n + i]).sum(),
            None => 0.0,
        };
    }
}

/// Step 3's right-hand side `Q = B K + Kᵀ Bᵀ + e κᵀ + κ eᵀ + B D Dᵀ Bᵀ`
/// into `ws.q`.
fn lyapunov_rhs(road: &FixedRoad, n: usize, ws: &mut CoupledWork) {
    let m = road.m;
    let mut bdd = [0.0; MAX_N * 4];
    for i in 0..n {
        for c in 0..m {
            bdd[i * m + c] = (0..m).map(|d| ws.b[i * m + d] * road.dd[d * m + c]).sum();
        }
    }
    for i in 0..n {
        for j in i..n {
            let mut v = ws.e[i] * ws.kappa[j] + ws.kappa[i] * ws.e[j];
            for c in 0..m {
                v += ws.b[i * m + c] * ws.k[c * n + j]
                    + ws.k[c * n + i] * ws.b[j * m + c]
                    + bdd[i * m + c] * ws.b[j * m + c];
            }
            ws.q[i * n + j] = v;
            ws.q[j * n + i] = v;
        }
    }
}

/// Largest componentwise relative residual of `A P + P Aᵀ + Q = 0`.
fn residual(a: &[f64], p: &[f64], q: &[f64], n: usize) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in i..n {
            let (mut r, mut scale) = (q[i * n + j], q[i * n + j].abs());
            for k in 0..n {
                let (u, v) = (a[i * n + k] * p[k * n + j], p[i * n + k] * a[j * n + k]);
                r += u + v;
                scale += u.abs() + v.abs();
            }
            if scale > 0.0 {
                worst = worst.max(r.abs() / scale);
            }
        }
    }
    worst
}

/// Step 4: the block's share of `var(a_w)`.
fn weighted_variance(
    road: &FixedRoad,
    w: &Weighting,
    n: usize,
    alpha: f64,
    ws: &mut CoupledWork,
) -> f64 {
    let (m, nr, nw) = (road.m, road.nr, w.block.n);
    // y₀ = c X + α W P_rr, then Y Cᵀ and Y Wᵀ.
    let mut ycu = [0.0; 16 * 4];
    let mut yw = [0.0; 16];
    for j in 0..nr {
        let mut y0: f64 = (0..n).map(|i| ws.c[i] * ws.x[j * n + i]).sum();
        if let Some(wp) = &road.warp {
            y0 += alpha * wp.omega[j];
        }
        for a in 0..nw {
            for c in 0..m {
                ycu[a * m + c] += y0 * w.gu[(j * nw + a) * m + c];
            }
            if !w.gw.is_empty() {
                yw[a] += y0 * w.gw[j * nw + a];
            }
        }
    }
    // Rᵀ in the Hessenberg basis, column a:
    // b_w,a Qᵀ(P cᵀ + α κ) + (Qᵀ B)(Y Cᵀ)_aᵀ + (Y Wᵀ)_a Qᵀ e.
    for i in 0..n {
        ws.v[i] = (0..n).map(|j| ws.p[i * n + j] * ws.c[j]).sum::<f64>() + alpha * ws.kappa[i];
    }
    ws.hess.to_basis(&ws.v, &mut ws.rhs);
    for i in 0..n {
        for a in 0..nw {
            let by: f64 = (0..m).map(|c| ws.bt[i * m + c] * ycu[a * m + c]).sum();
            ws.rz[a * n + i] = w.block.b[a] * ws.rhs[i] + by + yw[a] * ws.et[i];
        }
    }
    // H Z̃ᵀ + Z̃ᵀ A_wᵀ + R̃ᵀ = 0; Z cᵀ = Z̃ (Qᵀ c).
    solve_sylvester(&ws.hess, &w.filter, &mut ws.rz, &mut ws.z, &mut ws.dense);
    2.0 * (0..nw)
        .map(|a| {
            let zc: f64 = (0..n).map(|i| ws.z[a * n + i] * ws.ct[i]).sum();
            w.block.lb[a] * (zc + alpha * yw[a])
        })
        .sum::<f64>()
}

/// Step 5: the covariance of all the block's states into `out.p`.
fn expand(
    road: &FixedRoad,
    sys: &BlockSystem<'_>,
    n: usize,
    ws: &CoupledWork,
    out: &mut BlockSolution,
) {
    let full = sys.accel.len();
    out.p.clear();
    out.p.resize(full * full, 0.0);
    let Some((g, k)) = sys.warp else {
        out.p.copy_from_slice(&ws.p[..n * n]);
        return;
    };
    let kept = |i: usize| if i < k { i } else { i + 1 };
    let var_w = road.warp.as_ref().map_or(0.0, |w| w.var);
    // x_k = t·x − (W r)/g_k: cov(x_k, x_j) = (P t)_j − κ_j/g_k.
    let mut tpt = 0.0;
    let mut tkappa = 0.0;
    for j in 0..n {
        let pt: f64 = (0..n).map(|l| ws.p[j * n + l] * ws.t[l]).sum();
        let cross = pt - ws.kappa[j] / g[k];
        out.p[k * full + kept(j)] = cross;
        out.p[kept(j) * full + k] = cross;
        tpt += ws.t[j] * pt;
        tkappa += ws.t[j] * ws.kappa[j];
        for i in 0..n {
            out.p[kept(i) * full + kept(j)] = ws.p[i * n + j];
        }
    }
    out.p[k * full + k] = tpt - 2.0 * tkappa / g[k] + var_w / (g[k] * g[k]);
}
