//! What `run`, `merge` and `schedule` do after their results are complete:
//! the study copy, `overview.svg`, the designs summary and the warnings.
//! Each file is written atomically and is a pure function of the finished
//! result files, so resumed, sharded and merged runs write the same bytes.

use crate::conditions::DESIGNS_FILE;
use crate::rundir::{RunDir, STUDY_COPY};
use crate::study::Study;
use std::path::{Path, PathBuf};

/// The overview's file name.
pub const OVERVIEW_FILE: &str = "overview.svg";

fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    crate::output::write_atomic(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// After `run` into `dir`: writes the study copy (`run-study.toml`) and,
/// when `dir` holds the whole grid (`whole`), `overview.svg`. Returns the
/// lines to print: the designs summary, the overview's path, the warnings.
pub fn after_run(dir: &Path, study: Option<&Study>, whole: bool) -> Result<Vec<String>, String> {
    if let Some(s) = study {
        write(&dir.join(STUDY_COPY), s.source.as_bytes())?;
    }
    if !whole {
        return Ok(Vec::new());
    }
    let mut lines = Vec::new();
    let run = RunDir::open(dir)?;
    if let Some(c) = &run.conditions {
        let stable = count_stable(&run.path(DESIGNS_FILE))?;
        lines.push(format!(
            "designs: {} designs x {} conditions ({}), {stable} stable under every condition -> {}",
            c.design_count(),
            c.condition_count(),
            c.condition_axes().join(", "),
            run.path(DESIGNS_FILE).display()
        ));
    }
    // The study's name as run.toml records it: the same for a run and a
    // merge of its shards.
    let title = run
        .manifest
        .as_deref()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("study")?.as_str().map(str::to_string))
        .or_else(|| study.map(|s| s.name.clone()))
        .unwrap_or_default();
    if let Some(fig) = crate::figures::overview(&run, &title)? {
        let path = dir.join(OVERVIEW_FILE);
        write(&path, fig.render().as_bytes())?;
        lines.push(format!("overview -> {}", path.display()));
    }
    for w in crate::warnings::warnings(&run)? {
        lines.push(w.to_string());
    }
    Ok(lines)
}

fn count_stable(path: &Path) -> Result<usize, String> {
    let header = crate::table::read_header_of(path)?;
    let s = crate::table::Layout::of(&header).stable;
    let mut n = 0;
    let wanted: Vec<usize> = s.into_iter().collect();
    crate::table::stream(path, &wanted, |row| {
        n += usize::from(s.is_some_and(|s| row.is_true(s)));
    })?;
    Ok(n)
}

/// After `merge` of `shards` into `out`: the first shard's study copy,
/// then as [`after_run`] for the whole grid.
pub fn after_merge(shards: &[PathBuf], out: &Path) -> Result<Vec<String>, String> {
    if let Some(first) = shards.first() {
        let copy = first.join(STUDY_COPY);
        if copy.exists() {
            let text = std::fs::read(&copy).map_err(|e| format!("{}: {e}", copy.display()))?;
            write(&out.join(STUDY_COPY), &text)?;
        }
    }
    after_run(out, None, true)
}

/// After `schedule` into `dir`: `schedule_loss.csv` and the warnings.
pub fn after_schedule(
    dir: &Path,
    schedule: &crate::schedule::Schedule,
) -> Result<Vec<String>, String> {
    crate::warnings::write_schedule_losses(dir, schedule)?;
    let run = RunDir::open(dir)?;
    Ok(run
        .schedule_loss
        .as_ref()
        .map(crate::warnings::loss_warnings)
        .unwrap_or_default()
        .iter()
        .map(|w| w.to_string())
        .collect())
}
