//! Columnar results: `points.parquet`, written by `run --format parquet`
//! with the guarantees of `points.csv` (committed row groups, resume,
//! shards, merge), and read by every command that reads results.
//!
//! - [`encode`]: the schema of a results header and row groups encoded on
//!   their own, placeable anywhere in a file;
//! - [`writer`]: the append-only, resumable file of a run;
//! - [`decode`]: row groups read back, and rendered as the CSV text the same
//!   rows have in `points.csv`;
//! - [`plain`]: column chunks read in place, where their pages allow it.

pub mod decode;
pub mod encode;
pub mod plain;
pub mod writer;

pub use decode::{is_parquet, ParquetTable};
pub use encode::{Column, Columns};
pub use writer::{append_rows, footer_path, GroupEncoder, ParquetWriter, GROUP_ROWS};

#[cfg(test)]
mod tests {
    use super::decode::csv_rows;
    use super::*;
    use crate::output::csv_header_line as header_line;
    use parquet::data_type::ByteArray;

    fn header() -> Vec<String> {
        ["x", "stable", "status", "y"].map(String::from).to_vec()
    }

    /// Numbers that stress the round trip: signed zeros, subnormals, the
    /// extremes, and the non-finite values that become nulls.
    fn block(rows: usize, seed: u64) -> Columns {
        let special = [
            0.0,
            -0.0,
            5e-324,
            -2.2250738585072014e-308,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.1,
        ];
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s
        };
        let numbers = |n: &mut dyn FnMut() -> u64| {
            (0..rows)
                .map(|i| match i % 3 {
                    0 => special[i / 3 % special.len()],
                    _ => f64::from_bits(n() >> 2),
                })
                .collect::<Vec<f64>>()
        };
        let x = numbers(&mut next);
        let y = numbers(&mut next);
        Columns {
            data: vec![
                Column::Number(x),
                Column::Flag((0..rows).map(|i| i % 5 != 0).collect()),
                Column::Text(
                    (0..rows)
                        .map(|i| ByteArray::from(if i % 5 == 0 { "invalid" } else { "ok" }))
                        .collect(),
                ),
                Column::Number(y),
            ],
        }
    }

    /// Groups written by the writer at their places read back through the
    /// footer as the same rows, and render as the CSV writer's text (a
    /// non-finite number becomes an empty cell, as in points.csv).
    #[test]
    fn placed_row_groups_read_back_as_the_csv_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let blocks = [block(70_000, 1), block(1_000, 2), block(100_000, 3)];
        let mut w = ParquetWriter::create(&path, &header()).unwrap();
        let mut expected = header_line(&header());
        for b in &blocks {
            csv_rows(b, &mut expected);
            w.push(b.clone()).unwrap();
        }
        w.finish().unwrap();
        let t = ParquetTable::open(&path).unwrap();
        assert_eq!(t.header, header());
        assert_eq!(t.rows(), 171_000);
        // Groups of GROUP_ROWS from the first row, whatever the blocks.
        assert_eq!(t.groups(), 171_000usize.div_ceil(GROUP_ROWS));
        assert_eq!(t.group_rows(0), GROUP_ROWS as u64);
        let mut text = Vec::new();
        let reader = decode::CsvText::new(ParquetTable::open(&path).unwrap());
        std::io::Read::read_to_end(&mut { reader }, &mut text).unwrap();
        assert!(text == expected, "the rendered rows differ");
        let mut rows = 0;
        crate::table::stream(&path, &[0], |row| {
            for c in 0..4 {
                let text = row.text(c);
                let parsed = crate::table::parse_cell(std::str::from_utf8(&text).unwrap());
                assert_eq!(row.value(c).to_bits(), parsed.to_bits());
            }
            rows += 1;
        })
        .unwrap();
        assert_eq!(rows, 171_000);
    }

    /// Chunks without nulls are read in place (numbers, flags and text),
    /// chunks with nulls decoded; either way every cell is the decoded
    /// group's, and a listed row renders as its line of the CSV text.
    #[test]
    fn chunks_without_nulls_are_read_in_place_as_decoded() {
        use decode::{listed_records, Cell, ChunkCells};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut b = block(GROUP_ROWS + 5_000, 4);
        // x without nulls: every value finite.
        if let Column::Number(x) = &mut b.data[0] {
            for (i, v) in x.iter_mut().enumerate() {
                *v = if v.is_finite() { *v } else { i as f64 * -0.5 };
            }
        }
        let mut w = ParquetWriter::create(&path, &header()).unwrap();
        w.push(b.clone()).unwrap();
        w.finish().unwrap();
        let mut lines = Vec::new();
        csv_rows(&b, &mut lines);
        let lines: Vec<&[u8]> = lines.split(|&c| c == b'\n').collect();
        let t = ParquetTable::open(&path).unwrap();
        let mut first = 0;
        for g in 0..t.groups() {
            let n = t.group_rows(g) as usize;
            let decoded = t.group(g).unwrap();
            let cells: Vec<ChunkCells> = t
                .group_cells(g, &[true; 4], None)
                .unwrap()
                .into_iter()
                .flatten()
                .collect();
            let in_place: Vec<bool> = cells
                .iter()
                .map(|c| matches!(c, ChunkCells::InPlace(_)))
                .collect();
            assert_eq!(in_place, [true, true, true, false], "group {g}");
            for row in 0..n {
                for (c, column) in decoded.data.iter().enumerate() {
                    let (a, e) = (
                        cells[c].cell(row, row).number(),
                        Cell::of(column, row).number(),
                    );
                    assert_eq!(a.to_bits(), e.to_bits(), "group {g} row {row} column {c}");
                }
                assert_eq!(cells[1].cell(row, row).is_false(), (first + row) % 5 == 0);
            }
            // Several blocks of listed rows, the last one partial.
            let listed: Vec<usize> = (0..n).step_by(97).collect();
            let cells: Vec<ChunkCells> = t
                .group_cells(g, &[true; 4], Some(&listed))
                .unwrap()
                .into_iter()
                .flatten()
                .collect();
            let records = listed_records(&cells, &listed);
            assert_eq!(records.len(), listed.len());
            for (record, &row) in records.iter().zip(&listed) {
                let text: Vec<&[u8]> = record.iter().collect();
                assert_eq!(
                    text.join(&b","[..]),
                    lines[first + row],
                    "group {g} row {row}"
                );
            }
            first += n;
        }
    }
}
