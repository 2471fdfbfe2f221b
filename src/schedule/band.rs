//! One band: its feasible interval in ln R and its optimum.

use super::spec::{sig, RoadCase, ScheduleSpec, CURVATURE_STEP, SCAN_2D, SCAN_POINTS, SKYHOOK};
use super::variables::{Also, Axis};

use crate::bandlimited::BandQuadrature;
use crate::design::{Design, DesignError, Setters};
use crate::optim::{self, axis_simplex};
use crate::response::{Evaluation, Outputs};

/// Normalised constraint slack the other axle's slice of a per-axle
/// schedule tolerates ([`BandProblem::swapped`]): the scheduled axle's
/// refined R often sits on a constraint both axles share (the worst
/// corner's tire load) to within its last bit, so without a tolerance the
/// slice's feasibility would flip with rounding from one R to the next.
/// 1e-9 of the constraint's size is far below any engineering margin.
pub const SHARED_SLACK_TOLERANCE: f64 = 1e-9;

/// Iteration cap of the two-variable (R, c_sky or R_rear) Nelder-Mead
/// searches.
const NELDER_MEAD_ITERATIONS: u64 = 1000;

/// What ends a band's feasible interval on one side.
#[derive(Debug, Clone, PartialEq)]
pub enum Limit {
    /// `R_min` or `R_max`.
    Bound,
    /// These constraints (indices into `ScheduleSpec::constraints`) are
    /// active at the interval's end.
    Constraints(Vec<usize>),
}

/// The optimum of one band.
#[derive(Debug, Clone, PartialEq)]
pub struct BandOptimum {
    /// `x*_b = ln R*_b`.
    pub ln_r: f64,
    /// `R*_b`, ohm ([`Axis::value`] of `ln_r`).
    pub resistance: f64,
    /// The second variable ([`ScheduleSpec::second_path`]) of the band:
    /// `c_sky` (N s/m; its optimum when it is a decision variable,
    /// otherwise the base design's) or the other axle's R (ohm).
    pub other: f64,
    /// Feasible interval `[a_b, b_b]` in `ln R` at that second value.
    pub interval: [f64; 2],
    /// What ends the interval below and above.
    pub limits: [Limit; 2],
    /// The goal's value `J_b` at the optimum.
    pub objective: f64,
    /// `h_b` after the floor.
    pub curvature: f64,
    /// The finite-difference `φ_b''` before the floor.
    pub curvature_raw: f64,
}

impl BandOptimum {
    /// `R*_b`, ohm.
    pub fn load_resistance(&self) -> f64 {
        self.resistance
    }
}

/// Result of optimising one band.
#[derive(Debug, Clone, PartialEq)]
pub enum BandOutcome {
    Feasible(BandOptimum),
    /// No admissible value satisfies the constraints; the reason says which.
    Infeasible(String),
}

/// The objective and constraint values at one design.
#[derive(Debug, Clone)]
struct Sample {
    x: f64,
    /// `sign · J`: smaller is better.
    phi: f64,
    /// Raw slack of each constraint (≥ 0 when satisfied).
    slack: Vec<f64>,
    /// `|lhs| + |rhs|` of each constraint.
    size: Vec<f64>,
    lhs: Vec<f64>,
    rhs: Vec<f64>,
}

