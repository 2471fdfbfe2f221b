//! What to select: objectives, constraints and the baseline of a front.

use super::objective::{Objective, Sense};

use crate::design::PARAMETERS;
use crate::expr::Constraint;
use crate::response::{Evaluation, Evaluator};
use crate::study::{Study, StudyError};

/// A named constraint of `[constraints]` (or a `--where`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedConstraint {
    pub name: String,
    pub constraint: Constraint,
}

/// What a front is taken over: objectives, constraints and the reference
/// (baseline) design, plus which columns are design variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    pub objectives: Vec<Objective>,
    pub constraints: Vec<NamedConstraint>,
    /// Values of the baseline design by column name (its outputs and its
    /// parameters by dotted path), if the study names one.
    pub baseline: Option<Vec<(String, f64)>>,
    /// Design-variable columns, shown in summaries.
    pub design_columns: Vec<String>,
    /// The file of the run directory the front is taken from:
    /// `points.csv`, or `designs.csv` when the objectives and constraints
    /// name its aggregated columns (a study with `[conditions]`).
    pub input: String,
}

/// [`Selection::input`] of a front over grid points.
pub const POINTS_INPUT: &str = "points.csv";

/// The file `regenopt run` writes beside `pareto.csv` so that `merge` can
/// take the same front without the study file.
pub const SELECTION_FILE: &str = "pareto.toml";

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

impl Selection {
    /// The `[objectives]`, `[constraints]` and `[baseline]` of a study, or
    /// `None` if it has no `[objectives]`. Variables are the output columns
    /// and the grid columns (`baseline.*` too if the study has `[baseline]`,
    /// whose design is evaluated once here). Errors name the key and line.
    pub fn from_study(study: &Study) -> Result<Option<Selection>, StudyError> {
        let cx = study.locator();
        let sections = &study.sections;
        let Some(objectives) = &sections.objectives else {
            if sections.constraints.is_some() {
                return Err(cx.error(
                    "constraints",
                    "[constraints] select rows of a Pareto front: add an [objectives] section (e.g. a_w_rms = \"minimize\")",
                ));
            }
            return Ok(None);
        };
        let grid: Vec<&str> = study.axes.iter().map(|a| a.key.as_str()).collect();
        let outputs = study.output_names();
        // With [conditions], designs.csv's aggregated columns too.
        let conditions = crate::conditions::Conditions::from_study(study)?;
        let designs_header: Vec<String> = conditions
            .as_ref()
            .map(|c| c.designs_header(&crate::output::points_header(study)))
            .unwrap_or_default();
        let is_column = |name: &str| {
            outputs.contains(&name)
                || grid.contains(&name)
                || designs_header.iter().any(|h| h == name)
        };
        let all_columns = || -> Vec<String> {
            outputs
                .iter()
                .chain(&grid)
                .map(|s| s.to_string())
                .chain(designs_header.iter().cloned())
                .collect()
        };
        let columns_hint = || {
            let mut all: Vec<&str> = outputs.clone();
            all.extend(&grid);
            all.join(", ")
        };
        if objectives.is_empty() {
            return Err(cx.error(
                "objectives",
                "no objectives: list output columns with \"minimize\" or \"maximize\" (e.g. a_w_rms = \"minimize\")",
            ));
        }
        let mut objs = Vec::new();
        for (column, value) in objectives {
            let key = format!("objectives.{column}");
            if !is_column(column) {
                return Err(cx.error(
                    &key,
                    format!(
                        "unknown column \"{column}\": expected an output or grid column ({}){}",
                        columns_hint(),
                        did_you_mean(column, &all_columns())
                    ),
                ));
            }
            if column == "a_w_rms" && !study.options.weighted_acceleration {
                return Err(cx.error(
                    &key,
                    "a_w_rms is not computed ([outputs] weighted_acceleration = false)",
                ));
            }
            let sense = match value {
                toml::Value::String(s) => Sense::parse(s),
                _ => None,
            }
            .ok_or_else(|| {
                cx.error(
                    &key,
                    format!(
                        "expected \"minimize\" or \"maximize\", found {}",
                        value_text(value)
                    ),
                )
            })?;
            objs.push(Objective {
                column: column.clone(),
                sense,
            });
        }
        let baseline = match study.baseline()? {
            None => None,
            Some(design) => {
                let mut ev = Evaluator::with_options(study.options);
                let outputs = match design.evaluate_with(&mut ev) {
                    Evaluation::Stable(o) => o,
                    Evaluation::Unstable => return Err(cx.error(
                        "baseline",
                        "the baseline design is unstable (an eigenvalue of A has real part >= 0)",
                    )),
                    Evaluation::Invalid(why) => {
                        return Err(cx.error(
                            "baseline",
                            format!("the baseline design is not physical: {why}"),
                        ))
                    }
                    Evaluation::IllConditioned(why) => {
                        return Err(cx.error("baseline", format!("the baseline design: {why}")))
                    }
                };
                let mut values: Vec<(String, f64)> = outputs
                    .columns()
                    .iter()
                    .zip(outputs.values())
                    .filter(|(_, v)| v.is_finite())
                    .map(|(c, v)| (c.name.to_string(), *v))
                    .collect();
                for (p, _) in PARAMETERS {
                    if let Some(v) = design.get(p) {
                        values.push((p.to_string(), v));
                    }
                }
                Some(values)
            }
        };
        let mut constraints = Vec::new();
        if let Some(table) = &sections.constraints {
            for (name, value) in table {
                let key = format!("constraints.{name}");
                let toml::Value::String(text) = value else {
                    return Err(cx.error(
                        &key,
                        format!(
                            "expected a constraint string such as \"tire_load_ratio <= 0.333\", found {}",
                            value_text(value)
                        ),
                    ));
                };
                let constraint =
                    parse_constraint(text, &is_column, &all_columns(), baseline.as_deref())
                        .map_err(|m| cx.error(&key, m))?;
                constraints.push(NamedConstraint {
                    name: name.clone(),
                    constraint,
                });
            }
        }
        let input = crate::conditions::front_input(
            &cx,
            &designs_header,
            &objs
                .iter()
                .map(|o| (format!("objectives.{}", o.column), vec![o.column.as_str()]))
                .chain(constraints.iter().map(|c| {
                    let vars = c.constraint.variables();
                    let vars = vars
                        .into_iter()
                        .filter(|v| !v.starts_with("baseline."))
                        .collect();
                    (format!("constraints.{}", c.name), vars)
                }))
                .collect::<Vec<_>>(),
        )?;
        let design_columns = match &conditions {
            Some(c) if input != POINTS_INPUT => {
                c.design_axes().iter().map(|s| s.to_string()).collect()
            }
            _ => grid.iter().map(|s| s.to_string()).collect(),
        };
        Ok(Some(Selection {
            objectives: objs,
            constraints,
            baseline,
            design_columns,
            input,
        }))
    }

