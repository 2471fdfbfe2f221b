//! Per-frequency-band load-resistance schedules (`regenopt schedule`).
//!
//! For every speed, road and frequency band of the study's `[schedule]`
//! section this module finds the load resistance `R` (optionally with a
//! skyhook gain `c_sky`) that is best for the band's band-limited outputs
//! ([`crate::bandlimited`]) under the schedule's constraints, and then
//! refines the per-band optima of each (speed, road) into one smooth,
//! bounded, rate-limited schedule with a QP.
//!
//! Conventions (README, "Resistance schedules"):
//! - The decision variable is `x = ln R`. A band's feasible set in `x` (at
//!   its `c_sky`) is an interval `[a_b, b_b]`: the bounds, cut by the
//!   constraints (boundaries bracketed by a scan of [`SCAN_POINTS`] values
//!   and refined by Brent root finding to 1e-12 in `x`).
//! - Per-band optimum `x*_b`: argmin's Brent minimiser on the objective
//!   inside the feasible interval (started in the best scanned cell); with
//!   `also = "actuator.skyhook_gain"`, Nelder–Mead over `(ln R, c_sky)` on a
//!   penalised objective first fixes `c_sky*_b`, then the `R` slice at that
//!   `c_sky` is solved exactly as above, so the optimum is feasible by
//!   construction.
//! - Curvature `h_b = φ_b''(x*_b)` by central differences (step
//!   [`CURVATURE_STEP`] in `ln R`) of the normalised objective
//!   `φ_b = ±J_b / |J_b(x*_b)|` (sign so that smaller is better), floored at
//!   `curvature_floor` (at a constrained optimum the objective may be flat
//!   or concave there).
//! - Refinement QP (clarabel), per (speed, road):
//!   `min Σ ½ h_b (x_b − x*_b)² + λ Σ (x_{b+1} − x_b)²` subject to
//!   `a_b ≤ x_b ≤ b_b` and `|x_{b+1} − x_b| ≤ Δ`. Infeasible bands are left
//!   out; two feasible bands separated by `g` infeasible ones are coupled
//!   with `λ/(g+1)` and `Δ (g+1)` (the values a free chain in between would
//!   give).

use crate::bandlimited::BandQuadrature;
use crate::design::{Design, RoadLevel, RoadSpec};
use crate::expr::{Constraint, Expr, Relation};
use crate::output::{push_f64, write_atomic};
use crate::response::{Evaluation, Outputs, OUTPUT_NAMES};
use crate::road::iso8608_gq_n0;
use crate::study::{Locator, Study, StudyError};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::{BrentOpt, BrentRoot};
use argmin::solver::neldermead::NelderMead;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use rayon::prelude::*;
use std::fmt;
use std::path::{Path, PathBuf};

/// The scheduled variable.
pub const VARIABLE: &str = "actuator.load_resistance";
/// The optional second decision variable (`also = ...`).
pub const SKYHOOK: &str = "actuator.skyhook_gain";
/// Values of `ln R` scanned per band to bracket the feasible interval.
pub const SCAN_POINTS: usize = 129;
/// Grid of the `(ln R, c_sky)` start search: points in `ln R` and in `c_sky`.
pub const SCAN_2D: [usize; 2] = [33, 17];
/// Central-difference step in `ln R` for the curvature `h_b`.
pub const CURVATURE_STEP: f64 = 0.01;
/// Default floor of `h_b`.
pub const DEFAULT_CURVATURE_FLOOR: f64 = 1e-3;
/// Frequencies a band may use, Hz.
pub const BAND_RANGE_HZ: [f64; 2] = [0.01, 1000.0];
/// Distance in `ln R` within which the refined value counts as being on a
/// limit (bound, constraint or rate limit) for the `binding` column.
pub const BINDING_TOLERANCE: f64 = 1e-6;
/// With `R_min = 0` the search in `ln R` starts at this fraction of the
/// coil resistance (the damping is then within 0.1 % of `k_a²/r_c`).
pub const ZERO_R_FRACTION: f64 = 1e-3;

/// Keys of `[schedule]`.
pub const KEYS: [&str; 13] = [
    "bands",
    "speeds",
    "classes",
    "variable",
    "bounds",
    "also",
    "also_bounds",
    "maximize",
    "minimize",
    "constraints",
    "smoothing",
    "max_step",
    "curvature_floor",
];

