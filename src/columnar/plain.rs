//! Column chunks read where they lie: a chunk of doubles, booleans or
//! strings whose data pages are all PLAIN with every value present is its
//! pages' value bytes, and row `i` is read straight from them (a string
//! chunk through the offsets of its values, found once). Nothing is copied into a
//! column (a mapped file's pages are slices of the mapping), so a reader
//! that wants a few rows, or a few cells of every row, pays only for
//! those. Other chunks (dictionary pages, nulls, other types) are decoded
//! as before.
//!
//! Page layouts (Parquet format): a v1 data page is the repetition levels
//! (none here: tables are flat), the definition levels (only for an
//! optional column: a 4-byte little-endian length, then the RLE /
//! bit-packed hybrid of bit width 1), then the values; a v2 page gives the
//! level lengths and its null count in its header. PLAIN doubles are 8
//! bytes little-endian each; PLAIN booleans one bit each, the first value
//! in the least significant bit; PLAIN strings a 4-byte little-endian
//! length and the bytes, one after another.

use super::decode::Cell;
use bytes::Bytes;
use parquet::basic::{Encoding, Type as Physical};
use parquet::column::page::Page;
use parquet::file::reader::RowGroupReader;

/// The value type of an in-place chunk.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Double,
    Boolean,
    Text,
}

/// A column chunk read in place: its data pages' value bytes.
#[derive(Debug, Clone)]
pub struct PlainChunk {
    kind: Kind,
    /// The first row of each page (ascending, from 0).
    starts: Vec<usize>,
    /// Each page's values.
    pages: Vec<Bytes>,
    /// Text chunks: where each row's string begins in its page (after its
    /// length), and its length.
    texts: Vec<(u32, u32)>,
    /// Rows of the chunk (the row group's).
    rows: usize,
}

impl PlainChunk {
    /// Column `k` of `group` in place, or None if it cannot be read so (a
    /// type other than double, boolean or string, a page that is not PLAIN
    /// or has a null, a dictionary page, or a page that cannot be read:
    /// the decoder, which the caller falls back to, reports that error
    /// if and where it reads the page).
    pub fn of(group: &dyn RowGroupReader, k: usize) -> Option<PlainChunk> {
        let descr = group.metadata().column(k).column_descr();
        let kind = match descr.physical_type() {
            Physical::DOUBLE => Kind::Double,
            Physical::BOOLEAN => Kind::Boolean,
            Physical::BYTE_ARRAY => Kind::Text,
            _ => return None,
        };
        let optional = descr.max_def_level() > 0;
        let mut reader = group.get_column_page_reader(k).ok()?;
        let (mut starts, mut pages, mut texts, mut rows) = (Vec::new(), Vec::new(), Vec::new(), 0);
        while let Some(page) = reader.get_next_page().ok()? {
            let (values, count) = page_values(page, optional)?;
            let fits = match kind {
                Kind::Double => values.len() >= count * 8,
                Kind::Boolean => values.len() >= count.div_ceil(8),
                Kind::Text => string_offsets(&values, count, &mut texts),
            };
            if !fits {
                return None;
            }
            if count == 0 {
                continue;
            }
            starts.push(rows);
            pages.push(values);
            rows += count;
        }
        if rows != group.metadata().num_rows() as usize {
            return None;
        }
        Some(PlainChunk {
            kind,
            starts,
            pages,
            texts,
            rows,
        })
    }

    /// The page holding `row`, and the row's place in it.
    #[inline]
    fn locate(&self, row: usize) -> (&[u8], usize) {
        let p = if self.starts.len() == 1 {
            0
        } else {
            self.starts.partition_point(|&s| s <= row) - 1
        };
        (&self.pages[p], row - self.starts[p])
    }

    /// Each page's values and its number of rows.
    fn pages_and_rows(&self) -> impl Iterator<Item = (&[u8], usize)> {
        let ends = self.starts.iter().skip(1).copied().chain([self.rows]);
        self.pages
            .iter()
            .zip(self.starts.iter().zip(ends))
            .map(|(page, (start, end))| (&page[..], end - start))
    }

