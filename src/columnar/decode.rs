//! Reading a Parquet results file: row groups decoded into [`Columns`], and
//! rows rendered as the CSV text regenopt writes for the same values, so
//! that every reader of CSV results reads Parquet through the same code.
//!
//! The rendering is the CSV writer's own: numbers by
//! [`crate::output::push_f64`] (the shortest text that parses back to the
//! same bits; null empty), `stable` as `true`/`false`, text as it is
//! (quoted only where CSV needs it, which regenopt's statuses never do).
//! So a row of `points.parquet` renders to the bytes the same row has in
//! `points.csv`.

use super::encode::{Column, Columns};
use super::plain::PlainChunk;
use crate::mapped::MappedFile;
use crate::output::{push_csv_field, push_f64};
use parquet::column::reader::{ColumnReader, ColumnReaderImpl};
use parquet::data_type::{ByteArray, DataType};
use parquet::file::reader::{FileReader, RowGroupReader};
use parquet::file::serialized_reader::SerializedFileReader;
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Whether `path` names a Parquet file (by its extension).
pub fn is_parquet(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "parquet")
}

/// An open Parquet results file.
pub struct ParquetTable {
    reader: SerializedFileReader<bytes::Bytes>,
    /// Column names.
    pub header: Vec<String>,
    name: String,
}

impl ParquetTable {
    /// Opens `path`; a flat schema of numbers, booleans and strings is
    /// required (errors name the file and the column).
    pub fn open(path: &Path) -> Result<ParquetTable, String> {
        let name = path.display().to_string();
        let mut file = File::open(path).map_err(|e| format!("{name}: {e}"))?;
        // Mapped, pages are slices of the file (no buffer zeroed, no copy),
        // shared by the threads that decode row groups; a file that cannot
        // be mapped (not a regular file, or mmap refused) is read whole.
        let bytes = match MappedFile::of(&file) {
            Some(map) => bytes::Bytes::from_owner(map),
            None => {
                let mut data = Vec::new();
                file.read_to_end(&mut data)
                    .map_err(|e| format!("{name}: {e}"))?;
                bytes::Bytes::from(data)
            }
        };
        let reader = SerializedFileReader::new(bytes)
            .map_err(|e| format!("{name}: not a readable Parquet file: {e}"))?;
        let schema = reader.metadata().file_metadata().schema_descr();
        let mut header = Vec::with_capacity(schema.num_columns());
        for c in schema.columns() {
            if c.max_rep_level() > 0 || c.path().parts().len() != 1 {
                return Err(format!(
                    "{name}: column \"{}\" is nested or repeated; only flat tables are read",
                    c.path()
                ));
            }
            header.push(c.name().to_string());
        }
        Ok(ParquetTable {
            reader,
            header,
            name,
        })
    }

    /// Number of row groups.
    pub fn groups(&self) -> usize {
        self.reader.num_row_groups()
    }

    /// Number of rows.
    pub fn rows(&self) -> u64 {
        self.reader.metadata().file_metadata().num_rows() as u64
    }

    /// Rows of row group `i`.
    pub fn group_rows(&self, i: usize) -> u64 {
        self.reader.metadata().row_group(i).num_rows() as u64
    }

    /// Row group `i`, decoded.
    pub fn group(&self, i: usize) -> Result<Columns, String> {
        self.block(i, Rows::All(self.group_rows(i) as usize))
    }

    /// Every column of row group `i`, the rows `rows` of each.
    fn block(&self, i: usize, rows: Rows<'_>) -> Result<Columns, String> {
        let all = vec![true; self.header.len()];
        let data = self.read_group(i, &all, rows)?;
        Ok(Columns {
            data: data.into_iter().flatten().collect(),
        })
    }

    /// The cells of the columns `wanted` of row group `i`: in place where
    /// the chunk allows it ([`PlainChunk`]), else the rows `rows` decoded
    /// (all of them if `rows` is None); None for the columns not wanted.
    pub fn group_cells(
        &self,
        i: usize,
        wanted: &[bool],
        rows: Option<&[usize]>,
    ) -> Result<Vec<Option<ChunkCells>>, String> {
        let group = self.reader.get_row_group(i).map_err(|e| self.error(i, e))?;
        let selected = match rows {
            Some(list) => Rows::Listed(list),
            None => Rows::All(self.group_rows(i) as usize),
        };
        let cells = |k: usize| -> parquet::errors::Result<ChunkCells> {
            Ok(match PlainChunk::of(group.as_ref(), k) {
                Some(chunk) => ChunkCells::InPlace(chunk),
                None => ChunkCells::Decoded(read_column(group.as_ref(), k, selected)?),
            })
        };
        (0..self.header.len())
            .map(|k| {
                wanted[k]
                    .then(|| cells(k).map_err(|e| self.error(i, e)))
                    .transpose()
            })
            .collect()
    }

