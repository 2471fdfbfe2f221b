//! The general dense route of the multi-wheel models on a random road: the
//! augmented system `[x_v, r, x_wk]` of the vehicle, its road realisation
//! and Wk, the warp invariant eliminated, one Lyapunov solve, and the
//! quasi-static term of the road fit's low-frequency deficit.
//!
//! Everything but the vehicle's own rows depends only on the road and the
//! wheel geometry: [`DenseRoute`] (one per thread, in the evaluator) keeps
//! it per (wheels, road, Wk) key — the realisation with its Padé roots and
//! road-filter fit, the deficit, the road and Wk blocks of the augmented
//! system, the warp elimination map — with the solver and the work arrays,
//! so that a design point writes its vehicle rows and solves. The
//! arithmetic is the one-shot route's, operation for operation.

use super::{
    fit_deficit, realise, realise_track, unit_track, vehicle_warp, Kept, Realisation, Wheels,
};
use crate::covariance::lyapunov::{LyapunovError, LyapunovSolver};
use crate::model::{OutputSet, VehicleSystem};
use crate::response::{evaluate_columns, Covariance, Evaluation};
use crate::road::RandomRoad;
use crate::statespace::Siso;
use crate::weighting::wk_filter;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

/// The augmented system of a multi-wheel model on its road, with the warp
/// invariant eliminated: states `[x_v, r, x_wk]` (less one), `A`, the
/// noise input `G` (unit white noise per track process) and the map `T`
/// back to the full states; `n` vehicle, `nr` road and `nw` Wk states.
pub struct Augmented {
    pub a: Mat<f64>,
    pub g: Mat<f64>,
    pub t: Mat<f64>,
    pub n: usize,
    pub nr: usize,
    pub nw: usize,
}

/// Builds the [`Augmented`] system (the caller checks the refusals).
pub fn augmented(
    wheels: &Wheels,
    sys: &VehicleSystem,
    road: &RandomRoad,
    weighted: bool,
) -> Augmented {
    let mut s = Skeleton::new(wheels, sys, realise(wheels, road), weighted);
    s.load(sys);
    let big = s.a.nrows();
    let (a, g) = s.reduced();
    Augmented {
        a: a.to_owned(),
        g: g.to_owned(),
        t: s.reduction
            .as_ref()
            .map_or_else(|| Mat::identity(big, big), |r| r.t.clone()),
        n: s.n,
        nr: s.nr,
        nw: s.nw,
    }
}

/// The augmented system of one realisation: the design-independent blocks
/// (road, Wk's own dynamics, zeros) filled once, the vehicle rows
/// rewritten per design point by [`Skeleton::load`].
#[derive(Debug)]
struct Skeleton {
    r: Realisation,
    wk: Option<Siso>,
    n: usize,
    nr: usize,
    nw: usize,
    /// Full `A` and `G` over `[x_v, r, x_wk]`.
    a: Mat<f64>,
    g: Mat<f64>,
    /// The warp elimination (full car) and its reduced `A_r`, `G_r`.
    reduction: Option<Reduction>,
    ar: Mat<f64>,
    gr: Mat<f64>,
}

impl Skeleton {
    /// The skeleton of `r` for a model shaped like `sys` (n states).
    fn new(wheels: &Wheels, sys: &VehicleSystem, r: Realisation, weighted: bool) -> Skeleton {
        let n = sys.order();
        let nr = r.a.nrows();
        let wk = weighted.then(wk_filter);
        let nw = wk.as_ref().map_or(0, Siso::order);
        let big = n + nr + nw;
        let processes = r.g.ncols();
        let mut a = Mat::zeros(big, big);
        let mut g = Mat::zeros(big, processes);
        for i in 0..nr {
            for j in 0..nr {
                a[(n + i, n + j)] = r.a[(i, j)];
            }
            for k in 0..processes {
                g[(n + i, k)] = r.g[(i, k)];
            }
        }
        if let Some(w) = &wk {
            let o = n + nr;
            for i in 0..nw {
                for j in 0..nw {
                    a[(o + i, o + j)] = w.a[(i, j)];
                }
            }
        }
        let reduction = vehicle_warp(wheels, n).map(|gv| {
            let mut h = vec![0.0; big];
            h[..n].copy_from_slice(&gv);
            if let Some(row) = &r.warp {
                h[n..n + nr].copy_from_slice(row);
            }
            // Eliminate the front-left tire deflection.
            Reduction::new(&h, 4)
        });
        Skeleton {
            r,
            wk,
            n,
            nr,
            nw,
            a,
            g,
            reduction,
            ar: Mat::zeros(0, 0),
            gr: Mat::zeros(0, 0),
        }
    }

