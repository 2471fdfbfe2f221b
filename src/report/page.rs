//! The report page of a result directory.

use super::html::{escape, html_table, inline_svg, table_html, STYLE};
use crate::rundir::RunDir;
use crate::table::{read_header_of, stream, Layout, Table};
use crate::warnings::{constraint_counts, warnings, Warning};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The report's file name in DIR.
pub const REPORT_FILE: &str = "report.html";

/// Most rows of a table shown.
pub const MAX_TABLE_ROWS: usize = 200;

/// Status counts of a `points.csv`.
fn status_counts(path: &Path) -> Result<Vec<(String, usize)>, String> {
    let header = read_header_of(path)?;
    let Some(status) = Layout::of(&header).status else {
        return Ok(Vec::new());
    };
    let mut counts: Vec<(String, usize)> = Vec::new();
    stream(path, &[], |row| {
        let text = row.text(status);
        let s = String::from_utf8_lossy(&text);
        match counts.iter_mut().find(|c| c.0 == s) {
            Some(c) => c.1 += 1,
            None => counts.push((s.into_owned(), 1)),
        }
    })?;
    Ok(counts)
}

/// The SVG files of `dir`, sorted by name.
pub fn figures_of(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("svg") && p.is_file())
        .collect();
    v.sort();
    Ok(v)
}

fn name_of(run: &RunDir) -> String {
    let from_manifest = run
        .manifest
        .as_deref()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("study")?.as_str().map(str::to_string));
    let from_study = run
        .study
        .as_deref()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("name")?.as_str().map(str::to_string));
    from_manifest
        .or(from_study)
        .unwrap_or_else(|| run.dir.display().to_string())
}