/// Why a schedule could not be made.
#[derive(Debug)]
pub enum ScheduleError {
    /// The study file (its `[schedule]` section) is not valid.
    Study(StudyError),
    /// A band-limited evaluation or a per-band optimisation failed.
    Evaluation { context: String, reason: String },
    /// The refinement QP did not end with an optimal solution.
    Refinement { context: String, message: String },
    /// Writing the output failed.
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScheduleError::Study(e) => write!(f, "{e}"),
            ScheduleError::Evaluation { context, reason } => write!(f, "{context}: {reason}"),
            ScheduleError::Refinement { context, message } => {
                write!(f, "schedule refinement QP for {context}: {message}")
            }
            ScheduleError::Io { path, error } => {
                write!(f, "cannot write {}: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for ScheduleError {}

impl From<StudyError> for ScheduleError {
    fn from(e: StudyError) -> Self {
        ScheduleError::Study(e)
    }
}

/// The optimisation goal of every band.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    pub expr: Expr,
    /// As written.
    pub text: String,
    pub maximize: bool,
}

impl Goal {
    /// +1 to minimise, −1 to maximise: `sign · J` is minimised.
    pub fn sign(&self) -> f64 {
        if self.maximize {
            -1.0
        } else {
            1.0
        }
    }
}

/// A road of the schedule: its label in `schedule.csv` and its level.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadCase {
    /// ISO 8608 class letter, `power-law`, or `gq_n0=...`.
    pub label: String,
    pub level: RoadLevel,
}

/// A validated `[schedule]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleSpec {
    /// Bands in Hz, increasing and non-overlapping.
    pub bands: Vec<[f64; 2]>,
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
    pub roads: Vec<RoadCase>,
    /// `[R_min, R_max]`, ohm, as given.
    pub bounds: [f64; 2],
    /// The search interval in `x = ln R` (`ln R_min`, or
    /// `ln(ZERO_R_FRACTION · r_c)` when `R_min = 0`; `ln R_max`).
    pub search: [f64; 2],
    /// Bounds of `c_sky` (N s/m) when it is a decision variable.
    pub skyhook: Option<[f64; 2]>,
    pub goal: Goal,
    pub constraints: Vec<Constraint>,
    /// λ of the refinement QP.
    pub smoothing: f64,
    /// Δ, the rate limit on `|x_{b+1} − x_b|` (None: no limit).
    pub max_step: Option<f64>,
    /// Floor of the curvature `h_b`.
    pub curvature_floor: f64,
    /// Whether `a_w_rms` is computed (`[outputs] weighted_acceleration`).
    pub weighted: bool,
    /// The study's base design (everything but R, c_sky, speed and road level).
    pub base: Design,
    /// The `[baseline]` design, for `baseline.<column>`.
    pub baseline: Option<Design>,
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn number_pair(v: &toml::Value) -> Option<[f64; 2]> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([a, b]) => Some([number(a)?, number(b)?]),
        _ => None,
    }
}

fn is_known(name: &str) -> bool {
    OUTPUT_NAMES.contains(&name)
        || name == VARIABLE
        || name == SKYHOOK
        || name
            .strip_prefix("baseline.")
            .is_some_and(|c| OUTPUT_NAMES.contains(&c))
}

fn known_names() -> String {
    format!(
        "an output column ({}), baseline.<column>, {VARIABLE} or {SKYHOOK}",
        OUTPUT_NAMES.join(", ")
    )
}

fn label_of(level: RoadLevel) -> String {
    match level {
        RoadLevel::PowerLaw(_) => "power-law".into(),
        RoadLevel::GqN0(g) => ["A", "B", "C", "D", "E", "F", "G", "H"]
            .iter()
            .find(|c| iso8608_gq_n0(c) == Some(g))
            .map(|c| c.to_string())
            .unwrap_or_else(|| {
                let mut b = Vec::new();
                push_f64(&mut b, g);
                format!("gq_n0={}", String::from_utf8_lossy(&b))
            }),
    }
}

