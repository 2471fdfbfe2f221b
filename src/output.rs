//! CSV output of sweep results and the files of a run directory.
//!
//! Rows are formatted in parallel into byte buffers (floats as the shortest
//! text that parses back to the same f64, via `zmij`; non-finite and absent
//! values empty; a grid value's text made once per run, [`GridTexts`]) and
//! appended to `points.csv.partial`; the file is renamed to
//! `points.csv` only when complete, so a result file is never seen
//! half-written.

use crate::engine::PointResult;
use crate::response::Evaluation;
use crate::study::{GridPoints, Study};
use rayon::prelude::*;
use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Column names of `points.csv`: the grid keys, `stable`, `status`, then
/// the outputs.
pub fn points_header(study: &Study) -> Vec<String> {
    study
        .axes
        .iter()
        .map(|a| a.key.clone())
        .chain(["stable".to_string(), "status".to_string()])
        .chain(study.columns().iter().map(|c| c.name.to_string()))
        .collect()
}

/// The header line of `points.csv`, with its newline.
pub fn header_line(study: &Study) -> Vec<u8> {
    csv_header_line(&points_header(study))
}

/// `names` as a CSV header line, with its newline.
pub fn csv_header_line(names: &[String]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(names).expect("in-memory write");
    w.into_inner().expect("in-memory write")
}

/// Appends a CSV field, quoted (quotes doubled) only where the `csv`
/// crate's writer quotes it (a comma, a quote or a line break in it), so
/// that the bytes are that writer's.
pub fn push_csv_field(out: &mut Vec<u8>, text: &[u8]) {
    if !text
        .iter()
        .any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r'))
    {
        out.extend_from_slice(text);
        return;
    }
    out.push(b'"');
    for &b in text {
        if b == b'"' {
            out.push(b'"');
        }
        out.push(b);
    }
    out.push(b'"');
}

/// Appends the shortest round-trip text of `v` (nothing if non-finite).
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        out.extend_from_slice(zmij::Buffer::new().format_finite(v).as_bytes());
    }
}

/// The CSV text of every value of a study's grid axes, made once per run,
/// so that a row copies its grid cells instead of formatting them again
/// (an axis of more than [`MAX_CACHED_VALUES`] values is formatted per row).
pub struct GridTexts {
    axes: Vec<Option<ValueTexts>>,
}

/// Most values of one axis whose text [`GridTexts`] keeps.
pub const MAX_CACHED_VALUES: usize = 1 << 16;

/// The texts of one axis's values, end to end: value `j` is
/// `text[ends[j - 1]..ends[j]]` (from 0 for the first).
struct ValueTexts {
    text: Vec<u8>,
    ends: Vec<usize>,
}

impl ValueTexts {
    fn get(&self, j: usize) -> &[u8] {
        let start = if j == 0 { 0 } else { self.ends[j - 1] };
        &self.text[start..self.ends[j]]
    }
}

impl GridTexts {
    /// The texts of `study`'s grid values.
    pub fn new(study: &Study) -> GridTexts {
        let points = study.points();
        let axes = (0..points.axis_count())
            .map(|k| {
                let values = points.axis_values(k);
                (values.len() <= MAX_CACHED_VALUES).then(|| {
                    let mut texts = ValueTexts {
                        text: Vec::new(),
                        ends: Vec::with_capacity(values.len()),
                    };
                    for &v in values {
                        push_f64(&mut texts.text, v);
                        texts.ends.push(texts.text.len());
                    }
                    texts
                })
            })
            .collect();
        GridTexts { axes }
    }
}

/// Appends one CSV row for `r`. Grid keys and numbers never need quoting.
fn push_row(
    out: &mut Vec<u8>,
    points: &GridPoints,
    grid: &GridTexts,
    outputs: usize,
    r: &PointResult,
) {
    for (k, texts) in grid.axes.iter().enumerate() {
        match texts {
            Some(t) => out.extend_from_slice(t.get(points.value_index(r.index, k))),
            None => push_f64(out, points.value(r.index, k)),
        }
        out.push(b',');
    }
    let e = &r.evaluation;
    out.extend_from_slice(if e.is_stable() { b"true," } else { b"false," });
    out.extend_from_slice(e.status().as_bytes());
    match e {
        Evaluation::Stable(o) => {
            for &v in o.values() {
                out.push(b',');
                push_f64(out, v);
            }
        }
        _ => out.extend(std::iter::repeat_n(b',', outputs)),
    }
    out.push(b'\n');
}

