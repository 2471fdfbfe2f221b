//! The design grid: `[grid]` axes (lists or `{ start, stop, count, scale }`
//! ranges), their size limits, and per-point access to values and designs.

use super::error::StudyError;
use super::locator::Locator;
use crate::design::{Design, DesignError, Setters, PARAMETERS};

/// Largest grid a study may define (points): a product of axis lengths
/// beyond it, or one that does not fit in the index type, is a study error.
pub const MAX_GRID_POINTS: usize = 1_000_000_000_000;

/// Largest number of values of one grid axis (a `{ start, stop, count }`
/// range or a list).
pub const MAX_AXIS_VALUES: usize = 10_000_000;

/// One axis of the design grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// Dotted parameter path, e.g. `actuator.load_resistance`.
    pub key: String,
    pub values: Vec<f64>,
}

/// A study's grid with axis strides and parameter accessors resolved once
/// ([`super::Study::points`]): grid values and designs without string matching.
#[derive(Debug, Clone)]
pub struct GridPoints<'a> {
    axes: &'a [GridAxis],
    base: &'a Design,
    strides: Vec<usize>,
    setters: Setters,
}

impl<'a> GridPoints<'a> {
    /// The grid of `axes` over `base` with its strides and setters resolved.
    pub fn new(axes: &'a [GridAxis], base: &'a Design) -> GridPoints<'a> {
        let mut stride = 1;
        let mut strides = vec![0; axes.len()];
        for (s, axis) in strides.iter_mut().zip(axes).rev() {
            *s = stride;
            stride *= axis.values.len();
        }
        GridPoints {
            axes,
            base,
            strides,
            setters: Setters::new(axes.iter().map(|a| a.key.as_str())),
        }
    }

    /// Number of grid axes.
    pub fn axis_count(&self) -> usize {
        self.strides.len()
    }

    /// Value of axis `k` at grid point `index`.
    pub fn value(&self, index: usize, k: usize) -> f64 {
        self.axes[k].values[self.value_index(index, k)]
    }

    /// Which of axis `k`'s values grid point `index` has.
    pub fn value_index(&self, index: usize, k: usize) -> usize {
        (index / self.strides[k]) % self.axes[k].values.len()
    }

    /// The values of axis `k`.
    pub fn axis_values(&self, k: usize) -> &'a [f64] {
        &self.axes[k].values
    }

    /// The design at grid point `index` (an axis the base design lacks is
    /// skipped; validation rejects such studies), checked in the parts the
    /// axes touch.
    pub fn design(&self, index: usize) -> Result<Design, DesignError> {
        self.setters.apply(self.base, |k| self.value(index, k))
    }

    /// The design the grid's points vary: every point is it with the axes
    /// set ([`GridPoints::set`]).
    pub fn base(&self) -> &Design {
        self.base
    }

    /// [`GridPoints::design`] in place: sets the axes of `design` (the base
    /// design or an earlier point of this grid) to grid point `index`,
    /// checked; on an error `design` is left as it was.
    pub fn set(&self, index: usize, design: &mut Design) -> Result<(), DesignError> {
        self.setters.set(design, |k| self.value(index, k))
    }
}

pub(super) fn grid(
    table: &toml::Table,
    base: &Design,
    cx: &Locator,
) -> Result<Vec<GridAxis>, StudyError> {
    let axes = grid_axes(table, base, cx)?;
    let product = axes
        .iter()
        .try_fold(1u128, |p, a| p.checked_mul(a.values.len() as u128));
    if product.is_none_or(|p| p > MAX_GRID_POINTS as u128) {
        let sizes: Vec<String> = axes
            .iter()
            .map(|a| format!("{} ({})", a.key, a.values.len()))
            .collect();
        let product = product.map_or("more than 2^128".to_string(), |p| p.to_string());
        return Err(cx.error(
            "grid",
            format!(
                "the grid {} has {product} points, more than the maximum {MAX_GRID_POINTS}: use fewer values (or split the study)",
                sizes.join(" x ")
            ),
        ));
    }
    Ok(axes)
}

