//! `merge`: complete shard directories of one study combined into the
//! directory a single run would have written, in the shards' format.

use super::{orphaned_data, Manifest, RunError};
use crate::columnar::{ParquetTable, ParquetWriter};
use crate::engine::shard_range;
use crate::lock::DirLock;
use crate::output::{
    copy_rows, partial_path, remove_stale_temporaries, sync_parent, AppendFile, ContentHash,
    DataHasher,
};
use crate::pareto::{run_front, shard_selection, FrontSummary};
use crate::points_file::PointsFormat;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What `merge` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeReport {
    pub rows: usize,
    /// The Pareto front, if the shards' study has `[objectives]`.
    pub pareto: Option<FrontSummary>,
}

/// Combines complete shard directories of one study into `out`
/// (`points.csv` or `points.parquet`, the shards' format, and `run.toml` as
/// a single complete run would write them,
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
        let name = m.format.file_name();
        let renamed = dir.join(name).exists();
        if m.complete && !renamed {
            return Err(RunError(format!(
                "{}: shard {}/{} was interrupted just before its {name} was renamed: finish it with run --resume",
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
        if m.format != first.format {
            return Err(RunError(format!(
                "{} holds {} but {} holds {}: shards to merge must be written in one format",
                dir.display(),
                m.format.file_name(),
                first_dir.display(),
                first.format.file_name()
            )));
        }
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
    let name = m.format.file_name();
    let points = dir.join(name);
    let (hasher, bytes, lines) =
        DataHasher::of_file(&points, None).map_err(|e| RunError::io(&points, e))?;
    let hash = hasher.digest();
    if bytes != m.bytes_done {
        return Err(bad(format!(
            "{name} has {bytes} bytes, {} were committed",
            m.bytes_done
        )));
    }
    if hash != m.committed_hash(dir)? {
        return Err(bad(format!(
            "{name} content hash {} differs from the committed {}",
            hash.hex(),
            m.data_hash
        )));
    }
    let (rows, own) = match m.format {
        PointsFormat::Csv => (lines.saturating_sub(1), first_line(&points)?),
        PointsFormat::Parquet => {
            let t = ParquetTable::open(&points).map_err(RunError)?;
            (t.rows(), crate::output::csv_header_line(&t.header))
        }
    };
    if rows != m.rows_done as u64 {
        return Err(bad(format!(
            "{name} has {rows} rows, {} were committed",
            m.rows_done
        )));
    }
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
    let points = out.join(first.format.file_name());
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

/// Writes the merged data file like a run: an incomplete `run.toml`
/// first, the rows to `<file>.partial`, the complete `run.toml`, then
/// the rename. On an error the partial file and the manifest are removed.
fn write_merged(
    shards: &[(Manifest, PathBuf)],
    first: &Manifest,
    header: &[u8],
    out: &Path,
) -> Result<usize, RunError> {
    let points = out.join(first.format.file_name());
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
    let copied = match first.format {
        PointsFormat::Csv => copy_shards(shards, header, &partial),
        PointsFormat::Parquet => merge_parquet(shards, &partial),
    };
    let result = copied.and_then(|(len, hash)| {
        manifest.rows_done = first.total_points;
        manifest.bytes_done = len;
        manifest.data_hash = hash.hex();
        manifest.complete = true;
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

/// The shards' rows re-encoded into row groups counted from the study's
/// first point, as a single run writes them (so the bytes are a single
/// run's).
fn merge_parquet(
    shards: &[(Manifest, PathBuf)],
    partial: &Path,
) -> Result<(u64, ContentHash), RunError> {
    let mut writer: Option<ParquetWriter> = None;
    for (m, dir) in shards {
        let table = ParquetTable::open(&dir.join(m.format.file_name())).map_err(RunError)?;
        let w = match &mut writer {
            Some(w) => w,
            None => writer.insert(
                ParquetWriter::create(partial, &table.header)
                    .map_err(|e| RunError::io(partial, e))?,
            ),
        };
        for i in 0..table.groups() {
            w.push(table.group(i).map_err(RunError)?)
                .map_err(|e| RunError::io(partial, e))?;
        }
    }
    let mut w = writer.expect("at least one shard");
    w.finish().map_err(|e| RunError::io(partial, e))?;
    let (_, len, hash) = w.committed();
    Ok((len, hash))
}

fn copy_shards(
    shards: &[(Manifest, PathBuf)],
    header: &[u8],
    partial: &Path,
) -> Result<(u64, ContentHash), RunError> {
    let mut data = AppendFile::create(partial).map_err(|e| RunError::io(partial, e))?;
    data.append(header).map_err(|e| RunError::io(partial, e))?;
    for (_, dir) in shards {
        let src = dir.join("points.csv");
        let mut sink = DataSink(&mut data);
        copy_rows(&src, header, &mut sink).map_err(|e| RunError::io(&src, e))?;
    }
    data.sync().map_err(|e| RunError::io(partial, e))?;
    Ok((data.len, data.hash.digest()))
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
