//! `[conditions]`: validation (errors name the key and its line) and the
//! file `conditions.toml` that a run writes so that `merge` can aggregate
//! without the study file.
//!
//! ```toml
//! [conditions]
//! axes = ["road.gq_n0", "road.speed"]        # grid axes that are operating conditions
//! weights = { "road.speed" = [0.3, 0.7] }    # per value of an axis; default equal
//! ```
//! Weights are normalised per axis (to sum 1); a condition's weight is the
//! product of its axes' weights.

use crate::study::{Study, StudyError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file a run writes beside `points.csv` when the study has
/// `[conditions]`.
pub const CONDITIONS_FILE: &str = "conditions.toml";

/// The aggregated file.
pub const DESIGNS_FILE: &str = "designs.csv";

/// One grid axis, in grid order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionAxis {
    /// Dotted path (the `points.csv` column).
    pub key: String,
    /// Number of values of the axis.
    pub count: usize,
    /// For an operating-condition axis: its normalised weights, one per
    /// value; `None` for a design axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
}

/// The validated `[conditions]` of a study: every grid axis, marked as a
/// condition (with weights) or a design axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conditions {
    pub grid: Vec<ConditionAxis>,
}

fn numbers(v: &toml::Value) -> Option<Vec<f64>> {
    v.as_array()?
        .iter()
        .map(|x| match x {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        })
        .collect()
}

impl Conditions {
    /// The study's `[conditions]`, validated, or `None` without one.
    pub fn from_study(study: &Study) -> Result<Option<Conditions>, StudyError> {
        let Some(table) = &study.sections.conditions else {
            return Ok(None);
        };
        let cx = study.locator();
        let keys: Vec<&str> = study.axes.iter().map(|a| a.key.as_str()).collect();
        for k in table.keys() {
            if k != "axes" && k != "weights" {
                return Err(cx.error(
                    &format!("conditions.{k}"),
                    "unknown key: expected `axes` (grid axes that are operating conditions) or `weights`",
                ));
            }
        }
        let hint = |name: &str| {
            let near = crate::expr::closest_name(name, keys.iter().copied())
                .map(|c| format!("did you mean \"{c}\"? "))
                .unwrap_or_default();
            format!(
                "{near}the grid axes are: {}",
                if keys.is_empty() {
                    "none (add a [grid])".to_string()
                } else {
                    keys.join(", ")
                }
            )
        };
        let axes_value = table.get("axes").ok_or_else(|| {
            cx.error(
                "conditions.axes",
                "missing required key `axes`: the grid axes that are operating conditions, e.g. axes = [\"road.speed\"]",
            )
        })?;
        let list = axes_value.as_array().ok_or_else(|| {
            cx.error(
                "conditions.axes",
                format!(
                    "expected a list of grid axes such as [\"road.speed\"], found {axes_value}"
                ),
            )
        })?;
        if list.is_empty() {
            return Err(cx.error(
                "conditions.axes",
                "no axes: name at least one grid axis that is an operating condition",
            ));
        }
        let mut axes: Vec<String> = Vec::new();
        for item in list {
            let name = item.as_str().ok_or_else(|| {
                cx.error(
                    "conditions.axes",
                    format!("expected a string naming a grid axis, found {item}"),
                )
            })?;
            if !keys.contains(&name) {
                return Err(cx.error(
                    "conditions.axes",
                    format!(
                        "\"{name}\" is not a grid axis of this study: {}",
                        hint(name)
                    ),
                ));
            }
            if axes.iter().any(|a| a == name) {
                return Err(cx.error("conditions.axes", format!("\"{name}\" is listed twice")));
            }
            axes.push(name.to_string());
        }
        let mut weights: Vec<(String, Vec<f64>)> = Vec::new();
        if let Some(w) = table.get("weights") {
            let wt = w.as_table().ok_or_else(|| {
                cx.error(
                    "conditions.weights",
                    format!(
                        "expected a table such as {{ \"road.speed\" = [0.3, 0.7] }}, found {w}"
                    ),
                )
            })?;
            for (axis, value) in wt {
                let key = format!("conditions.weights.{axis}");
                if !axes.contains(axis) {
                    return Err(cx.error(
                        &key,
                        format!(
                            "\"{axis}\" is not one of conditions.axes ({})",
                            axes.join(", ")
                        ),
                    ));
                }
                let count = study
                    .axes
                    .iter()
                    .find(|a| &a.key == axis)
                    .map_or(0, |a| a.values.len());
                let ws = numbers(value).ok_or_else(|| {
                    cx.error(
                        &key,
                        format!("expected a list of {count} numbers (one per value of the axis), found {value}"),
                    )
                })?;
                if ws.len() != count {
                    return Err(cx.error(
                        &key,
                        format!(
                            "expected {count} weights (one per value of the axis), found {}",
                            ws.len()
                        ),
                    ));
                }
                if let Some(bad) = ws.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
                    return Err(cx.error(
                        &key,
                        format!("weights must be finite and >= 0, found {bad}"),
                    ));
                }
                let sum: f64 = ws.iter().sum();
                if !(sum > 0.0 && sum.is_finite()) {
                    return Err(cx.error(
                        &key,
                        "the weights sum to 0: give at least one positive weight",
                    ));
                }
                weights.push((axis.clone(), ws.iter().map(|w| w / sum).collect()));
            }
        }
        let grid = study
            .axes
            .iter()
            .map(|a| ConditionAxis {
                key: a.key.clone(),
                count: a.values.len(),
                weights: axes.contains(&a.key).then(|| {
                    weights
                        .iter()
                        .find(|(k, _)| *k == a.key)
                        .map(|(_, w)| w.clone())
                        .unwrap_or_else(|| vec![1.0 / a.values.len() as f64; a.values.len()])
                }),
            })
            .collect();
        Ok(Some(Conditions { grid }))
    }

    /// Keys of the operating-condition axes, in grid order.
    pub fn condition_axes(&self) -> Vec<&str> {
        self.grid
            .iter()
            .filter(|a| a.weights.is_some())
            .map(|a| a.key.as_str())
            .collect()
    }

    /// Keys of the design axes, in grid order.
    pub fn design_axes(&self) -> Vec<&str> {
        self.grid
            .iter()
            .filter(|a| a.weights.is_none())
            .map(|a| a.key.as_str())
            .collect()
    }

    /// Number of designs (the product of the design axes' lengths).
    pub fn design_count(&self) -> usize {
        self.grid
            .iter()
            .filter(|a| a.weights.is_none())
            .map(|a| a.count)
            .product()
    }

    /// Number of conditions per design.
    pub fn condition_count(&self) -> usize {
        self.grid
            .iter()
            .filter(|a| a.weights.is_some())
            .map(|a| a.count)
            .product()
    }

    /// The header of `designs.csv` for a `points.csv` header: the design
    /// axes, `stable`, then `<col>_mean` and `<col>_max` for every output
    /// column (every column after `status`).
    pub fn designs_header(&self, points_header: &[String]) -> Vec<String> {
        let layout = crate::table::Layout::of(points_header);
        let mut h: Vec<String> = self.design_axes().iter().map(|s| s.to_string()).collect();
        h.push("stable".into());
        for &c in &layout.outputs {
            h.push(format!("{}_mean", points_header[c]));
            h.push(format!("{}_max", points_header[c]));
        }
        h
    }

    /// The text of `conditions.toml`.
    pub fn to_toml(&self) -> String {
        format!(
            "# Written by regenopt: the operating conditions that designs.csv aggregates over (read by `regenopt merge`).\n{}",
            toml::to_string(self).expect("conditions serialise")
        )
    }

    /// Reads the text of `conditions.toml` (`file` names it in errors).
    pub fn from_toml(text: &str, file: &str) -> Result<Conditions, String> {
        toml::from_str(text)
            .map_err(|e| format!("{file}: not a regenopt conditions file: {}", e.message()))
    }

    /// Writes `DIR/conditions.toml` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let path = dir.join(CONDITIONS_FILE);
        crate::output::write_atomic(&path, self.to_toml().as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Reads `DIR/conditions.toml`, if there is one.
    pub fn read(dir: &Path) -> Result<Option<Conditions>, String> {
        let path = dir.join(CONDITIONS_FILE);
        if !path.exists() {
            return Ok(None);
        }
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Conditions::from_toml(&text, &path.display().to_string()).map(Some)
    }
}

