//! Fronts of CSV text in memory, parsed in parallel and in place: the text
//! is cut at line ends into pieces, each thread scans its pieces' fields
//! where they lie (no record or cell is copied), feeds the feasible rows
//! into a front of its own, and the threads' fronts are merged (the front of
//! a union is the front of the parts' fronts, whatever their grouping).
//! Only the rows on the final front are copied out.
//!
//! The fast scan reads the plain CSV that regenopt writes: no quotes, no
//! carriage returns, no byte-order mark, no empty lines, every row with the
//! header's number of fields. Text with any of these goes, whole, through
//! the streaming reader ([`front_of_reader`]), which is the reference: both
//! give the same front, counts, background and errors.

use super::front_csv::{front_of_reader, Counts, FrontOptions, FrontResult, FrontRow, RowPlan};
use super::nondominated::{FrontBuilder, FrontSet};
use super::selection::Selection;

use crate::mapped::MappedFile;
use rayon::prelude::*;
use std::io;
use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The front of the CSV text `bytes` (`name` names it in errors), parsed in
/// parallel on the current rayon pool; identical to [`front_of_reader`] on
/// the same text.
pub fn front_of_bytes(
    bytes: &[u8],
    name: &str,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    if let Some(mut scan) = PlainScan::start(bytes, name, selection, options)? {
        if scan.window(&bytes[scan.header_len..]) {
            return Ok(scan.finish());
        }
    }
    front_of_reader(bytes, name, selection, options)
}

/// The front of the CSV file at `path`, mapped into memory and parsed in
/// place in parallel ([`front_of_bytes`]); a file that cannot be mapped
/// (a pipe, say) is streamed through [`front_of_reader`]. The file must not
/// change while it is read: regenopt's own files never do (they are written
/// whole, then renamed into place).
pub fn front_of_file(
    path: &Path,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let name = path.display().to_string();
    if crate::columnar::is_parquet(path) {
        return super::parquet_front::front_of_parquet(path, selection, options);
    }
    let io_error = |e: io::Error| format!("{name}: {e}");
    let file = std::fs::File::open(path).map_err(io_error)?;
    if let Some(map) = MappedFile::of(&file) {
        let result = front_of_bytes(map.bytes(), &name, selection, options);
        // Unmapping a file read whole takes a while.
        crate::dispose::drop_in_background(map);
        return result;
    }
    front_of_reader(
        io::BufReader::with_capacity(1 << 20, file),
        &name,
        selection,
        options,
    )
}

/// A feasible row of a window: `id` is `piece << 32 | row within the
/// piece` until the pieces' row counts are known; the item is the row's
/// first byte in the window.
type Item = usize;

/// What one thread made of its pieces of a window.
struct Part {
    front: FrontBuilder<Item>,
    counts: Counts,
    /// Rows of each piece scanned: (piece, rows).
    rows: Vec<(usize, u64)>,
    /// Objective values of each piece's feasible rows, while the whole text
    /// may still be within the background limit: (piece, values).
    background: Vec<(usize, Vec<f64>)>,
    /// A piece needs the streaming reader.
    general: bool,
    /// Field starts of the current line (reused).
    starts: Vec<usize>,
}

/// The parts of a window merged.
struct Done {
    front: FrontSet<Item>,
    counts: Counts,
    rows: Vec<(usize, u64)>,
    background: Vec<(usize, Vec<f64>)>,
    general: bool,
}

impl Done {
    fn merged(mut self, mut other: Done) -> Done {
        self.front = self.front.merge(other.front);
        self.counts = add_counts(self.counts, other.counts);
        self.rows.append(&mut other.rows);
        self.background.append(&mut other.background);
        self.general |= other.general;
        self
    }
}

pub(super) fn add_counts(a: Counts, b: Counts) -> Counts {
    Counts {
        rows: a.rows + b.rows,
        unstable: a.unstable + b.unstable,
        missing: a.missing + b.missing,
        infeasible: a.infeasible + b.infeasible,
        feasible: a.feasible + b.feasible,
    }
}

/// The parallel scan of plain CSV text, a window at a time.
struct PlainScan<'a> {
    options: &'a FrontOptions,
    plan: RowPlan,
    header: Vec<String>,
    /// Bytes of the header line with its newline.
    header_len: usize,
    front: FrontSet<FrontRow>,
    counts: Counts,
    /// Objective values of the feasible rows, while within the limit.
    background: Option<Vec<f64>>,
}

