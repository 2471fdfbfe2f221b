//! `regenopt plot CSV --x COL --y COL [--color COL] [--by COL] [--where EXPR]... --out FILE.svg`:
//! any view of a results CSV (e.g. power against R, one line per k_a).
//!
//! Rows with `stable = false` (if the file has a `stable` column), rows
//! failing a `--where` constraint and rows without a finite x or y are left
//! out. Without `--by` the rows are markers; with `--by` there is one line
//! per distinct value of that column (in increasing order when numeric,
//! else in order of appearance), points sorted by x, each with its own
//! colour, marker and dash. `--color` shades the markers by a column
//! (colour scale beside the plot). Axes whose positive values span a
//! factor of 20 or more are logarithmic. The input is read into memory.

use super::chart::{number, Axis, Figure, Panel, Series};
use super::labels::long_label as axis_label;
use super::overview::wants_log;
use crate::expr::Constraint;
use crate::table::Table;
use std::path::Path;

/// The options of `regenopt plot`.
#[derive(Debug, Clone, Default)]
pub struct PlotRequest {
    pub x: String,
    pub y: String,
    pub color: Option<String>,
    pub by: Option<String>,
    pub wheres: Vec<String>,
}

/// Most lines `--by` draws.
pub const MAX_GROUPS: usize = 24;

/// The figure of `request` over `table` (`name` names the input), and how
/// many rows it draws.
pub fn plot_figure(
    table: &Table,
    name: &str,
    req: &PlotRequest,
) -> Result<(Figure, usize), String> {
    let x = table.require(&req.x, "--x")?;
    let y = table.require(&req.y, "--y")?;
    let color = req
        .color
        .as_deref()
        .map(|c| table.require(c, "--color"))
        .transpose()?;
    let by = req
        .by
        .as_deref()
        .map(|c| table.require(c, "--by"))
        .transpose()?;
    let names: Vec<&str> = table.header.iter().map(String::as_str).collect();
    let wheres = req
        .wheres
        .iter()
        .map(|w| {
            Constraint::parse(w, |n| names.contains(&n))
                .map_err(|e| format!("--where: {}", e.suggest(names.iter().copied())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut groups: Vec<(String, f64, Vec<usize>)> = Vec::new();
    let mut drawn = 0;
    for i in 0..table.len() {
        if !table.is_stable(i) {
            continue;
        }
        let look = |n: &str| table.get(i, n);
        if !wheres.iter().all(|w| w.holds(&look)) {
            continue;
        }
        if !(table.values[i][x].is_finite() && table.values[i][y].is_finite()) {
            continue;
        }
        let key = by.map(|b| table.cells[i][b].clone()).unwrap_or_default();
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.2.push(i),
            None => {
                let v = by.map_or(f64::NAN, |b| table.values[i][b]);
                groups.push((key, v, vec![i]));
            }
        }
        drawn += 1;
    }
    if groups.len() > MAX_GROUPS {
        return Err(format!(
            "--by {}: {} distinct values, at most {MAX_GROUPS} lines are drawn (narrow it with --where)",
            req.by.as_deref().unwrap_or(""),
            groups.len()
        ));
    }
    if groups.iter().all(|g| g.1.is_finite()) {
        groups.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
    let range = color.map(|c| {
        groups
            .iter()
            .flat_map(|g| g.2.iter().map(|&i| table.values[i][c]))
            .filter(|v| v.is_finite())
            .fold([f64::INFINITY, f64::NEG_INFINITY], |r, v| {
                [r[0].min(v), r[1].max(v)]
            })
    });
    let mut series = Vec::new();
    for (si, (key, val, rows)) in groups.iter().enumerate() {
        let mut rows = rows.clone();
        if by.is_some() {
            rows.sort_by(|a, b| table.values[*a][x].total_cmp(&table.values[*b][x]));
        }
        let label = match &req.by {
            Some(_) if val.is_finite() => number(*val, 6),
            Some(_) => key.clone(),
            None => String::new(),
        };
        let mut s = Series::styled(
            si,
            label,
            rows.iter()
                .map(|&i| [table.values[i][x], table.values[i][y]])
                .collect(),
            by.is_some(),
        );
        if let Some(c) = color {
            s.shades = Some(rows.iter().map(|&i| table.values[i][c]).collect());
            s.opacity = 0.85;
        }
        series.push(s);
    }
    let column = |c: usize| -> Vec<f64> {
        groups
            .iter()
            .flat_map(|g| g.2.iter().map(move |&i| table.values[i][c]))
            .collect()
    };
    let panel = Panel {
        title: format!("{} vs {}", req.y, req.x),
        x: Axis {
            label: axis_label(&req.x),
            log: wants_log(&column(x)),
            range: None,
        },
        y: Axis {
            label: axis_label(&req.y),
            log: wants_log(&column(y)) && {
                let v = column(y);
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(0.0, f64::max);
                hi / lo > 1e3
            },
            range: None,
        },
        series,
        legend_title: req.by.clone().unwrap_or_default(),
        color_scale: match (&req.color, range) {
            (Some(c), Some(r)) if r[0].is_finite() => Some((axis_label(c), r)),
            _ => None,
        },
        ..Panel::default()
    };
    let mut notes = vec![format!("{drawn} of {} rows of {name}", table.len())];
    if !req.wheres.is_empty() {
        notes.push(format!("where {}", req.wheres.join(" and ")));
    }
    Ok((
        Figure {
            title: format!("{} vs {}", req.y, req.x),
            panels: vec![panel],
            columns: 1,
            plot_size: [560.0, 380.0],
            notes,
        },
        drawn,
    ))
}

/// `regenopt plot`: writes `out` (an `.svg`) atomically. Returns a
/// one-line summary.
pub fn plot_command(input: &Path, req: &PlotRequest, out: &Path) -> Result<String, String> {
    if out.extension().and_then(|e| e.to_str()) != Some("svg") {
        return Err(format!("--out {}: give an .svg file", out.display()));
    }
    if std::fs::canonicalize(input)
        .ok()
        .is_some_and(|i| std::fs::canonicalize(out).ok() == Some(i))
    {
        return Err(format!(
            "--out {} is the input: choose another --out",
            out.display()
        ));
    }
    let table = Table::read(input)?;
    let (fig, drawn) = plot_figure(&table, &input.display().to_string(), req)?;
    crate::output::write_atomic(out, fig.render().as_bytes())
        .map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(format!(
        "plot: {drawn} of {} rows -> {}",
        table.len(),
        out.display()
    ))
}
