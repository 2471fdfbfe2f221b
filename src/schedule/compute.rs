//! The whole schedule: every (speed, road) group, its bands and its
//! refinement.

use super::band::{BandOptimum, BandOutcome, BandProblem, Limit};
use super::spec::{context, ScheduleError, ScheduleSpec, BINDING_TOLERANCE};
use super::variables::Also;

use super::qp::RefineProblem;

use crate::response::Outputs;
use crate::study::Study;
use rayon::prelude::*;

/// The refined value of one band.
#[derive(Debug, Clone, PartialEq)]
pub struct RefinedBand {
    /// Refined `R`, ohm.
    pub load_resistance: f64,
    /// `c_e = n k_a² / (r_c + R)` at the refined `R` (of the scheduled
    /// variable's actuator), N s/m.
    pub electrical_damping: f64,
    /// The second variable ([`ScheduleSpec::second_path`]): `c_sky` (N s/m)
    /// or the other axle's refined R (ohm).
    pub other: f64,
    /// With the other axle's R as `also`: its slice at the refined R of
    /// the scheduled axle (interval, optimum, curvature) and its `c_e`.
    pub other_axle: Option<OtherAxle>,
    /// Band-limited outputs at the refined value.
    pub outputs: Outputs,
    /// What is active at the refined value: constraint texts, "bounds",
    /// "rate limit" (empty: nothing).
    pub binding: Vec<String>,
}

/// The other axle of a per-axle schedule, in one band.
#[derive(Debug, Clone, PartialEq)]
pub struct OtherAxle {
    /// Its R's slice at the scheduled axle's refined R.
    pub slice: BandOptimum,
    /// The scheduled axle's slice at this axle's refined R: the feasible
    /// interval and the binding limits of the pair as written (None if it
    /// found no feasible value, which tolerance aside cannot happen).
    pub own_slice: Option<BandOptimum>,
    /// `c_e` at its refined R, N s/m.
    pub electrical_damping: f64,
}

/// One row of `schedule.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct BandRow {
    pub band: [f64; 2],
    pub outcome: BandOutcome,
    /// None for an infeasible band.
    pub refined: Option<RefinedBand>,
}

impl BandRow {
    /// `ok` or `infeasible: <reason>`.
    pub fn status(&self) -> String {
        match &self.outcome {
            BandOutcome::Feasible(_) => "ok".into(),
            BandOutcome::Infeasible(why) => format!("infeasible: {why}"),
        }
    }
}

/// The schedule of one (speed, road).
#[derive(Debug, Clone, PartialEq)]
pub struct GroupSchedule {
    pub speed: f64,
    pub road: String,
    /// The refinement QP's status (`Solved`, or `no feasible band`).
    pub qp_status: String,
    /// The QP objective at the refined schedule.
    pub qp_objective: f64,
    pub rows: Vec<BandRow>,
}

/// A computed schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The study's name.
    pub name: String,
    pub spec: ScheduleSpec,
    /// Groups in the order speeds × roads (roads varying fastest).
    pub groups: Vec<GroupSchedule>,
}

/// Computes the schedule of a study (no files written).
pub fn compute_schedule(study: &Study) -> Result<Schedule, ScheduleError> {
    let spec = ScheduleSpec::from_study(study)?;
    let groups = compute_groups(&spec)?;
    Ok(Schedule {
        name: study.name.clone(),
        spec,
        groups,
    })
}

