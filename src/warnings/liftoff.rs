//! Tire lift-off: the probability that the dynamic tire load pulls the
//! tire off the road, `P(F_dyn < −F_static)`. For the Gaussian stationary
//! response with `tire_load_ratio = σ(F_dyn)/F_static` it is
//! `Φ(−1/tire_load_ratio)`; the column `liftoff_probability` is used when
//! the file has it (`liftoff_probability_max`, or `tire_load_ratio_max`,
//! in `designs.csv`: the worst condition).
//!
//! Flagged above [`LIFTOFF_THRESHOLD`] = 1.35·10⁻³ = Φ(−3), the usual
//! road-holding limit `tire_load_ratio ≤ 1/3` (the dynamic load stays
//! within 3σ of the static load): the tire leaves the road more than
//! 0.135 % of the time, so a design that meets that limit is never flagged. Checked over the
//! Pareto front when there is one (the designs one would build), else over
//! every stable row.

use super::warning::Warning;
use crate::figures::number;
use crate::rundir::RunDir;
use crate::table::{stream, Layout};

/// Probability of lift-off above which a design is flagged: Φ(−3)
/// rounded up, i.e. `tire_load_ratio` > 1/3 (0.33337).
pub const LIFTOFF_THRESHOLD: f64 = 1.35e-3;

/// `erfc(x)` with fractional error below 1.2·10⁻⁷ everywhere (the
/// Chebyshev fit of Numerical Recipes, `erfcc`).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398
                                + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// The standard normal distribution function `Φ(x)`.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// `P(lift-off)` from a tire load ratio: `Φ(−1/ratio)` (0 for ratio 0).
pub fn liftoff_from_ratio(ratio: f64) -> f64 {
    if ratio <= 0.0 {
        0.0
    } else {
        normal_cdf(-1.0 / ratio)
    }
}

/// Which column gives the lift-off probability of a header: its index and
/// whether it is a probability (else a tire load ratio).
pub fn liftoff_column(header: &[String]) -> Option<(usize, bool)> {
    let find = |n: &str| header.iter().position(|h| h == n);
    find("liftoff_probability")
        .or_else(|| find("liftoff_probability_max"))
        .map(|i| (i, true))
        .or_else(|| {
            find("tire_load_ratio")
                .or_else(|| find("tire_load_ratio_max"))
                .map(|i| (i, false))
        })
}

/// The lift-off warning: over the front if there is one, else over every
/// stable row of the run's main file.
pub fn liftoff_warning(run: &RunDir) -> Result<Option<Warning>, String> {
    let mut flagged = 0usize;
    let mut total = 0usize;
    let mut worst: Option<(f64, String)> = None;
    let mut visit = |header: &[String], values: &[f64], cells: &dyn Fn(usize) -> String| {
        let Some((col, is_p)) = liftoff_column(header) else {
            return;
        };
        let v = values[col];
        if !v.is_finite() {
            return;
        }
        total += 1;
        let p = if is_p { v } else { liftoff_from_ratio(v) };
        if p > LIFTOFF_THRESHOLD {
            flagged += 1;
            if worst.as_ref().is_none_or(|(w, _)| p > *w) {
                let layout = Layout::of(header);
                let at: Vec<String> = layout
                    .axes
                    .iter()
                    .map(|&a| format!("{}={}", header[a], cells(a)))
                    .collect();
                worst = Some((
                    p,
                    format!("{}={} at {}", header[col], number(v, 4), at.join(" ")),
                ));
            }
        }
    };
    let what = if let Some(front) = &run.front {
        for i in 0..front.len() {
            visit(&front.header, &front.values[i], &|c| {
                front.cells[i][c].clone()
            });
        }
        "front designs"
    } else {
        let input = run.main_input();
        let header = crate::table::read_header_of(&input)?;
        let stable = Layout::of(&header).stable;
        stream(&input, |v, rec| {
            if stable.is_some_and(|s| &rec[s] != b"true") {
                return;
            }
            let cells = |c: usize| String::from_utf8_lossy(&rec[c]).into_owned();
            visit(&header, v, &cells);
        })?;
        "stable rows"
    };
    Ok(worst.map(|(p, at)| Warning {
        kind: "liftoff",
        text: format!(
            "tire lift-off: {flagged} of {total} {what} have P(dynamic tire load < -static load) > {LIFTOFF_THRESHOLD} (worst P = {}, {at})",
            number(p, 3)
        ),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_cdf_matches_tables() {
        // Φ(−1) = 0.158655254, Φ(−3) = 1.349898e-3, Φ(−5) = 2.866516e-7.
        for (x, p) in [
            (-1.0, 0.158655254),
            (-3.0, 1.349898e-3),
            (-5.0, 2.866516e-7),
            (0.0, 0.5),
        ] {
            assert!(
                (normal_cdf(x) - p).abs() <= 2e-7 * p,
                "{x}: {}",
                normal_cdf(x)
            );
        }
        assert!((liftoff_from_ratio(1.0 / 3.0) - 1.349898e-3).abs() < 1e-9);
        assert_eq!(liftoff_from_ratio(0.0), 0.0);
    }
}
