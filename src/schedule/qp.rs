//! The refinement QP (clarabel) that makes a schedule smooth, bounded
//! and rate-limited, with a KKT polish of its solution.

use super::spec::sig;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// The refinement QP of one (speed, road) over its feasible bands:
/// minimise `Σ ½ h_i (x_i − t_i)² + λ Σ (x_{i+1} − x_i)² / s_i` subject to
/// `lower_i ≤ x_i ≤ upper_i` and `|x_{i+1} − x_i| ≤ Δ s_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineProblem {
    /// Per-band optima `x*_i`.
    pub target: Vec<f64>,
    /// `h_i > 0`.
    pub curvature: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// λ ≥ 0.
    pub smoothing: f64,
    /// Δ > 0, or None for no rate limit.
    pub max_step: Option<f64>,
    /// `s_i ≥ 1` for each adjacent pair (1 + the infeasible bands between).
    pub spacing: Vec<f64>,
}

/// The QP's solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    pub x: Vec<f64>,
    /// The solver's status (always `Solved` when returned).
    pub status: SolverStatus,
    /// The objective at `x`.
    pub objective: f64,
    pub iterations: u32,
    /// Whether the point was polished by an exact solve of the KKT system
    /// of the active set (always verified: feasible, multipliers ≥ 0).
    pub polished: bool,
}

impl RefineProblem {
    /// The objective at `x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let fit: f64 = (0..x.len())
            .map(|i| 0.5 * self.curvature[i] * (x[i] - self.target[i]).powi(2))
            .sum();
        let smooth: f64 = (1..x.len())
            .map(|i| (x[i] - x[i - 1]).powi(2) / self.spacing[i - 1])
            .sum();
        fit + self.smoothing * smooth
    }

    /// Solves the QP with clarabel. Any status but `Solved` is an error.
    pub fn solve(&self) -> Result<Refined, String> {
        let n = self.target.len();
        if n == 0 {
            return Ok(Refined {
                x: Vec::new(),
                status: SolverStatus::Solved,
                objective: 0.0,
                iterations: 0,
                polished: false,
            });
        }
        // P (upper triangle): diag(h) + 2λ/s Σ (e_{i+1} − e_i)(e_{i+1} − e_i)ᵀ.
        let mut diag = self.curvature.clone();
        let mut off = vec![0.0; n.saturating_sub(1)];
        for i in 0..n.saturating_sub(1) {
            let w = 2.0 * self.smoothing / self.spacing[i];
            diag[i] += w;
            diag[i + 1] += w;
            off[i] = -w;
        }
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            if j > 0 && off[j - 1] != 0.0 {
                rowval.push(j - 1);
                nzval.push(off[j - 1]);
            }
            rowval.push(j);
            nzval.push(diag[j]);
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(n, n, colptr, rowval, nzval);
        let q: Vec<f64> = (0..n)
            .map(|i| -self.curvature[i] * self.target[i])
            .collect();
        // Rows `a·x (=|≤) b`: equalities (degenerate intervals) first, then
        // the inequalities.
        let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
        let degenerate: Vec<bool> = (0..n)
            .map(|i| self.upper[i] - self.lower[i] <= 1e-12 * self.upper[i].abs().max(1.0))
            .collect();
        for i in (0..n).filter(|&i| degenerate[i]) {
            rows.push((vec![(i, 1.0)], self.lower[i]));
        }
        let equalities = rows.len();
        for i in (0..n).filter(|&i| !degenerate[i]) {
            rows.push((vec![(i, 1.0)], self.upper[i]));
            rows.push((vec![(i, -1.0)], -self.lower[i]));
        }
        if let Some(delta) = self.max_step {
            for i in 0..n.saturating_sub(1) {
                let lim = delta * self.spacing[i];
                rows.push((vec![(i + 1, 1.0), (i, -1.0)], lim));
                rows.push((vec![(i, 1.0), (i + 1, -1.0)], lim));
            }
        }
        let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
        for (r, (entries, _)) in rows.iter().enumerate() {
            for &(c, v) in entries {
                ri.push(r);
                ci.push(c);
                vi.push(v);
            }
        }
        let b: Vec<f64> = rows.iter().map(|(_, rhs)| *rhs).collect();
        let m = b.len();
        let a = CscMatrix::new_from_triplets(m, n, ri, ci, vi);
        let mut cones = Vec::new();
        if equalities > 0 {
            cones.push(SupportedConeT::ZeroConeT(equalities));
        }
        if m > equalities {
            cones.push(SupportedConeT::NonnegativeConeT(m - equalities));
        }
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            tol_ktratio: 1e-8,
            max_iter: 200,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| format!("cannot set up the QP: {e}"))?;
        solver.solve();
        let sol = &solver.solution;
        if sol.status != SolverStatus::Solved {
            let hint = match sol.status {
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    let intervals: Vec<String> = (0..n)
                        .map(|i| format!("[{}, {}]", sig(self.lower[i]), sig(self.upper[i])))
                        .collect();
                    format!(
                        ": the rate limit max_step = {} cannot connect the bands' feasible ln R intervals {} (raise max_step or widen the bounds)",
                        self.max_step.map_or("none".into(), |d| d.to_string()),
                        intervals.join(", ")
                    )
                }
                _ => String::new(),
            };
            return Err(format!(
                "solver status {} (expected Solved){hint}",
                sol.status
            ));
        }
        // Polish: solve the KKT system of the active set the interior-point
        // solution identifies (rows with z > s). If that point is feasible
        // with non-negative multipliers it is the exact minimiser (a KKT
        // certificate), free of the interior-point method's 1/h-amplified
        // centring error on weakly curved bands.
        let mut x = sol.x.clone();
        let mut polished = false;
        let mut dense_p = vec![vec![0.0; n]; n];
        for i in 0..n {
            dense_p[i][i] = diag[i];
            if i + 1 < n {
                dense_p[i][i + 1] = off[i];
                dense_p[i + 1][i] = off[i];
            }
        }
        let active: Vec<usize> = (0..rows.len())
            .filter(|&r| r < equalities || sol.z[r] > sol.s[r])
            .collect();
        if let Some(xp) = kkt_polish(&dense_p, &q, &rows, &active, equalities) {
            if self.objective(&xp) <= self.objective(&x) + 1e-14 * (1.0 + self.objective(&x).abs())
            {
                x = xp;
                polished = true;
            }
        }
        Ok(Refined {
            objective: self.objective(&x),
            x,
            status: sol.status,
            iterations: sol.iterations,
            polished,
        })
    }
}

