//! A run directory: `points.csv` for a study (or one shard of it), written
//! in committed chunks so that an interrupted run can be resumed, and the
//! manifest `run.toml` that records what the directory holds.
//!
//! Protocol (crash-safe at every instant):
//! 1. `run.toml` is written (atomically) with `rows_done = 0, bytes_done = 0`
//!    before `points.csv.partial` is created.
//! 2. Rows are appended to `points.csv.partial`; about every
//!    [`COMMIT_INTERVAL`] the data are synced and `run.toml` is atomically
//!    replaced with the new `rows_done`/`bytes_done`.
//! 3. At the end `run.toml` is written with `complete = true`, then the
//!    partial file is renamed to `points.csv`.
//!
//! `--resume` cuts `points.csv.partial` back to `bytes_done` and continues
//! at `rows_done`; since every row is a pure function of the study and its
//! index, the result is byte-identical to an uninterrupted run.

use crate::engine::{shard_range, sweep, PointResult, SweepSummary};
use crate::output::{
    copy_rows, format_rows, header_line, partial_path, sync_parent, write_atomic, AppendFile,
};
use crate::pareto::{run_front, shard_selection, FrontSummary, Selection};
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How often completed rows are made durable.
pub const COMMIT_INTERVAL: Duration = Duration::from_millis(500);

/// Points evaluated per parallel chunk.
pub const CHUNK_POINTS: usize = 16_384;

/// Contents of `run.toml`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Study name.
    pub study: String,
    /// [`Study::fingerprint`] of the study this directory belongs to.
    pub fingerprint: String,
    /// This shard (1-based) and the number of shards.
    pub shard: usize,
    pub shards: usize,
    /// Grid points of the whole study.
    pub total_points: usize,
    /// This shard's grid indices, `[first_point, end_point)`.
    pub first_point: usize,
    pub end_point: usize,
    /// Rows durably written to the data file.
    pub rows_done: usize,
    /// Bytes durably written, header included.
    pub bytes_done: u64,
    /// Whether `points.csv` is complete.
    pub complete: bool,
}

impl Manifest {
    fn read(dir: &Path) -> Result<Option<Manifest>, RunError> {
        let path = dir.join("run.toml");
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| RunError::io(&path, e))?;
        toml::from_str(&text).map(Some).map_err(|e| {
            RunError(format!(
                "{}: not a regenopt run manifest: {}",
                path.display(),
                e.message()
            ))
        })
    }

    fn write(&self, dir: &Path) -> Result<(), RunError> {
        let path = dir.join("run.toml");
        let text = toml::to_string(self).expect("manifest serialises");
        write_atomic(&path, text.as_bytes()).map_err(|e| RunError::io(&path, e))
    }
}

/// The manifest (`run.toml`) of the run directory `dir`, if it has one.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, RunError> {
    Manifest::read(dir)
}

/// A run failure, with a message for the user.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError(pub String);

impl RunError {
    fn io(path: &Path, e: std::io::Error) -> RunError {
        RunError(format!("{}: {e}", path.display()))
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RunError {}

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSettings {
    /// Shard `k` (1-based) of `n`.
    pub shard: (usize, usize),
    /// Continue an interrupted run in the same directory.
    pub resume: bool,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            shard: (1, 1),
            resume: false,
        }
    }
}

/// Counts of a finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Points evaluated by this invocation (excludes rows already done).
    pub summary: SweepSummary,
    /// Rows found committed when resuming.
    pub resumed_rows: usize,
    /// Rows of this shard.
    pub shard_points: usize,
    /// The Pareto front written (`pareto.csv`, `pareto.svg`), if the study
    /// has `[objectives]`.
    pub pareto: Option<FrontSummary>,
}

/// Parses `K/N` (1 ≤ K ≤ N).
pub fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard expects K/N with 1 <= K <= N (e.g. 3/8), got \"{text}\"");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Runs `study` into `dir` (see the module docs), calling `progress(rows)`
/// after each chunk with the number of rows just added. If the study has
/// `[objectives]`, the Pareto front is written too (see [`run_study_with`]).
pub fn run_study(
    study: &Study,
    dir: &Path,
    settings: RunSettings,
    progress: impl FnMut(usize) + Send,
) -> Result<RunReport, RunError> {
    run_study_with(study, dir, settings, 0, progress)
}