/// Longest text of one field with its separator: the shortest round-trip
/// text of an f64 has at most 24 characters (`-2.2250738585072014e-308`).
const MAX_FIELD_BYTES: usize = 25;

/// Formats a chunk of results of `study` as CSV rows, in parallel, in
/// order; `grid` is [`GridTexts::new`] of the same study. Each part of 512
/// rows is formatted into one buffer sized for the longest possible rows,
/// so a chunk costs one allocation per 512 rows plus one; the parts are
/// handed on as they are (their concatenation is the chunk's text), not
/// copied into one buffer.
pub fn format_rows(study: &Study, grid: &GridTexts, chunk: &[PointResult]) -> CsvRows {
    let points = study.points();
    let outputs = study.columns().len();
    let row_bytes = (points.axis_count() + 1 + outputs) * MAX_FIELD_BYTES;
    let parts = chunk
        .par_chunks(512)
        .map(|part| {
            let mut buf = Vec::with_capacity(part.len() * row_bytes);
            for r in part {
                push_row(&mut buf, &points, grid, outputs, r);
            }
            buf
        })
        .collect();
    CsvRows { parts }
}

/// CSV rows of a chunk ([`format_rows`]): pieces of text in order.
pub struct CsvRows {
    parts: Vec<Vec<u8>>,
}

impl CsvRows {
    /// The pieces, in order.
    pub fn parts(&self) -> &[Vec<u8>] {
        &self.parts
    }

    /// Bytes in all.
    pub fn len(&self) -> usize {
        self.parts.iter().map(Vec::len).sum()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// `<path>.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Writes `bytes` to `path` atomically: a synced temporary file with a
/// fresh random name, created exclusively (`O_EXCL`, so a planted symlink
/// is never followed) in `path`'s directory, then renamed over `path`. On
/// failure the temporary is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    stage(path, bytes)?.commit()
}

/// A file's new contents written and synced under a temporary name beside
/// it, not yet in place: [`Staged::commit`] renames it over the file, and
/// dropping it instead removes the temporary. Several files can be staged
/// side by side and committed only once all of them were written, so that
/// none is replaced if another fails.
pub struct Staged {
    tmp: tempfile::NamedTempFile,
    path: PathBuf,
}

impl Staged {
    /// Renames the temporary over the file and syncs the directory.
    pub fn commit(self) -> io::Result<()> {
        self.tmp.persist(&self.path).map_err(|e| e.error)?;
        sync_parent(&self.path)
    }
}

/// The first half of [`write_atomic`]: `bytes` written and synced to a
/// temporary in `path`'s directory, to be committed.
pub fn stage(path: &Path, bytes: &[u8]) -> io::Result<Staged> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX).suffix(TEMP_SUFFIX);
    // An ordinary file's mode (0o666 less the umask), not tempfile's
    // owner-only default: the results are for the user's tools and team.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    Ok(Staged {
        tmp,
        path: path.to_path_buf(),
    })
}

/// Prefix and suffix of [`write_atomic`]'s temporaries.
const TEMP_PREFIX: &str = ".regenopt-";
const TEMP_SUFFIX: &str = ".tmp";

/// Removes the temporaries a killed [`write_atomic`] left in `dir` (and the
/// fixed-name `run.toml.partial` of run format 1). Only for a caller that
/// holds `dir`'s exclusive lock, so no other process is writing them.
pub fn remove_stale_temporaries(dir: &Path) -> io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let temporary = name.starts_with(TEMP_PREFIX) && name.ends_with(TEMP_SUFFIX);
        if (temporary || name == "run.toml.partial") && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
        }
    }
    Ok(())
}

/// Makes a rename in `path`'s directory durable.
pub fn sync_parent(path: &Path) -> io::Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => File::open(dir)?.sync_all(),
        _ => File::open(".")?.sync_all(),
    }
}

/// The content hash `run.toml` records of the committed data: the 64-bit
/// XXH3 of the bytes (default seed and secret). It detects truncation,
/// edits and appended rows; it is not a defence against deliberate forgery.
/// XXH3 reads many bytes per instruction where run format 2's FNV-1a took
/// a multiply per byte, on the writer's serial path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContentHash(pub u64);