/// The conditions the shard directories share (their `conditions.toml`),
/// if they have them. Errors if some have it and some do not, or they
/// differ.
pub fn shard_conditions(dirs: &[PathBuf]) -> Result<Option<Conditions>, String> {
    let shared = crate::output::shared_shard_file(
        dirs,
        CONDITIONS_FILE,
        "has operating conditions",
        "have different operating conditions",
    )?;
    shared
        .map(|(text, d)| {
            Conditions::from_toml(&text, &d.join(CONDITIONS_FILE).display().to_string())
        })
        .transpose()
}

/// Which file a study's front is over: [`DESIGNS_FILE`] if any objective
/// or constraint (`uses`: its key and the columns it names) names a column
/// only `designs.csv` has (`<col>_mean`, `<col>_max`), else `points.csv`.
/// A front over designs may name only `designs.csv` columns: an error at
/// the offending key otherwise (e.g. a condition axis, or a per-point
/// output beside aggregated ones).
pub fn front_input(
    cx: &crate::study::Locator,
    designs_header: &[String],
    uses: &[(String, Vec<&str>)],
) -> Result<String, StudyError> {
    let in_designs = |c: &str| designs_header.iter().any(|h| h == c);
    let aggregated =
        |c: &str| in_designs(c) && c != "stable" && (c.ends_with("_mean") || c.ends_with("_max"));
    let over_designs = uses
        .iter()
        .any(|(_, cols)| cols.iter().any(|c| aggregated(c)));
    if !over_designs {
        return Ok("points.csv".into());
    }
    for (key, cols) in uses {
        if let Some(c) = cols.iter().find(|c| !in_designs(c)) {
            return Err(cx.error(
                key,
                format!(
                    "\"{c}\" is a column of points.csv, but this front is over designs.csv (other objectives or constraints name its aggregated columns): use {c}_mean or {c}_max, or a design axis ({})",
                    designs_header
                        .iter()
                        .take_while(|h| *h != "stable")
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    }
    Ok(DESIGNS_FILE.into())
}
