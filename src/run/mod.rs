//! A run directory: `points.csv` (or `points.parquet`, see
//! [`crate::points_file`]) for a study or one shard of it, written in
//! committed chunks so that an interrupted run can be resumed, and the
//! manifest `run.toml` that records what the directory holds. The same
//! protocol holds for both formats (a Parquet commit also writes the
//! committed row groups' footer, `points.parquet.footer`, before
//! `run.toml`).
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
//!
//! The directory is locked ([`DirLock`]) for the whole run, so a second
//! process on it is refused ("in use by pid N") instead of corrupting it.
//! `run.toml` records the run format ([`RUN_FORMAT_VERSION`]), and with the
//! committed rows and bytes a content hash of them, which `--resume` and
//! `merge` check before they use the data.

use crate::engine::{shard_range, sweep, PointResult, SweepSummary};
use crate::lock::DirLock;
use crate::output::{
    partial_path, remove_stale_temporaries, sync_parent, write_atomic, ContentHash,
};
use crate::pareto::{run_front, FrontSummary, Selection};
use crate::points_file::{data_file_names, PointsFormat, PointsWriter};
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

/// How often completed rows are made durable.
pub const COMMIT_INTERVAL: Duration = Duration::from_millis(500);

/// Points evaluated per parallel chunk.
pub const CHUNK_POINTS: usize = 16_384;

/// Version of the run-directory format (`run.toml` fields and the study
/// fingerprint). Directories written in another format are refused by
/// `--resume` and `merge` with a message naming both versions. Format 1
/// (regenopt before the version was recorded) had no `format_version`;
/// format 2 hashed the data with FNV-1a, format 3 with XXH3
/// ([`crate::output::ContentHash`]).
pub const RUN_FORMAT_VERSION: u32 = 3;

/// Contents of `run.toml`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`RUN_FORMAT_VERSION`] of the regenopt that wrote the directory.
    pub format_version: u32,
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
    /// [`ContentHash`] (16 hex digits) of those `bytes_done` bytes.
    pub data_hash: String,
    /// Whether the data file is complete.
    pub complete: bool,
    /// The data file's format (recorded only when not CSV).
    #[serde(default, skip_serializing_if = "PointsFormat::is_csv")]
    pub format: PointsFormat,
}

impl Manifest {
    /// The manifest (`run.toml`) of the run directory `dir`, if it has one.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, RunError> {
        let path = dir.join("run.toml");
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| RunError::io(&path, e))?;
        let not_manifest = |e: toml::de::Error| {
            RunError(format!(
                "{}: not a regenopt run manifest: {}",
                path.display(),
                e.message().trim()
            ))
        };
        let table: toml::Table = toml::from_str(&text).map_err(not_manifest)?;
        let version = match table.get("format_version") {
            None => "1 (no format_version)".to_string(),
            Some(toml::Value::Integer(v)) if *v == RUN_FORMAT_VERSION as i64 => String::new(),
            Some(v) => v.to_string(),
        };
        if !version.is_empty() {
            return Err(RunError(format!(
                "{}: written in run format {version}; this regenopt {} reads run format {RUN_FORMAT_VERSION} only: run the study again into a new directory",
                path.display(),
                env!("CARGO_PKG_VERSION")
            )));
        }
        toml::from_str(&text).map(Some).map_err(not_manifest)
    }

    fn committed_hash(&self, dir: &Path) -> Result<ContentHash, RunError> {
        u64::from_str_radix(&self.data_hash, 16)
            .map(ContentHash)
            .map_err(|_| {
                RunError(format!(
                    "{}: data_hash \"{}\" is not 16 hex digits",
                    dir.join("run.toml").display(),
                    self.data_hash
                ))
            })
    }

    fn write(&self, dir: &Path) -> Result<(), RunError> {
        let path = dir.join("run.toml");
        let text = toml::to_string(self).expect("manifest serialises");
        write_atomic(&path, text.as_bytes()).map_err(|e| RunError::io(&path, e))
    }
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
    /// The data file's format; None: CSV for a fresh run, the run's own
    /// for `--resume`.
    pub format: Option<PointsFormat>,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            shard: (1, 1),
            resume: false,
            format: None,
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
    if let Some(e) = study.random_road_refusal() {
        return Err(RunError(e.to_string()));
    }
    let selection = Selection::from_study(study).map_err(|e| RunError(e.to_string()))?;
    let conditions =
        crate::conditions::Conditions::from_study(study).map_err(|e| RunError(e.to_string()))?;
    if refine > 0
        && selection
            .as_ref()
            .is_some_and(|s| s.input != crate::pareto::POINTS_INPUT)
    {
        return Err(RunError(
            "--refine refines grid points: this front is over designs.csv ([conditions])".into(),
        ));
    }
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
    if study.sections.schedule.is_some() {
        // Validated here too, so that a typo in [schedule] is not silently
        // ignored by `run`.
        crate::schedule::ScheduleSpec::from_study(study).map_err(|e| RunError(e.to_string()))?;
    }
    let mut lock = lock_run_dir(dir, settings.resume)?;
    let mut report = run_points(study, dir, settings, &mut lock, progress)?;
    let whole = settings.shard.1 == 1;
    crate::conditions::finish(dir, conditions.as_ref(), whole).map_err(RunError)?;
    if let Some(sel) = &selection {
        if whole || sel.input == crate::pareto::POINTS_INPUT {
            let refine = (refine > 0).then_some((study, refine));
            report.pareto = Some(run_front(dir, sel, &study.name, refine).map_err(RunError)?);
        } else {
            // A shard has part of each design's conditions: only the
            // selection, for merge.
            crate::pareto::write_selection(dir, sel).map_err(RunError)?;
        }
    }
    Ok(report)
}

