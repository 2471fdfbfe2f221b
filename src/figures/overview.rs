//! `overview.svg`: every output column against each swept axis of a run.
//!
//! The file drawn is `designs.csv` when the run has operating conditions
//! (its `<col>_mean` columns against each design axis), else `points.csv`
//! (every output column — every column after `status` — against each grid
//! axis with more than one value, harmonic `road.frequency` included: a
//! response-vs-frequency plot). In the panels of axis `k` there is one line
//! per value of the next swept axis (at most six, evenly chosen), and every
//! other axis is held at the **knee design** of the Pareto front when the
//! study has `[objectives]` over the same file, otherwise at the **middle
//! value** of each axis (its `len/2`-th value in grid order). A constraint
//! of the form `column OP number` (or `k * column`, `column * k`) is drawn
//! as a dashed limit on that column's panels. An axis whose positive values
//! span a factor of 20 or more is drawn on a log scale. Unstable or
//! not-physical points are gaps in the lines.

use super::chart::{Axis, Figure, Limit, Panel, Series};
use super::labels::{axis_label, limits_of};
use crate::rundir::RunDir;
use crate::table::{stream, Layout};

/// Most lines per panel (values of the next axis).
pub const MAX_LINES: usize = 6;

/// Most distinct values tracked per axis.
const MAX_TRACKED: usize = 100_000;