    /// A selection for any CSV with columns `header`: objectives in command
    /// line order, `--where` constraints over any column.
    pub fn for_csv(
        header: &[String],
        objectives: &[(String, Sense)],
        wheres: &[String],
    ) -> Result<Selection, String> {
        if objectives.is_empty() {
            return Err("no objectives: give at least one --min COL or --max COL".into());
        }
        let is_column = |name: &str| header.iter().any(|h| h == name);
        let mut objs: Vec<Objective> = Vec::new();
        for (column, sense) in objectives {
            let flag = match sense {
                Sense::Minimize => "--min",
                Sense::Maximize => "--max",
            };
            if !is_column(column) {
                return Err(format!(
                    "{flag} {column}: unknown column \"{column}\" (columns: {}){}",
                    header.join(", "),
                    did_you_mean(column, header)
                ));
            }
            if objs.iter().any(|o| &o.column == column) {
                return Err(format!(
                    "{flag} {column}: column given twice as an objective"
                ));
            }
            objs.push(Objective {
                column: column.clone(),
                sense: *sense,
            });
        }
        let mut constraints = Vec::new();
        for (i, text) in wheres.iter().enumerate() {
            let constraint = parse_constraint(text, &is_column, header, None)
                .map_err(|m| format!("--where: {m}"))?;
            constraints.push(NamedConstraint {
                name: format!("where{}", i + 1),
                constraint,
            });
        }
        // In regenopt's points.csv the grid columns come before `stable`
        // and the outputs after `status`; in another table, every column
        // that is no model's output.
        let grid_end = match (
            header.iter().position(|h| h == "stable"),
            header.iter().any(|h| h == "status"),
        ) {
            (Some(i), true) => i,
            _ => header.len(),
        };
        let outputs = crate::model::all_output_names();
        let design_columns = header[..grid_end]
            .iter()
            .filter(|h| {
                !outputs.contains(&h.as_str())
                    && h.as_str() != "stable"
                    && h.as_str() != "status"
                    && h.as_str() != "refined"
                    && !objs.iter().any(|o| &o.column == *h)
            })
            .cloned()
            .collect();
        Ok(Selection {
            objectives: objs,
            constraints,
            baseline: None,
            design_columns,
            input: POINTS_INPUT.into(),
        })
    }