impl Default for ContentHash {
    /// The hash of no bytes.
    fn default() -> Self {
        DataHasher::default().digest()
    }
}

impl ContentHash {
    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// A [`ContentHash`] being computed over a stream of bytes.
#[derive(Clone, Default)]
pub struct DataHasher(Box<xxhash_rust::xxh3::Xxh3Default>);

impl DataHasher {
    /// Continues the hash over `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        self.0.update(bytes);
    }

    /// The hash of every byte so far.
    pub fn digest(&self) -> ContentHash {
        ContentHash(self.0.digest())
    }

    /// The hasher after the first `len` bytes of `path` (all of it if
    /// `len` is None), with their byte length and line count.
    pub fn of_file(path: &Path, len: Option<u64>) -> io::Result<(DataHasher, u64, u64)> {
        let file = open_no_follow(path, false)?;
        let mut reader = BufReader::with_capacity(1 << 20, file.take(len.unwrap_or(u64::MAX)));
        let (mut hash, mut bytes, mut lines) = (DataHasher::default(), 0u64, 0u64);
        loop {
            let buf = reader.fill_buf()?;
            if buf.is_empty() {
                break;
            }
            hash.update(buf);
            bytes += buf.len() as u64;
            lines += memchr::memchr_iter(b'\n', buf).count() as u64;
            let n = buf.len();
            reader.consume(n);
        }
        Ok((hash, bytes, lines))
    }
}

/// Opens an existing file without following a symlink at `path`.
fn open_no_follow(path: &Path, write: bool) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    OpenOptions::new()
        .read(true)
        .write(write)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)
}

/// An append-only data file whose committed length and content hash are
/// known.
pub struct AppendFile {
    file: File,
    /// Bytes written so far (committed or not).
    pub len: u64,
    /// Hash of everything written so far.
    pub hash: DataHasher,
}

impl AppendFile {
    /// Creates `path`, which must not exist (`O_EXCL`: a file or a planted
    /// symlink there is an error, never overwritten or followed).
    pub fn create(path: &Path) -> io::Result<AppendFile> {
        Ok(AppendFile {
            file: OpenOptions::new().write(true).create_new(true).open(path)?,
            len: 0,
            hash: DataHasher::default(),
        })
    }

    /// Opens `path`, checks that its first `len` bytes hash to `expected`
    /// (the last commit) and cuts it back to them.
    pub fn resume(path: &Path, len: u64, expected: ContentHash) -> io::Result<AppendFile> {
        let mut file = open_no_follow(path, true)?;
        let actual = file.metadata()?.len();
        if actual < len {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                format!(
                    "{} has {actual} bytes but {len} were committed",
                    path.display()
                ),
            ));
        }
        let (hash, _, _) = DataHasher::of_file(path, Some(len))?;
        if hash.digest() != expected {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{}: the committed {len} bytes do not match run.toml's content hash (the data were changed): start a fresh run",
                    path.display()
                ),
            ));
        }
        file.set_len(len)?;
        file.seek(SeekFrom::End(0))?;
        Ok(AppendFile { file, len, hash })
    }

    pub fn append(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.file.write_all(bytes)?;
        self.len += bytes.len() as u64;
        self.hash.update(bytes);
        Ok(())
    }

    /// Makes everything appended so far durable.
    pub fn sync(&mut self) -> io::Result<()> {
        self.file.sync_data()
    }
}

/// Copies the rows of CSV file `src` (without its header line) to `out`,
/// after checking that the header equals `header`.
pub fn copy_rows(src: &Path, header: &[u8], out: &mut impl Write) -> io::Result<u64> {
    let mut reader = BufReader::new(File::open(src)?);
    let mut first = Vec::new();
    reader.read_until(b'\n', &mut first)?;
    if first != header {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{} has a different header", src.display()),
        ));
    }
    let mut rest = reader.take(u64::MAX);
    io::copy(&mut rest, out)
}

