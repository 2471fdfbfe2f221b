//! CSV output of sweep results. Files are written under a temporary name and
//! renamed when complete, so a result file is never seen half-written.

use crate::engine::PointResult;
use crate::response::{Evaluation, OUTPUT_NAMES};
use crate::study::Study;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Header of `points.csv`: the grid keys, `stable`, then the outputs.
pub fn points_header(study: &Study) -> Vec<String> {
    study
        .axes
        .iter()
        .map(|a| a.key.clone())
        .chain(std::iter::once("stable".to_string()))
        .chain(OUTPUT_NAMES.iter().map(|s| s.to_string()))
        .collect()
}

/// Shortest decimal text that parses back to the same f64 (Rust's `Display`
/// guarantees the round trip); non-finite values are written empty.
pub fn format_f64(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn record(r: &PointResult) -> Vec<String> {
    let mut row: Vec<String> = r.grid.iter().map(|&v| format_f64(v)).collect();
    match &r.evaluation {
        Evaluation::Stable(o) => {
            row.push("true".into());
            row.extend(o.values().iter().map(|&v| format_f64(v)));
        }
        Evaluation::Unstable | Evaluation::Invalid(_) => {
            row.push("false".into());
            row.extend(OUTPUT_NAMES.iter().map(|_| String::new()));
        }
    }
    row
}

/// A CSV file being written under `<path>.partial`, renamed on `finish`.
pub struct AtomicCsv {
    writer: csv::Writer<BufWriter<File>>,
    partial: PathBuf,
    path: PathBuf,
}

impl AtomicCsv {
    /// Starts `path` (as `<path>.partial`) with the given header.
    pub fn create(path: &Path, header: &[String]) -> io::Result<AtomicCsv> {
        let partial = partial_path(path);
        let file = File::create(&partial)?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        writer.write_record(header).map_err(io::Error::other)?;
        Ok(AtomicCsv {
            writer,
            partial,
            path: path.to_path_buf(),
        })
    }

    /// Appends sweep results as rows.
    pub fn write_points(&mut self, chunk: &[PointResult]) -> io::Result<()> {
        for r in chunk {
            self.writer
                .write_record(record(r))
                .map_err(io::Error::other)?;
        }
        Ok(())
    }

    /// Flushes, syncs and renames the file to its final name.
    pub fn finish(self) -> io::Result<()> {
        let file = self
            .writer
            .into_inner()
            .map_err(|e| io::Error::other(e.to_string()))?
            .into_inner()
            .map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.partial, &self.path)
    }

    /// Removes the partial file (on error).
    pub fn abandon(self) {
        let partial = self.partial.clone();
        drop(self);
        let _ = std::fs::remove_file(partial);
    }
}

fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Writes `text` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, text: &str) -> io::Result<()> {
    let partial = partial_path(path);
    let mut f = File::create(&partial)?;
    f.write_all(text.as_bytes())?;
    f.sync_all()?;
    std::fs::rename(partial, path)
}
