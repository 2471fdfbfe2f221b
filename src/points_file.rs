//! The data file of a run directory, in either format: `points.csv` (the
//! default) or `points.parquet` (`run --format parquet`). Both are written
//! as `<name>.partial`, committed, resumed and renamed by the same protocol
//! ([`crate::run`]); this module is what differs between them.

use crate::columnar::{footer_path, ParquetWriter};
use crate::engine::PointResult;
use crate::output::ContentHash;
use crate::output::{
    format_rows, header_line, partial_path, points_header, write_atomic, AppendFile, GridTexts,
};
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::io;
use std::path::{Path, PathBuf};

/// The format of a run's data file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PointsFormat {
    /// `points.csv`: one text row per grid point.
    #[default]
    Csv,
    /// `points.parquet`: the same rows by column (readable by pandas,
    /// polars, DuckDB and Arrow).
    Parquet,
}

impl PointsFormat {
    /// Parses `--format`'s value (the error completes clap's "invalid
    /// value 'X' for '--format': ...").
    pub fn parse(text: &str) -> Result<PointsFormat, String> {
        match text {
            "csv" => Ok(PointsFormat::Csv),
            "parquet" => Ok(PointsFormat::Parquet),
            _ => Err("expected csv or parquet".into()),
        }
    }

    /// `--format`'s value for this format.
    pub fn name(self) -> &'static str {
        match self {
            PointsFormat::Csv => "csv",
            PointsFormat::Parquet => "parquet",
        }
    }

    /// The data file's name in a run directory.
    pub fn file_name(self) -> &'static str {
        match self {
            PointsFormat::Csv => "points.csv",
            PointsFormat::Parquet => "points.parquet",
        }
    }

    /// Whether this is the default (CSV); `run.toml` records other formats
    /// only, so a CSV run's manifest is what it was before Parquet existed.
    pub fn is_csv(&self) -> bool {
        *self == PointsFormat::Csv
    }

    /// Both formats, CSV first.
    pub const ALL: [PointsFormat; 2] = [PointsFormat::Csv, PointsFormat::Parquet];
}

/// The points file of result directory `dir`: `points.parquet` if it is
/// there and `points.csv` is not, else `points.csv`.
pub fn points_file(dir: &Path) -> PathBuf {
    let parquet = dir.join(PointsFormat::Parquet.file_name());
    let csv = dir.join(PointsFormat::Csv.file_name());
    if parquet.exists() && !csv.exists() {
        parquet
    } else {
        csv
    }
}

/// The file `input` (a [`crate::pareto::Selection::input`]) of result
/// directory `dir`: `points.csv` stands for the grid points in either
/// format ([`points_file`]).
pub fn resolve(dir: &Path, input: &str) -> PathBuf {
    if input == crate::pareto::POINTS_INPUT {
        points_file(dir)
    } else {
        dir.join(input)
    }
}

/// The data files a run in either format may leave in its directory.
pub fn data_file_names() -> Vec<String> {
    let mut names = Vec::new();
    for f in PointsFormat::ALL {
        let name = f.file_name();
        names.push(name.to_string());
        names.push(format!("{name}.partial"));
    }
    let partial = partial_path(Path::new(PointsFormat::Parquet.file_name()));
    names.push(footer_path(&partial).display().to_string());
    names
}

/// A run's data file being written (as `<name>.partial`), in either
/// format.
pub struct PointsWriter {
    partial: PathBuf,
    kind: Kind,
}

enum Kind {
    Csv {
        file: AppendFile,
        rows: usize,
        grid: GridTexts,
    },
    Parquet(ParquetWriter),
}

impl PointsWriter {
    /// Creates `partial` (which must not exist) for `study`'s rows.
    pub fn create(format: PointsFormat, partial: &Path, study: &Study) -> io::Result<Self> {
        let kind = match format {
            PointsFormat::Csv => {
                let mut file = AppendFile::create(partial)?;
                file.append(&header_line(study))?;
                Kind::Csv {
                    file,
                    rows: 0,
                    grid: GridTexts::new(study),
                }
            }
            PointsFormat::Parquet => {
                Kind::Parquet(ParquetWriter::create(partial, &points_header(study))?)
            }
        };
        Ok(PointsWriter {
            partial: partial.to_path_buf(),
            kind,
        })
    }

    /// Continues `partial` after the commit of `rows` rows in `len` bytes
    /// hashing to `hash`.
    pub fn resume(
        format: PointsFormat,
        partial: &Path,
        study: &Study,
        (len, hash, rows): (u64, ContentHash, usize),
    ) -> io::Result<Self> {
        let kind = match format {
            PointsFormat::Csv => Kind::Csv {
                file: AppendFile::resume(partial, len, hash)?,
                rows,
                grid: GridTexts::new(study),
            },
            PointsFormat::Parquet => {
                let footer_file = footer_path(partial);
                let footer = std::fs::read(&footer_file).map_err(|e| {
                    io::Error::new(e.kind(), format!("{}: {e}", footer_file.display()))
                })?;
                let header = points_header(study);
                Kind::Parquet(ParquetWriter::resume(
                    partial, &header, len, hash, &footer, rows,
                )?)
            }
        };
        Ok(PointsWriter {
            partial: partial.to_path_buf(),
            kind,
        })
    }

    /// Appends the rows of `chunk`.
    pub fn append(&mut self, study: &Study, chunk: &[PointResult]) -> io::Result<()> {
        match &mut self.kind {
            Kind::Csv { file, rows, grid } => {
                for part in format_rows(study, grid, chunk).parts() {
                    file.append(part)?;
                }
                *rows += chunk.len();
                Ok(())
            }
            Kind::Parquet(w) => w.push_rows(study, chunk),
        }
    }

    /// Makes the rows a commit covers durable; returns their count, and the
    /// file's length and hash, for `run.toml`.
    pub fn commit(&mut self) -> io::Result<(usize, u64, ContentHash)> {
        match &mut self.kind {
            Kind::Csv { file, rows, .. } => {
                file.sync()?;
                Ok((*rows, file.len, file.hash.digest()))
            }
            Kind::Parquet(w) => {
                let footer = w.sync()?;
                write_atomic(&footer_path(&self.partial), &footer)?;
                Ok(w.committed())
            }
        }
    }

    /// Completes the file (the Parquet footer) and makes it durable; returns
    /// what [`PointsWriter::commit`] does. The `.footer` file of the commits
    /// is left for [`PointsWriter::discard_commit_files`] after the rename.
    pub fn finish(&mut self) -> io::Result<(usize, u64, ContentHash)> {
        match &mut self.kind {
            Kind::Csv { .. } => self.commit(),
            Kind::Parquet(w) => {
                w.finish()?;
                Ok(w.committed())
            }
        }
    }

    /// Removes what only an unfinished file needs (the `.footer` file).
    pub fn discard_commit_files(partial: &Path) -> io::Result<()> {
        let footer = footer_path(partial);
        match std::fs::remove_file(&footer) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => Err(e),
            _ => Ok(()),
        }
    }
}