/// Locks `dir` for a run, creating it for a fresh one (a resume needs it).
fn lock_run_dir(dir: &Path, resume: bool) -> Result<DirLock, RunError> {
    if !dir.is_dir() {
        if resume {
            return Err(RunError(format!(
                "{}: nothing to resume (no such directory); run without --resume",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    }
    DirLock::acquire(dir).map_err(|e| RunError(e.to_string()))
}

/// The refusal for data files without the manifest that makes them
/// verifiable: the same for a fresh run and for `--resume`.
fn orphaned_data(dir: &Path) -> Option<RunError> {
    let found: Vec<String> = data_file_names()
        .into_iter()
        .filter(|f| dir.join(f).symlink_metadata().is_ok())
        .collect();
    (!found.is_empty()).then(|| {
        RunError(format!(
            "{} holds {} but no run.toml (its manifest is gone, so the rows can be neither verified nor resumed): remove {} or choose another --out",
            dir.display(),
            found.join(" and "),
            found.join(" and ")
        ))
    })
}

fn run_points(
    study: &Study,
    dir: &Path,
    settings: RunSettings,
    lock: &mut DirLock,
    mut progress: impl FnMut(usize) + Send,
) -> Result<RunReport, RunError> {
    let (k, n) = settings.shard;
    let total = study.point_count();
    let range = shard_range(total, k, n);
    let existing = Manifest::read(dir)?;
    let format = run_format(settings, existing.as_ref(), dir)?;
    let points = dir.join(format.file_name());
    let partial = partial_path(&points);
    let fresh = Manifest {
        format_version: RUN_FORMAT_VERSION,
        study: study.name.clone(),
        fingerprint: study.fingerprint(),
        shard: k,
        shards: n,
        total_points: total,
        first_point: range.start,
        end_point: range.end,
        rows_done: 0,
        bytes_done: 0,
        data_hash: ContentHash::default().hex(),
        complete: false,
        format,
    };
    if existing.is_none() {
        if let Some(e) = orphaned_data(dir) {
            return Err(e);
        }
    }
    let mut manifest = if settings.resume {
        let m = existing.ok_or_else(|| {
            RunError(format!(
                "{}: nothing to resume (no run.toml); run without --resume",
                dir.display()
            ))
        })?;
        check_same_run(&m, &fresh, dir)?;
        lock.announce().map_err(|e| RunError(e.to_string()))?;
        // A kill during a manifest commit leaves its temporary behind.
        remove_stale_temporaries(dir).map_err(|e| RunError::io(dir, e))?;
        m
    } else {
        if existing.is_some() {
            return Err(RunError(format!(
                "{} already holds a run: use --resume to finish it, or choose another --out",
                dir.display()
            )));
        }
        lock.announce().map_err(|e| RunError(e.to_string()))?;
        remove_stale_temporaries(dir).map_err(|e| RunError::io(dir, e))?;
        fresh.write(dir)?;
        fresh
    };
    let resumed_rows = manifest.rows_done;
    let shard_points = range.len();
    if manifest.complete {
        if partial.exists() && !points.exists() {
            std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
        }
        PointsWriter::discard_commit_files(&partial).map_err(|e| RunError::io(&partial, e))?;
        return Ok(RunReport {
            summary: SweepSummary::default(),
            resumed_rows,
            shard_points,
            pareto: None,
        });
    }
    let mut data = open_data(study, &mut manifest, dir, &partial)?;
    let mut last_commit = Instant::now();
    let start = range.start + manifest.rows_done;
    let summary = sweep(
        study,
        start..range.end,
        CHUNK_POINTS,
        |chunk: &[PointResult]| {
            data.append(study, chunk)
                .map_err(|e| RunError::io(&partial, e))?;
            if last_commit.elapsed() >= COMMIT_INTERVAL {
                let committed = data.commit().map_err(|e| RunError::io(&partial, e))?;
                record(&mut manifest, committed, dir)?;
                last_commit = Instant::now();
            }
            progress(chunk.len());
            Ok::<(), RunError>(())
        },
    )?;
    manifest.complete = true;
    let finished = data.finish().map_err(|e| RunError::io(&partial, e))?;
    record(&mut manifest, finished, dir)?;
    drop(data);
    std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
    PointsWriter::discard_commit_files(&partial).map_err(|e| RunError::io(&partial, e))?;
    sync_parent(&points).map_err(|e| RunError::io(&points, e))?;
    Ok(RunReport {
        summary,
        resumed_rows,
        shard_points,
        pareto: None,
    })
}

/// The data format of this run: `--format`, else (resuming) the run's
/// own; a resume in another format than the run's is refused.
fn run_format(
    settings: RunSettings,
    existing: Option<&Manifest>,
    dir: &Path,
) -> Result<PointsFormat, RunError> {
    let own = existing.filter(|_| settings.resume).map(|m| m.format);
    match (settings.format, own) {
        (Some(asked), Some(own)) if asked != own => Err(RunError(format!(
            "{} holds a run written as {}: resume it without --format, or with --format {}",
            dir.display(),
            own.file_name(),
            own.name()
        ))),
        (asked, own) => Ok(asked.or(own).unwrap_or_default()),
    }
}

/// The data file of a run: created (with its header) for a run with
/// nothing committed, else cut back to its last commit.
fn open_data(
    study: &Study,
    manifest: &mut Manifest,
    dir: &Path,
    partial: &Path,
) -> Result<PointsWriter, RunError> {
    let format = manifest.format;
    if manifest.bytes_done == 0 {
        if partial.symlink_metadata().is_ok() {
            // Left by a kill before the first commit: nothing was committed.
            std::fs::remove_file(partial).map_err(|e| RunError::io(partial, e))?;
        }
        manifest.rows_done = 0;
        return PointsWriter::create(format, partial, study).map_err(|e| RunError::io(partial, e));
    }
    let hash = manifest.committed_hash(dir)?;
    let committed = (manifest.bytes_done, hash, manifest.rows_done);
    PointsWriter::resume(format, partial, study, committed).map_err(|e| RunError::io(partial, e))
}

/// Records a commit (rows, bytes, hash) in `run.toml`.
fn record(
    manifest: &mut Manifest,
    (rows, bytes, hash): (usize, u64, ContentHash),
    dir: &Path,
) -> Result<(), RunError> {
    manifest.rows_done = rows;
    manifest.bytes_done = bytes;
    manifest.data_hash = hash.hex();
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

mod merge;
pub use merge::{merge, merge_with_front, MergeReport};
