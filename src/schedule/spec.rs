//! The `[schedule]` section: constants, errors, the validated spec.

use crate::design::{Design, DesignError, RoadLevel, RoadSpec};
use crate::expr::{Constraint, Expr, Relation};
use crate::output::push_f64;
use crate::road::iso8608_gq_n0;
use crate::study::{Locator, Study, StudyError};
use std::fmt;
use std::path::PathBuf;

pub use super::variables::{Also, Axis, FRONT, REAR, SKYHOOK, VARIABLE, ZERO_R_FRACTION};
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
    /// The scheduled R: path, `[R_min, R_max]` (ohm) and search interval.
    pub variable: Axis,
    /// The second decision variable, if any (`also`).
    pub also: Option<Also>,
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

use super::variables::{number, number_pair};

/// Whether `name` is a variable of a schedule goal or constraint for a
/// model with the output columns `outputs`.
fn is_known(outputs: &[&str], variables: &[&str], name: &str) -> bool {
    outputs.contains(&name)
        || variables.contains(&name)
        || name
            .strip_prefix("baseline.")
            .is_some_and(|c| outputs.contains(&c))
}

fn known_names(outputs: &[&str], variables: &[&str]) -> String {
    format!(
        "an output column ({}), baseline.<column>, {}",
        outputs.join(", "),
        variables.join(" or ")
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
        let path = super::variables::variable(t, &study.base, &cx)?;
        let overriding = study.base.vehicle().setup().and_then(|s| {
            let key = VARIABLE.strip_prefix("actuator.").expect("an actuator key");
            s.overriding_axle(key)
        });
        if let (VARIABLE, Some(axle)) = (path, overriding) {
            return Err(cx.error(
                &format!("actuator.{axle}.load_resistance"),
                format!("[actuator.{axle}] sets load_resistance, so a schedule of {VARIABLE} (every corner) would not reach that axle: remove it from [actuator.{axle}] to schedule one R for all corners, or schedule `variable = \"actuator.{axle}.load_resistance\"`"),
            ));
        }
        let RoadSpec::Random {
            level, speed, fit, ..
        } = *study.base.road()
        else {
            return Err(cx.error(
                "road.kind",
                "a schedule needs a random road (kind = \"iso8608\" or \"power-law\"), not a harmonic one",
            ));
        };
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

        let variable = super::variables::axis(path, t.get("bounds"), "bounds", &study.base, &cx)?;
        let also = super::variables::also(t, &variable, &study.base, &cx)?;
        let sky_override = study
            .base
            .vehicle()
            .setup()
            .and_then(|s| s.overriding_axle("skyhook_gain"));
        if let (Some(Also::Skyhook(_)), Some(axle)) = (&also, sky_override) {
            return Err(cx.error(
                &format!("actuator.{axle}.skyhook_gain"),
                format!("[actuator.{axle}] sets skyhook_gain, so `also = \"{SKYHOOK}\"` (every corner) would not reach that axle: remove it from [actuator.{axle}]"),
            ));
        }
        // The names a goal or constraint may use besides the outputs.
        let variables = [variable.path, also.as_ref().map_or(SKYHOOK, Also::path)];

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
        let outputs = study.output_names();
        let known = |name: &str| is_known(&outputs, &variables, name);
        let goal_text = text_of(goal_key, &t[goal_key])?;
        let goal = Goal {
            expr: Expr::parse(&goal_text, known).map_err(|e| {
                cx.error(
                    &goal_path,
                    format!("{e}; expected {}", known_names(&outputs, &variables)),
                )
            })?,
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
                        let c = Constraint::parse(text, known).map_err(|e| {
                            cx.error(
                                "schedule.constraints",
                                format!(
                                    "constraint {}: {e}; expected {}",
                                    i + 1,
                                    known_names(&outputs, &variables)
                                ),
                            )
                        })?;
                        if matches!(c.relation, Relation::Equal | Relation::NotEqual) {
                            return Err(cx.error(
                                "schedule.constraints",
                                format!("constraint {}: a schedule's constraints bound a continuous R: use <=, >=, < or >, not == or !=", i + 1),
                            ));
                        }
                        Ok(c)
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
            variable,
            also,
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

    /// The scheduled `R = e^x`, ohm ([`Axis::value`]).
    pub fn resistance(&self, x: f64) -> f64 {
        self.variable.value(x)
    }

    /// The path of the second variable every band sets: `also`'s, or the
    /// skyhook gain (held at the base design's) without one.
    pub fn second_path(&self) -> &'static str {
        self.also.as_ref().map_or(SKYHOOK, Also::path)
    }

    /// The base design on `road` at `speed`.
    pub fn design_for(
        &self,
        design: Design,
        speed: f64,
        road: &RoadCase,
    ) -> Result<Design, DesignError> {
        let mut r = *design.road();
        if let RoadSpec::Random {
            level, speed: v, ..
        } = &mut r
        {
            *level = road.level;
            *v = speed;
        }
        design.with_road(r)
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

/// How errors and reports name one (speed, road) group.
pub fn context(speed: f64, road: &str) -> String {
    format!("speed {speed} m/s, road {road}")
}
