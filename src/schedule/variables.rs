//! The schedule's decision variables: the scheduled load resistance (one R
//! for every corner, or one axle's) with its bounds and its search interval
//! in `ln R`, and the optional second variable (`also`): the skyhook gain,
//! or the other axle's load resistance.

use crate::actuator::Actuator;
use crate::design::Design;
use crate::study::{Locator, StudyError};

/// One R for every corner (the default scheduled variable).
pub const VARIABLE: &str = "actuator.load_resistance";
/// The front axle's R (half-4dof, full-7dof).
pub const FRONT: &str = "actuator.front.load_resistance";
/// The rear axle's R (half-4dof, full-7dof).
pub const REAR: &str = "actuator.rear.load_resistance";
/// The skyhook gain as the second decision variable.
pub const SKYHOOK: &str = "actuator.skyhook_gain";
/// With `R_min = 0` the search in `ln R` starts at this fraction of the
/// coil resistance (the damping is then within 0.1 % of `k_a²/r_c`).
pub const ZERO_R_FRACTION: f64 = 1e-3;

/// A scheduled load resistance: its parameter path, bounds and search
/// interval in `x = ln R`.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// [`VARIABLE`], [`FRONT`] or [`REAR`].
    pub path: &'static str,
    /// `[R_min, R_max]`, ohm, as given.
    pub bounds: [f64; 2],
    /// The search interval in `x = ln R` (`ln R_min`, or
    /// `ln(ZERO_R_FRACTION · r_c)` when `R_min = 0`; `ln R_max`).
    pub search: [f64; 2],
}

impl Axis {
    /// `R = e^x`, ohm, exactly `R_min` or `R_max` at the ends of the
    /// search interval.
    pub fn value(&self, x: f64) -> f64 {
        if x == self.search[1] {
            self.bounds[1]
        } else if x == self.search[0] && self.bounds[0] > 0.0 {
            self.bounds[0]
        } else {
            x.exp()
        }
    }

    /// The axle the path names (`"front"`, `"rear"`), None for every corner.
    pub fn axle(&self) -> Option<&'static str> {
        match self.path {
            FRONT => Some("front"),
            REAR => Some("rear"),
            _ => None,
        }
    }

    /// The actuator this R belongs to in `design`: the axle's (its
    /// `[actuator.<axle>]` overrides applied) or `[actuator]`.
    pub fn actuator(&self, design: &Design) -> Actuator {
        let base = *design.actuator();
        match (self.axle(), design.vehicle().setup()) {
            (Some("front"), Some(s)) => s.actuators(&base).0,
            (Some("rear"), Some(s)) => s.actuators(&base).1,
            _ => base,
        }
    }
}

/// The second decision variable of every band (`also = ...`).
#[derive(Debug, Clone, PartialEq)]
pub enum Also {
    /// `c_sky` in `[c_min, c_max]`, N s/m: optimised per band jointly with
    /// R, held at its band optimum (not refined).
    Skyhook([f64; 2]),
    /// The other axle's R: optimised per band jointly with the scheduled
    /// axle's, then refined by its own QP on the slice at the scheduled
    /// axle's refined R.
    Resistance(Axis),
}

impl Also {
    /// The parameter path.
    pub fn path(&self) -> &'static str {
        match self {
            Also::Skyhook(_) => SKYHOOK,
            Also::Resistance(a) => a.path,
        }
    }
}

/// A TOML float or integer as f64.
pub(super) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A TOML list of exactly two numbers.
pub(super) fn number_pair(v: &toml::Value) -> Option<[f64; 2]> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([a, b]) => Some([number(a)?, number(b)?]),
        _ => None,
    }
}

/// `schedule.variable` (default [`VARIABLE`]): one of the load-resistance
/// paths the base design has.
pub(super) fn variable(
    t: &toml::Table,
    base: &Design,
    cx: &Locator,
) -> Result<&'static str, StudyError> {
    let per_axle = base.has_parameter(FRONT);
    let allowed: &[&'static str] = if per_axle {
        &[VARIABLE, FRONT, REAR]
    } else {
        &[VARIABLE]
    };
    let Some(v) = t.get("variable") else {
        return Ok(VARIABLE);
    };
    let expected = allowed
        .iter()
        .map(|p| format!("\"{p}\""))
        .collect::<Vec<_>>()
        .join(" or ");
    match v.as_str() {
        Some(s) => allowed.iter().copied().find(|p| *p == s).ok_or_else(|| {
            let hint = if per_axle {
                format!("; add `also = \"{SKYHOOK}\"` (or the other axle's R) for a second decision variable")
            } else {
                format!(" (add `also = \"{SKYHOOK}\"` for a second decision variable; per-axle R needs half-4dof or full-7dof)")
            };
            cx.error(
                "schedule.variable",
                format!("cannot schedule \"{s}\": expected {expected}{hint}"),
            )
        }),
        None => Err(cx.error(
            "schedule.variable",
            format!("expected the string {expected}, found {v}"),
        )),
    }
}