impl ScheduleSpec {
    /// Validates the study's `[schedule]` section. Errors name the key and
    /// its line.
    pub fn from_study(study: &Study) -> Result<ScheduleSpec, StudyError> {
        let cx = study.locator();
        let Some(t) = &study.sections.schedule else {
            return Err(cx.error(
                "schedule",
                "the study has no [schedule] section (see the README, \"Resistance schedules\")",
            ));
        };
        if let Some(k) = t.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(cx.error(
                &format!("schedule.{k}"),
                format!(
                    "unknown key in [schedule]; expected one of: {}",
                    KEYS.join(", ")
                ),
            ));
        }
        let RoadSpec::Random {
            level, speed, fit, ..
        } = study.base.road
        else {
            return Err(cx.error(
                "road.kind",
                "a schedule needs a random road (kind = \"iso8608\" or \"power-law\"), not a harmonic one",
            ));
        };
        if let Some(v) = t.get("variable") {
            match v.as_str() {
                Some(VARIABLE) => {}
                Some(other) => {
                    return Err(cx.error(
                        "schedule.variable",
                        format!("cannot schedule \"{other}\": the scheduled variable is \"{VARIABLE}\" (add `also = \"{SKYHOOK}\"` for a second decision variable)"),
                    ))
                }
                None => {
                    return Err(cx.error(
                        "schedule.variable",
                        format!("expected the string \"{VARIABLE}\", found {v}"),
                    ))
                }
            }
        }
        let speeds = match t.get("speeds") {
            None => vec![speed],
            Some(v) => {
                let items = v.as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
                    cx.error(
                        "schedule.speeds",
                        format!("expected a non-empty list of speeds in m/s, found {v}"),
                    )
                })?;
                items
                    .iter()
                    .map(|s| {
                        number(s)
                            .filter(|x| x.is_finite() && *x > 0.0)
                            .ok_or_else(|| {
                                cx.error(
                                    "schedule.speeds",
                                    format!("expected speeds > 0 in m/s, found {s}"),
                                )
                            })
                    })
                    .collect::<Result<Vec<f64>, _>>()?
            }
        };
        let roads = match t.get("classes") {
            None => vec![RoadCase {
                label: label_of(level),
                level,
            }],
            Some(v) => {
                let items = v.as_array().filter(|a| !a.is_empty()).ok_or_else(|| {
                    cx.error(
                        "schedule.classes",
                        format!("expected a non-empty list of ISO 8608 classes such as [\"B\", \"C\"], found {v}"),
                    )
                })?;
                items
                    .iter()
                    .map(|c| {
                        let g = c.as_str().and_then(iso8608_gq_n0).ok_or_else(|| {
                            cx.error(
                                "schedule.classes",
                                format!(
                                    "unknown ISO 8608 class {c}: expected one of \"A\" … \"H\""
                                ),
                            )
                        })?;
                        Ok(RoadCase {
                            label: c.as_str().unwrap_or_default().to_uppercase(),
                            level: RoadLevel::GqN0(g),
                        })
                    })
                    .collect::<Result<Vec<RoadCase>, StudyError>>()?
            }
        };
        let bands = parse_bands(t.get("bands"), &speeds, fit.band, &cx)?;

        let bounds = match t.get("bounds") {
            None => return Err(cx.error(
                "schedule.bounds",
                "missing required key `bounds`: expected [R_min, R_max] in ohm, e.g. [1.0, 500.0]",
            )),
            Some(v) => number_pair(v).ok_or_else(|| {
                cx.error(
                    "schedule.bounds",
                    format!("expected [R_min, R_max] in ohm, found {v}"),
                )
            })?,
        };
        if !(bounds[0] >= 0.0 && bounds[1] > bounds[0] && bounds[1].is_finite()) {
            return Err(cx.error(
                "schedule.bounds",
                format!(
                    "expected [R_min, R_max] with 0 <= R_min < R_max (ohm), got [{}, {}]",
                    bounds[0], bounds[1]
                ),
            ));
        }
        let r_c = study.base.actuator.coil_resistance;
        let x_lo = if bounds[0] > 0.0 {
            bounds[0].ln()
        } else if r_c > 0.0 && ZERO_R_FRACTION * r_c < bounds[1] {
            (ZERO_R_FRACTION * r_c).ln()
        } else {
            return Err(cx.error(
                "schedule.bounds",
                "R_min = 0 needs actuator.coil_resistance > 0 (and below 1000 R_max): with r_c = 0 a short circuit has infinite damping; give R_min > 0",
            ));
        };
        let search = [x_lo, bounds[1].ln()];

        let skyhook = match (t.get("also"), t.get("also_bounds")) {
            (None, None) => None,
            (None, Some(_)) => {
                return Err(cx.error(
                    "schedule.also_bounds",
                    format!("`also_bounds` needs `also = \"{SKYHOOK}\"`"),
                ))
            }
            (Some(v), b) => {
                if v.as_str() != Some(SKYHOOK) {
                    return Err(cx.error(
                        "schedule.also",
                        format!(
                            "expected \"{SKYHOOK}\" (the only second decision variable), found {v}"
                        ),
                    ));
                }
                let b = b.ok_or_else(|| {
                    cx.error(
                        "schedule.also",
                        "missing `also_bounds = [c_min, c_max]` (N s/m) for the skyhook gain",
                    )
                })?;
                let pair = number_pair(b)
                    .filter(|p| p[0] >= 0.0 && p[1] > p[0] && p[1].is_finite())
                    .ok_or_else(|| {
                        cx.error(
                            "schedule.also_bounds",
                            format!("expected [c_min, c_max] in N s/m with 0 <= c_min < c_max, found {b}"),
                        )
                    })?;
                Some(pair)
            }
        };

        let text_of = |key: &str, v: &toml::Value| -> Result<String, StudyError> {
            v.as_str().map(str::to_string).ok_or_else(|| {
                cx.error(
                    &format!("schedule.{key}"),
                    format!("expected a string such as \"power_mean\", found {v}"),
                )
            })
        };
        let (goal_key, maximize) = match (t.get("maximize"), t.get("minimize")) {
            (Some(_), Some(_)) => {
                return Err(cx.error(
                    "schedule.minimize",
                    "give either `maximize` or `minimize`, not both",
                ))
            }
            (Some(_), None) => ("maximize", true),
            (None, Some(_)) => ("minimize", false),
            (None, None) => {
                return Err(cx.error(
                    "schedule.maximize",
                    "missing the goal: `maximize = \"COLUMN\"` or `minimize = \"COLUMN\"` (e.g. maximize = \"power_mean\")",
                ))
            }
        };
        let goal_path = format!("schedule.{goal_key}");
        let goal_text = text_of(goal_key, &t[goal_key])?;
        let goal = Goal {
            expr: Expr::parse(&goal_text, is_known)
                .map_err(|e| cx.error(&goal_path, format!("{e}; expected {}", known_names())))?,
            text: goal_text.trim().to_string(),
            maximize,
        };
        let constraints = match t.get("constraints") {
            None => Vec::new(),
            Some(v) => {
                let items = v.as_array().ok_or_else(|| {
                    cx.error(
                        "schedule.constraints",
                        format!("expected a list of strings such as [\"tire_load_ratio <= 0.333\"], found {v}"),
                    )
                })?;
                items
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let text = c.as_str().ok_or_else(|| {
                            cx.error(
                                "schedule.constraints",
                                format!("constraint {}: expected a string, found {c}", i + 1),
                            )
                        })?;
                        Constraint::parse(text, is_known).map_err(|e| {
                            cx.error(
                                "schedule.constraints",
                                format!("constraint {}: {e}; expected {}", i + 1, known_names()),
                            )
                        })
                    })
                    .collect::<Result<Vec<Constraint>, StudyError>>()?
            }
        };
        let baseline = study.baseline()?;
        let weighted = study.options.weighted_acceleration;
        let uses: Vec<(&str, Vec<&str>)> =
            std::iter::once((goal_path.as_str(), goal.expr.variables()))
                .chain(
                    constraints
                        .iter()
                        .map(|c| ("schedule.constraints", c.variables())),
                )
                .collect();
        for (key, vars) in &uses {
            for var in vars {
                if var.starts_with("baseline.") && baseline.is_none() {
                    return Err(cx.error(
                        key,
                        format!("`{var}` refers to the baseline design, but the study has no [baseline] section (e.g. [baseline] \"actuator.load_resistance\" = 35.0)"),
                    ));
                }
                if var.ends_with("a_w_rms") && !weighted {
                    return Err(cx.error(
                        key,
                        format!("`{var}` is not computed: [outputs] weighted_acceleration = false"),
                    ));
                }
            }
        }

        let scalar = |key: &str, default: f64, positive: bool| -> Result<f64, StudyError> {
            let path = format!("schedule.{key}");
            match t.get(key) {
                None => Ok(default),
                Some(v) => number(v)
                    .filter(|x| x.is_finite() && if positive { *x > 0.0 } else { *x >= 0.0 })
                    .ok_or_else(|| {
                        cx.error(
                            &path,
                            format!(
                                "expected a number {} , found {v}",
                                if positive { "> 0" } else { ">= 0" }
                            )
                            .replace(" ,", ","),
                        )
                    }),
            }
        };
        let smoothing = scalar("smoothing", 0.0, false)?;
        let max_step = match t.get("max_step") {
            None => None,
            Some(_) => Some(scalar("max_step", 0.0, true)?),
        };
        let curvature_floor = scalar("curvature_floor", DEFAULT_CURVATURE_FLOOR, true)?;
        Ok(ScheduleSpec {
            bands,
            speeds,
            roads,
            bounds,
            search,
            skyhook,
            goal,
            constraints,
            smoothing,
            max_step,
            curvature_floor,
            weighted,
            base: study.base,
            baseline,
        })
    }

    /// `R = e^x`, ohm, exactly `R_min` or `R_max` at the ends of the
    /// search interval.
    pub fn resistance(&self, x: f64) -> f64 {
        if x == self.search[1] {
            self.bounds[1]
        } else if x == self.search[0] && self.bounds[0] > 0.0 {
            self.bounds[0]
        } else {
            x.exp()
        }
    }

    /// The base design on `road` at `speed`.
    pub fn design_for(&self, design: Design, speed: f64, road: &RoadCase) -> Design {
        let mut d = design;
        if let RoadSpec::Random {
            level, speed: v, ..
        } = &mut d.road
        {
            *level = road.level;
            *v = speed;
        }
        d
    }

    /// The problem of band `band` at speed index `s` and road index `r`.
    pub fn band_problem(&self, s: usize, r: usize, band: usize) -> Result<BandProblem<'_>, String> {
        BandProblem::new(self, self.speeds[s], &self.roads[r], self.bands[band])
    }
}