fn grid_axes(
    table: &toml::Table,
    base: &Design,
    cx: &Locator,
) -> Result<Vec<GridAxis>, StudyError> {
    table
        .iter()
        .map(|(key, spec)| {
            let path = format!("grid.{key}");
            if let Some(field) = key.strip_prefix("actuator.") {
                if let Some(axle) = base.vehicle().setup().and_then(|s| s.overriding_axle(field)) {
                    return Err(cx.error(
                        &path,
                        format!(
                            "[actuator.{axle}] sets {field}, so a grid of actuator.{field} (every corner) would not reach that axle: grid \"actuator.front.{field}\" and \"actuator.rear.{field}\" instead, or remove {field} from [actuator.{axle}]"
                        ),
                    ));
                }
            }
            if !base.has_parameter(key) {
                let known: Vec<&str> = PARAMETERS
                    .iter()
                    .map(|(p, _)| *p)
                    .filter(|p| base.has_parameter(p))
                    .collect();
                return Err(cx.error(
                    &path,
                    format!(
                        "not a parameter of this study; expected one of: {}",
                        known.join(", ")
                    ),
                ));
            }
            let values = axis_values(spec, &path, cx)?;
            Ok(GridAxis {
                key: key.clone(),
                values,
            })
        })
        .collect()
}

pub(super) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn axis_values(spec: &toml::Value, path: &str, cx: &Locator) -> Result<Vec<f64>, StudyError> {
    match spec {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(cx.error(path, "empty list: a grid axis needs at least one value"));
            }
            if items.len() > MAX_AXIS_VALUES {
                return Err(cx.error(
                    path,
                    format!(
                        "{} values: a grid axis has at most {MAX_AXIS_VALUES}",
                        items.len()
                    ),
                ));
            }
            items
                .iter()
                .map(|v| {
                    number(v)
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| cx.error(path, format!("expected a list of numbers, found {v}")))
                })
                .collect()
        }
        toml::Value::Table(t) => range_values(t, path, cx),
        other => Err(cx.error(
            path,
            format!(
                "expected a list of numbers or {{ start, stop, count, scale = \"lin\"|\"log\" }}, found {}",
                other.type_str()
            ),
        )),
    }
}

fn range_values(t: &toml::Table, path: &str, cx: &Locator) -> Result<Vec<f64>, StudyError> {
    if let Some(k) = t
        .keys()
        .find(|k| !["start", "stop", "count", "scale"].contains(&k.as_str()))
    {
        return Err(cx.error(
            &format!("{path}.{k}"),
            "unknown range key: expected start, stop, count, scale",
        ));
    }
    let num = |k: &str| {
        t.get(k)
            .and_then(number)
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                cx.error(
                    &format!("{path}.{k}"),
                    format!("range needs a finite number `{k}`"),
                )
            })
    };
    let (start, stop) = (num("start")?, num("stop")?);
    let count = match t.get("count") {
        Some(toml::Value::Integer(c)) if (1..=MAX_AXIS_VALUES as i64).contains(c) => *c as usize,
        Some(v) => {
            return Err(cx.error(
                &format!("{path}.count"),
                format!("expected an integer in [1, {MAX_AXIS_VALUES}], found {v}"),
            ))
        }
        None => return Err(cx.error(path, "range needs `count` (an integer >= 1)")),
    };
    let scale = match t.get("scale") {
        None => "lin",
        Some(toml::Value::String(s)) if s == "lin" || s == "log" => s.as_str(),
        Some(v) => {
            return Err(cx.error(
                &format!("{path}.scale"),
                format!("expected \"lin\" or \"log\", found {v}"),
            ))
        }
    };
    if scale == "log" && !(start > 0.0 && stop > 0.0) {
        return Err(cx.error(path, "a log range needs start > 0 and stop > 0"));
    }
    Ok(linspace(start, stop, count, scale == "log"))
}

/// `count` values from `start` to `stop` inclusive, evenly spaced (in log if `log`).
pub fn linspace(start: f64, stop: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![start];
    }
    let (a, b) = if log {
        (start.ln(), stop.ln())
    } else {
        (start, stop)
    };
    (0..count)
        .map(|i| match i {
            // The ends exactly as written, whatever the rounding in between.
            0 => start,
            _ if i == count - 1 => stop,
            _ => {
                let x = a + (b - a) * (i as f64 / (count - 1) as f64);
                if log {
                    x.exp()
                } else {
                    x
                }
            }
        })
        .collect()
}