/// Per-constraint scale: the largest `|lhs| + |rhs|` seen, so that the
/// normalised slack is continuous and comparable across constraints.
fn constraint_scales<'a>(m: usize, samples: impl Iterator<Item = &'a Sample> + Clone) -> Vec<f64> {
    (0..m)
        .map(|i| {
            samples
                .clone()
                .map(|s| s.size[i])
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// The smallest normalised slack of a sample (≥ 0 when feasible), capped at 1.
fn normalised_margin(s: &Sample, scales: &[f64]) -> f64 {
    s.slack
        .iter()
        .zip(scales)
        .map(|(slack, scale)| slack / scale)
        .fold(f64::INFINITY, f64::min)
        .min(1.0)
}

/// One band of one (speed, road): the band-limited evaluator, the baseline
/// design's band-limited outputs, and the goal and constraints; its
/// one-dimensional slices run over `axis` with the second variable fixed.
#[derive(Debug, Clone)]
pub struct BandProblem<'a> {
    spec: &'a ScheduleSpec,
    design: Design,
    /// The R the slices vary.
    axis: Axis,
    /// `[axis.path, the second variable's path]`.
    paths: [&'static str; 2],
    setters: Setters,
    /// Normalised slack a slice still counts as feasible (0, or
    /// [`SHARED_SLACK_TOLERANCE`] on the other axle's slice).
    tolerance: f64,
    quad: BandQuadrature,
    baseline: Option<Outputs>,
    /// Speed, m/s.
    pub speed: f64,
    /// Band, Hz.
    pub band: [f64; 2],
}

type Lookup<'o> = Box<dyn Fn(&str) -> Option<f64> + 'o>;

impl<'a> BandProblem<'a> {
    /// The problem of `band` (Hz) on `road` at `speed`.
    pub fn new(
        spec: &'a ScheduleSpec,
        speed: f64,
        road: &RoadCase,
        band: [f64; 2],
    ) -> Result<BandProblem<'a>, String> {
        let design = spec
            .design_for(spec.base, speed, road)
            .map_err(|e| e.to_string())?;
        let random = design
            .road()
            .random_road()
            .ok_or("a schedule needs a random road")?;
        let quad = BandQuadrature::new(&random, band, spec.weighted);
        let baseline = match spec.baseline {
            None => None,
            Some(b) => {
                let b = spec
                    .design_for(b, speed, road)
                    .map_err(|e| format!("the baseline design: {e}"))?;
                match quad.response(b.vehicle(), &b.vehicle().state_space(b.actuator())) {
                    Evaluation::Stable(o) => Some(o),
                    Evaluation::Unstable => return Err("the baseline design is unstable".into()),
                    Evaluation::Invalid(r) | Evaluation::IllConditioned(r) => {
                        return Err(format!("the baseline design: {r}"))
                    }
                }
            }
        };
        let paths = [spec.variable.path, spec.second_path()];
        Ok(BandProblem {
            spec,
            design,
            axis: spec.variable.clone(),
            paths,
            setters: Setters::new(paths),
            tolerance: 0.0,
            quad,
            baseline,
            speed,
            band,
        })
    }

    /// The design at `R` (ohm, the slice variable) and the second
    /// variable's value (`c_sky` in N s/m, or the other axle's R in ohm).
    pub fn design(&self, r: f64, other: f64) -> Result<Design, DesignError> {
        self.setters.apply(&self.design, |k| [r, other][k])
    }

    /// The base `c_sky` (used when it is not a decision variable).
    pub fn base_skyhook(&self) -> f64 {
        self.design.actuator().skyhook_gain
    }

    /// The same band sliced along the other axle's R (`also` a
    /// resistance), with this problem's R as the second variable; None
    /// for any other `also`.
    pub fn swapped(&self) -> Option<BandProblem<'a>> {
        let Some(Also::Resistance(axis)) = &self.spec.also else {
            return None;
        };
        let paths = [axis.path, self.paths[0]];
        Some(BandProblem {
            axis: axis.clone(),
            paths,
            setters: Setters::new(paths),
            tolerance: SHARED_SLACK_TOLERANCE,
            ..self.clone()
        })
    }

    /// This problem with its slices tolerating [`SHARED_SLACK_TOLERANCE`]
    /// (the scheduled axle's slice at the other axle's refined R, which may
    /// sit on a constraint both share).
    pub fn sharing(&self) -> BandProblem<'a> {
        BandProblem {
            tolerance: SHARED_SLACK_TOLERANCE,
            ..self.clone()
        }
    }

    /// The R the slices vary.
    pub fn axis(&self) -> &Axis {
        &self.axis
    }

    /// " at <second variable> = <value>" for messages (empty for the base
    /// `c_sky` of 0 when it is not a decision variable).
    fn at_other(&self, other: f64) -> String {
        match self.paths[1] {
            SKYHOOK if self.spec.also.is_none() && other == 0.0 => String::new(),
            SKYHOOK => format!(" at c_sky = {} N s/m", sig(other)),
            path => format!(" at {path} = {} ohm", sig(other)),
        }
    }

    /// The baseline design's band-limited outputs, if there is a baseline.
    pub fn baseline_outputs(&self) -> Option<&Outputs> {
        self.baseline.as_ref()
    }

    /// Band-limited outputs at `R`, `c_sky`.
    pub fn outputs(&self, r: f64, c_sky: f64) -> Result<Outputs, String> {
        let d = self.design(r, c_sky).map_err(|e| e.to_string())?;
        match self
            .quad
            .response(d.vehicle(), &d.vehicle().state_space(d.actuator()))
        {
            Evaluation::Stable(o) => Ok(o),
            Evaluation::Unstable => Err(format!("unstable at R = {r} ohm, c_sky = {c_sky}")),
            Evaluation::Invalid(reason) | Evaluation::IllConditioned(reason) => Err(reason),
        }
    }

    fn lookup<'o>(&'o self, o: &'o Outputs, r: f64, c_sky: f64) -> Lookup<'o> {
        Box::new(move |name: &str| {
            if name == self.paths[0] {
                return Some(r);
            }
            if name == self.paths[1] {
                return Some(c_sky);
            }
            match name.strip_prefix("baseline.") {
                Some(col) => self.baseline.as_ref()?.get(col),
                None => o.get(name),
            }
        })
    }

    /// The goal `J` for outputs `o` at `R`, `c_sky`.
    pub fn goal_value(&self, o: &Outputs, r: f64, c_sky: f64) -> f64 {
        self.spec.goal.expr.eval(&self.lookup(o, r, c_sky))
    }

    /// Slack of every constraint (≥ 0 when satisfied) for outputs `o`.
    pub fn slacks(&self, o: &Outputs, r: f64, c_sky: f64) -> Vec<f64> {
        let look = self.lookup(o, r, c_sky);
        self.spec
            .constraints
            .iter()
            .map(|c| c.slack(&look))
            .collect()
    }

    /// Whether every constraint holds at `R`, `c_sky`.
    pub fn is_feasible(&self, r: f64, c_sky: f64) -> Result<bool, String> {
        let o = self.outputs(r, c_sky)?;
        Ok(self.slacks(&o, r, c_sky).iter().all(|s| *s >= 0.0))
    }

    fn sample(&self, x: f64, c_sky: f64) -> Result<Sample, String> {
        let r = self.axis.value(x);
        let o = self.outputs(r, c_sky)?;
        let look = self.lookup(&o, r, c_sky);
        let phi = self.spec.goal.sign() * self.spec.goal.expr.eval(&look);
        if !phi.is_finite() {
            return Err(format!(
                "the goal `{}` is not finite at R = {r} ohm",
                self.spec.goal.text
            ));
        }
        let mut s = Sample {
            x,
            phi,
            slack: Vec::new(),
            size: Vec::new(),
            lhs: Vec::new(),
            rhs: Vec::new(),
        };
        for c in &self.spec.constraints {
            let (l, rr) = (c.lhs.eval(&look), c.rhs.eval(&look));
            s.slack.push(c.relation.slack(l, rr));
            s.size.push(l.abs() + rr.abs());
            s.lhs.push(l);
            s.rhs.push(rr);
        }
        Ok(s)
    }

    /// Optimises the band: its feasible interval, optimum and curvature.
    pub fn optimise(&self) -> Result<BandOutcome, String> {
        match &self.spec.also {
            None => self.slice(self.base_skyhook()),
            Some(Also::Skyhook([lo, hi])) => {
                let span = hi - lo;
                self.optimise_jointly(|y| lo + span * y, &format!("c_sky in [{lo}, {hi}] N s/m"))
            }
            Some(Also::Resistance(a)) => {
                let [lo, hi] = a.search;
                let range = format!("{} in [{}, {}] ohm", a.path, a.bounds[0], a.bounds[1]);
                self.optimise_jointly(|y| a.value(lo + (hi - lo) * y), &range)
            }
        }
    }

    /// The optimum over `R` alone at a fixed second variable (`c_sky`, or
    /// the other axle's R).
    pub fn slice(&self, c_sky: f64) -> Result<BandOutcome, String> {
        let [x_lo, x_hi] = self.axis.search;
        let xs = crate::study::linspace(x_lo, x_hi, SCAN_POINTS, false);
        let samples = xs
            .iter()
            .map(|&x| self.sample(x, c_sky))
            .collect::<Result<Vec<Sample>, String>>()?;
        let m = self.spec.constraints.len();
        let scales = constraint_scales(m, samples.iter());
        let margin = |s: &Sample| normalised_margin(s, &scales) + self.tolerance;
        let g = |x: f64| -> Result<f64, String> { Ok(margin(&self.sample(x, c_sky)?)) };
        let flags: Vec<bool> = samples.iter().map(|s| margin(s) >= 0.0).collect();

        // The feasible run to use: [s, e] in scan indices, plus the points
        // just outside it (None at a bound).
        let (run_lo, run_hi, inner): (Option<f64>, Option<f64>, Vec<Sample>);
        if flags.iter().any(|f| *f) {
            let mut runs: Vec<(usize, usize)> = Vec::new();
            for (i, &f) in flags.iter().enumerate() {
                if f {
                    match runs.last_mut() {
                        Some((_, e)) if *e + 1 == i => *e = i,
                        _ => runs.push((i, i)),
                    }
                }
            }
            let best_of = |&(s, e): &(usize, usize)| {
                samples[s..=e]
                    .iter()
                    .map(|p| p.phi)
                    .fold(f64::INFINITY, f64::min)
            };
            let (s, e) = *runs
                .iter()
                .min_by(|a, b| best_of(a).total_cmp(&best_of(b)))
                .expect("a run");
            run_lo = (s > 0).then(|| xs[s - 1]);
            run_hi = (e + 1 < xs.len()).then(|| xs[e + 1]);
            inner = samples[s..=e].to_vec();
        } else {
            // No scanned value is feasible: the feasible set, if any, is
            // narrower than the scan. Maximise the margin near its best.
            let k = (0..samples.len())
                .max_by(|&i, &j| margin(&samples[i]).total_cmp(&margin(&samples[j])))
                .expect("samples");
            let lo = xs[k.saturating_sub(1)];
            let hi = xs[(k + 1).min(xs.len() - 1)];
            let x = optim::minimize_1d(|x| g(x).map(|v| -v), lo, hi)?;
            let best = self.sample(x, c_sky)?;
            if margin(&best) < 0.0 {
                return Ok(BandOutcome::Infeasible(
                    self.infeasibility(&samples, &scales, c_sky),
                ));
            }
            run_lo = (x > x_lo).then_some(lo);
            run_hi = (x < x_hi).then_some(hi);
            inner = vec![best];
        }
        let first = &inner[0];
        let last = &inner[inner.len() - 1];
        let (a, limit_lo) = match run_lo {
            None => (first.x, Limit::Bound),
            Some(out) => self.boundary(first.x, out, c_sky, &g, &scales)?,
        };
        let (b, limit_hi) = match run_hi {
            None => (last.x, Limit::Bound),
            Some(out) => self.boundary(last.x, out, c_sky, &g, &scales)?,
        };
        // The optimum inside [a, b]: Brent in the best scanned cell, then
        // the better of it and the interval's ends.
        let phi = |x: f64| -> Result<f64, String> { Ok(self.sample(x, c_sky)?.phi) };
        let k = (0..inner.len())
            .min_by(|&i, &j| inner[i].phi.total_cmp(&inner[j].phi))
            .expect("inner");
        let step = (x_hi - x_lo) / (SCAN_POINTS - 1) as f64;
        let (lo, hi) = ((inner[k].x - step).max(a), (inner[k].x + step).min(b));
        let mut candidates = vec![(a, phi(a)?), (b, phi(b)?), (inner[k].x, inner[k].phi)];
        if hi > lo {
            let x = optim::minimize_1d(phi, lo, hi)?;
            candidates.push((x, phi(x)?));
        }
        let mut best: Option<(f64, f64)> = None;
        for (x, v) in candidates {
            if best.is_none_or(|(_, bv)| v < bv) && g(x)? >= 0.0 {
                best = Some((x, v));
            }
        }
        let (x_opt, phi_opt) = best.ok_or("no feasible candidate in the feasible interval")?;
        let (curvature_raw, curvature) = self.curvature(x_opt, phi_opt, c_sky)?;
        Ok(BandOutcome::Feasible(BandOptimum {
            ln_r: x_opt,
            resistance: self.axis.value(x_opt),
            other: c_sky,
            interval: [a, b],
            limits: [limit_lo, limit_hi],
            objective: self.spec.goal.sign() * phi_opt,
            curvature,
            curvature_raw,
        }))
    }

    /// The feasible end of `[inside, outside]` (a feasible and an
    /// infeasible value of `ln R`) refined to 1e-12, and the constraints
    /// active there.
    fn boundary(
        &self,
        inside: f64,
        outside: f64,
        c_sky: f64,
        g: &impl Fn(f64) -> Result<f64, String>,
        scales: &[f64],
    ) -> Result<(f64, Limit), String> {
        let root = optim::root_1d(g, inside.min(outside), inside.max(outside))?;
        // Step back to the feasible side if the root lies just outside.
        let dir = (inside - outside).signum();
        let mut x = root;
        let mut step = 1e-13;
        while g(x)? < 0.0 {
            x += dir * step;
            step *= 2.0;
            if (x - inside) * dir >= 0.0 {
                x = inside;
                break;
            }
        }
        let s = self.sample(x, c_sky)?;
        let norm: Vec<f64> = s.slack.iter().zip(scales).map(|(v, sc)| v / sc).collect();
        let min = norm.iter().copied().fold(f64::INFINITY, f64::min);
        let active: Vec<usize> = (0..norm.len()).filter(|&i| norm[i] <= min + 1e-9).collect();
        Ok((x, Limit::Constraints(active)))
    }

    /// Why no scanned value was feasible.
    fn infeasibility(&self, samples: &[Sample], scales: &[f64], c_sky: f64) -> String {
        let [lo, hi] = self.axis.bounds;
        let mut never = Vec::new();
        for (i, c) in self.spec.constraints.iter().enumerate() {
            let best = samples
                .iter()
                .max_by(|a, b| (a.slack[i] / scales[i]).total_cmp(&(b.slack[i] / scales[i])))
                .expect("samples");
            if best.slack[i] < 0.0 {
                never.push(format!(
                    "`{}` (closest: {} vs {} at R = {} ohm)",
                    c.text,
                    sig(best.lhs[i]),
                    sig(best.rhs[i]),
                    sig(best.x.exp())
                ));
            }
        }
        let sky = self.at_other(c_sky);
        if never.is_empty() {
            format!("the constraints cannot all hold at one R in [{lo}, {hi}] ohm{sky}")
        } else {
            format!(
                "no R in [{lo}, {hi}] ohm{sky} satisfies {}",
                never.join(" or ")
            )
        }
    }

    /// `φ''` of the normalised objective at `x` (value `phi` there), and
    /// its floored value.
    fn curvature(&self, x: f64, phi: f64, c_sky: f64) -> Result<(f64, f64), String> {
        let d = CURVATURE_STEP;
        let plus = self.sample(x + d, c_sky)?.phi;
        let minus = self.sample(x - d, c_sky)?.phi;
        let norm = if phi != 0.0 { phi.abs() } else { 1.0 };
        let raw = (plus - 2.0 * phi + minus) / (d * d) / norm;
        let floored = if raw.is_finite() {
            raw.max(self.spec.curvature_floor)
        } else {
            self.spec.curvature_floor
        };
        Ok((raw, floored))
    }

    /// `(R, second variable)`: Nelder–Mead on a penalised objective from
    /// the best feasible point of a grid, then the exact `R` slice at the
    /// second value found (and at the grid's best; the better is kept).
    /// `value` maps `y ∈ [0, 1]` to the second variable (linear for `c_sky`,
    /// in `ln R` for a resistance); `range` describes its bounds.
    fn optimise_jointly(
        &self,
        value: impl Fn(f64) -> f64,
        range: &str,
    ) -> Result<BandOutcome, String> {
        let [x_lo, x_hi] = self.axis.search;
        let [nx, ny] = SCAN_2D;
        let to_c = |y: f64| value(y.clamp(0.0, 1.0));
        let mut grid = Vec::with_capacity(nx * ny);
        for &x in &crate::study::linspace(x_lo, x_hi, nx, false) {
            for &y in &crate::study::linspace(0.0, 1.0, ny, false) {
                grid.push((y, self.sample(x, to_c(y))?));
            }
        }
        let m = self.spec.constraints.len();
        let scales = constraint_scales(m, grid.iter().map(|(_, s)| s));
        let margin = |s: &Sample| normalised_margin(s, &scales);
        let start = grid
            .iter()
            .filter(|(_, s)| margin(s) >= 0.0)
            .min_by(|a, b| a.1.phi.total_cmp(&b.1.phi));
        let (y0, x0, phi0) = match start {
            Some((y, s)) => (*y, s.x, s.phi),
            None => {
                // Search for any feasible point: maximise the margin.
                let (y, s) = grid
                    .iter()
                    .max_by(|a, b| margin(&a.1).total_cmp(&margin(&b.1)))
                    .expect("grid");
                let p = optim::nelder_mead(
                    |p: &[f64]| {
                        let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                        let out = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                        Ok(-margin(&self.sample(x, to_c(y))?) + 1e3 * out)
                    },
                    axis_simplex(
                        &[s.x, *y],
                        &[(x_hi - x_lo) / (nx - 1) as f64, 1.0 / (ny - 1) as f64],
                        None,
                    ),
                    NELDER_MEAD_ITERATIONS,
                )?
                .param;
                let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                let s = self.sample(x, to_c(y))?;
                if margin(&s) < 0.0 {
                    let mut why = self.infeasibility(
                        &grid.iter().map(|(_, s)| s.clone()).collect::<Vec<_>>(),
                        &scales,
                        to_c(y),
                    );
                    why = why.replace(&self.at_other(to_c(y)), &format!(" and {range}"));
                    return Ok(BandOutcome::Infeasible(why));
                }
                (y, x, s.phi)
            }
        };
        let norm = if phi0 != 0.0 { phi0.abs() } else { 1.0 };
        let penalty = 1e6;
        let p = optim::nelder_mead(
            |p: &[f64]| {
                let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                let out = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                let s = self.sample(x, to_c(y))?;
                let viol: f64 = (0..m)
                    .map(|i| (-s.slack[i] / scales[i]).max(0.0).powi(2))
                    .sum();
                Ok(s.phi / norm + penalty * (viol + out))
            },
            axis_simplex(
                &[x0, y0],
                &[(x_hi - x_lo) / (nx - 1) as f64, 1.0 / (ny - 1) as f64],
                None,
            ),
            NELDER_MEAD_ITERATIONS,
        )?
        .param;
        let mut best: Option<BandOptimum> = None;
        for c in [to_c(p[1]), to_c(y0)] {
            if let BandOutcome::Feasible(o) = self.slice(c)? {
                let better = best
                    .as_ref()
                    .is_none_or(|b| self.spec.goal.sign() * (o.objective - b.objective) < 0.0);
                if better {
                    best = Some(o);
                }
            }
        }
        match best {
            Some(o) => Ok(BandOutcome::Feasible(o)),
            None => Ok(BandOutcome::Infeasible(match self.paths[1] {
                SKYHOOK => format!(
                    "no feasible R at the c_sky found ({} N s/m)",
                    sig(to_c(p[1]))
                ),
                path => format!(
                    "no feasible R at the {path} found ({} ohm)",
                    sig(to_c(p[1]))
                ),
            })),
        }
    }
}

impl ScheduleSpec {
    /// The problem of band `band` at speed index `s` and road index `r`.
    pub fn band_problem(&self, s: usize, r: usize, band: usize) -> Result<BandProblem<'_>, String> {
        BandProblem::new(self, self.speeds[s], &self.roads[r], self.bands[band])
    }
}
