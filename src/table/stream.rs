//! Streaming the rows of a results file in order, for the passes that
//! `run`, `merge` and `report` make over a finished `points.csv` (the
//! overview, the warnings, the counts).
//!
//! The plain CSV that regenopt writes (no quotes, no carriage returns, no
//! empty lines, every row with the header's number of fields) is read from
//! a memory mapping in place: pieces of about a megabyte, cut at line ends,
//! are split into fields in parallel, and the columns the caller names as
//! `wanted` are parsed there; any other column of a row is parsed when the
//! caller asks for it. Text that is not plain goes through the `csv` crate
//! from its first row that is not: the rows before it were given already,
//! and the crate reads them alike, so the rows, values and errors are the
//! crate's either way. A `.parquet` file's cells are given as the numbers
//! and text its CSV rendering would parse to: read in place from chunks
//! of plain values without nulls, decoded from the others.

use super::parse_cell;
use crate::columnar::decode::ChunkCells;
use crate::columnar::ParquetTable;
use crate::mapped::MappedFile;
use rayon::prelude::*;
use std::borrow::Cow;
use std::ops::Range;
use std::path::Path;

/// One row of a results file, as [`stream`] gives it.
pub struct Row<'a>(Source<'a>);

enum Source<'a> {
    /// A line of plain CSV: `fields[k]..fields[k + 1] - 1` is field `k` of
    /// `line`; `eager` holds the wanted columns' values, `slots` maps a
    /// column to its place there (`NOT_EAGER` for the others).
    Line {
        line: &'a [u8],
        fields: &'a [usize],
        eager: &'a [f64],
        slots: &'a [usize],
    },
    /// A record of the `csv` crate and every cell's value.
    Record {
        record: &'a csv::ByteRecord,
        values: &'a [f64],
    },
    /// Row `row` of a Parquet row group.
    Parquet { cells: &'a [ChunkCells], row: usize },
}

/// `slots` entry of a column parsed only when asked for.
const NOT_EAGER: usize = usize::MAX;

impl<'a> Row<'a> {
    /// Column `c` as a number: NaN when empty, not a number or a flag
    /// ([`parse_cell`] of its text).
    pub fn value(&self, c: usize) -> f64 {
        match &self.0 {
            Source::Line {
                eager,
                slots,
                line,
                fields,
                ..
            } => match slots[c] {
                NOT_EAGER => cell_value(field(line, fields, c)),
                s => eager[s],
            },
            Source::Record { values, .. } => values[c],
            Source::Parquet { cells, row } => cells[c].cell(*row, *row).number(),
        }
    }

    /// The text of column `c`, as its CSV field has it (unquoted).
    pub fn text(&self, c: usize) -> Cow<'a, [u8]> {
        match &self.0 {
            Source::Line { line, fields, .. } => Cow::Borrowed(field(line, fields, c)),
            Source::Record { record, .. } => Cow::Borrowed(&record[c]),
            Source::Parquet { cells, row } => cells[c].cell(*row, *row).text(),
        }
    }

    /// Whether column `c` reads `true` (the `stable` column's test).
    pub fn is_true(&self, c: usize) -> bool {
        self.text(c).as_ref() == b"true"
    }
}

fn field<'l>(line: &'l [u8], fields: &[usize], c: usize) -> &'l [u8] {
    &line[fields[c]..fields[c + 1] - 1]
}

/// A cell's bytes as a number, as the `csv` path has always read them.
fn cell_value(bytes: &[u8]) -> f64 {
    std::str::from_utf8(bytes).map_or(f64::NAN, parse_cell)
}