    /// An error of row group `i`, naming the file (with a hint where a
    /// codec is not built in).
    fn error(&self, i: usize, e: parquet::errors::ParquetError) -> String {
        let hint = match e {
            parquet::errors::ParquetError::General(ref m) if m.contains("Disabled feature") => {
                " (regenopt reads uncompressed and Snappy-compressed Parquet: write the file with one of those)"
            }
            _ => "",
        };
        format!("{}: row group {i}: {e}{hint}", self.name)
    }

    /// The columns `wanted` of row group `i`, the rows `rows` of each.
    fn read_group(
        &self,
        i: usize,
        wanted: &[bool],
        rows: Rows<'_>,
    ) -> Result<Vec<Option<Column>>, String> {
        let err = |e| self.error(i, e);
        let group = self.reader.get_row_group(i).map_err(err)?;
        (0..self.header.len())
            .map(|k| {
                wanted[k]
                    .then(|| read_column(group.as_ref(), k, rows).map_err(err))
                    .transpose()
            })
            .collect()
    }
}

/// Appends the rows of `block` as CSV lines.
pub fn csv_rows(block: &Columns, out: &mut Vec<u8>) {
    for row in 0..block.rows() {
        for (k, column) in block.data.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            match Cell::of(column, row) {
                Cell::Text(t) => push_csv_field(out, t),
                cell => cell.push_text(out),
            }
        }
        out.push(b'\n');
    }
}

/// One cell of a results table, as its CSV field reads: a number (NaN for
/// a null, which CSV leaves empty), a flag, or text. Every reading of a
/// cell (its number, its text, whether it is `false`) is derived here, for
/// decoded columns and in-place chunks alike.
#[derive(Debug, Clone, Copy)]
pub enum Cell<'a> {
    Number(f64),
    Flag(bool),
    Text(&'a [u8]),
}

impl<'a> Cell<'a> {
    /// Row `row` of a decoded column.
    #[inline]
    pub fn of(column: &'a Column, row: usize) -> Cell<'a> {
        match column {
            Column::Number(v) => Cell::Number(v[row]),
            Column::Flag(v) => Cell::Flag(v[row]),
            Column::Text(v) => Cell::Text(v[row].data()),
        }
    }

    /// The number the cell's CSV text parses to
    /// ([`crate::table::parse_cell`]): NaN for a null, for a flag and for
    /// text that is not a number.
    #[inline]
    pub fn number(self) -> f64 {
        match self {
            Cell::Number(v) => v,
            Cell::Flag(_) => f64::NAN,
            Cell::Text(t) => std::str::from_utf8(t).map_or(f64::NAN, crate::table::parse_cell),
        }
    }

    /// Whether the cell's CSV text is `false`.
    #[inline]
    pub fn is_false(self) -> bool {
        matches!(self, Cell::Flag(false) | Cell::Text(b"false"))
    }

    /// Appends the cell's CSV text, unquoted (numbers as [`push_f64`]
    /// renders them).
    pub fn push_text(self, out: &mut Vec<u8>) {
        match self {
            Cell::Number(v) => push_f64(out, v),
            Cell::Flag(f) => out.extend_from_slice(if f { b"true" } else { b"false" }),
            Cell::Text(t) => out.extend_from_slice(t),
        }
    }

    /// The cell's CSV text, unquoted; borrowed but for a number.
    pub fn text(self) -> std::borrow::Cow<'a, [u8]> {
        use std::borrow::Cow;
        match self {
            Cell::Number(_) => {
                let mut out = Vec::with_capacity(24);
                self.push_text(&mut out);
                Cow::Owned(out)
            }
            Cell::Flag(f) => Cow::Borrowed(if f { b"true" } else { b"false" }),
            Cell::Text(t) => Cow::Borrowed(t),
        }
    }
}

/// The cells of a column chunk: read in place, or decoded into a column
/// (all the group's rows, or the rows a reader listed).
pub enum ChunkCells {
    InPlace(PlainChunk),
    Decoded(Column),
}