/// [`run_study`], then, if the study has `[objectives]`, the Pareto front
/// of the finished `points.csv` (`DIR/pareto.csv`, `DIR/pareto.svg` and
/// `DIR/pareto.toml`, each written atomically), with `refine` front points
/// refined beyond the grid (0 = none; refinement needs an unsharded run).
/// The study's `[objectives]`/`[constraints]` are validated before anything
/// is written.
pub fn run_study_with(
    study: &Study,
    dir: &Path,
    settings: RunSettings,
    refine: usize,
    progress: impl FnMut(usize) + Send,
) -> Result<RunReport, RunError> {
    let selection = Selection::from_study(study).map_err(|e| RunError(e.to_string()))?;
    if refine > 0 {
        if selection.is_none() {
            return Err(RunError(format!(
                "--refine needs a Pareto front: {} has no [objectives] section",
                study.file
            )));
        }
        if settings.shard.1 > 1 {
            return Err(RunError(
                "--refine needs the whole front: run without --shard (refinement is not part of shards or merge)".into(),
            ));
        }
    }
    let mut report = run_points(study, dir, settings, progress)?;
    if let Some(sel) = &selection {
        let refine = (refine > 0).then_some((study, refine));
        report.pareto = Some(run_front(dir, sel, &study.name, refine).map_err(RunError)?);
    }
    Ok(report)
}