/// Streams the rows of the results file at `path` in order: `f(row)` per
/// row. `wanted` names the columns the caller reads from (nearly) every
/// row: those are parsed in parallel, ahead; any other column is parsed
/// when asked for. Returns the header. Memory does not grow with the file
/// (a mapped file's pages are the kernel's page cache, reclaimable).
pub fn stream(
    path: &Path,
    wanted: &[usize],
    mut f: impl FnMut(&Row<'_>),
) -> Result<Vec<String>, String> {
    let name = path.display().to_string();
    if crate::columnar::is_parquet(path) {
        return stream_parquet(path, &mut f);
    }
    let file = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    let Some(map) = MappedFile::of(&file) else {
        return stream_records(super::csv_reader(path)?, &name, 0, &mut f);
    };
    let bytes = map.bytes();
    let given = match PlainText::start(bytes, wanted) {
        Some(plain) => match plain.stream(&mut f) {
            Ok(()) => return Ok(plain.header),
            Err(given) => given,
        },
        None => 0,
    };
    stream_records(super::reader_of(bytes), &name, given, &mut f)
}

/// The rows of a `csv` reader, the first `skip` not given to `f`.
fn stream_records<R: std::io::Read>(
    mut r: csv::Reader<R>,
    name: &str,
    skip: usize,
    f: &mut impl FnMut(&Row<'_>),
) -> Result<Vec<String>, String> {
    let header = super::header_of(&mut r, name)?;
    let mut record = csv::ByteRecord::new();
    let mut values = Vec::with_capacity(header.len());
    let mut row = 0usize;
    while r
        .read_byte_record(&mut record)
        .map_err(|e| format!("{name}: {e}"))?
    {
        row += 1;
        if row <= skip {
            continue;
        }
        values.clear();
        values.extend(record.iter().map(cell_value));
        f(&Row(Source::Record {
            record: &record,
            values: &values,
        }));
    }
    Ok(header)
}

/// The rows of a Parquet file, a row group at a time.
fn stream_parquet(path: &Path, f: &mut impl FnMut(&Row<'_>)) -> Result<Vec<String>, String> {
    let table = ParquetTable::open(path)?;
    let every = vec![true; table.header.len()];
    for g in 0..table.groups() {
        let cells: Vec<ChunkCells> = table
            .group_cells(g, &every, None)?
            .into_iter()
            .flatten()
            .collect();
        for row in 0..table.group_rows(g) as usize {
            f(&Row(Source::Parquet { cells: &cells, row }));
        }
    }
    Ok(table.header)
}

/// Bytes of text per piece split by one task.
const PIECE_BYTES: usize = 1 << 20;

/// Pieces split in parallel before their rows are given.
const WINDOW_PIECES: usize = 32;

/// Plain CSV text in memory, read in place.
struct PlainText<'a> {
    header: Vec<String>,
    body: &'a [u8],
    /// Per column: its place among the wanted columns, or `NOT_EAGER`.
    slots: Vec<usize>,
    wanted: Vec<usize>,
}

/// One piece's rows split into fields.
#[derive(Default)]
struct Piece {
    /// Each row's line, as a range of the body.
    lines: Vec<Range<usize>>,
    /// `columns + 1` field bounds per row (see [`Source::Line`]).
    fields: Vec<usize>,
    /// The wanted columns' values, `wanted.len()` per row.
    eager: Vec<f64>,
    /// Whether the piece ended early at a line that is not plain.
    stopped: bool,
}

impl Piece {
    fn clear(&mut self) {
        self.lines.clear();
        self.fields.clear();
        self.eager.clear();
        self.stopped = false;
    }
}

impl<'a> PlainText<'a> {
    /// The text after a plain header line, or None when the header is not
    /// plain (quoted, with a carriage return or byte-order mark, not UTF-8).
    fn start(bytes: &'a [u8], wanted: &[usize]) -> Option<PlainText<'a>> {
        let (header, body) = super::plain_header(bytes)?;
        let mut slots = vec![NOT_EAGER; header.len()];
        let mut kept = Vec::new();
        for &c in wanted.iter().filter(|&&c| c < header.len()) {
            if slots[c] == NOT_EAGER {
                slots[c] = kept.len();
                kept.push(c);
            }
        }
        Some(PlainText {
            header,
            body: &bytes[body..],
            slots,
            wanted: kept,
        })
    }

    /// Gives every row to `f`; on a line that is not plain, stops before it
    /// and returns how many rows were given.
    fn stream(&self, f: &mut impl FnMut(&Row<'_>)) -> Result<(), usize> {
        let mut given = 0usize;
        let mut start = 0;
        // Reused from window to window: no fresh pages per window.
        let mut pieces: Vec<Piece> = (0..WINDOW_PIECES).map(|_| Piece::default()).collect();
        let mut cuts = Vec::with_capacity(WINDOW_PIECES);
        while start < self.body.len() {
            cuts.clear();
            while cuts.len() < WINDOW_PIECES && start < self.body.len() {
                let end = super::piece_end(self.body, start, PIECE_BYTES);
                cuts.push(start..end);
                start = end;
            }
            let used = &mut pieces[..cuts.len()];
            used.par_iter_mut()
                .zip(cuts.par_iter())
                .for_each(|(piece, range)| self.split(range.clone(), piece));
            for piece in used.iter() {
                given += self.give(piece, f);
                if piece.stopped {
                    return Err(given);
                }
            }
        }
        Ok(())
    }

    /// Splits the lines of `range` of the body into `piece` (emptied first)
    /// and parses the wanted columns, up to the first line that is not
    /// plain. One pass over the text finds every separator and line end.
    fn split(&self, range: Range<usize>, piece: &mut Piece) {
        piece.clear();
        let mut text = &self.body[range.clone()];
        // A quote or carriage return: only the lines before its line.
        if let Some(p) = memchr::memchr2(b'"', b'\r', text) {
            text = &text[..memchr::memrchr(b'\n', &text[..p]).map_or(0, |i| i + 1)];
            piece.stopped = true;
        }
        let mut line_start = 0;
        let mut mark = 0;
        piece.fields.push(0);
        for i in memchr::memchr2_iter(b',', b'\n', text) {
            if text[i] == b',' {
                piece.fields.push(i + 1 - line_start);
                continue;
            }
            if !self.end_line(piece, mark, range.start + line_start..range.start + i) {
                return;
            }
            line_start = i + 1;
            mark = piece.fields.len();
            piece.fields.push(0);
        }
        if line_start < text.len() {
            // The last line of the text, without a line end.
            self.end_line(
                piece,
                mark,
                range.start + line_start..range.start + text.len(),
            );
        } else {
            piece.fields.truncate(mark);
        }
    }

    /// Completes the row of `line` (a range of the body) whose field
    /// starts are `piece.fields[mark..]`: checks that it is plain and
    /// parses its wanted columns. Returns false (and marks the piece
    /// stopped, the row left out) if it is not plain.
    fn end_line(&self, piece: &mut Piece, mark: usize, line: Range<usize>) -> bool {
        let text = &self.body[line.clone()];
        piece.fields.push(text.len() + 1);
        if text.is_empty() || piece.fields.len() - mark != self.header.len() + 1 {
            piece.fields.truncate(mark);
            piece.stopped = true;
            return false;
        }
        let fields = &piece.fields[mark..];
        piece.eager.extend(
            self.wanted
                .iter()
                .map(|&c| cell_value(field(text, fields, c))),
        );
        piece.lines.push(line);
        true
    }

    /// Gives the rows of `piece` to `f`; returns how many.
    fn give(&self, piece: &Piece, f: &mut impl FnMut(&Row<'_>)) -> usize {
        let columns = self.header.len();
        let w = self.wanted.len();
        for (i, line) in piece.lines.iter().enumerate() {
            f(&Row(Source::Line {
                line: &self.body[line.clone()],
                fields: &piece.fields[i * (columns + 1)..(i + 1) * (columns + 1)],
                eager: &piece.eager[i * w..(i + 1) * w],
                slots: &self.slots,
            }));
        }
        piece.lines.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A header and every row as (value bits, text) of each column.
    type Read = (Vec<String>, Vec<(Vec<u64>, Vec<Vec<u8>>)>);

    /// Rows of `text` as (values of every column, text of every column),
    /// by [`stream`] over a file holding it.
    fn rows_of(text: &[u8], wanted: &[usize]) -> Result<Read, String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, text).unwrap();
        // Every row is as wide as the header line (else an error ends it).
        let line = text.split(|&b| b == b'\n').next().unwrap();
        let n = line.split(|&b| b == b',').count();
        let mut rows = Vec::new();
        let header = stream(&path, wanted, |row| {
            rows.push((
                (0..n).map(|c| row.value(c).to_bits()).collect(),
                (0..n).map(|c| row.text(c).into_owned()).collect(),
            ));
        })?;
        Ok((header, rows))
    }

    /// The same rows read by the `csv` crate alone, each cell's number by
    /// [`parse_cell`] of its text (none of this module's code).
    fn reference(text: &[u8]) -> Result<Read, String> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text);
        let err = |e: csv::Error| format!("t: {e}");
        let header = r
            .headers()
            .map_err(err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for record in r.byte_records() {
            let record = record.map_err(err)?;
            let number = |c: &[u8]| std::str::from_utf8(c).map_or(f64::NAN, parse_cell);
            rows.push((
                record.iter().map(|c| number(c).to_bits()).collect(),
                record.iter().map(<[u8]>::to_vec).collect(),
            ));
        }
        Ok((header, rows))
    }

    #[test]
    fn plain_and_quoted_text_read_as_the_csv_crate_reads_them() {
        let plain =
            b"a,stable,status,x\n1,true,ok,2.5\n2,false,unstable,\n3,true,ok, 7 \n".to_vec();
        let mut long = b"a,b,c\n".to_vec();
        for i in 0..200_000 {
            long.extend_from_slice(format!("{i},{}.25,x{}\n", i % 7, i % 3).as_bytes());
        }
        let mut late_quote = long.clone();
        late_quote.extend_from_slice(b"\"5\",6,7\n9,9,9");
        let mut ragged = long.clone();
        ragged.extend_from_slice(b"1,2\n");
        let mut empty_line = long.clone();
        empty_line.extend_from_slice(b"\n4,5,6\n");
        for text in [
            plain,
            long,
            late_quote,
            ragged,
            empty_line,
            b"a,b\r\n1,2\r\n".to_vec(),
            b"a,b".to_vec(),
        ] {
            for wanted in [&[][..], &[0, 2], &[1, 1, 9]] {
                // Errors compared without the file's name.
                let unnamed = |e: String| e.split_once(": ").map(|(_, m)| m.to_string());
                assert_eq!(
                    rows_of(&text, wanted).map_err(unnamed),
                    reference(&text).map_err(unnamed)
                );
            }
        }
    }

    #[test]
    fn a_ragged_row_is_the_csv_crates_error() {
        let e = rows_of(b"a,b\n1,2\n3\n", &[0]).unwrap_err();
        assert!(e.contains("found record with 1 field"), "{e}");
    }
}
