//! argmin adapters shared by the schedule and the Pareto refinement:
//! closures as argmin cost functions, Brent minimisation and root finding,
//! and Nelder–Mead, which reports why argmin stopped.

use argmin::core::{CostFunction, Executor, IterState, Solver, State};
use argmin::solver::brent::{BrentOpt, BrentRoot};
use argmin::solver::neldermead::NelderMead;

/// A scalar closure as an argmin cost function.
struct Cost1<F>(F);

impl<F: Fn(f64) -> Result<f64, String>> CostFunction for Cost1<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, argmin::core::Error> {
        (self.0)(*x).map_err(argmin::core::Error::msg)
    }
}

/// A closure of a vector as an argmin cost function.
struct CostN<F>(F);

impl<F: Fn(&[f64]) -> Result<f64, String>> CostFunction for CostN<F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        (self.0)(x).map_err(argmin::core::Error::msg)
    }
}

/// Brent's minimiser (argmin) on `[lo, hi]`, to ~1e-10 in `x`.
pub(crate) fn minimize_1d(
    f: impl Fn(f64) -> Result<f64, String>,
    lo: f64,
    hi: f64,
) -> Result<f64, String> {
    let solver = BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-10);
    run_scalar(Cost1(f), solver, "Brent minimiser", Pick::Best)
}

/// Brent's root finder (argmin) on `[lo, hi]` (a sign change), to 1e-12.
pub(crate) fn root_1d(
    f: impl Fn(f64) -> Result<f64, String>,
    lo: f64,
    hi: f64,
) -> Result<f64, String> {
    // The last iterate, not the best: argmin ranks a root finder's iterates
    // by |f|, and where f is flat and tiny on one side of the sign change
    // (a constraint another variable holds at its limit, slack ~1e-15 for
    // a whole range) an early iterate on that plateau has the smallest
    // |f| while lying far from the crossing the bracket converged to.
    run_scalar(
        Cost1(f),
        BrentRoot::new(lo, hi, 1e-12),
        "Brent root finder",
        Pick::Last,
    )
}

/// Which point of an argmin run is the answer.
enum Pick {
    /// The lowest cost seen (a minimiser's).
    Best,
    /// The final iterate (a root finder's converged bracket end).
    Last,
}

/// Runs a scalar argmin solver for at most 500 iterations; its best or
/// final point.
fn run_scalar<C, S>(cost: C, solver: S, what: &str, pick: Pick) -> Result<f64, String>
where
    C: CostFunction<Param = f64, Output = f64>,
    S: Solver<C, IterState<f64, (), (), (), (), f64>>,
{
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(500))
        .run()
        .map_err(|e| e.to_string())?;
    let state = res.state();
    match pick {
        Pick::Best => state.get_best_param(),
        Pick::Last => state.get_param(),
    }
    .copied()
    .ok_or_else(|| format!("{what} returned no point"))
}

/// The best point Nelder–Mead found and why it stopped.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Minimum {
    /// Best parameter vector.
    pub param: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// Iterations run.
    pub iterations: u64,
    /// argmin's termination reason, e.g. "Maximum number of iterations
    /// reached" or "Solver converged".
    pub stop: String,
}

/// Nelder–Mead (argmin) from the given initial simplex (`n + 1` vertices of
/// length `n`), until the standard deviation of the simplex's costs is
/// below 1e-12 or `max_iters` iterations. An error says why no point came
/// back (a bad simplex, or the cost function failed).
pub(crate) fn nelder_mead(
    f: impl Fn(&[f64]) -> Result<f64, String>,
    simplex: Vec<Vec<f64>>,
    max_iters: u64,
) -> Result<Minimum, String> {
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| format!("Nelder-Mead could not start: {e}"))?;
    let res = Executor::new(CostN(f), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()
        .map_err(|e| format!("Nelder-Mead failed: {e}"))?;
    let state = res.state();
    let param = state
        .get_best_param()
        .cloned()
        .ok_or_else(|| "Nelder-Mead returned no point".to_string())?;
    let stop = match state.get_termination_reason() {
        Some(reason) => reason.text().to_string(),
        None => "not terminated".to_string(),
    };
    Ok(Minimum {
        param,
        cost: state.get_best_cost(),
        iterations: state.get_iter(),
        stop,
    })
}

/// The axis-aligned initial simplex at `start`: one vertex moved by
/// `step[i]` along each axis `i`, backwards where forwards would leave
/// `[.., upper]` (if given).
pub(crate) fn axis_simplex(start: &[f64], step: &[f64], upper: Option<f64>) -> Vec<Vec<f64>> {
    let mut simplex = vec![start.to_vec()];
    for i in 0..start.len() {
        let mut v = start.to_vec();
        let forward = start[i] + step[i];
        v[i] = match upper {
            Some(u) if forward > u => start[i] - step[i],
            _ => forward,
        };
        simplex.push(v);
    }
    simplex
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum_and_says_why_it_stopped() {
        let f = |x: &[f64]| Ok((x[0] - 1.0).powi(2) + 10.0 * (x[1] + 2.0).powi(2));
        let m = nelder_mead(f, axis_simplex(&[0.0, 0.0], &[0.5, 0.5], None), 2000).unwrap();
        assert!((m.param[0] - 1.0).abs() < 1e-5, "{m:?}");
        assert!((m.param[1] + 2.0).abs() < 1e-5, "{m:?}");
        assert_eq!(m.stop, "Solver converged");
    }

    #[test]
    fn nelder_mead_reports_an_iteration_cap() {
        let f = |x: &[f64]| Ok(x[0].powi(2) + x[1].powi(2));
        let m = nelder_mead(f, axis_simplex(&[5.0, 5.0], &[0.1, 0.1], None), 3).unwrap();
        assert_eq!(m.iterations, 3);
        assert_eq!(m.stop, "Maximum number of iterations reached");
    }

    #[test]
    fn axis_simplex_steps_back_at_the_upper_bound() {
        let s = axis_simplex(&[0.95, 0.2], &[0.1, 0.1], Some(1.0));
        assert_eq!(
            s,
            vec![
                vec![0.95, 0.2],
                vec![0.85, 0.2],
                vec![0.95, 0.30000000000000004]
            ]
        );
    }

    #[test]
    fn brent_minimum_and_root() {
        let x = minimize_1d(|x| Ok((x - 0.3).powi(2)), -1.0, 2.0).unwrap();
        assert!((x - 0.3).abs() < 1e-8);
        let r = root_1d(|x| Ok(x * x - 2.0), 0.0, 2.0).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-11);
    }
}