/// The resistance axis of `path` from the bounds under `key`
/// (`schedule.bounds` or `schedule.also_bounds`).
pub(super) fn axis(
    path: &'static str,
    bounds: Option<&toml::Value>,
    key: &str,
    base: &Design,
    cx: &Locator,
) -> Result<Axis, StudyError> {
    let key_path = format!("schedule.{key}");
    let bounds = match bounds {
        None => {
            return Err(cx.error(
                &key_path,
                format!(
                "missing required key `{key}`: expected [R_min, R_max] in ohm, e.g. [1.0, 500.0]"
            ),
            ))
        }
        Some(v) => number_pair(v).ok_or_else(|| {
            cx.error(
                &key_path,
                format!("expected [R_min, R_max] in ohm, found {v}"),
            )
        })?,
    };
    if !(bounds[0] >= 0.0 && bounds[1] > bounds[0] && bounds[1].is_finite()) {
        return Err(cx.error(
            &key_path,
            format!(
                "expected [R_min, R_max] with 0 <= R_min < R_max (ohm), got [{}, {}]",
                bounds[0], bounds[1]
            ),
        ));
    }
    let axis = Axis {
        path,
        bounds,
        search: [0.0; 2],
    };
    let r_c = axis.actuator(base).coil_resistance;
    // The key that sets this R's coil resistance: its axle's override, or
    // [actuator].
    let overridden = |axle: &str| {
        base.vehicle().setup().is_some_and(|s| {
            let o = if axle == "front" { &s.front } else { &s.rear };
            o.overrides("coil_resistance")
        })
    };
    let coil_key = match axis.axle() {
        Some(axle) if overridden(axle) => format!("actuator.{axle}.coil_resistance"),
        _ => "actuator.coil_resistance".to_string(),
    };
    let x_lo = if bounds[0] > 0.0 {
        bounds[0].ln()
    } else if r_c > 0.0 && ZERO_R_FRACTION * r_c < bounds[1] {
        (ZERO_R_FRACTION * r_c).ln()
    } else {
        return Err(cx.error(
            &key_path,
            format!("R_min = 0 needs {coil_key} > 0 (and below 1000 R_max) for {path}: with r_c = 0 a short circuit has infinite damping; give R_min > 0"),
        ));
    };
    Ok(Axis {
        search: [x_lo, bounds[1].ln()],
        ..axis
    })
}

/// `schedule.also` and `schedule.also_bounds`: the skyhook gain (bounds
/// required, N s/m) or, when the scheduled variable is one axle's R, the
/// other axle's R (bounds default to the scheduled variable's).
pub(super) fn also(
    t: &toml::Table,
    variable: &Axis,
    base: &Design,
    cx: &Locator,
) -> Result<Option<Also>, StudyError> {
    let other = match variable.path {
        FRONT => Some(REAR),
        REAR => Some(FRONT),
        _ => None,
    };
    let expected = match other {
        Some(o) => format!("\"{SKYHOOK}\" or \"{o}\""),
        None => format!(
            "\"{SKYHOOK}\" (the only second decision variable of `variable = \"{}\"`)",
            variable.path
        ),
    };
    let (v, b) = match (t.get("also"), t.get("also_bounds")) {
        (None, None) => return Ok(None),
        (None, Some(_)) => {
            return Err(cx.error(
                "schedule.also_bounds",
                format!("`also_bounds` needs `also = {expected}`"),
            ))
        }
        (Some(v), b) => (v, b),
    };
    match v.as_str() {
        Some(SKYHOOK) => {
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
                        format!(
                            "expected [c_min, c_max] in N s/m with 0 <= c_min < c_max, found {b}"
                        ),
                    )
                })?;
            Ok(Some(Also::Skyhook(pair)))
        }
        Some(s) if Some(s) == other => {
            let path = other.expect("the other axle");
            // Without its own bounds, the scheduled variable's (the search
            // floor at R_min = 0 follows this axle's coil resistance).
            let (bounds, key) = match b {
                Some(b) => (Some(b), "also_bounds"),
                None => (t.get("bounds"), "bounds"),
            };
            Ok(Some(Also::Resistance(axis(path, bounds, key, base, cx)?)))
        }
        _ => Err(cx.error("schedule.also", format!("expected {expected}, found {v}"))),
    }
}