/// The text of the small file `name` that shard directories `dirs` share,
/// with the directory it was read from, if they have it. Errors if some
/// have it and some do not (`has` says what it holds: "has a Pareto front"),
/// or their copies differ (`differ`: "select different Pareto fronts").
pub fn shared_shard_file<'a>(
    dirs: &'a [PathBuf],
    name: &str,
    has: &str,
    differ: &str,
) -> Result<Option<(String, &'a PathBuf)>, String> {
    let mut found: Option<(String, &PathBuf)> = None;
    let mut without: Option<&PathBuf> = None;
    for dir in dirs {
        let path = dir.join(name);
        if !path.exists() {
            without = Some(dir);
            continue;
        }
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        match &found {
            None => found = Some((text, dir)),
            Some((t, d)) if *t != text => {
                return Err(format!(
                    "{} and {} {differ} ({name} differs): were they run from the same study file?",
                    d.display(),
                    dir.display()
                ))
            }
            _ => {}
        }
    }
    match (found, without) {
        (Some((_, d)), Some(w)) => Err(format!(
            "{} {has} ({name}) but {} has none: were they run from the same study file?",
            d.display(),
            w.display()
        )),
        (found, _) => Ok(found),
    }
}

#[cfg(test)]
mod tests {
    use super::{push_f64, write_atomic};

    /// Files written atomically get the mode an ordinary `File::create`
    /// gets under the same umask (not the temporary's owner-only mode).
    #[cfg(unix)]
    #[test]
    fn atomic_files_have_an_ordinary_files_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.csv");
        std::fs::File::create(&plain).unwrap();
        let atomic = dir.path().join("atomic.csv");
        write_atomic(&atomic, b"x\n").unwrap();
        let mode = |p: &std::path::Path| p.metadata().unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&atomic), mode(&plain));
        assert_eq!(std::fs::read(&atomic).unwrap(), b"x\n");
    }

    /// Rows formatted with the grid's texts made once carry, parsed back,
    /// the grid values of their points: on axes short enough to keep and on
    /// one too long to keep (formatted per row).
    #[test]
    fn rows_carry_their_grid_values() {
        use crate::engine::PointResult;
        use crate::response::Evaluation;
        let case = &crate::bench::cases()[0];
        let study = crate::bench::grid_study(case, 10 * 70_000 * 70_000);
        let points = study.points();
        assert!(points.axis_values(0).len() > super::MAX_CACHED_VALUES);
        assert!(points.axis_values(2).len() <= super::MAX_CACHED_VALUES);
        let chunk: Vec<PointResult> = (0..3000u64)
            .map(|i| PointResult {
                index: (i.wrapping_mul(0x9e37_79b9_7f4a_7c15) % study.point_count() as u64)
                    as usize,
                evaluation: Evaluation::Unstable,
            })
            .collect();
        let grid = super::GridTexts::new(&study);
        let text = super::format_rows(&study, &grid, &chunk).parts().concat();
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(&text[..]);
        let mut rows = 0;
        for (r, record) in chunk.iter().zip(reader.records()) {
            let record = record.unwrap();
            for k in 0..points.axis_count() {
                let parsed: f64 = record[k].parse().unwrap();
                assert_eq!(parsed.to_bits(), points.value(r.index, k).to_bits());
            }
            assert_eq!(&record[points.axis_count()], "false");
            rows += 1;
        }
        assert_eq!(rows, chunk.len());
    }

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn numbers_round_trip_and_non_finite_ones_are_empty() {
        let mut state = 0x9e3779b97f4a7c15u64;
        for k in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Any bit pattern (subnormals, huge, tiny), then everyday magnitudes.
            let v = if k % 2 == 0 {
                f64::from_bits(state)
            } else {
                (state >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi(k % 25 - 12)
            };
            if !v.is_finite() {
                continue;
            }
            let t = text(v);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{t}");
            // Shortest: Rust's own shortest representation has no more digits.
            let digits = |s: &str| {
                let mantissa = s.split(['e', 'E']).next().unwrap();
                let d: String = mantissa.chars().filter(char::is_ascii_digit).collect();
                d.trim_start_matches('0').trim_end_matches('0').len()
            };
            let std_text = format!("{v:e}");
            assert!(digits(&t) <= digits(&std_text), "{t} vs {std_text}");
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(text(v), "");
        }
        assert_eq!(text(0.5), "0.5");
        assert_eq!(text(-1.0), "-1.0");
    }
}