impl<'a> PlainScan<'a> {
    /// The scan of the text that starts with `head`, or None if its header
    /// line needs the streaming reader. Errors if a column the selection
    /// needs is missing.
    fn start(
        head: &[u8],
        name: &str,
        selection: &Selection,
        options: &'a FrontOptions,
    ) -> Result<Option<PlainScan<'a>>, String> {
        let Some((header, header_len)) = crate::table::plain_header(head) else {
            return Ok(None);
        };
        let plan = RowPlan::new(&header, name, selection)?;
        Ok(Some(PlainScan {
            options,
            front: FrontSet::new(plan.objectives()),
            plan,
            header,
            header_len,
            counts: Counts::default(),
            background: Some(Vec::new()),
        }))
    }

    /// Scans `text` (whole lines) into the front; false if it needs the
    /// streaming reader.
    fn window(&mut self, text: &[u8]) -> bool {
        let options = self.options;
        let (plan, fields) = (&self.plan, self.header.len());
        let seen = AtomicU64::new(self.counts.rows);
        let k = plan.objectives();
        let done = pieces(text, options.piece_bytes)
            .into_par_iter()
            .enumerate()
            .fold(
                || Part {
                    front: FrontBuilder::new(k, options.chunk_rows),
                    counts: Counts::default(),
                    rows: Vec::new(),
                    background: Vec::new(),
                    general: false,
                    starts: Vec::with_capacity(fields),
                },
                |mut part, (p, range)| {
                    if !part.general {
                        scan_piece(text, p, range, fields, plan, options, &seen, &mut part);
                    }
                    part
                },
            )
            .map(|part| Done {
                front: part.front.finish(),
                counts: part.counts,
                rows: part.rows,
                background: part.background,
                general: part.general,
            })
            .reduce(
                || Done {
                    front: FrontSet::new(k),
                    counts: Counts::default(),
                    rows: Vec::new(),
                    background: Vec::new(),
                    general: false,
                },
                Done::merged,
            );
        if done.general {
            return false;
        }
        self.add(text, done);
        true
    }

    /// Adds a window's result: ids made row numbers, its front's rows
    /// copied out of the window.
    fn add(&mut self, text: &[u8], mut done: Done) {
        let before = self.counts.rows;
        done.rows.sort_unstable();
        let mut first_row = Vec::with_capacity(done.rows.len());
        let mut total = before;
        for &(_, rows) in &done.rows {
            first_row.push(total);
            total += rows;
        }
        self.counts = add_counts(self.counts, done.counts);
        if total > self.options.background_limit {
            self.background = None;
        }
        if let Some(b) = &mut self.background {
            done.background.sort_unstable_by_key(|(p, _)| *p);
            for (_, values) in &done.background {
                b.extend_from_slice(values);
            }
        }
        let (plan, fields) = (&self.plan, self.header.len());
        let window = done.front.map(|id, start| {
            let end = memchr::memchr(b'\n', &text[start..]).map_or(text.len(), |i| start + i);
            let line = &text[start..end];
            let mut record = csv::ByteRecord::with_capacity(line.len(), fields);
            for field in line.split(|&b| b == b',') {
                record.push_field(field);
            }
            let row = first_row[(id >> 32) as usize] + (id & 0xffff_ffff);
            let objectives = plan.user_values(|c| record.get(c));
            let item = FrontRow {
                id: row,
                record,
                objectives,
                refined: false,
            };
            (row, item)
        });
        let front = std::mem::replace(&mut self.front, FrontSet::new(plan.objectives()));
        self.front = front.merge(window);
    }

    fn finish(self) -> FrontResult {
        FrontResult {
            header: self.header,
            rows: self.front.into_items(),
            counts: self.counts,
            background: self.background,
            refined_column: false,
        }
    }
}

/// The offsets at which the fields of `line` start (0 and one past each
/// comma), into `starts`.
fn field_starts(line: &[u8], starts: &mut Vec<usize>) {
    starts.clear();
    starts.push(0);
    let mut at = 0;
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            __m128i, _mm_cmpeq_epi8, _mm_loadu_si128, _mm_movemask_epi8, _mm_set1_epi8,
        };
        // SAFETY: SSE2 is part of x86_64; every load reads 16 bytes of `line`.
        unsafe {
            let comma = _mm_set1_epi8(b',' as i8);
            while at + 16 <= line.len() {
                let v = _mm_loadu_si128(line.as_ptr().add(at) as *const __m128i);
                let mut mask = _mm_movemask_epi8(_mm_cmpeq_epi8(v, comma)) as u32;
                while mask != 0 {
                    starts.push(at + mask.trailing_zeros() as usize + 1);
                    mask &= mask - 1;
                }
                at += 16;
            }
        }
    }
    for (i, &b) in line.iter().enumerate().skip(at) {
        if b == b',' {
            starts.push(i + 1);
        }
    }
}

