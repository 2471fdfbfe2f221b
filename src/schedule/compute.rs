//! The whole schedule: every (speed, road) group, its bands and its
//! refinement.

use super::band::{BandOptimum, BandOutcome, BandProblem, Limit};
use super::spec::{context, ScheduleError, ScheduleSpec, BINDING_TOLERANCE};

use super::qp::RefineProblem;

use crate::response::Outputs;
use crate::study::Study;
use rayon::prelude::*;

/// The refined value of one band.
#[derive(Debug, Clone, PartialEq)]
pub struct RefinedBand {
    /// Refined `R`, ohm.
    pub load_resistance: f64,
    /// `c_e = n k_a² / (r_c + R)` at the refined `R`, N s/m.
    pub electrical_damping: f64,
    /// `c_sky`, N s/m.
    pub skyhook_gain: f64,
    /// Band-limited outputs at the refined value.
    pub outputs: Outputs,
    /// What is active at the refined value: constraint texts, "bounds",
    /// "rate limit" (empty: nothing).
    pub binding: Vec<String>,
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
    let qp = RefineProblem {
        target: feasible.iter().map(|(_, o)| o.ln_r).collect(),
        curvature: feasible.iter().map(|(_, o)| o.curvature).collect(),
        lower: feasible.iter().map(|(_, o)| o.interval[0]).collect(),
        upper: feasible.iter().map(|(_, o)| o.interval[1]).collect(),
        smoothing: spec.smoothing,
        max_step: spec.max_step,
        spacing: feasible
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) as f64)
            .collect(),
    };
    let refined = qp.solve().map_err(|message| ScheduleError::Refinement {
        context: context(speed, &road),
        message,
    })?;
    let qp_status = if feasible.is_empty() {
        "no feasible band".to_string()
    } else {
        refined.status.to_string()
    };
    let mut rows: Vec<BandRow> = bands
        .iter()
        .map(|(p, o)| BandRow {
            band: p.band,
            outcome: o.clone(),
            refined: None,
        })
        .collect();
    for (k, &(i, opt)) in feasible.iter().enumerate() {
        let x = refined.x[k].clamp(opt.interval[0], opt.interval[1]);
        let problem = &bands[i].0;
        let r = spec.resistance(x);
        let outputs =
            problem
                .outputs(r, opt.skyhook_gain)
                .map_err(|reason| ScheduleError::Evaluation {
                    context: format!(
                        "{}, band [{}, {}] Hz",
                        context(speed, &road),
                        problem.band[0],
                        problem.band[1]
                    ),
                    reason,
                })?;
        let mut binding = Vec::new();
        for (end, limit) in opt.interval.iter().zip(&opt.limits) {
            if (x - end).abs() <= BINDING_TOLERANCE {
                match limit {
                    Limit::Bound => binding.push("bounds".to_string()),
                    Limit::Constraints(cs) => {
                        binding.extend(cs.iter().map(|&c| spec.constraints[c].text.clone()))
                    }
                }
            }
        }
        if let Some(delta) = spec.max_step {
            let active = |j: usize| {
                (refined.x[j + 1] - refined.x[j]).abs() >= delta * qp.spacing[j] - BINDING_TOLERANCE
            };
            if (k > 0 && active(k - 1)) || (k + 1 < feasible.len() && active(k)) {
                binding.push("rate limit".to_string());
            }
        }
        binding.dedup();
        rows[i].refined = Some(RefinedBand {
            load_resistance: r,
            electrical_damping: problem
                .design(r, opt.skyhook_gain)
                .map_or(f64::NAN, |d| d.actuator().electrical_damping()),
            skyhook_gain: opt.skyhook_gain,
            outputs,
            binding,
        });
    }
    Ok(GroupSchedule {
        speed,
        road,
        qp_status,
        qp_objective: refined.objective,
        rows,
    })
}
