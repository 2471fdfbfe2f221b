//! `points.parquet.partial`, written the way `points.csv.partial` is: rows
//! appended in order, made durable at commits, resumable from the last one.
//!
//! Rows are gathered into row groups of [`GROUP_ROWS`] (counted from the
//! file's first row, so the groups, and with them the file's bytes, do not
//! depend on when commits happened, on the thread count, or on a resume).
//! A commit covers the row groups written so far: their bytes are synced,
//! and their metadata (a Parquet footer) is written atomically beside the
//! data as `points.parquet.footer` before `run.toml` records the committed
//! length and hash. Rows still gathering are not committed; a resume
//! recomputes them. The finished file is the groups followed by their
//! footer.

use super::encode::{as_stored, writer_properties, Column, Columns, EncodedGroup, MAGIC};
use super::encode::{encode_group, footer, group_end, groups_of_footer, placed, schema_of};
use crate::engine::PointResult;
use crate::output::{AppendFile, ContentHash};
use crate::response::Evaluation;
use crate::study::Study;
use parquet::data_type::ByteArray;
use parquet::file::metadata::RowGroupMetaData;
use parquet::file::properties::WriterPropertiesPtr;
use parquet::schema::types::TypePtr;
use std::io;
use std::path::{Path, PathBuf};

/// Rows per row group of `points.parquet` (the last group may be shorter).
pub const GROUP_ROWS: usize = 65_536;

/// `<path>.footer`: the committed row groups' metadata of a partial file.
pub fn footer_path(partial: &Path) -> PathBuf {
    let name = partial.file_name().unwrap_or_default().to_string_lossy();
    let base = name.strip_suffix(".partial").unwrap_or(&name);
    partial.with_file_name(format!("{base}.footer"))
}

fn invalid(e: impl std::fmt::Display) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, e.to_string())
}

/// Rows gathered into row groups of [`GROUP_ROWS`] and encoded (what a
/// [`ParquetWriter`] does before it places the groups in its file).
pub struct GroupEncoder {
    schema: TypePtr,
    props: WriterPropertiesPtr,
    /// Rows not yet in a group.
    pending: Columns,
}

impl GroupEncoder {
    /// An encoder for rows with columns `header`.
    pub fn new(header: &[String]) -> GroupEncoder {
        GroupEncoder {
            schema: schema_of(header),
            props: writer_properties(),
            pending: Columns::empty(header),
        }
    }

    /// The schema of the rows.
    pub fn schema(&self) -> &TypePtr {
        &self.schema
    }

    /// Gathers `block`; returns every group that is now full, encoded.
    pub fn push(&mut self, block: Columns) -> io::Result<Vec<EncodedGroup>> {
        self.pending.extend(block);
        self.full_groups()
    }

    /// Gathers the rows of `chunk` of `study`'s sweep (appended where they
    /// gather, [`append_rows`]); returns every group now full, encoded.
    pub fn push_rows(
        &mut self,
        study: &Study,
        chunk: &[PointResult],
    ) -> io::Result<Vec<EncodedGroup>> {
        if self.pending.rows() == 0 {
            // Room for a whole group: a group's rows are not moved again.
            self.pending.reserve(GROUP_ROWS.max(chunk.len()));
        }
        append_rows(&mut self.pending, study, chunk);
        self.full_groups()
    }

    /// Every full group of the rows gathered, encoded.
    fn full_groups(&mut self) -> io::Result<Vec<EncodedGroup>> {
        let mut full = Vec::new();
        while self.pending.rows() >= GROUP_ROWS {
            let group = self.pending.split_front(GROUP_ROWS);
            full.push(self.encode(&group)?);
        }
        Ok(full)
    }

    /// The rows still gathering as one group (None if there are none,
    /// unless `always`: a file needs one group, even an empty one).
    pub fn rest(&mut self, always: bool) -> io::Result<Option<EncodedGroup>> {
        if self.pending.rows() == 0 && !always {
            return Ok(None);
        }
        let rest = self.pending.split_front(self.pending.rows());
        self.encode(&rest).map(Some)
    }

    fn encode(&self, block: &Columns) -> io::Result<EncodedGroup> {
        encode_group(&self.schema, &self.props, block).map_err(invalid)
    }
}

/// An append-only Parquet results file.
pub struct ParquetWriter {
    file: AppendFile,
    encoder: GroupEncoder,
    /// Row groups in the file, placed.
    groups: Vec<RowGroupMetaData>,
}

impl ParquetWriter {
    /// Creates `path` (which must not exist) for rows with columns `header`.
    pub fn create(path: &Path, header: &[String]) -> io::Result<ParquetWriter> {
        let mut file = AppendFile::create(path)?;
        file.append(MAGIC)?;
        Ok(ParquetWriter {
            file,
            encoder: GroupEncoder::new(header),
            groups: Vec::new(),
        })
    }