fn run_points(
    study: &Study,
    dir: &Path,
    settings: RunSettings,
    mut progress: impl FnMut(usize) + Send,
) -> Result<RunReport, RunError> {
    let (k, n) = settings.shard;
    let total = study.point_count();
    let range = shard_range(total, k, n);
    let points = dir.join("points.csv");
    let partial = partial_path(&points);
    let existing = Manifest::read(dir)?;
    let fresh = Manifest {
        study: study.name.clone(),
        fingerprint: study.fingerprint(),
        shard: k,
        shards: n,
        total_points: total,
        first_point: range.start,
        end_point: range.end,
        rows_done: 0,
        bytes_done: 0,
        complete: false,
    };
    let mut manifest = if settings.resume {
        let m = existing.ok_or_else(|| {
            RunError(format!(
                "{}: nothing to resume (no run.toml); run without --resume",
                dir.display()
            ))
        })?;
        check_same_run(&m, &fresh, dir)?;
        m
    } else {
        if existing.is_some() || points.exists() || partial.exists() {
            return Err(RunError(format!(
                "{} already holds a run: use --resume to finish it, or choose another --out",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
        fresh.write(dir)?;
        fresh
    };
    let resumed_rows = manifest.rows_done;
    let shard_points = range.len();
    if manifest.complete {
        if partial.exists() {
            std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
        }
        return Ok(RunReport {
            summary: SweepSummary::default(),
            resumed_rows,
            shard_points,
            pareto: None,
        });
    }
    let header = header_line(study);
    let mut data = if manifest.bytes_done == 0 {
        let mut f = AppendFile::create(&partial).map_err(|e| RunError::io(&partial, e))?;
        f.append(&header).map_err(|e| RunError::io(&partial, e))?;
        manifest.rows_done = 0;
        f
    } else {
        AppendFile::resume(&partial, manifest.bytes_done).map_err(|e| RunError::io(&partial, e))?
    };
    let mut last_commit = Instant::now();
    let start = range.start + manifest.rows_done;
    let summary = sweep(
        study,
        start..range.end,
        CHUNK_POINTS,
        |chunk: &[PointResult]| {
            data.append(&format_rows(study, chunk))
                .map_err(|e| RunError::io(&partial, e))?;
            manifest.rows_done += chunk.len();
            if last_commit.elapsed() >= COMMIT_INTERVAL {
                commit(&mut data, &mut manifest, dir, &partial)?;
                last_commit = Instant::now();
            }
            progress(chunk.len());
            Ok::<(), RunError>(())
        },
    )?;
    manifest.complete = true;
    commit(&mut data, &mut manifest, dir, &partial)?;
    drop(data);
    std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
    sync_parent(&points).map_err(|e| RunError::io(&points, e))?;
    Ok(RunReport {
        summary,
        resumed_rows,
        shard_points,
        pareto: None,
    })
}

fn commit(
    data: &mut AppendFile,
    manifest: &mut Manifest,
    dir: &Path,
    partial: &Path,
) -> Result<(), RunError> {
    data.sync().map_err(|e| RunError::io(partial, e))?;
    manifest.bytes_done = data.len;
    manifest.write(dir)
}

fn check_same_run(found: &Manifest, expected: &Manifest, dir: &Path) -> Result<(), RunError> {
    if found.fingerprint != expected.fingerprint {
        return Err(RunError(format!(
            "{} holds a run of a different study (\"{}\", fingerprint {}; this study is {}): choose another --out",
            dir.display(),
            found.study,
            found.fingerprint,
            expected.fingerprint
        )));
    }
    if (found.shard, found.shards) != (expected.shard, expected.shards) {
        return Err(RunError(format!(
            "{} holds shard {}/{}, not {}/{}",
            dir.display(),
            found.shard,
            found.shards,
            expected.shard,
            expected.shards
        )));
    }
    Ok(())
}

/// What `merge` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeReport {
    pub rows: usize,
    /// The Pareto front, if the shards' study has `[objectives]`.
    pub pareto: Option<FrontSummary>,
}

/// Combines complete shard directories of one study into `out`
/// (`points.csv` and `run.toml` as a single complete run would write them,
/// and the Pareto front if the study has one). Returns the number of rows.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, RunError> {
    merge_with_front(dirs, out).map(|r| r.rows)
}

/// [`merge`], reporting the Pareto front too: computed from the merged
/// `points.csv` by the same function as a single run's, under the
/// selection the shards recorded (`pareto.toml`), so it is byte-identical.
pub fn merge_with_front(dirs: &[PathBuf], out: &Path) -> Result<MergeReport, RunError> {
    let mut shards: Vec<(Manifest, PathBuf)> = Vec::new();
    for dir in dirs {
        let m = Manifest::read(dir)?.ok_or_else(|| {
            RunError(format!(
                "{}: not a run directory (no run.toml)",
                dir.display()
            ))
        })?;
        if !m.complete || !dir.join("points.csv").exists() {
            return Err(RunError(format!(
                "{}: shard {}/{} is incomplete ({} of {} rows): finish it with run --resume",
                dir.display(),
                m.shard,
                m.shards,
                m.rows_done,
                m.end_point - m.first_point
            )));
        }
        shards.push((m, dir.clone()));
    }
    let (first, first_dir) = shards
        .first()
        .cloned()
        .ok_or_else(|| RunError("merge needs at least one run directory".into()))?;
    for (m, dir) in &shards {
        if m.fingerprint != first.fingerprint || m.shards != first.shards {
            return Err(RunError(format!(
                "{} belongs to another study or split (\"{}\" {} in {} shards) than {} (\"{}\" {} in {} shards)",
                dir.display(),
                m.study,
                m.fingerprint,
                m.shards,
                first_dir.display(),
                first.study,
                first.fingerprint,
                first.shards
            )));
        }
    }
    shards.sort_by_key(|(m, _)| m.shard);
    for pair in shards.windows(2) {
        if pair[0].0.shard == pair[1].0.shard {
            return Err(RunError(format!(
                "shard {}/{} given twice: {} and {}",
                pair[0].0.shard,
                first.shards,
                pair[0].1.display(),
                pair[1].1.display()
            )));
        }
    }
    let present: Vec<usize> = shards.iter().map(|(m, _)| m.shard).collect();
    let missing: Vec<String> = (1..=first.shards)
        .filter(|s| !present.contains(s))
        .map(|s| format!("{s}/{}", first.shards))
        .collect();
    if !missing.is_empty() {
        return Err(RunError(format!(
            "missing shard(s): {}",
            missing.join(", ")
        )));
    }
    let shard_dirs: Vec<PathBuf> = shards.iter().map(|(_, d)| d.clone()).collect();
    let selection = shard_selection(&shard_dirs).map_err(RunError)?;
    let rows = write_merged(&shards, &first, out)?;
    let pareto = match &selection {
        Some(sel) => Some(run_front(out, sel, &first.study, None).map_err(RunError)?),
        None => None,
    };
    Ok(MergeReport { rows, pareto })
}

fn write_merged(
    shards: &[(Manifest, PathBuf)],
    first: &Manifest,
    out: &Path,
) -> Result<usize, RunError> {
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    let points = out.join("points.csv");
    if points.exists() || out.join("run.toml").exists() {
        return Err(RunError(format!(
            "{} already holds a run: choose another --out",
            out.display()
        )));
    }
    let header = first_line(&shards[0].1.join("points.csv"))?;
    let partial = partial_path(&points);
    let mut data = AppendFile::create(&partial).map_err(|e| RunError::io(&partial, e))?;
    data.append(&header)
        .map_err(|e| RunError::io(&partial, e))?;
    for (_, dir) in shards {
        let src = dir.join("points.csv");
        let mut sink = DataSink(&mut data);
        copy_rows(&src, &header, &mut sink).map_err(|e| RunError::io(&src, e))?;
    }
    data.sync().map_err(|e| RunError::io(&partial, e))?;
    let manifest = Manifest {
        shard: 1,
        shards: 1,
        first_point: 0,
        end_point: first.total_points,
        rows_done: first.total_points,
        bytes_done: data.len,
        complete: true,
        ..first.clone()
    };
    drop(data);
    manifest.write(out)?;
    std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
    Ok(first.total_points)
}

struct DataSink<'a>(&'a mut AppendFile);

impl Write for DataSink<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.append(buf)?;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn first_line(path: &Path) -> Result<Vec<u8>, RunError> {
    use std::io::BufRead;
    let mut line = Vec::new();
    std::io::BufReader::new(std::fs::File::open(path).map_err(|e| RunError::io(path, e))?)
        .read_until(b'\n', &mut line)
        .map_err(|e| RunError::io(path, e))?;
    Ok(line)
}