/// Ranges of whole lines of `text`, each about `size` bytes.
fn pieces(text: &[u8], size: usize) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut from = 0;
    while from < text.len() {
        let to = crate::table::piece_end(text, from, size);
        out.push(from..to);
        from = to;
    }
    out
}

/// Scans the rows of piece `p` (`range` of `bytes`) into `part`.
#[allow(clippy::too_many_arguments)]
fn scan_piece(
    window: &[u8],
    p: usize,
    range: Range<usize>,
    fields: usize,
    plan: &RowPlan,
    options: &FrontOptions,
    seen: &AtomicU64,
    part: &mut Part,
) {
    let text = &window[range.clone()];
    if crate::table::has_quote_or_cr(text) {
        part.general = true;
        return;
    }
    let limit = options.background_limit;
    // While the rows seen so far are within the limit, the whole text may
    // be: keep this piece's background values.
    let mut background = (seen.load(Ordering::Relaxed) <= limit).then(Vec::new);
    let k = plan.objectives();
    let (mut user, mut minform) = (vec![0.0; k], vec![0.0; k]);
    let mut rows = 0u64;
    let mut at = 0;
    while at < text.len() {
        let end = memchr::memchr(b'\n', &text[at..]).map_or(text.len(), |i| at + i);
        let line = &text[at..end];
        field_starts(line, &mut part.starts);
        if line.is_empty() || part.starts.len() != fields {
            part.general = true;
            return;
        }
        let starts = &part.starts;
        let field = |c: usize| -> Option<&[u8]> {
            let from = *starts.get(c)?;
            let to = starts.get(c + 1).map_or(line.len(), |s| s - 1);
            Some(&line[from..to])
        };
        let id = (p as u64) << 32 | rows;
        rows += 1;
        if plan.classify(field, &mut user, &mut minform, &mut part.counts) {
            if let Some(b) = &mut background {
                if rows <= limit {
                    b.extend_from_slice(&user);
                }
            }
            part.front.push(&minform, id, range.start + at);
        }
        at = end + 1;
    }
    assert!(rows < 1 << 32, "a piece holds fewer than 2^32 rows");
    seen.fetch_add(rows, Ordering::Relaxed);
    part.rows.push((p, rows));
    if let Some(b) = background {
        part.background.push((p, b));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pareto::Sense;

    fn selection() -> Selection {
        let header: Vec<String> = ["a", "stable", "f", "g"].map(String::from).to_vec();
        Selection::for_csv(
            &header,
            &[("f".into(), Sense::Minimize), ("g".into(), Sense::Maximize)],
            &[],
        )
        .unwrap()
    }

    /// Whether the parallel scan (not the reader it falls back to) takes
    /// `text`.
    fn plain(text: &str) -> bool {
        let options = FrontOptions {
            piece_bytes: 8,
            ..FrontOptions::default()
        };
        let selection = selection();
        match PlainScan::start(text.as_bytes(), "t", &selection, &options).unwrap() {
            Some(mut scan) => scan.window(&text.as_bytes()[scan.header_len..]),
            None => false,
        }
    }

    #[test]
    fn plain_csv_is_scanned_in_parallel_and_quirks_go_to_the_reader() {
        let rows = "1,true,0.5,2\n2,false,,\n3,true,0.25,1e3\n4,true, 7 ,nan\n";
        assert!(plain(&format!("a,stable,f,g\n{rows}")));
        assert!(plain("a,stable,f,g\n1,true,0.5,2"), "no last newline");
        assert!(plain("a,stable,f,g\n"), "no rows");
        for quirk in [
            format!("\u{feff}a,stable,f,g\n{rows}"),
            format!("\na,stable,f,g\n{rows}"),
            format!("a,stable,f,g\n{rows}\n5,true,1,2\n"),
            format!("a,stable,f,g\r\n{rows}"),
            format!("a,stable,f,g\n{rows}5,true,\"1\",2\n"),
            format!("a,stable,f,g\n{rows}5,true,1\n"),
            "a,stable,f,g".to_string(),
        ] {
            assert!(!plain(&quirk), "{quirk:?}");
        }
    }
}