    /// Writes the design's rows: the vehicle's `A`, its inputs through the
    /// road (`B C_u`, `B D_u`) and Wk's input, the body acceleration.
    fn load(&mut self, sys: &VehicleSystem) {
        let (n, m, nr) = (self.n, sys.inputs, self.nr);
        let r = &self.r;
        for i in 0..n {
            for j in 0..n {
                self.a[(i, j)] = sys.a(i, j);
            }
            for j in 0..nr {
                self.a[(i, n + j)] = (0..m).map(|c| sys.b(i, c) * r.cu[(c, j)]).sum();
            }
            for k in 0..r.g.ncols() {
                self.g[(i, k)] = (0..m).map(|c| sys.b(i, c) * r.du[(c, k)]).sum();
            }
        }
        if let Some(w) = &self.wk {
            let o = n + nr;
            let acc = sys.state_signal(0);
            for i in 0..self.nw {
                for (j, aj) in acc.iter().enumerate() {
                    self.a[(o + i, j)] = w.b[i] * aj;
                }
            }
        }
    }

    /// `A` and `G` with the warp invariant eliminated (as loaded).
    fn reduced(&mut self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        match &mut self.reduction {
            Some(red) => {
                red.apply(self.a.as_ref(), self.g.as_ref(), &mut self.ar, &mut self.gr);
                (self.ar.as_ref(), self.gr.as_ref())
            }
            None => (self.a.as_ref(), self.g.as_ref()),
        }
    }

    /// `T X` into `out`: reduced states back to the full ones.
    fn expand(&self, x: MatRef<'_, f64>, out: &mut Mat<f64>) {
        match &self.reduction {
            Some(red) => product(out, red.t.as_ref(), x),
            None => {
                resize(out, x.nrows(), x.ncols());
                out.copy_from(x);
            }
        }
    }
}

/// Eliminates state `k` with the invariant `h·x = 0`: `x = T x_r`,
/// `A_r = S A T`, `G_r = S G` (`S` drops row `k`).
#[derive(Debug)]
pub(super) struct Reduction {
    keep: Vec<usize>,
    t: Mat<f64>,
    /// `A T`.
    at: Mat<f64>,
}

impl Reduction {
    pub(super) fn new(h: &[f64], k: usize) -> Reduction {
        let n = h.len();
        let keep: Vec<usize> = (0..n).filter(|&i| i != k).collect();
        let t = Mat::from_fn(n, n - 1, |i, j| {
            if i == k {
                -h[keep[j]] / h[k]
            } else if i == keep[j] {
                1.0
            } else {
                0.0
            }
        });
        Reduction {
            keep,
            t,
            at: Mat::zeros(0, 0),
        }
    }

    /// `A_r` and `G_r` of `a` and `g` into `ar` and `gr`.
    pub(super) fn apply(
        &mut self,
        a: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        ar: &mut Mat<f64>,
        gr: &mut Mat<f64>,
    ) {
        product(&mut self.at, a, self.t.as_ref());
        let m = self.keep.len();
        resize(ar, m, m);
        resize(gr, m, g.ncols());
        for (i, &k) in self.keep.iter().enumerate() {
            for j in 0..m {
                ar[(i, j)] = self.at[(k, j)];
            }
            for j in 0..g.ncols() {
                gr[(i, j)] = g[(k, j)];
            }
        }
    }
}

/// `out = l r` (faer, sequential: the parallelism is across points).
fn product(out: &mut Mat<f64>, l: MatRef<'_, f64>, r: MatRef<'_, f64>) {
    resize(out, l.nrows(), r.ncols());
    matmul(out.as_mut(), Accum::Replace, l, r, 1.0, Par::Seq);
}

/// `m` as a `rows × cols` matrix (reallocated only when the shape changes;
/// the contents are the caller's to write).
fn resize(m: &mut Mat<f64>, rows: usize, cols: usize) {
    if m.nrows() != rows || m.ncols() != cols {
        *m = Mat::zeros(rows, cols);
    }
}

/// The design-independent part of one (wheels, road, Wk) key.
#[derive(Debug)]
struct Prepared {
    main: Skeleton,
    /// The road-velocity variance the fit misses and the skeleton of its
    /// quasi-static response (unit track processes, no Wk), where it is
    /// not zero.
    quasi: Option<(f64, Skeleton)>,
}

impl Prepared {
    fn new(wheels: &Wheels, sys: &VehicleSystem, road: &RandomRoad, weighted: bool) -> Prepared {
        let main = Skeleton::new(wheels, sys, realise(wheels, road), weighted);
        let deficit = fit_deficit(road);
        let quasi = (deficit != 0.0).then(|| {
            let r = realise_track(wheels, &unit_track(), road.speed, true);
            (deficit, Skeleton::new(wheels, sys, r, false))
        });
        Prepared { main, quasi }
    }
}

/// Work arrays of the per-point solve.
#[derive(Debug)]
struct Workspace {
    solver: Option<LyapunovSolver>,
    q: Mat<f64>,
    /// The covariance of the reduced states, then `T P_r`.
    pr: Mat<f64>,
    tp: Mat<f64>,
    /// The covariance of the full states.
    p: Mat<f64>,
    p_vv: Vec<f64>,
}