fn parse_bands(
    v: Option<&toml::Value>,
    speeds: &[f64],
    road_band: [f64; 2],
    cx: &Locator,
) -> Result<Vec<[f64; 2]>, StudyError> {
    let key = "schedule.bands";
    let example = "a list of [lo, hi] pairs in Hz, e.g. [[0.5, 1.5], [1.5, 4.0]]";
    let v = v.ok_or_else(|| {
        cx.error(
            key,
            format!("missing required key `bands`: expected {example}"),
        )
    })?;
    let items = v
        .as_array()
        .filter(|a| !a.is_empty())
        .ok_or_else(|| cx.error(key, format!("expected {example}, found {v}")))?;
    let mut bands: Vec<[f64; 2]> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let k = i + 1;
        let [lo, hi] = number_pair(item).ok_or_else(|| {
            cx.error(
                key,
                format!("band {k}: expected [lo, hi] (two numbers in Hz), found {item}"),
            )
        })?;
        let shown = format!("band {k} [{lo}, {hi}] Hz");
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > 0.0) {
            return Err(cx.error(key, format!("{shown}: frequencies must be finite and > 0")));
        }
        if lo >= hi {
            return Err(cx.error(key, format!("{shown}: lo must be below hi")));
        }
        if lo < BAND_RANGE_HZ[0] || hi > BAND_RANGE_HZ[1] {
            return Err(cx.error(
                key,
                format!(
                    "{shown} lies outside {}–{} Hz, the range a suspension schedule can use",
                    BAND_RANGE_HZ[0], BAND_RANGE_HZ[1]
                ),
            ));
        }
        for &v in speeds {
            let (n_lo, n_hi) = (lo / v, hi / v);
            if n_lo < road_band[0] || n_hi > road_band[1] {
                return Err(cx.error(
                    key,
                    format!(
                        "{shown} at {v} m/s spans {n_lo}–{n_hi} cycles/m, outside the road's spatial band [{}, {}] cycles/m (road.band)",
                        road_band[0], road_band[1]
                    ),
                ));
            }
        }
        if let Some(&[plo, phi]) = bands.last() {
            if lo < plo {
                return Err(cx.error(
                    key,
                    format!("{shown} starts below band {i} [{plo}, {phi}] Hz: list bands in increasing frequency"),
                ));
            }
            if lo < phi {
                return Err(cx.error(
                    key,
                    format!("{shown} overlaps band {i} [{plo}, {phi}] Hz (bands may touch, e.g. [0.5, 1.5], [1.5, 4.0], but not overlap)"),
                ));
            }
        }
        bands.push([lo, hi]);
    }
    Ok(bands)
}