    /// The cell in `row`.
    #[inline]
    pub fn cell(&self, row: usize) -> Cell<'_> {
        let (page, i) = self.locate(row);
        match self.kind {
            Kind::Double => Cell::Number(f64::from_le_bytes(
                page[8 * i..8 * i + 8].try_into().expect("8 bytes"),
            )),
            Kind::Boolean => Cell::Flag(page[i / 8] >> (i % 8) & 1 == 1),
            Kind::Text => {
                let (at, len) = self.texts[row];
                Cell::Text(&page[at as usize..(at + len) as usize])
            }
        }
    }

    /// Appends [`Cell::number`] of every row, in order (doubles a page at a
    /// time).
    pub fn numbers_into(&self, out: &mut Vec<f64>) {
        match self.kind {
            Kind::Double => {
                for (page, rows) in self.pages_and_rows() {
                    out.extend(
                        page[..8 * rows]
                            .chunks_exact(8)
                            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
                    );
                }
            }
            // A flag's number is NaN, whatever the flag.
            Kind::Boolean => out.resize(out.len() + self.rows, f64::NAN),
            Kind::Text => out.extend((0..self.rows).map(|r| self.cell(r).number())),
        }
    }

    /// Appends [`Cell::is_false`] of every row, in order (flags a page at
    /// a time).
    pub fn falses_into(&self, out: &mut Vec<bool>) {
        match self.kind {
            Kind::Boolean => {
                for (page, rows) in self.pages_and_rows() {
                    out.extend((0..rows).map(|i| page[i / 8] >> (i % 8) & 1 == 0));
                }
            }
            // A number is never `false`.
            Kind::Double => out.resize(out.len() + self.rows, false),
            Kind::Text => out.extend((0..self.rows).map(|r| self.cell(r).is_false())),
        }
    }
}

/// Appends to `offsets` where each of the `count` PLAIN strings of `values`
/// begins and its length; false if they do not fit in `values` (or a page
/// is past 4 GiB).
fn string_offsets(values: &[u8], count: usize, offsets: &mut Vec<(u32, u32)>) -> bool {
    if values.len() > u32::MAX as usize {
        return false;
    }
    offsets.reserve(count);
    let mut at = 0usize;
    for _ in 0..count {
        let Some(len) = values.get(at..at + 4) else {
            return false;
        };
        let len = u32::from_le_bytes(len.try_into().expect("4 bytes")) as usize;
        at += 4;
        if values.len() - at < len {
            return false;
        }
        offsets.push((at as u32, len as u32));
        at += len;
    }
    true
}

/// The value bytes and value count of a data page that is PLAIN with every
/// value present; None for any other page.
fn page_values(page: Page, optional: bool) -> Option<(Bytes, usize)> {
    match page {
        Page::DataPage {
            buf,
            num_values,
            encoding: Encoding::PLAIN,
            def_level_encoding,
            ..
        } => {
            let count = num_values as usize;
            if !optional {
                return Some((buf, count));
            }
            if def_level_encoding != Encoding::RLE || buf.len() < 4 {
                return None;
            }
            let length = u32::from_le_bytes(buf[..4].try_into().ok()?) as usize;
            let end = length.checked_add(4)?;
            let levels = buf.get(4..end)?;
            all_ones(levels, count).then(|| (buf.slice(end..), count))
        }
        Page::DataPageV2 {
            buf,
            num_values,
            encoding: Encoding::PLAIN,
            num_nulls: 0,
            def_levels_byte_len,
            rep_levels_byte_len,
            ..
        } => {
            // The levels are checked as well as the header's null count,
            // as the decoder places values by the levels.
            let (rep, def) = (rep_levels_byte_len as usize, def_levels_byte_len as usize);
            let skip = rep.checked_add(def)?;
            let count = num_values as usize;
            let levels = buf.get(rep..skip)?;
            let present = !optional || all_ones(levels, count);
            present.then(|| (buf.slice(skip..), count))
        }
        _ => None,
    }
}