    /// Continues `path` after its last commit: the first `len` bytes must
    /// hash to `hash`, and `footer` (the commit's `.footer` file) must
    /// describe row groups that end exactly there and hold `rows` rows.
    pub fn resume(
        path: &Path,
        header: &[String],
        len: u64,
        hash: ContentHash,
        footer: &[u8],
        rows: usize,
    ) -> io::Result<ParquetWriter> {
        let file = AppendFile::resume(path, len, hash)?;
        let mut groups = groups_of_footer(footer).map_err(|e| {
            invalid(format!(
                "{}: {e}: start a fresh run",
                footer_path(path).display()
            ))
        })?;
        // A commit writes the footer before run.toml: groups the manifest
        // does not cover yet are dropped (their rows are recomputed).
        groups.retain(|g| group_end(g) <= len);
        let in_groups: i64 = groups.iter().map(|g| g.num_rows()).sum();
        let end = groups.last().map_or(MAGIC.len() as u64, group_end);
        if in_groups != rows as i64 || end != len {
            return Err(invalid(format!(
                "{}: its row groups ({in_groups} rows, ending at byte {end}) do not match run.toml ({rows} rows, {len} bytes): start a fresh run",
                footer_path(path).display()
            )));
        }
        Ok(ParquetWriter {
            file,
            encoder: GroupEncoder::new(header),
            groups,
        })
    }

    /// What a commit now would cover: the rows in the file's row groups,
    /// the bytes written and their hash.
    pub fn committed(&self) -> (usize, u64, ContentHash) {
        let rows: i64 = self.groups.iter().map(|g| g.num_rows()).sum();
        (rows as usize, self.file.len, self.file.hash.digest())
    }

    /// Appends rows; every full group of [`GROUP_ROWS`] is written.
    pub fn push(&mut self, block: Columns) -> io::Result<()> {
        for group in self.encoder.push(block)? {
            self.place(group)?;
        }
        Ok(())
    }

    /// Appends the rows of `chunk` of `study`'s sweep, as
    /// [`ParquetWriter::push`] their [`append_rows`].
    pub fn push_rows(&mut self, study: &Study, chunk: &[PointResult]) -> io::Result<()> {
        for group in self.encoder.push_rows(study, chunk)? {
            self.place(group)?;
        }
        Ok(())
    }

    /// Appends an encoded group at the file's end.
    fn place(&mut self, encoded: EncodedGroup) -> io::Result<()> {
        let meta = placed(&encoded.meta, self.file.len, self.groups.len())
            .and_then(|m| as_stored(self.encoder.schema(), m))
            .map_err(invalid)?;
        self.file.append(encoded.data())?;
        self.groups.push(meta);
        Ok(())
    }

    /// Makes the row groups durable and returns the footer that describes
    /// them, for the `.footer` file of this commit.
    pub fn sync(&mut self) -> io::Result<Vec<u8>> {
        self.file.sync()?;
        footer(self.encoder.schema(), &self.groups).map_err(invalid)
    }

    /// Writes the rows still gathering as the last group, then the footer:
    /// the file is complete (and synced).
    pub fn finish(&mut self) -> io::Result<()> {
        if let Some(rest) = self.encoder.rest(self.groups.is_empty())? {
            self.place(rest)?;
        }
        let tail = footer(self.encoder.schema(), &self.groups).map_err(invalid)?;
        self.file.append(&tail)?;
        self.file.sync()
    }
}

/// Appends the rows of `chunk` to `block` (the columns of `points.parquet`
/// for `study`): the grid values, `stable`, `status` and the outputs (NaN,
/// written as null, where the point has none), as
/// [`crate::output::format_rows`] writes them. The outputs are gathered in
/// one pass over the rows (a pass per column read every result again).
pub fn append_rows(block: &mut Columns, study: &Study, chunk: &[PointResult]) {
    let points = study.points();
    let (axes, rest) = block.data.split_at_mut(points.axis_count());
    for (k, axis) in axes.iter_mut().enumerate() {
        numbers(axis).extend(chunk.iter().map(|r| points.value(r.index, k)));
    }
    let [Column::Flag(stable), Column::Text(status), outputs @ ..] = rest else {
        unreachable!("a points header: the axes, stable, status, the outputs")
    };
    stable.extend(chunk.iter().map(|r| r.evaluation.is_stable()));
    // Static text: no allocation per row.
    status.extend(
        chunk
            .iter()
            .map(|r| ByteArray::from(bytes::Bytes::from_static(r.evaluation.status().as_bytes()))),
    );
    let mut outputs: Vec<&mut Vec<f64>> = outputs.iter_mut().map(numbers).collect();
    for v in outputs.iter_mut() {
        v.reserve(chunk.len());
    }
    for r in chunk {
        match &r.evaluation {
            Evaluation::Stable(o) => {
                for (v, &x) in outputs.iter_mut().zip(o.values()) {
                    v.push(x);
                }
            }
            _ => outputs.iter_mut().for_each(|v| v.push(f64::NAN)),
        }
    }
}

fn numbers(column: &mut Column) -> &mut Vec<f64> {
    match column {
        Column::Number(v) => v,
        _ => unreachable!("grid and output columns are numbers"),
    }
}