impl ChunkCells {
    /// A cell: `row` is its row in the group, `at` its place among the
    /// rows decoded (the same when all were).
    #[inline]
    pub fn cell(&self, row: usize, at: usize) -> Cell<'_> {
        match self {
            ChunkCells::InPlace(chunk) => chunk.cell(row),
            ChunkCells::Decoded(column) => Cell::of(column, at),
        }
    }

    /// Appends [`Cell::number`] of every cell in order (all the group's
    /// rows: cells read in place, or decoded for all rows).
    pub fn numbers_into(&self, out: &mut Vec<f64>) {
        match self {
            ChunkCells::InPlace(chunk) => chunk.numbers_into(out),
            ChunkCells::Decoded(column) => {
                out.extend((0..column.len()).map(|r| Cell::of(column, r).number()))
            }
        }
    }

    /// Appends [`Cell::is_false`] of every cell in order (as
    /// [`ChunkCells::numbers_into`]).
    pub fn falses_into(&self, out: &mut Vec<bool>) {
        match self {
            ChunkCells::InPlace(chunk) => chunk.falses_into(out),
            ChunkCells::Decoded(column) => {
                out.extend((0..column.len()).map(|r| Cell::of(column, r).is_false()))
            }
        }
    }
}

/// The listed `rows` (ascending, the rows `cells` were read for) of a
/// group's `cells` (every column), each as the record a CSV reader gives
/// for its line in `points.csv` (fields unquoted).
///
/// Read a block of rows at a time, one column after another: rows picked
/// out of a group lie far apart (a front's rows are on every page of the
/// file), so each cell is a cache miss; a column's cells of a block are
/// independent loads, which the processor overlaps, where reading a row's
/// cells and rendering them in turn waited for one miss after another.
pub fn listed_records(cells: &[ChunkCells], rows: &[usize]) -> Vec<csv::ByteRecord> {
    const BLOCK: usize = 256;
    let mut records = Vec::with_capacity(rows.len());
    let mut block: Vec<Vec<Cell>> = vec![Vec::with_capacity(BLOCK); cells.len()];
    let mut text = Vec::with_capacity(32);
    for (b, block_rows) in rows.chunks(BLOCK).enumerate() {
        for (column, out) in cells.iter().zip(&mut block) {
            out.clear();
            let at = b * BLOCK;
            out.extend(
                block_rows
                    .iter()
                    .enumerate()
                    .map(|(j, &row)| column.cell(row, at + j)),
            );
        }
        for j in 0..block_rows.len() {
            let mut record = csv::ByteRecord::with_capacity(24 * cells.len(), cells.len());
            for column in &block {
                text.clear();
                column[j].push_text(&mut text);
                record.push_field(&text);
            }
            records.push(record);
        }
    }
    records
}

/// Which rows of a column chunk to read.
#[derive(Clone, Copy)]
enum Rows<'a> {
    /// All of them (the chunk's row count).
    All(usize),
    /// These, ascending: decoded a batch at a time and picked out, and
    /// batches without one of them skipped.
    Listed(&'a [usize]),
}

impl Rows<'_> {
    fn count(&self) -> usize {
        match self {
            Rows::All(n) => *n,
            Rows::Listed(rows) => rows.len(),
        }
    }
}

/// Rows of a fixed-width column decoded per call when picking listed rows:
/// a call to the column reader costs about as much as decoding a hundred
/// such values, so a batch is decoded whole rather than one call made per
/// listed row.
const PICK_BATCH: usize = 1024;

/// The same for text: every decoded string takes and drops a reference to
/// its page, which costs more than the call, so text rows are read one at
/// a time and the others skipped (skipping only walks their lengths).
const PICK_TEXT: usize = 1;

/// Reads exactly `count` records of `r`, appending their definition levels
/// (none for a required column) and values.
fn read_exact<T: DataType>(
    r: &mut ColumnReaderImpl<T>,
    count: usize,
    levels: &mut Vec<i16>,
    values: &mut Vec<T::T>,
) -> parquet::errors::Result<()> {
    let mut done = 0;
    while done < count {
        let (records, _, _) = r.read_records(count - done, Some(&mut *levels), None, values)?;
        if records == 0 {
            return Err(parquet::errors::ParquetError::EOF(format!(
                "{done} of {count} rows"
            )));
        }
        done += records;
    }
    Ok(())
}