/// Whether the RLE / bit-packed hybrid `levels` (bit width 1) begins with
/// `count` ones: every value of the page present.
fn all_ones(mut levels: &[u8], count: usize) -> bool {
    let mut seen = 0;
    while seen < count {
        let Some((header, used)) = uleb128(levels) else {
            return false;
        };
        levels = &levels[used..];
        let n = (header >> 1) as usize;
        if header & 1 == 0 {
            // A run of n copies of one value, in one byte (bit width 1).
            match levels.split_first() {
                Some((&1, rest)) if n > 0 => {
                    levels = rest;
                    seen += n;
                }
                _ => return false,
            }
        } else {
            // n groups of eight values, a byte each; the values past
            // `count` are padding.
            let Some(bytes) = levels.get(..n) else {
                return false;
            };
            for (g, &b) in bytes.iter().enumerate() {
                let valid = count.saturating_sub(seen + 8 * g).min(8);
                let mask = ((1u16 << valid) - 1) as u8;
                if b & mask != mask {
                    return false;
                }
            }
            levels = &levels[n..];
            seen += 8 * n;
        }
    }
    true
}

/// An unsigned LEB128 varint at the start of `bytes`: its value and length.
fn uleb128(bytes: &[u8]) -> Option<(u64, usize)> {
    let mut value = 0u64;
    for (i, &b) in bytes.iter().enumerate().take(10) {
        value |= u64::from(b & 0x7f) << (7 * i);
        if b & 0x80 == 0 {
            return Some((value, i + 1));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_of_ones_are_all_present() {
        // One RLE run of 20 000 ones: header 40 000 as LEB128, value 1.
        assert!(all_ones(&[0xc0, 0xb8, 0x02, 1], 20_000));
        assert!(!all_ones(&[0xc0, 0xb8, 0x02, 1], 20_001));
        assert!(!all_ones(&[0xc0, 0xb8, 0x02, 0], 20_000));
        // Two RLE runs, 8 and 3.
        assert!(all_ones(&[16, 1, 6, 1], 11));
        // Bit-packed: two groups, the last with 3 values and padding.
        assert!(all_ones(&[0b101, 0xff, 0b0000_0111], 11));
        assert!(!all_ones(&[0b101, 0xff, 0b0000_0101], 11));
        assert!(!all_ones(&[0b101, 0xfe, 0b0000_0111], 11));
        // Truncated.
        assert!(!all_ones(&[0b101, 0xff], 11));
        assert!(!all_ones(&[0x80], 1));
    }

    fn v2_page(levels: &[u8], values: &[u8], num_nulls: u32) -> Page {
        Page::DataPageV2 {
            buf: Bytes::from([levels, values].concat()),
            num_values: 3,
            encoding: Encoding::PLAIN,
            num_nulls,
            num_rows: 3,
            def_levels_byte_len: levels.len() as u32,
            rep_levels_byte_len: 0,
            is_compressed: false,
            statistics: None,
        }
    }

    /// A v2 page is read in place only if its levels, not just its null
    /// count, say every value is present; its values follow the levels.
    #[test]
    fn v2_pages_are_read_by_their_levels() {
        let values = [1u8, 2, 3];
        // Levels: one RLE run of three ones; then a bit-packed group 1, 0, 1.
        let (ones, hole) = ([6u8, 1], [3u8, 0b101]);
        let page = page_values(v2_page(&ones, &values, 0), true).expect("in place");
        assert_eq!((&page.0[..], page.1), (&values[..], 3));
        assert!(page_values(v2_page(&hole, &values, 0), true).is_none());
        assert!(page_values(v2_page(&ones, &values, 1), true).is_none());
        // Levels longer than the page.
        let mut short = v2_page(&ones, &[], 0);
        if let Page::DataPageV2 {
            def_levels_byte_len,
            ..
        } = &mut short
        {
            *def_levels_byte_len = 9;
        }
        assert!(page_values(short, true).is_none());
    }
}