/// Solves `min ½xᵀPx + qᵀx` with the rows in `active` as equalities (dense
/// KKT system). Returns the point if it satisfies every row and the
/// inequality multipliers are non-negative, i.e. if it is optimal.
fn kkt_polish(
    p: &[Vec<f64>],
    q: &[f64],
    rows: &[(Vec<(usize, f64)>, f64)],
    active: &[usize],
    equalities: usize,
) -> Option<Vec<f64>> {
    let n = q.len();
    let dim = n + active.len();
    // The KKT matrix row-major with its right-hand side; not a hot loop
    // (one polish per refinement), so it may allocate.
    let mut k = vec![0.0; dim * dim];
    let mut sol = vec![0.0; dim];
    for i in 0..n {
        k[i * dim..i * dim + n].copy_from_slice(&p[i]);
        sol[i] = -q[i];
    }
    for (j, &r) in active.iter().enumerate() {
        for &(c, v) in &rows[r].0 {
            k[c * dim + n + j] = v;
            k[(n + j) * dim + c] = v;
        }
        sol[n + j] = rows[r].1;
    }
    if !crate::linalg::eliminate(
        &mut k,
        dim,
        &mut sol,
        crate::linalg::Pivoting {
            tiny: crate::linalg::TinyPivot::Refuse(1e-13),
            // As this polish always pivoted (its golden bits depend on it).
            last_on_ties: true,
        },
    ) {
        return None;
    }
    let x = sol[..n].to_vec();
    let feasible = rows.iter().enumerate().all(|(r, (entries, rhs))| {
        let ax: f64 = entries.iter().map(|&(c, v)| v * x[c]).sum();
        let tol = 1e-12 * (1.0 + rhs.abs());
        if r < equalities {
            (ax - rhs).abs() <= tol
        } else {
            ax <= rhs + tol
        }
    });
    let mu_scale = sol[n..].iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let dual_ok = active
        .iter()
        .enumerate()
        .all(|(j, &r)| r < equalities || sol[n + j] >= -1e-12 * mu_scale);
    (feasible && dual_ok && x.iter().all(|v| v.is_finite())).then_some(x)
}