/// The report page of `dir` (nothing written).
pub fn report_html(dir: &Path) -> Result<(String, Vec<Warning>), String> {
    let run = RunDir::open(dir)?;
    let name = name_of(&run);
    let warnings = warnings(&run)?;
    let mut b = String::new();
    let _ = write!(
        b,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>regenopt report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(&name)
    );
    let _ = writeln!(
        b,
        "<h1>{}</h1>\n<p class=\"note\">regenopt {} report of <code>{}</code></p>",
        escape(&name),
        env!("CARGO_PKG_VERSION"),
        escape(&dir.display().to_string())
    );
    // Summary.
    b.push_str("<section id=\"summary\">\n<h2>Run summary</h2>\n<dl class=\"summary\">\n");
    let mut item = |k: &str, v: String| {
        let _ = writeln!(b, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(&v));
    };
    if let Some(m) = run
        .manifest
        .as_deref()
        .and_then(|t| t.parse::<toml::Table>().ok())
    {
        for key in ["fingerprint", "shard", "rows_done", "complete"] {
            if let Some(v) = m.get(key) {
                item(key, v.to_string());
            }
        }
    }
    let points = crate::points_file::points_file(&run.dir);
    if points.exists() {
        let counts = status_counts(&points)?;
        let total: usize = counts.iter().map(|c| c.1).sum();
        let by: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
        let name = points.file_name().unwrap_or_default().to_string_lossy();
        item(&name, format!("{total} rows: {}", by.join(", ")));
    }
    if let Some(c) = &run.conditions {
        item(
            "operating conditions",
            format!(
                "{} ({} conditions per design, {} designs in designs.csv)",
                c.condition_axes().join(", "),
                c.condition_count(),
                c.design_count()
            ),
        );
    }
    if let Some(sel) = &run.selection {
        let objs: Vec<String> = sel
            .objectives
            .iter()
            .map(|o| format!("{} ({})", o.column, o.sense.as_str()))
            .collect();
        item("front over", format!("{}: {}", sel.input, objs.join(", ")));
        if let Some(f) = &run.front {
            item("front", format!("{} rows in pareto.csv", f.len()));
        }
    }
    if let Some(s) = &run.schedule {
        item("schedule", format!("{} rows in schedule.csv", s.len()));
    }
    b.push_str("</dl>\n</section>\n");
    // Warnings.
    b.push_str("<section id=\"warnings\">\n<h2>Warnings</h2>\n");
    if warnings.is_empty() {
        b.push_str("<p class=\"ok\">No warnings.</p>\n");
    } else {
        b.push_str("<ul class=\"warnings\">\n");
        for w in &warnings {
            let _ = writeln!(
                b,
                "<li class=\"warn\"><strong>{}</strong>: {}</li>",
                escape(w.kind),
                escape(&w.text)
            );
        }
        b.push_str("</ul>\n");
    }
    b.push_str("</section>\n");
    // Figures.
    let figs = figures_of(dir)?;
    b.push_str("<section id=\"figures\">\n<h2>Figures</h2>\n");
    if figs.is_empty() {
        b.push_str("<p class=\"note\">No figures in this directory.</p>\n");
    }
    for f in &figs {
        let svg = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
        let file = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let _ = writeln!(
            b,
            "<figure>\n<figcaption>{}</figcaption>\n{}\n</figure>",
            escape(file),
            inline_svg(&svg)
        );
    }
    b.push_str("</section>\n");
    // Front.
    if let (Some(front), Some(sel)) = (&run.front, &run.selection) {
        b.push_str("<section id=\"front\">\n<h2>Pareto front</h2>\n");
        let mut marks = vec![String::new(); front.len()];
        for j in 0..sel.objectives.len() {
            if let Some(i) = run.best(j) {
                marks[i] = "best".into();
            }
        }
        if let Some(k) = run.knee() {
            marks[k] = "knee".into();
        }
        let _ = writeln!(
            b,
            "<p class=\"note\">{} rows, sorted by {}; highlighted: the knee (yellow) and the best row in each objective (blue).</p>",
            front.len(),
            escape(&sel.objectives[0].column)
        );
        b.push_str(&table_html(front, MAX_TABLE_ROWS, &marks));
        if let Some(c) = constraint_counts(&run)? {
            let _ = writeln!(
                b,
                "<h3>Constraints</h3>\n<p class=\"note\">over the {} stable rows of {} ({} rows); {} satisfy all</p>",
                c.stable, escape(&c.input), c.rows, c.feasible
            );
            let rows: Vec<Vec<String>> = c
                .failing
                .iter()
                .map(|(n, t, k)| vec![n.clone(), t.clone(), k.to_string()])
                .collect();
            b.push_str(&html_table(
                &[
                    "constraint".into(),
                    "expression".into(),
                    "rows excluded".into(),
                ],
                &rows,
                &[],
            ));
        }
        b.push_str("</section>\n");
    } else if run.has(crate::conditions::DESIGNS_FILE) {
        let t = Table::read(&run.path(crate::conditions::DESIGNS_FILE))?;
        b.push_str("<section id=\"designs\">\n<h2>Designs</h2>\n");
        b.push_str(&table_html(&t, MAX_TABLE_ROWS, &[]));
        b.push_str("</section>\n");
    }
    // Schedule.
    if let Some(s) = &run.schedule {
        b.push_str("<section id=\"schedule\">\n<h2>Resistance schedule</h2>\n");
        b.push_str(&table_html(s, MAX_TABLE_ROWS, &[]));
        if let Some(l) = &run.schedule_loss {
            let _ = writeln!(
                b,
                "<h3>Refinement loss per band</h3>\n<p class=\"note\">loss = how much worse the goal is at the refined R than at the band's own optimum, as a fraction of the optimum (flagged above {} %)</p>",
                100.0 * crate::warnings::SCHEDULE_LOSS_THRESHOLD
            );
            b.push_str(&table_html(l, MAX_TABLE_ROWS, &[]));
        }
        b.push_str("</section>\n");
    }
    // Study.
    if let Some(study) = &run.study {
        let _ = writeln!(
            b,
            "<section id=\"study\">\n<h2>Study file</h2>\n<pre>{}</pre>\n</section>",
            escape(study)
        );
    }
    b.push_str("</body>\n</html>\n");
    Ok((b, warnings))
}

/// `regenopt report DIR`: writes `DIR/report.html` atomically; returns its
/// path and the warnings.
pub fn report_command(dir: &Path) -> Result<(PathBuf, Vec<Warning>), String> {
    let (html, warnings) = report_html(dir)?;
    let path = dir.join(REPORT_FILE);
    crate::output::write_atomic(&path, html.as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((path, warnings))
}
