//! `regenopt pareto ... --by COL...`: one Pareto front per value of the
//! named columns (e.g. one per road class and speed of a `points.csv`),
//! instead of one front that mixes them.
//!
//! The rows are grouped by the text of the `--by` cells (groups in order of
//! first appearance, which is grid order for a run's files); each group's
//! front is computed by the same function as an ungrouped front (same
//! rules, same order within the group). `FILE` holds the input's header and
//! every group's front rows, group after group; the picture beside it
//! draws the first objective against the second, one colour, marker and
//! line per group. The summary has one block per group.

use crate::figures::{axis_label, Axis, Figure, Panel, Series};
use crate::pareto::{
    front_of_reader, svg_path_for, FrontOptions, FrontResult, FrontSummary, Selection, Sense,
};
use std::fmt::Write as _;
use std::path::Path;

/// The `--by` cells of a group.
type GroupKey = Vec<Vec<u8>>;

/// Most groups `--by` makes.
pub const MAX_GROUPS: usize = 10_000;

/// The fronts of the groups of `input`: `(label, front)` per group.
pub fn grouped_fronts(
    input: &Path,
    selection: &Selection,
    by: &[String],
) -> Result<Vec<(String, FrontResult)>, String> {
    let header = crate::table::read_header_of(input)?;
    let mut cols = Vec::new();
    for b in by {
        match header.iter().position(|h| h == b) {
            Some(i) => cols.push(i),
            None => {
                return Err(format!(
                    "--by {b}: unknown column \"{b}\"{} (columns: {})",
                    crate::pareto::did_you_mean(b, &header),
                    header.join(", ")
                ))
            }
        }
    }
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(input)
        .map_err(|e| format!("{}: {e}", input.display()))?;
    let mut head = csv::Writer::from_writer(Vec::new());
    head.write_record(&header).map_err(|e| e.to_string())?;
    let head = head.into_inner().map_err(|e| e.to_string())?;
    let mut groups: Vec<(GroupKey, csv::Writer<Vec<u8>>)> = Vec::new();
    let mut rec = csv::ByteRecord::new();
    while r
        .read_byte_record(&mut rec)
        .map_err(|e| format!("{}: {e}", input.display()))?
    {
        let key: Vec<Vec<u8>> = cols.iter().map(|&c| rec[c].to_vec()).collect();
        let at = match groups.iter().position(|g| g.0 == key) {
            Some(i) => i,
            None => {
                if groups.len() == MAX_GROUPS {
                    return Err(format!(
                        "--by {}: more than {MAX_GROUPS} groups",
                        by.join(",")
                    ));
                }
                groups.push((key, csv::Writer::from_writer(head.clone())));
                groups.len() - 1
            }
        };
        groups[at]
            .1
            .write_byte_record(&rec)
            .map_err(|e| e.to_string())?;
    }
    let mut out = Vec::new();
    for (key, w) in groups {
        let text = w.into_inner().map_err(|e| e.to_string())?;
        let label: Vec<String> = by
            .iter()
            .zip(&key)
            .map(|(b, v)| format!("{b}={}", String::from_utf8_lossy(v)))
            .collect();
        let name = format!("{} ({})", input.display(), label.join(" "));
        let front = front_of_reader(text.as_slice(), &name, selection, &FrontOptions::default())?;
        out.push((label.join(" "), front));
    }
    Ok(out)
}

/// `regenopt pareto INPUT --min/--max ... --where ... --by COL... --out
/// FILE`: writes FILE and its picture (atomically); returns the summary
/// text. Nothing is written on error.
pub fn grouped_pareto_command(
    input: &Path,
    objectives: &[(String, Sense)],
    wheres: &[String],
    by: &[String],
    out: &Path,
) -> Result<String, String> {
    let header = crate::table::read_header_of(input)?;
    let selection = Selection::for_csv(&header, objectives, wheres)?;
    let svg = svg_path_for(out);
    if svg == out {
        return Err(format!(
            "--out {}: give the CSV's path (the picture goes to the .svg beside it)",
            out.display()
        ));
    }
    let fronts = grouped_fronts(input, &selection, by)?;
    let mut csv_bytes = csv::Writer::from_writer(Vec::new());
    csv_bytes.write_record(&header).map_err(|e| e.to_string())?;
    let mut csv_bytes = csv_bytes.into_inner().map_err(|e| e.to_string())?;
    let mut summary = String::new();
    for (label, front) in &fronts {
        let text = front.to_csv();
        let body = text
            .iter()
            .position(|b| *b == b'\n')
            .map_or(&text[..0], |i| &text[i + 1..]);
        csv_bytes.extend_from_slice(body);
        let _ = writeln!(
            summary,
            "[{label}] {}",
            FrontSummary::new(front, &selection)
        );
    }
    let picture = grouped_svg(
        &fronts,
        &selection,
        &format!("Pareto fronts of {} by {}", input.display(), by.join(", ")),
    )?;
    crate::output::write_atomic(out, &csv_bytes).map_err(|e| format!("{}: {e}", out.display()))?;
    crate::output::write_atomic(&svg, picture.as_bytes())
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    let _ = write!(
        summary,
        "{} fronts -> {}, {}",
        fronts.len(),
        out.display(),
        svg.display()
    );
    Ok(summary)
}

/// The first objective against the second (or against the row order with
/// one objective), one series per group.
fn grouped_svg(
    fronts: &[(String, FrontResult)],
    sel: &Selection,
    title: &str,
) -> Result<String, String> {
    let (xo, yo) = (
        &sel.objectives[0].column,
        sel.objectives.get(1).map(|o| &o.column),
    );
    let mut panel = Panel {
        title: title.to_string(),
        x: Axis {
            label: axis_label(xo),
            ..Axis::default()
        },
        y: Axis {
            label: yo.map_or("front row".to_string(), |c| axis_label(c)),
            ..Axis::default()
        },
        ..Panel::default()
    };
    for (i, (label, f)) in fronts.iter().enumerate().take(crate::figures::MAX_GROUPS) {
        let pts = f
            .rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                [
                    r.objectives[0],
                    r.objectives.get(1).copied().unwrap_or(k as f64),
                ]
            })
            .collect();
        panel
            .series
            .push(Series::styled(i, label.clone(), pts, true));
    }
    let fig = Figure {
        title: title.to_string(),
        panels: vec![panel],
        columns: 1,
        plot_size: [560.0, 380.0],
        notes: if fronts.len() > crate::figures::MAX_GROUPS {
            vec![format!(
                "first {} of {} groups drawn",
                crate::figures::MAX_GROUPS,
                fronts.len()
            )]
        } else {
            Vec::new()
        },
    };
    Ok(fig.render())
}