/// Evenly spaced indices into `n` items, at most `k`, first and last kept.
pub fn evenly(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    let mut v: Vec<usize> = (0..k)
        .map(|i| ((i as f64) * (n - 1) as f64 / (k - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// Whether positive `values` want a log axis.
pub fn wants_log(values: &[f64]) -> bool {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    lo > 0.0 && hi / lo >= 20.0
}

/// The overview figure of a run directory, or `None` if it has no swept
/// axis (or no `points.csv`).
pub fn overview(run: &RunDir, title: &str) -> Result<Option<Figure>, String> {
    let designs = run.path(crate::conditions::DESIGNS_FILE);
    let input = if designs.exists() {
        designs
    } else {
        crate::points_file::points_file(&run.dir)
    };
    if !input.exists() {
        return Ok(None);
    }
    let over_designs = input.ends_with(crate::conditions::DESIGNS_FILE);
    // Pass 1: the values of every axis.
    let header = crate::table::read_header_of(&input)?;
    let layout = Layout::of(&header);
    let na = layout.axes.len();
    let mut distinct: Vec<Vec<f64>> = vec![Vec::new(); na];
    let mut seen: Vec<std::collections::HashSet<u64>> = vec![Default::default(); na];
    // Each axis's value in the row before: in grid order most rows repeat
    // it, and a repeat is never a first appearance (no hashing for it).
    // (Compared by bits, as the set is: 0.0 and -0.0 are two values.)
    let mut before = vec![f64::NAN.to_bits(); na];
    stream(&input, &layout.axes, |row| {
        for (k, d) in distinct.iter_mut().enumerate() {
            let x = row.value(layout.axes[k]);
            if x.to_bits() == before[k] {
                continue;
            }
            before[k] = x.to_bits();
            if x.is_finite() && d.len() < MAX_TRACKED && seen[k].insert(x.to_bits()) {
                d.push(x);
            }
        }
    })?;
    let swept: Vec<usize> = (0..na).filter(|&k| distinct[k].len() > 1).collect();
    if swept.is_empty() {
        return Ok(None);
    }
    // The reference design.
    let same_input = run
        .selection
        .as_ref()
        .is_some_and(|s| input == run.front_input(s));
    let knee = if same_input { run.knee() } else { None };
    let mut reference: Vec<f64> = distinct.iter().map(|d| d[d.len() / 2]).collect();
    let note = match (knee, run.front.as_ref()) {
        (Some(i), Some(front)) => {
            for (k, r) in reference.iter_mut().enumerate() {
                if let Some(v) = front.get(i, &header[layout.axes[k]]) {
                    *r = v;
                }
            }
            "other axes held at the knee design of the Pareto front"
        }
        _ => "other axes held at the middle value of each axis",
    };
    let outputs: Vec<usize> = layout
        .outputs
        .iter()
        .copied()
        .filter(|&c| !over_designs || header[c].ends_with("_mean"))
        .collect();
    // Pass 2: the rows on each panel row's lines.
    struct Group {
        axis: usize,
        next: Option<usize>,
        values: Vec<f64>,
        /// Per line: (x, output values).
        lines: Vec<Vec<(f64, Vec<f64>)>>,
    }
    let mut groups: Vec<Group> = swept
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next = (swept.len() > 1).then(|| swept[(i + 1) % swept.len()]);
            let values = match next {
                Some(j) => evenly(distinct[j].len(), MAX_LINES)
                    .into_iter()
                    .map(|t| distinct[j][t])
                    .collect(),
                None => vec![f64::NAN],
            };
            Group {
                axis: k,
                next,
                lines: vec![Vec::new(); values.len()],
                values,
            }
        })
        .collect();
    stream(&input, &layout.axes, |row| {
        for g in groups.iter_mut() {
            let held = (0..na)
                .filter(|&a| a != g.axis && Some(a) != g.next)
                .all(|a| row.value(layout.axes[a]) == reference[a]);
            if !held {
                continue;
            }
            let line = match g.next {
                Some(j) => match g
                    .values
                    .iter()
                    .position(|x| *x == row.value(layout.axes[j]))
                {
                    Some(l) => l,
                    None => continue,
                },
                None => 0,
            };
            g.lines[line].push((
                row.value(layout.axes[g.axis]),
                outputs.iter().map(|&c| row.value(c)).collect(),
            ));
        }
    })?;
    let limits = limits_of(run, &input);
    let mut panels = Vec::new();
    for g in &mut groups {
        for line in &mut g.lines {
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let xname = &header[layout.axes[g.axis]];
        for (oi, &c) in outputs.iter().enumerate() {
            let yname = &header[c];
            let ys: Vec<f64> = g
                .lines
                .iter()
                .flat_map(|l| l.iter().map(|p| p.1[oi]))
                .collect();
            if !ys.iter().any(|y| y.is_finite()) {
                continue;
            }
            let series = g
                .lines
                .iter()
                .zip(&g.values)
                .enumerate()
                .map(|(si, (l, val))| {
                    let name = match g.next {
                        Some(_) => super::chart::number(*val, 6),
                        None => String::new(),
                    };
                    Series::styled(si, name, l.iter().map(|p| [p.0, p.1[oi]]).collect(), true)
                })
                .collect();
            let positive: Vec<f64> = ys.iter().copied().filter(|y| y.is_finite()).collect();
            panels.push(Panel {
                title: format!("{yname} vs {xname}"),
                x: Axis {
                    label: axis_label(xname),
                    log: wants_log(&distinct[g.axis]),
                    range: None,
                },
                y: Axis {
                    label: axis_label(yname),
                    log: wants_log(&positive) && positive.iter().all(|y| *y > 0.0) && {
                        let (lo, hi) = positive
                            .iter()
                            .fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(*y), b.max(*y)));
                        hi / lo > 1e3
                    },
                    range: None,
                },
                series,
                limits: limits
                    .iter()
                    .filter(|(col, _, _)| col == yname)
                    .map(|(_, value, label)| Limit {
                        vertical: false,
                        value: *value,
                        label: label.clone(),
                    })
                    .collect(),
                legend_title: g
                    .next
                    .map(|j| header[layout.axes[j]].clone())
                    .unwrap_or_default(),
                ..Panel::default()
            });
        }
    }
    let held: Vec<String> = (0..na)
        .map(|k| {
            format!(
                "{} = {}",
                header[layout.axes[k]],
                super::chart::number(reference[k], 6)
            )
        })
        .collect();
    Ok(Some(Figure {
        title: format!(
            "{title}: outputs of {} against each swept axis",
            input
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("points.csv")
        ),
        panels,
        columns: 3,
        plot_size: [250.0, 170.0],
        notes: vec![format!("{note}: {}", held.join(", "))],
    }))
}