fn compute_groups(spec: &ScheduleSpec) -> Result<Vec<GroupSchedule>, ScheduleError> {
    let (ns, nr, nb) = (spec.speeds.len(), spec.roads.len(), spec.bands.len());
    let tasks: Vec<(usize, usize, usize)> = (0..ns)
        .flat_map(|s| (0..nr).flat_map(move |r| (0..nb).map(move |b| (s, r, b))))
        .collect();
    let solved: Vec<(BandProblem<'_>, BandOutcome)> = tasks
        .par_iter()
        .map(|&(s, r, b)| {
            let fail = |reason: String| ScheduleError::Evaluation {
                context: format!(
                    "{}, band [{}, {}] Hz",
                    context(spec.speeds[s], &spec.roads[r].label),
                    spec.bands[b][0],
                    spec.bands[b][1]
                ),
                reason,
            };
            let problem = spec.band_problem(s, r, b).map_err(fail)?;
            let outcome = problem.optimise().map_err(fail)?;
            Ok((problem, outcome))
        })
        .collect::<Result<Vec<_>, ScheduleError>>()?;
    let mut groups = Vec::with_capacity(ns * nr);
    for (g, chunk) in solved.chunks(nb).enumerate() {
        let (speed, road) = (spec.speeds[g / nr], spec.roads[g % nr].label.clone());
        groups.push(refine_group(spec, speed, road, chunk)?);
    }
    Ok(groups)
}

fn refine_group(
    spec: &ScheduleSpec,
    speed: f64,
    road: String,
    bands: &[(BandProblem<'_>, BandOutcome)],
) -> Result<GroupSchedule, ScheduleError> {
    let feasible: Vec<(usize, &BandOptimum)> = bands
        .iter()
        .enumerate()
        .filter_map(|(i, (_, o))| match o {
            BandOutcome::Feasible(opt) => Some((i, opt)),
            BandOutcome::Infeasible(_) => None,
        })
        .collect();
    let fail = |problem: &BandProblem<'_>, reason: String| ScheduleError::Evaluation {
        context: format!(
            "{}, band [{}, {}] Hz",
            context(speed, &road),
            problem.band[0],
            problem.band[1]
        ),
        reason,
    };
    let chain = refine_chain(spec, &feasible).map_err(|message| ScheduleError::Refinement {
        context: context(speed, &road),
        message,
    })?;
    let qp_status = if feasible.is_empty() {
        "no feasible band".to_string()
    } else {
        chain.status.clone()
    };
    let mut rows: Vec<BandRow> = bands
        .iter()
        .map(|(p, o)| BandRow {
            band: p.band,
            outcome: o.clone(),
            refined: None,
        })
        .collect();
    // A per-axle schedule: the other axle's R on its slice at each band's
    // refined R, refined by its own QP (Also::Resistance).
    let others = match &spec.also {
        Some(Also::Resistance(_)) => {
            // The bands' slices are independent: in parallel.
            let slices = feasible
                .par_iter()
                .enumerate()
                .map(|(k, &(i, _))| {
                    let problem = &bands[i].0;
                    let swapped = problem.swapped().expect("a per-axle schedule");
                    let r = spec.resistance(chain.x[k]);
                    swapped.slice(r).map_err(|e| fail(problem, e))
                })
                .collect::<Result<Vec<_>, ScheduleError>>()?;
            Some(slices)
        }
        _ => None,
    };
    let other_feasible: Vec<(usize, &BandOptimum)> = others
        .iter()
        .flatten()
        .zip(&feasible)
        .filter_map(|(o, &(i, _))| match o {
            BandOutcome::Feasible(opt) => Some((i, opt)),
            BandOutcome::Infeasible(_) => None,
        })
        .collect();
    let other_chain = match others {
        None => None,
        Some(_) => Some(refine_chain(spec, &other_feasible).map_err(|message| {
            ScheduleError::Refinement {
                context: format!("{}, the other axle", context(speed, &road)),
                message,
            }
        })?),
    };
    // The scheduled axle's slices at the other axle's refined R (in
    // parallel): what binds, and the interval, of the pair as written.
    let own_slices: Vec<Option<BandOptimum>> = match (&other_chain, &spec.also) {
        (Some(other_chain), Some(Also::Resistance(axis))) => other_feasible
            .par_iter()
            .enumerate()
            .map(|(j, &(i, _))| {
                let problem = bands[i].0.sharing();
                match problem.slice(axis.value(other_chain.x[j])) {
                    Ok(BandOutcome::Feasible(o)) => Ok(Some(o)),
                    Ok(BandOutcome::Infeasible(_)) => Ok(None),
                    Err(e) => Err(fail(&bands[i].0, e)),
                }
            })
            .collect::<Result<Vec<_>, ScheduleError>>()?,
        _ => Vec::new(),
    };
    for (k, &(i, opt)) in feasible.iter().enumerate() {
        let problem = &bands[i].0;
        let x = chain.x[k];
        let r = spec.resistance(x);
        let mut binding = Vec::new();
        let (other, other_axle) = match (&others, &other_chain, &spec.also) {
            (Some(slices), Some(other_chain), Some(Also::Resistance(axis))) => {
                let slice = match &slices[k] {
                    BandOutcome::Feasible(o) => o,
                    // Not expected: the refined R lies in its interval at
                    // the joint optimum's other R, so that R is feasible on
                    // this slice; only a feasible set too narrow for the
                    // slice's scan and margin search ends here, reported
                    // (conservatively) as infeasible.
                    BandOutcome::Infeasible(why) => {
                        rows[i].outcome = BandOutcome::Infeasible(format!(
                            "{why} (at {} = {} ohm, refined)",
                            spec.variable.path,
                            super::spec::sig(r)
                        ));
                        continue;
                    }
                };
                let j = other_feasible
                    .iter()
                    .position(|&(b, _)| b == i)
                    .expect("a feasible slice");
                let axle = axis.axle().unwrap_or("other");
                let own_slice = own_slices[j].clone();
                binding.extend(chain.binding(spec, k, own_slice.as_ref().unwrap_or(opt), ""));
                binding.extend(other_chain.binding(spec, j, slice, &format!(" ({axle})")));
                let r_other = axis.value(other_chain.x[j]);
                let damping = problem
                    .design(r, r_other)
                    .map_or(f64::NAN, |d| axis.actuator(&d).electrical_damping());
                let other_axle = OtherAxle {
                    slice: slice.clone(),
                    own_slice,
                    electrical_damping: damping,
                };
                (r_other, Some(other_axle))
            }
            _ => {
                binding.extend(chain.binding(spec, k, opt, ""));
                (opt.other, None)
            }
        };
        let outputs = problem
            .outputs(r, other)
            .map_err(|reason| fail(problem, reason))?;
        binding.dedup();
        rows[i].refined = Some(RefinedBand {
            load_resistance: r,
            electrical_damping: problem.design(r, other).map_or(f64::NAN, |d| {
                spec.variable.actuator(&d).electrical_damping()
            }),
            other,
            other_axle,
            outputs,
            binding,
        });
    }
    let qp_status = match &other_chain {
        Some(c) if !other_feasible.is_empty() && c.status != qp_status => {
            format!("{qp_status}; other axle: {}", c.status)
        }
        _ => qp_status,
    };
    Ok(GroupSchedule {
        speed,
        road,
        qp_status,
        qp_objective: chain.objective + other_chain.as_ref().map_or(0.0, |c| c.objective),
        rows,
    })
}

/// The refinement QP's solution over a chain of feasible band optima.
struct RefinedChain {
    /// Band-index gaps between consecutive optima.
    spacing: Vec<f64>,
    /// The QP's solution (unclamped), for the rate-limit test.
    raw: Vec<f64>,
    /// Refined `x_b` per optimum, clamped to its feasible interval.
    x: Vec<f64>,
    status: String,
    objective: f64,
}

/// Solves the refinement QP of `optima` (band index, optimum).
fn refine_chain(
    spec: &ScheduleSpec,
    optima: &[(usize, &BandOptimum)],
) -> Result<RefinedChain, String> {
    let qp = RefineProblem {
        target: optima.iter().map(|(_, o)| o.ln_r).collect(),
        curvature: optima.iter().map(|(_, o)| o.curvature).collect(),
        lower: optima.iter().map(|(_, o)| o.interval[0]).collect(),
        upper: optima.iter().map(|(_, o)| o.interval[1]).collect(),
        smoothing: spec.smoothing,
        max_step: spec.max_step,
        spacing: optima
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) as f64)
            .collect(),
    };
    let refined = qp.solve()?;
    let x = optima
        .iter()
        .zip(&refined.x)
        .map(|((_, o), x)| x.clamp(o.interval[0], o.interval[1]))
        .collect();
    Ok(RefinedChain {
        spacing: qp.spacing,
        raw: refined.x,
        x,
        status: refined.status.to_string(),
        objective: refined.objective,
    })
}

impl RefinedChain {
    /// What is active at optimum `k`'s refined value: its interval's
    /// bounds or constraints, the rate limit; each text with `suffix`.
    fn binding(
        &self,
        spec: &ScheduleSpec,
        k: usize,
        opt: &BandOptimum,
        suffix: &str,
    ) -> Vec<String> {
        let x = self.x[k];
        let mut binding = Vec::new();
        for (end, limit) in opt.interval.iter().zip(&opt.limits) {
            if (x - end).abs() <= BINDING_TOLERANCE {
                match limit {
                    Limit::Bound => binding.push(format!("bounds{suffix}")),
                    Limit::Constraints(cs) => binding.extend(
                        cs.iter()
                            .map(|&c| format!("{}{suffix}", spec.constraints[c].text)),
                    ),
                }
            }
        }
        if let Some(delta) = spec.max_step {
            let active = |j: usize| {
                (self.raw[j + 1] - self.raw[j]).abs() >= delta * self.spacing[j] - BINDING_TOLERANCE
            };
            if (k > 0 && active(k - 1)) || (k + 1 < self.x.len() && active(k)) {
                binding.push(format!("rate limit{suffix}"));
            }
        }
        binding
    }
}