// ---------------------------------------------------------------------------
// One band
// ---------------------------------------------------------------------------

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
    /// `R*_b`, ohm ([`ScheduleSpec::resistance`] of `ln_r`).
    pub resistance: f64,
    /// `c_sky` of the band (its optimum when it is a decision variable,
    /// otherwise the base design's), N s/m.
    pub skyhook_gain: f64,
    /// Feasible interval `[a_b, b_b]` in `ln R` at that `c_sky`.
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
/// design's band-limited outputs, and the goal and constraints.
#[derive(Debug, Clone)]
pub struct BandProblem<'a> {
    spec: &'a ScheduleSpec,
    design: Design,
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
        let design = spec.design_for(spec.base, speed, road);
        let random = design
            .road
            .random_road()
            .ok_or("a schedule needs a random road")?;
        let quad = BandQuadrature::new(&random, band, spec.weighted);
        let baseline = match spec.baseline {
            None => None,
            Some(b) => {
                let b = spec.design_for(b, speed, road);
                match quad.response(&b.vehicle.state_space(&b.actuator)) {
                    Evaluation::Stable(o) => Some(o),
                    Evaluation::Unstable => return Err("the baseline design is unstable".into()),
                    Evaluation::Invalid(r) | Evaluation::IllConditioned(r) => {
                        return Err(format!("the baseline design: {r}"))
                    }
                }
            }
        };
        Ok(BandProblem {
            spec,
            design,
            quad,
            baseline,
            speed,
            band,
        })
    }

    /// The design at `R` (ohm) and `c_sky` (N s/m).
    pub fn design(&self, r: f64, c_sky: f64) -> Design {
        let mut d = self.design;
        d.actuator.load_resistance = r;
        d.actuator.skyhook_gain = c_sky;
        d
    }

    /// The base `c_sky` (used when it is not a decision variable).
    pub fn base_skyhook(&self) -> f64 {
        self.design.actuator.skyhook_gain
    }

    /// The baseline design's band-limited outputs, if there is a baseline.
    pub fn baseline_outputs(&self) -> Option<&Outputs> {
        self.baseline.as_ref()
    }

    /// Band-limited outputs at `R`, `c_sky`.
    pub fn outputs(&self, r: f64, c_sky: f64) -> Result<Outputs, String> {
        let d = self.design(r, c_sky);
        if let Some(reason) = d.invalidity() {
            return Err(reason);
        }
        match self.quad.response(&d.vehicle.state_space(&d.actuator)) {
            Evaluation::Stable(o) => Ok(o),
            Evaluation::Unstable => Err(format!("unstable at R = {r} ohm, c_sky = {c_sky}")),
            Evaluation::Invalid(reason) | Evaluation::IllConditioned(reason) => Err(reason),
        }
    }

    fn lookup<'o>(&'o self, o: &'o Outputs, r: f64, c_sky: f64) -> Lookup<'o> {
        Box::new(move |name: &str| {
            if name == VARIABLE {
                return Some(r);
            }
            if name == SKYHOOK {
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
        let r = self.spec.resistance(x);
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
            s.slack.push(match c.relation {
                Relation::AtMost => rr - l,
                Relation::AtLeast => l - rr,
            });
            s.size.push(l.abs() + rr.abs());
            s.lhs.push(l);
            s.rhs.push(rr);
        }
        Ok(s)
    }

    /// Optimises the band: its feasible interval, optimum and curvature.
    pub fn optimise(&self) -> Result<BandOutcome, String> {
        match self.spec.skyhook {
            None => self.slice(self.base_skyhook()),
            Some(bounds) => self.optimise_with_skyhook(bounds),
        }
    }

    /// The optimum over `R` alone at fixed `c_sky`.
    pub fn slice(&self, c_sky: f64) -> Result<BandOutcome, String> {
        let [x_lo, x_hi] = self.spec.search;
        let xs = crate::study::linspace(x_lo, x_hi, SCAN_POINTS, false);
        let samples = xs
            .iter()
            .map(|&x| self.sample(x, c_sky))
            .collect::<Result<Vec<Sample>, String>>()?;
        let m = self.spec.constraints.len();
        let scales = constraint_scales(m, samples.iter());
        let margin = |s: &Sample| normalised_margin(s, &scales);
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
            let x = minimize_1d(|x| g(x).map(|v| -v), lo, hi)?;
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
            let x = minimize_1d(phi, lo, hi)?;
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
            resistance: self.spec.resistance(x_opt),
            skyhook_gain: c_sky,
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
        let root = root_1d(g, inside.min(outside), inside.max(outside))?;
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
        let [lo, hi] = self.spec.bounds;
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
        let sky = if self.spec.skyhook.is_some() || c_sky != 0.0 {
            format!(" at c_sky = {} N s/m", sig(c_sky))
        } else {
            String::new()
        };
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

    /// `(R, c_sky)`: Nelder–Mead on a penalised objective from the best
    /// feasible point of a grid, then the exact `R` slice at the `c_sky`
    /// found (and at the grid's best `c_sky`; the better is kept).
    fn optimise_with_skyhook(&self, c_bounds: [f64; 2]) -> Result<BandOutcome, String> {
        let [x_lo, x_hi] = self.spec.search;
        let [nx, ny] = SCAN_2D;
        let c_span = c_bounds[1] - c_bounds[0];
        let to_c = |y: f64| c_bounds[0] + c_span * y.clamp(0.0, 1.0);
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
                let p = nelder_mead(
                    |p: &[f64]| {
                        let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                        let out = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                        Ok(-margin(&self.sample(x, to_c(y))?) + 1e3 * out)
                    },
                    [s.x, *y],
                    [(x_hi - x_lo) / (nx - 1) as f64, 1.0 / (ny - 1) as f64],
                )?;
                let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                let s = self.sample(x, to_c(y))?;
                if margin(&s) < 0.0 {
                    let mut why = self.infeasibility(
                        &grid.iter().map(|(_, s)| s.clone()).collect::<Vec<_>>(),
                        &scales,
                        to_c(y),
                    );
                    why = why.replace(
                        &format!(" at c_sky = {} N s/m", sig(to_c(y))),
                        &format!(" and c_sky in [{}, {}] N s/m", c_bounds[0], c_bounds[1]),
                    );
                    return Ok(BandOutcome::Infeasible(why));
                }
                (y, x, s.phi)
            }
        };
        let norm = if phi0 != 0.0 { phi0.abs() } else { 1.0 };
        let penalty = 1e6;
        let p = nelder_mead(
            |p: &[f64]| {
                let (x, y) = (p[0].clamp(x_lo, x_hi), p[1].clamp(0.0, 1.0));
                let out = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                let s = self.sample(x, to_c(y))?;
                let viol: f64 = (0..m)
                    .map(|i| (-s.slack[i] / scales[i]).max(0.0).powi(2))
                    .sum();
                Ok(s.phi / norm + penalty * (viol + out))
            },
            [x0, y0],
            [(x_hi - x_lo) / (nx - 1) as f64, 1.0 / (ny - 1) as f64],
        )?;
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
            None => Ok(BandOutcome::Infeasible(format!(
                "no feasible R at the c_sky found ({} N s/m)",
                sig(to_c(p[1]))
            ))),
        }
    }
}