impl Default for Workspace {
    fn default() -> Self {
        let empty = || Mat::zeros(0, 0);
        Workspace {
            solver: None,
            q: empty(),
            pr: empty(),
            tp: empty(),
            p: empty(),
            p_vv: Vec::new(),
        }
    }
}

impl Workspace {
    /// Solves `A_r P_r + P_r A_rᵀ + G_r G_rᵀ = 0` of the loaded skeleton
    /// and maps `P_r` back to the full states (`P = T P_r Tᵀ` in `self.p`).
    fn covariance(&mut self, s: &mut Skeleton) -> Result<(), Evaluation> {
        let (a, g) = s.reduced();
        let dim = a.nrows();
        product(&mut self.q, g, g.transpose());
        if self.solver.as_ref().is_none_or(|v| v.dim() != dim) {
            self.solver = Some(LyapunovSolver::new(dim));
        }
        let solver = self.solver.as_mut().expect("solver");
        resize(&mut self.pr, dim, dim);
        match solver.solve(a, self.q.as_ref(), self.pr.as_mut()) {
            Ok(()) => {}
            Err(LyapunovError::NotStable { .. }) => return Err(Evaluation::Unstable),
            Err(e) => return Err(Evaluation::Invalid(e.to_string())),
        }
        match &s.reduction {
            Some(red) => {
                product(&mut self.tp, red.t.as_ref(), self.pr.as_ref());
                product(&mut self.p, self.tp.as_ref(), red.t.transpose());
            }
            None => {
                resize(&mut self.p, dim, dim);
                self.p.copy_from(&self.pr);
            }
        }
        Ok(())
    }

    /// The vehicle block of `self.p`, row-major, into `self.p_vv`.
    fn vehicle_block(&mut self, n: usize) {
        self.p_vv.clear();
        self.p_vv.extend((0..n * n).map(|k| self.p[(k / n, k % n)]));
    }

    /// Adds the quasi-static response `x xᵀ · deficit` of each track
    /// process to `self.p_vv`: the DC response of the vehicle with its
    /// delay blocks (the Padé block holds the warp `τ u` a delay leaves at
    /// zero frequency), with the warp invariant removed.
    fn add_quasi_static(&mut self, s: &mut Skeleton, sys: &VehicleSystem, deficit: f64) {
        s.load(sys);
        let (a, g) = s.reduced();
        let x = faer::linalg::solvers::Solve::solve(&a.partial_piv_lu(), g);
        s.expand(x.as_ref(), &mut self.tp);
        let n = s.n;
        for k in 0..self.tp.ncols() {
            let x = |i: usize| -self.tp[(i, k)];
            for i in 0..n {
                for j in 0..n {
                    self.p_vv[i * n + j] += x(i) * x(j) * deficit;
                }
            }
        }
    }
}

/// The Wk-weighted acceleration variance from the full covariance `p`
/// (NaN without Wk).
fn wk_variance(s: &Skeleton, p: &Mat<f64>) -> f64 {
    let Some(w) = &s.wk else {
        return f64::NAN;
    };
    let o = s.n + s.nr;
    (0..s.nw)
        .map(|i| {
            (0..s.nw)
                .map(|j| w.c[i] * p[(o + i, o + j)] * w.c[j])
                .sum::<f64>()
        })
        .sum()
}

/// The dense route's per-thread state: the prepared keys seen most
/// recently and the work arrays (see the module docs).
#[derive(Debug, Default)]
pub struct DenseRoute {
    prepared: Kept<Prepared>,
    ws: Workspace,
}

impl DenseRoute {
    /// Stationary random-road outputs of a multi-wheel model (`sys`, its
    /// state space, with wheels `wheels`) on `road`, with Wk if
    /// `weighted`. The caller has refused the roads it cannot evaluate
    /// (the warp and delay refusals).
    pub fn random_response(
        &mut self,
        wheels: &Wheels,
        sys: &VehicleSystem,
        columns: OutputSet,
        road: &RandomRoad,
        weighted: bool,
    ) -> Evaluation {
        let Prepared { main, quasi } =
            self.prepared.get_or_make(wheels, sys, road, weighted, || {
                Prepared::new(wheels, sys, road, weighted)
            });
        let ws = &mut self.ws;
        main.load(sys);
        if let Err(e) = ws.covariance(main) {
            return e;
        }
        let n = main.n;
        ws.vehicle_block(n);
        if let Some((deficit, s)) = quasi {
            ws.add_quasi_static(s, sys, *deficit);
        }
        let a_w_var = wk_variance(main, &ws.p);
        let moments = Covariance {
            p: &ws.p_vv,
            dim: n,
            stride: sys.extended(),
            a_w_rms: if a_w_var.is_nan() {
                f64::NAN
            } else {
                a_w_var.max(0.0).sqrt()
            },
        };
        evaluate_columns(sys, columns, &moments)
    }
}
