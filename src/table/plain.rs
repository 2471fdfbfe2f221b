//! What makes CSV text plain, the text regenopt writes and reads in place
//! (`table::stream`, `pareto`'s parallel scan): no quotes, no carriage
//! returns, no byte-order mark, UTF-8; and how such text is cut into
//! pieces of whole lines for threads to split. Text that is not plain goes
//! to the `csv` crate, whose reading of plain text is the same.

/// Whether `text` holds a quote or a carriage return (the bytes whose
/// meaning the `csv` crate decides, so the line is not plain).
pub(crate) fn has_quote_or_cr(text: &[u8]) -> bool {
    memchr::memchr2(b'"', b'\r', text).is_some()
}

/// The header of plain CSV text: its names and where the rows begin
/// (after the header's line end); None if the header line is empty,
/// begins with a byte-order mark, has a quote or a carriage return, is
/// not UTF-8 or has no line end (the `csv` crate reads such text).
pub(crate) fn plain_header(text: &[u8]) -> Option<(Vec<String>, usize)> {
    let end = memchr::memchr(b'\n', text)?;
    let line = &text[..end];
    if line.is_empty() || line.starts_with(b"\xef\xbb\xbf") || has_quote_or_cr(line) {
        return None;
    }
    let header = std::str::from_utf8(line)
        .ok()?
        .split(',')
        .map(str::to_string)
        .collect();
    Some((header, end + 1))
}

/// The end of the piece of whole lines that starts at `start` and holds
/// at least `size` bytes: past the first line end at or after
/// `start + size` (or the end of the text).
pub(crate) fn piece_end(text: &[u8], start: usize, size: usize) -> usize {
    let target = start.saturating_add(size.max(1));
    if target >= text.len() {
        return text.len();
    }
    memchr::memchr(b'\n', &text[target..]).map_or(text.len(), |i| target + i + 1)
}