    /// The selection as the text of `pareto.toml`.
    pub fn to_toml(&self) -> String {
        let mut t = toml::Table::new();
        t.insert(
            "design_columns".into(),
            toml::Value::Array(
                self.design_columns
                    .iter()
                    .map(|c| toml::Value::String(c.clone()))
                    .collect(),
            ),
        );
        if self.input != POINTS_INPUT {
            t.insert("input".into(), self.input.clone().into());
        }
        let mut o = toml::Table::new();
        for obj in &self.objectives {
            o.insert(obj.column.clone(), obj.sense.as_str().into());
        }
        t.insert("objectives".into(), toml::Value::Table(o));
        let mut c = toml::Table::new();
        for nc in &self.constraints {
            c.insert(nc.name.clone(), nc.constraint.text.clone().into());
        }
        t.insert("constraints".into(), toml::Value::Table(c));
        if let Some(b) = &self.baseline {
            let mut bt = toml::Table::new();
            for (name, v) in b {
                bt.insert(name.clone(), toml::Value::Float(*v));
            }
            t.insert("baseline".into(), toml::Value::Table(bt));
        }
        format!(
            "# Written by regenopt: how pareto.csv was selected (read by `regenopt merge`).\n{}",
            toml::to_string(&t).expect("a selection serialises")
        )
    }

    /// Reads the text of `pareto.toml` (see [`Selection::to_toml`]).
    pub fn from_toml(text: &str, file: &str) -> Result<Selection, String> {
        let bad = |what: &str| format!("{file}: not a regenopt front selection: {what}");
        let t: toml::Table = toml::from_str(text).map_err(|e| bad(e.message()))?;
        let strings = |key: &str| -> Result<Vec<(String, String)>, String> {
            match t.get(key) {
                Some(toml::Value::Table(tab)) => tab
                    .iter()
                    .map(|(k, v)| match v {
                        toml::Value::String(s) => Ok((k.clone(), s.clone())),
                        _ => Err(bad(&format!("{key}.{k} is not a string"))),
                    })
                    .collect(),
                None => Ok(Vec::new()),
                Some(_) => Err(bad(&format!("{key} is not a table"))),
            }
        };
        let mut objectives = Vec::new();
        for (column, s) in strings("objectives")? {
            let sense = Sense::parse(&s).ok_or_else(|| bad(&format!("objectives.{column}")))?;
            objectives.push(Objective { column, sense });
        }
        if objectives.is_empty() {
            return Err(bad("no objectives"));
        }
        let baseline = match t.get("baseline") {
            Some(toml::Value::Table(tab)) => Some(
                tab.iter()
                    .map(|(k, v)| match v {
                        toml::Value::Float(f) => Ok((k.clone(), *f)),
                        toml::Value::Integer(i) => Ok((k.clone(), *i as f64)),
                        _ => Err(bad(&format!("baseline.{k} is not a number"))),
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            ),
            None => None,
            Some(_) => return Err(bad("baseline is not a table")),
        };
        let mut constraints = Vec::new();
        for (name, text) in strings("constraints")? {
            let constraint = parse_constraint(&text, &|_| true, &[], baseline.as_deref())
                .map_err(|m| bad(&format!("constraints.{name}: {m}")))?;
            constraints.push(NamedConstraint { name, constraint });
        }
        let design_columns = match t.get("design_columns") {
            Some(toml::Value::Array(a)) => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| bad("design_columns"))
                })
                .collect::<Result<Vec<_>, _>>()?,
            _ => Vec::new(),
        };
        let input = match t.get("input") {
            None => POINTS_INPUT.to_string(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => return Err(bad("input is not a string")),
        };
        Ok(Selection {
            objectives,
            constraints,
            baseline,
            design_columns,
            input,
        })
    }

    /// The baseline's value of column `name`, if there is a baseline.
    pub fn baseline_value(&self, name: &str) -> Option<f64> {
        self.baseline
            .as_ref()?
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }
}

/// Parses a constraint whose variables are columns (`is_column`) or, given a
/// baseline, `baseline.NAME` for a value the baseline has.
fn parse_constraint(
    text: &str,
    is_column: &dyn Fn(&str) -> bool,
    candidates: &[String],
    baseline: Option<&[(String, f64)]>,
) -> Result<Constraint, String> {
    let known = |name: &str| match name.strip_prefix("baseline.") {
        Some(rest) if !is_column(name) => {
            baseline.is_some_and(|b| b.iter().any(|(n, _)| n == rest))
        }
        _ => is_column(name),
    };
    Constraint::parse(text, known).map_err(|e| {
        let mut names: Vec<String> = candidates.to_vec();
        if let Some(b) = baseline {
            names.extend(b.iter().map(|(n, _)| format!("baseline.{n}")));
        }
        let e = e.suggest(names.iter().map(String::as_str));
        let mut m = e.to_string();
        if e.message.contains("unknown column \"baseline.") {
            m.push_str(if baseline.is_none() {
                " (baseline.* needs a [baseline] section naming the reference design)"
            } else {
                " (the baseline has no such value)"
            });
        }
        m
    })
}

/// ` (did you mean "X"?)` for the closest of `candidates`, or nothing.
pub fn did_you_mean(name: &str, candidates: &[String]) -> String {
    crate::expr::closest_name(name, candidates.iter().map(String::as_str))
        .map(|c| format!(" (did you mean \"{c}\"?)"))
        .unwrap_or_default()
}
