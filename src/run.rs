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
//!
//! The directory is locked ([`DirLock`]) for the whole run, so a second
//! process on it is refused ("in use by pid N") instead of corrupting it.
//! `run.toml` records the run format ([`RUN_FORMAT_VERSION`]), and with the
//! committed rows and bytes a content hash of them, which `--resume` and
//! `merge` check before they use the data.

use crate::engine::{shard_range, sweep, PointResult, SweepSummary};
use crate::lock::DirLock;
use crate::output::{
    copy_rows, format_rows, header_line, partial_path, remove_stale_temporaries, sync_parent,
    write_atomic, AppendFile, ContentHash,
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

/// Version of the run-directory format (`run.toml` fields and the study
/// fingerprint). Directories written in another format are refused by
/// `--resume` and `merge` with a message naming both versions. Format 1
/// (regenopt before the version was recorded) had no `format_version`.
pub const RUN_FORMAT_VERSION: u32 = 2;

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
    /// Whether `points.csv` is complete.
    pub complete: bool,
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
    if let Some(e) = study.random_road_refusal() {
        return Err(RunError(e.to_string()));
    }
    let selection = Selection::from_study(study).map_err(|e| RunError(e.to_string()))?;
    let conditions =
        crate::conditions::Conditions::from_study(study).map_err(|e| RunError(e.to_string()))?;
    if refine > 0 && selection.as_ref().is_some_and(|s| s.input != "points.csv") {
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
        if whole || sel.input == "points.csv" {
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
    let found: Vec<&str> = ["points.csv", "points.csv.partial"]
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
    let points = dir.join("points.csv");
    let partial = partial_path(&points);
    let existing = Manifest::read(dir)?;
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
        return Ok(RunReport {
            summary: SweepSummary::default(),
            resumed_rows,
            shard_points,
            pareto: None,
        });
    }
    let header = header_line(study);
    let mut data = if manifest.bytes_done == 0 {
        if partial.symlink_metadata().is_ok() {
            // Left by a kill before the first commit: nothing was committed.
            std::fs::remove_file(&partial).map_err(|e| RunError::io(&partial, e))?;
        }
        let mut f = AppendFile::create(&partial).map_err(|e| RunError::io(&partial, e))?;
        f.append(&header).map_err(|e| RunError::io(&partial, e))?;
        manifest.rows_done = 0;
        f
    } else {
        let hash = manifest.committed_hash(dir)?;
        AppendFile::resume(&partial, manifest.bytes_done, hash)
            .map_err(|e| RunError::io(&partial, e))?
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
    manifest.data_hash = data.hash.hex();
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
    let shards = read_shards(dirs)?;
    let first = shards[0].0.clone();
    // Shards must not change while they are read: lock them (refused if a
    // run is still working in one).
    let _shard_locks = shards
        .iter()
        .map(|(_, dir)| DirLock::acquire(dir).map_err(|e| RunError(e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    let mut header: Option<Vec<u8>> = None;
    for (m, dir) in &shards {
        verify_shard(m, dir, &mut header)?;
    }
    let shard_dirs: Vec<PathBuf> = shards.iter().map(|(_, d)| d.clone()).collect();
    let selection = shard_selection(&shard_dirs).map_err(RunError)?;
    let conditions = crate::conditions::shard_conditions(&shard_dirs).map_err(RunError)?;
    let header = header.expect("at least one shard");
    let _out_lock = prepare_merge_output(out, &first)?;
    let rows = write_merged(&shards, &first, &header, out)?;
    crate::conditions::finish(out, conditions.as_ref(), true).map_err(RunError)?;
    let pareto = match &selection {
        Some(sel) => Some(run_front(out, sel, &first.study, None).map_err(RunError)?),
        None => None,
    };
    Ok(MergeReport { rows, pareto })
}

/// The manifests of `dirs`, sorted by shard: complete, of one study and
/// split, each shard once, none missing.
fn read_shards(dirs: &[PathBuf]) -> Result<Vec<(Manifest, PathBuf)>, RunError> {
    let mut shards: Vec<(Manifest, PathBuf)> = Vec::new();
    for dir in dirs {
        let m = Manifest::read(dir)?.ok_or_else(|| {
            RunError(format!(
                "{}: not a run directory (no run.toml)",
                dir.display()
            ))
        })?;
        let renamed = dir.join("points.csv").exists();
        if m.complete && !renamed {
            return Err(RunError(format!(
                "{}: shard {}/{} was interrupted just before its points.csv was renamed: finish it with run --resume",
                dir.display(),
                m.shard,
                m.shards
            )));
        }
        if !m.complete || !renamed {
            return Err(RunError(format!(
                "{}: shard {}/{} is incomplete ({} of {} rows): finish it with run --resume",
                dir.display(),
                m.shard,
                m.shards,
                m.rows_done,
                m.end_point.saturating_sub(m.first_point)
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
    Ok(shards)
}

/// Checks a complete shard against its manifest: its grid range is the one
/// its shard number gives, and its `points.csv` has exactly the committed
/// bytes (length and content hash), one header line and `rows_done` rows,
/// the header equal to the other shards' (`header`, set by the first).
fn verify_shard(m: &Manifest, dir: &Path, header: &mut Option<Vec<u8>>) -> Result<(), RunError> {
    let bad = |what: String| {
        RunError(format!(
            "{}: shard {}/{} does not match its run.toml ({what}): run that shard again",
            dir.display(),
            m.shard,
            m.shards
        ))
    };
    let range = (m.shard >= 1 && m.shard <= m.shards)
        .then(|| shard_range(m.total_points, m.shard, m.shards));
    if range != Some(m.first_point..m.end_point) || m.rows_done != m.end_point - m.first_point {
        return Err(bad(format!(
            "points {}..{} and {} rows recorded for shard {} of a {}-point grid",
            m.first_point, m.end_point, m.rows_done, m.shard, m.total_points
        )));
    }
    let points = dir.join("points.csv");
    let (hash, bytes, lines) =
        ContentHash::of_file(&points, None).map_err(|e| RunError::io(&points, e))?;
    if bytes != m.bytes_done {
        return Err(bad(format!(
            "points.csv has {bytes} bytes, {} were committed",
            m.bytes_done
        )));
    }
    if hash != m.committed_hash(dir)? {
        return Err(bad(format!(
            "points.csv content hash {} differs from the committed {}",
            hash.hex(),
            m.data_hash
        )));
    }
    if lines != m.rows_done as u64 + 1 {
        return Err(bad(format!(
            "points.csv has {} lines, expected a header and {} rows",
            lines, m.rows_done
        )));
    }
    let own = first_line(&points)?;
    match header {
        None => *header = Some(own),
        Some(h) if *h == own => {}
        Some(_) => return Err(bad("its header differs from the other shards'".into())),
    }
    Ok(())
}

/// Creates and locks `out` for a merge. A directory holding a finished run
/// is refused; the leftovers of an interrupted merge (or run) of the same
/// study without `points.csv` are removed so that the merge can be redone.
fn prepare_merge_output(out: &Path, first: &Manifest) -> Result<DirLock, RunError> {
    std::fs::create_dir_all(out).map_err(|e| RunError::io(out, e))?;
    let mut lock = DirLock::acquire(out).map_err(|e| RunError(e.to_string()))?;
    let points = out.join("points.csv");
    let partial = partial_path(&points);
    let taken = || {
        RunError(format!(
            "{} already holds a run: choose another --out",
            out.display()
        ))
    };
    if points.exists() {
        return Err(taken());
    }
    match Manifest::read(out) {
        Ok(None) if partial.symlink_metadata().is_ok() => {
            return Err(orphaned_data(out).unwrap_or_else(taken))
        }
        Ok(None) => {}
        Ok(Some(m)) if m.fingerprint == first.fingerprint && m.shards == 1 => {
            // An unfinished merge of these shards: start it again.
            for f in [&partial, &out.join("run.toml")] {
                if f.symlink_metadata().is_ok() {
                    std::fs::remove_file(f).map_err(|e| RunError::io(f, e))?;
                }
            }
        }
        Ok(Some(_)) | Err(_) => return Err(taken()),
    }
    lock.announce().map_err(|e| RunError(e.to_string()))?;
    remove_stale_temporaries(out).map_err(|e| RunError::io(out, e))?;
    Ok(lock)
}

/// Writes the merged `points.csv` like a run: an incomplete `run.toml`
/// first, the rows to `points.csv.partial`, the complete `run.toml`, then
/// the rename. On an error the partial file and the manifest are removed.
fn write_merged(
    shards: &[(Manifest, PathBuf)],
    first: &Manifest,
    header: &[u8],
    out: &Path,
) -> Result<usize, RunError> {
    let points = out.join("points.csv");
    let partial = partial_path(&points);
    let mut manifest = Manifest {
        shard: 1,
        shards: 1,
        first_point: 0,
        end_point: first.total_points,
        rows_done: 0,
        bytes_done: 0,
        data_hash: ContentHash::default().hex(),
        complete: false,
        ..first.clone()
    };
    manifest.write(out)?;
    let copied = copy_shards(shards, header, &partial);
    let result = copied.and_then(|data| {
        manifest.rows_done = first.total_points;
        manifest.bytes_done = data.len;
        manifest.data_hash = data.hash.hex();
        manifest.complete = true;
        drop(data);
        manifest.write(out)?;
        std::fs::rename(&partial, &points).map_err(|e| RunError::io(&points, e))?;
        sync_parent(&points).map_err(|e| RunError::io(&points, e))
    });
    if let Err(e) = result {
        let _ = std::fs::remove_file(&partial);
        let _ = std::fs::remove_file(out.join("run.toml"));
        return Err(e);
    }
    Ok(first.total_points)
}

fn copy_shards(
    shards: &[(Manifest, PathBuf)],
    header: &[u8],
    partial: &Path,
) -> Result<AppendFile, RunError> {
    let mut data = AppendFile::create(partial).map_err(|e| RunError::io(partial, e))?;
    data.append(header).map_err(|e| RunError::io(partial, e))?;
    for (_, dir) in shards {
        let src = dir.join("points.csv");
        let mut sink = DataSink(&mut data);
        copy_rows(&src, header, &mut sink).map_err(|e| RunError::io(&src, e))?;
    }
    data.sync().map_err(|e| RunError::io(partial, e))?;
    Ok(data)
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
