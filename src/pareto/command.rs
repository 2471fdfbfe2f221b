//! Writing fronts: `regenopt pareto`, the front of a run directory and
//! the selection that shards share.

use super::front_csv::{FrontOptions, FrontResult};
use super::objective::Sense;
use super::parallel_csv::front_of_file;
use super::refine::{apply_refinements, refine_front};
use super::selection::{Selection, SELECTION_FILE};
use super::summary::FrontSummary;

use crate::output::{stage, write_atomic};
use crate::study::Study;
use std::path::{Path, PathBuf};

/// The picture's path for a front written to `csv`: its `.svg` sibling.
pub fn svg_path_for(csv: &Path) -> PathBuf {
    csv.with_extension("svg")
}

/// Writes `result` as `csv` and its picture as the `.svg` beside it, each
/// atomically (a `.partial` file renamed).
pub fn write_front(
    result: &FrontResult,
    selection: &Selection,
    csv: &Path,
    title: &str,
) -> Result<Vec<PathBuf>, String> {
    let svg = svg_path_for(csv);
    if svg == csv {
        return Err(format!(
            "{}: the front's CSV must not end in .svg (the picture is written beside it)",
            csv.display()
        ));
    }
    // The picture and the table are independent: each made and written
    // (synced, under a temporary name) side by side, the table while the
    // picture is still being made; both put in place only once both are
    // written, so an error leaves neither file replaced.
    let stage_file = |path: &Path, bytes: Vec<u8>| {
        let staged = stage(path, &bytes).map_err(|e| format!("{}: {e}", path.display()));
        crate::dispose::drop_in_background(bytes);
        staged
    };
    let (table, picture) = rayon::join(
        || stage_file(csv, result.to_csv()),
        || {
            stage_file(
                &svg,
                super::plot::front_svg(result, selection, title)?.into_bytes(),
            )
        },
    );
    let (table, picture) = (table?, picture?);
    for (file, path) in [(table, csv), (picture, svg.as_path())] {
        file.commit()
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(vec![csv.to_path_buf(), svg])
}

/// `regenopt pareto INPUT --min/--max ... --where ... --out FILE`: writes
/// FILE (the front rows) and FILE with extension `.svg`. Nothing is written
/// on error.
pub fn pareto_command(
    input: &Path,
    objectives: &[(String, Sense)],
    wheres: &[String],
    out: &Path,
) -> Result<FrontSummary, String> {
    let header = crate::table::read_header_of(input)?;
    let selection = Selection::for_csv(&header, objectives, wheres)?;
    if svg_path_for(out) == out {
        return Err(format!(
            "--out {}: give the CSV's path (the picture goes to the .svg beside it)",
            out.display()
        ));
    }
    let result = front_of_file(input, &selection, &FrontOptions::default())?;
    let title = format!("Pareto front of {}", input.display());
    let files = write_front(&result, &selection, out, &title)?;
    let mut summary = FrontSummary::new(&result, &selection);
    crate::dispose::drop_in_background(result);
    summary.files = files;
    Ok(summary)
}

/// The front of a finished run directory: reads `DIR/points.csv`, refines
/// `refine.1` points if asked (needs the study), and writes `DIR/pareto.toml`,
/// `DIR/pareto.csv` and `DIR/pareto.svg`.
pub fn run_front(
    dir: &Path,
    selection: &Selection,
    title: &str,
    refine: Option<(&Study, usize)>,
) -> Result<FrontSummary, String> {
    let points = crate::points_file::resolve(dir, &selection.input);
    let mut result = front_of_file(&points, selection, &FrontOptions::default())?;
    let mut stats = None;
    if let Some((study, k)) = refine {
        let refinements = refine_front(study, selection, &result, k);
        stats = Some(apply_refinements(&mut result, selection, &refinements));
    }
    write_selection(dir, selection)?;
    let files = write_front(&result, selection, &dir.join("pareto.csv"), title)?;
    let mut summary = FrontSummary::new(&result, selection);
    crate::dispose::drop_in_background(result);
    summary.files = files;
    summary.refine = stats;
    Ok(summary)
}

/// Writes `DIR/pareto.toml` (the selection) atomically.
pub fn write_selection(dir: &Path, selection: &Selection) -> Result<(), String> {
    let toml_path = dir.join(SELECTION_FILE);
    write_atomic(&toml_path, selection.to_toml().as_bytes())
        .map_err(|e| format!("{}: {e}", toml_path.display()))
}

/// The selection the shard directories share (their `pareto.toml`), if
/// they have one. Errors if some have it and some do not, or they differ.
pub fn shard_selection(dirs: &[PathBuf]) -> Result<Option<Selection>, String> {
    let shared = crate::output::shared_shard_file(
        dirs,
        SELECTION_FILE,
        "has a Pareto front",
        "select different Pareto fronts",
    )?;
    shared
        .map(|(text, d)| Selection::from_toml(&text, &d.join(SELECTION_FILE).display().to_string()))
        .transpose()
}