// ---------------------------------------------------------------------------
// argmin wrappers
// ---------------------------------------------------------------------------

struct Cost1<F>(F);

impl<F: Fn(f64) -> Result<f64, String>> CostFunction for Cost1<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, argmin::core::Error> {
        (self.0)(*x).map_err(argmin::core::Error::msg)
    }
}

struct CostN<F>(F);

impl<F: Fn(&[f64]) -> Result<f64, String>> CostFunction for CostN<F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        (self.0)(x).map_err(argmin::core::Error::msg)
    }
}

/// Brent's minimiser (argmin) on `[lo, hi]`, to ~1e-10 in `x`.
fn minimize_1d(f: impl Fn(f64) -> Result<f64, String>, lo: f64, hi: f64) -> Result<f64, String> {
    let solver = BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-10);
    let res = Executor::new(Cost1(f), solver)
        .configure(|s| s.max_iters(500))
        .run()
        .map_err(|e| e.to_string())?;
    res.state()
        .get_best_param()
        .copied()
        .ok_or_else(|| "Brent minimiser returned no point".into())
}

/// Brent's root finder (argmin) on `[lo, hi]` (a sign change), to 1e-12.
fn root_1d(f: impl Fn(f64) -> Result<f64, String>, lo: f64, hi: f64) -> Result<f64, String> {
    let solver = BrentRoot::new(lo, hi, 1e-12);
    let res = Executor::new(Cost1(f), solver)
        .configure(|s| s.max_iters(500))
        .run()
        .map_err(|e| e.to_string())?;
    res.state()
        .get_best_param()
        .copied()
        .ok_or_else(|| "Brent root finder returned no point".into())
}

/// Nelder–Mead (argmin) from `start` with an axis-aligned initial simplex.
fn nelder_mead(
    f: impl Fn(&[f64]) -> Result<f64, String>,
    start: [f64; 2],
    step: [f64; 2],
) -> Result<Vec<f64>, String> {
    let simplex = vec![
        start.to_vec(),
        vec![start[0] + step[0], start[1]],
        vec![start[0], start[1] + step[1]],
    ];
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| e.to_string())?;
    let res = Executor::new(CostN(f), solver)
        .configure(|s| s.max_iters(1000))
        .run()
        .map_err(|e| e.to_string())?;
    res.state()
        .get_best_param()
        .cloned()
        .ok_or_else(|| "Nelder-Mead returned no point".into())
}

// ---------------------------------------------------------------------------
// Refinement QP
// ---------------------------------------------------------------------------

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
    let mut k = vec![vec![0.0; dim + 1]; dim];
    for i in 0..n {
        k[i][..n].copy_from_slice(&p[i]);
        k[i][dim] = -q[i];
    }
    for (j, &r) in active.iter().enumerate() {
        for &(c, v) in &rows[r].0 {
            k[c][n + j] = v;
            k[n + j][c] = v;
        }
        k[n + j][dim] = rows[r].1;
    }
    let scale = k
        .iter()
        .flat_map(|r| r[..dim].iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..dim {
        let piv = (c..dim).max_by(|&i, &j| k[i][c].abs().total_cmp(&k[j][c].abs()))?;
        if k[piv][c].abs() <= 1e-13 * scale {
            return None;
        }
        k.swap(c, piv);
        let (top, rest) = k.split_at_mut(c + 1);
        let pivot_row = &top[c];
        for row in rest.iter_mut() {
            let f = row[c] / pivot_row[c];
            if f != 0.0 {
                for (v, p) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                    *v -= f * p;
                }
            }
        }
    }
    let mut sol = vec![0.0; dim];
    for i in (0..dim).rev() {
        let acc: f64 = (i + 1..dim).map(|j| k[i][j] * sol[j]).sum();
        sol[i] = (k[i][dim] - acc) / k[i][i];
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

// ---------------------------------------------------------------------------
// The whole schedule
// ---------------------------------------------------------------------------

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

/// What [`run_schedule`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleReport {
    pub schedule: Schedule,
    /// `DIR/schedule.csv`.
    pub csv: PathBuf,
    /// `DIR/schedule.svg`.
    pub svg: PathBuf,
}