/// Values and definition levels of the rows `rows` of a column chunk, as
/// [`spread`] takes them; listed rows are picked out of batches of `batch`
/// rows.
fn read_typed<T: DataType>(
    r: &mut ColumnReaderImpl<T>,
    rows: Rows<'_>,
    batch: usize,
) -> parquet::errors::Result<(Vec<T::T>, Vec<i16>)> {
    let n = rows.count();
    let (mut values, mut levels) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let list = match rows {
        Rows::All(n) => {
            read_exact(r, n, &mut levels, &mut values)?;
            return Ok((values, levels));
        }
        Rows::Listed(list) => list,
    };
    let (mut batch_values, mut batch_levels) = (Vec::new(), Vec::new());
    let Some(&last) = list.last() else {
        return Ok((values, levels));
    };
    // `at`: the first row of the batch; `next`: the first listed row not
    // yet picked.
    let (mut at, mut next) = (0, 0);
    while next < list.len() {
        let gap = list[next] - at;
        if gap >= batch {
            let skip = gap - gap % batch;
            if r.skip_records(skip)? != skip {
                return Err(parquet::errors::ParquetError::EOF(format!(
                    "row {} of a shorter column chunk",
                    list[next]
                )));
            }
            at += skip;
        }
        let count = batch.min(last + 1 - at);
        batch_values.clear();
        batch_levels.clear();
        read_exact(r, count, &mut batch_levels, &mut batch_values)?;
        // A required column has no levels: row i of the batch is value i.
        // Otherwise value j belongs to the j-th row with a level set.
        let (mut row, mut value) = (0, 0);
        while next < list.len() && list[next] < at + count {
            let want = list[next] - at;
            if batch_levels.is_empty() {
                values.push(batch_values[want].clone());
            } else {
                while row < want {
                    value += usize::from(batch_levels[row] > 0);
                    row += 1;
                }
                levels.push(batch_levels[want]);
                if batch_levels[want] > 0 {
                    values.push(batch_values[value].clone());
                }
            }
            next += 1;
        }
        at += count;
    }
    Ok((values, levels))
}

/// Spreads `values` over the rows whose definition level is set (all rows
/// of a required column, whose levels are left empty), `missing` elsewhere.
fn spread<T: Clone>(values: Vec<T>, levels: &[i16], rows: usize, missing: T) -> Vec<T> {
    if levels.is_empty() || values.len() == rows {
        return values;
    }
    let mut it = values.into_iter();
    levels
        .iter()
        .map(|&l| {
            if l > 0 {
                it.next().unwrap_or_else(|| missing.clone())
            } else {
                missing.clone()
            }
        })
        .collect()
}

/// Column `k` of a row group as numbers (doubles, floats, integers), flags
/// (required booleans) or text (strings; booleans with nulls).
fn read_column(
    group: &dyn RowGroupReader,
    k: usize,
    selected: Rows<'_>,
) -> parquet::errors::Result<Column> {
    let rows = selected.count();
    let numbers = |v: Vec<f64>, l: &[i16]| Column::Number(spread(v, l, rows, f64::NAN));
    Ok(match group.get_column_reader(k)? {
        ColumnReader::DoubleColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_BATCH)?;
            numbers(v, &l)
        }
        ColumnReader::FloatColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_BATCH)?;
            numbers(v.into_iter().map(f64::from).collect(), &l)
        }
        ColumnReader::Int32ColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_BATCH)?;
            numbers(v.into_iter().map(f64::from).collect(), &l)
        }
        ColumnReader::Int64ColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_BATCH)?;
            numbers(v.into_iter().map(|x| x as f64).collect(), &l)
        }
        ColumnReader::BoolColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_BATCH)?;
            if v.len() == rows {
                Column::Flag(v)
            } else {
                let text = v
                    .into_iter()
                    .map(|b| ByteArray::from(if b { "true" } else { "false" }));
                Column::Text(spread(text.collect(), &l, rows, ByteArray::from("")))
            }
        }
        ColumnReader::ByteArrayColumnReader(mut r) => {
            let (v, l) = read_typed(&mut r, selected, PICK_TEXT)?;
            Column::Text(spread(v, &l, rows, ByteArray::from("")))
        }
        _ => {
            let physical = group.metadata().column(k).column_type();
            let name = group.metadata().column(k).column_path().string();
            return Err(parquet::errors::ParquetError::General(format!(
                "column \"{name}\" has type {physical}; numbers, booleans and strings are read"
            )));
        }
    })
}

/// The CSV text of a Parquet results file as a [`std::io::Read`]: the
/// header line, then the rows, rendered a row group at a time (memory does
/// not grow with the file).
pub struct CsvText {
    table: ParquetTable,
    next_group: usize,
    buf: Vec<u8>,
    pos: usize,
}

impl CsvText {
    /// The text of `table`.
    pub fn new(table: ParquetTable) -> CsvText {
        let buf = crate::output::csv_header_line(&table.header);
        CsvText {
            table,
            next_group: 0,
            buf,
            pos: 0,
        }
    }
}

impl std::io::Read for CsvText {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        while self.pos == self.buf.len() {
            if self.next_group == self.table.groups() {
                return Ok(0);
            }
            let block = self
                .table
                .group(self.next_group)
                .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
            self.next_group += 1;
            self.buf.clear();
            self.pos = 0;
            csv_rows(&block, &mut self.buf);
        }
        let n = out.len().min(self.buf.len() - self.pos);
        out[..n].copy_from_slice(&self.buf[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}