impl ScheduleReport {
    /// The schedule as a readable text table (what the CLI prints).
    pub fn table(&self) -> String {
        format_table(&self.schedule)
    }
}

fn context(speed: f64, road: &str) -> String {
    format!("speed {speed} m/s, road {road}")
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
                .actuator
                .electrical_damping(),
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

/// Computes the schedule of `study` and writes `out_dir/schedule.csv` and
/// `out_dir/schedule.svg` (each atomically; nothing is written when the
/// study or the computation fails).
pub fn run_schedule(study: &Study, out_dir: &Path) -> Result<ScheduleReport, ScheduleError> {
    let schedule = compute_schedule(study)?;
    let csv_bytes = schedule_csv(&schedule);
    let svg_text = schedule_svg(&schedule).map_err(|reason| ScheduleError::Evaluation {
        context: "schedule.svg".into(),
        reason,
    })?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| ScheduleError::Io { path, error }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let lock_error = |e: crate::lock::LockError| ScheduleError::Io {
        path: out_dir.to_path_buf(),
        error: std::io::Error::other(e.to_string()),
    };
    let mut lock = crate::lock::DirLock::acquire(out_dir).map_err(lock_error)?;
    lock.announce().map_err(lock_error)?;
    let csv = out_dir.join("schedule.csv");
    let svg = out_dir.join("schedule.svg");
    write_atomic(&csv, &csv_bytes).map_err(io(&csv))?;
    write_atomic(&svg, svg_text.as_bytes()).map_err(io(&svg))?;
    Ok(ScheduleReport { schedule, csv, svg })
}

// ---------------------------------------------------------------------------
// Output: CSV, SVG, text table
// ---------------------------------------------------------------------------

/// Column names of `schedule.csv`.
pub fn csv_header(spec: &ScheduleSpec) -> Vec<String> {
    let mut h: Vec<String> = ["speed", "road", "band_lo_hz", "band_hi_hz"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    h.push(format!("{VARIABLE}_band_opt"));
    h.push(VARIABLE.to_string());
    h.push("c_e".to_string());
    if spec.skyhook.is_some() {
        h.push(SKYHOOK.to_string());
    }
    h.extend(OUTPUT_NAMES.iter().map(|s| s.to_string()));
    h.push("binding".into());
    h.push("status".into());
    h.push("curvature".into());
    h.push(format!("{VARIABLE}_feasible_lo"));
    h.push(format!("{VARIABLE}_feasible_hi"));
    h
}

fn float(v: f64) -> String {
    let mut b = Vec::new();
    push_f64(&mut b, v);
    String::from_utf8(b).expect("ascii")
}

/// `schedule.csv` as bytes.
pub fn schedule_csv(s: &Schedule) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(csv_header(&s.spec))
        .expect("in-memory write");
    for g in &s.groups {
        for row in &g.rows {
            let mut rec = vec![
                float(g.speed),
                g.road.clone(),
                float(row.band[0]),
                float(row.band[1]),
            ];
            let opt = match &row.outcome {
                BandOutcome::Feasible(o) => Some(o),
                BandOutcome::Infeasible(_) => None,
            };
            rec.push(opt.map_or(String::new(), |o| float(o.load_resistance())));
            let r = row.refined.as_ref();
            rec.push(r.map_or(String::new(), |r| float(r.load_resistance)));
            rec.push(r.map_or(String::new(), |r| float(r.electrical_damping)));
            if s.spec.skyhook.is_some() {
                rec.push(r.map_or(String::new(), |r| float(r.skyhook_gain)));
            }
            for k in 0..OUTPUT_NAMES.len() {
                rec.push(r.map_or(String::new(), |r| float(r.outputs.values()[k])));
            }
            rec.push(r.map_or(String::new(), |r| r.binding.join("; ")));
            rec.push(row.status());
            rec.push(opt.map_or(String::new(), |o| float(o.curvature)));
            rec.push(opt.map_or(String::new(), |o| float(s.spec.resistance(o.interval[0]))));
            rec.push(opt.map_or(String::new(), |o| float(s.spec.resistance(o.interval[1]))));
            w.write_record(&rec).expect("in-memory write");
        }
    }
    w.into_inner().expect("in-memory write")
}

/// `schedule.svg`: the refined R against frequency (one step line per
/// speed and road, log axes), the per-band optima as circles.
pub fn schedule_svg(s: &Schedule) -> Result<String, String> {
    use plotters::prelude::*;
    let mut text = String::new();
    let bands = &s.spec.bands;
    let (f_lo, f_hi) = (bands[0][0], bands[bands.len() - 1][1]);
    let mut rs: Vec<f64> = Vec::new();
    for g in &s.groups {
        for row in &g.rows {
            if let (BandOutcome::Feasible(o), Some(r)) = (&row.outcome, &row.refined) {
                rs.push(o.load_resistance());
                rs.push(r.load_resistance);
            }
        }
    }
    let (r_min, r_max) = if rs.is_empty() {
        (s.spec.search[0].exp(), s.spec.bounds[1])
    } else {
        let lo = rs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = rs.iter().copied().fold(0.0, f64::max);
        // Start at a power of ten: plotters labels a log axis from there.
        (10f64.powf((lo / 1.2).log10().floor()), hi * 1.5)
    };
    {
        let root = SVGBackend::with_string(&mut text, (900, 560)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: {} {} per band (lines: refined, circles: per-band optimum)",
                    s.name,
                    if s.spec.goal.maximize { "max" } else { "min" },
                    s.spec.goal.text
                ),
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d((f_lo..f_hi).log_scale(), (r_min..r_max).log_scale())
            .map_err(e)?;
        let label = |v: &f64| {
            sig(*v)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        };
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.15))
            .x_labels(12)
            .y_labels(30)
            .x_label_formatter(&label)
            .y_label_formatter(&label)
            .x_desc("frequency band, Hz")
            .y_desc("load resistance R, ohm")
            .draw()
            .map_err(e)?;
        for (gi, g) in s.groups.iter().enumerate() {
            let color = Palette99::pick(gi).to_rgba();
            let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for row in &g.rows {
                match &row.refined {
                    Some(r) => {
                        let seg = segments.last_mut().expect("segment");
                        seg.push((row.band[0], r.load_resistance));
                        seg.push((row.band[1], r.load_resistance));
                    }
                    None => segments.push(Vec::new()),
                }
            }
            let label = format!("{} m/s, {}", g.speed, g.road);
            let mut labelled = false;
            for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                let series = chart
                    .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                    .map_err(e)?;
                if !labelled {
                    series.label(label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                    labelled = true;
                }
            }
            let optima: Vec<(f64, f64)> = g
                .rows
                .iter()
                .filter_map(|row| match &row.outcome {
                    BandOutcome::Feasible(o) => {
                        Some(((row.band[0] * row.band[1]).sqrt(), o.load_resistance()))
                    }
                    BandOutcome::Infeasible(_) => None,
                })
                .collect();
            chart
                .draw_series(
                    optima
                        .into_iter()
                        .map(|p| Circle::new(p, 5, color.stroke_width(2))),
                )
                .map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .draw()
            .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(text)
}

/// Four significant digits, plain or with an exponent.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if (-3..5).contains(&mag) {
        format!("{:.*}", (3 - mag).max(0) as usize, v)
    } else {
        format!("{v:.3e}")
    }
}

/// Output columns the goal and constraints use, in order of appearance.
fn used_outputs(spec: &ScheduleSpec) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    let vars = spec
        .goal
        .expr
        .variables()
        .into_iter()
        .chain(spec.constraints.iter().flat_map(|c| c.variables()));
    for v in vars {
        if let Some(name) = OUTPUT_NAMES.iter().find(|n| **n == v) {
            if !out.contains(name) {
                out.push(name);
            }
        }
    }
    out
}

/// The schedule as a readable text table.
pub fn format_table(s: &Schedule) -> String {
    let spec = &s.spec;
    let mut out = String::new();
    let constraints: Vec<&str> = spec.constraints.iter().map(|c| c.text.as_str()).collect();
    out.push_str(&format!(
        "schedule {}: {} {}{}\n",
        s.name,
        if spec.goal.maximize {
            "maximize"
        } else {
            "minimize"
        },
        spec.goal.text,
        if constraints.is_empty() {
            String::new()
        } else {
            format!(" subject to {}", constraints.join(", "))
        }
    ));
    out.push_str(&format!(
        "R in [{}, {}] ohm, x = ln R, smoothing λ = {}, max_step Δ = {}\n",
        spec.bounds[0],
        spec.bounds[1],
        spec.smoothing,
        spec.max_step.map_or("none".into(), |d| d.to_string())
    ));
    let cols = used_outputs(spec);
    let mut header: Vec<String> = vec![
        "band Hz".into(),
        "R_opt ohm".into(),
        "R ohm".into(),
        "c_e N s/m".into(),
    ];
    if spec.skyhook.is_some() {
        header.push("c_sky N s/m".into());
    }
    header.extend(cols.iter().map(|c| c.to_string()));
    header.push("binding / status".into());
    for g in &s.groups {
        out.push_str(&format!(
            "\n{} (QP: {})\n",
            context(g.speed, &g.road),
            g.qp_status
        ));
        let mut table: Vec<Vec<String>> = vec![header.clone()];
        for row in &g.rows {
            let mut cells = vec![format!("{}–{}", row.band[0], row.band[1])];
            match (&row.outcome, &row.refined) {
                (BandOutcome::Feasible(o), Some(r)) => {
                    cells.push(sig(o.load_resistance()));
                    cells.push(sig(r.load_resistance));
                    cells.push(sig(r.electrical_damping));
                    if spec.skyhook.is_some() {
                        cells.push(sig(r.skyhook_gain));
                    }
                    cells.extend(
                        cols.iter()
                            .map(|c| sig(r.outputs.get(c).unwrap_or(f64::NAN))),
                    );
                    cells.push(r.binding.join("; "));
                }
                _ => {
                    let blanks = 3 + spec.skyhook.is_some() as usize + cols.len();
                    cells.extend(std::iter::repeat_n("-".to_string(), blanks));
                    cells.push(row.status());
                }
            }
            table.push(cells);
        }
        let widths: Vec<usize> = (0..header.len())
            .map(|k| {
                table
                    .iter()
                    .map(|r| r[k].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for r in &table {
            let mut line = String::from(" ");
            for (k, cell) in r.iter().enumerate() {
                let pad = widths[k] - cell.chars().count();
                if k == 0 || k == r.len() - 1 {
                    line.push_str(&format!(" {cell}{}", " ".repeat(pad)));
                } else {
                    line.push_str(&format!(" {}{cell}", " ".repeat(pad)));
                }
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
    out
}
