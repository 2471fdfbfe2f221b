//! Results CSV files read generically, by their header: `points.csv`,
//! `designs.csv`, `pareto.csv`, `schedule.csv`, or any CSV with a header.
//! A `.parquet` file is read as the CSV text of its rows
//! ([`crate::columnar::decode::CsvText`]), so `points.parquet` reads as
//! the `points.csv` of the same run.
//!
//! Nothing here knows a model's output list. In `points.csv` the columns
//! before `stable` are the grid axes and every column after `status` is an
//! output column; in `designs.csv` (no `status`) every column after
//! `stable` is an output column.

use std::path::Path;

mod plain;
mod stream;
pub(crate) use plain::{has_quote_or_cr, piece_end, plain_header};
pub use stream::{stream, Row};

/// The text of the results file at `path` (errors name it): the file's
/// bytes, or for a `.parquet` file the CSV text of its rows.
pub fn open_text(path: &Path) -> Result<Box<dyn std::io::Read + Send>, String> {
    let name = path.display().to_string();
    if crate::columnar::is_parquet(path) {
        let table = crate::columnar::ParquetTable::open(path)?;
        return Ok(Box::new(crate::columnar::decode::CsvText::new(table)));
    }
    let file = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, file)))
}

/// A CSV reader (header expected) over [`open_text`].
pub fn csv_reader(path: &Path) -> Result<csv::Reader<Box<dyn std::io::Read + Send>>, String> {
    Ok(reader_of(open_text(path)?))
}

/// A CSV reader of `text` whose first record is the header.
pub fn reader_of<R: std::io::Read>(text: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text)
}

/// The header of `r` (`name` names the text in errors).
pub fn header_of<R: std::io::Read>(
    r: &mut csv::Reader<R>,
    name: &str,
) -> Result<Vec<String>, String> {
    Ok(r.headers()
        .map_err(|e| format!("{name}: {e}"))?
        .iter()
        .map(str::to_string)
        .collect())
}

/// Roles of a results file's columns, from its header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Grid-axis (or design-axis) columns: those before `stable`.
    pub axes: Vec<usize>,
    /// The `stable` column, if any.
    pub stable: Option<usize>,
    /// The `status` column, if any.
    pub status: Option<usize>,
    /// Output columns: after `status`, or after `stable` without `status`,
    /// or (with neither) every column.
    pub outputs: Vec<usize>,
}

impl Layout {
    /// The layout of a header.
    pub fn of(header: &[String]) -> Layout {
        let find = |name: &str| header.iter().position(|h| h == name);
        let (stable, status) = (find("stable"), find("status"));
        let axes = match stable {
            Some(s) => (0..s).collect(),
            None => Vec::new(),
        };
        let first_output = match (status, stable) {
            (Some(s), _) => s + 1,
            (None, Some(s)) => s + 1,
            (None, None) => 0,
        };
        Layout {
            axes,
            stable,
            status,
            outputs: (first_output..header.len()).collect(),
        }
    }
}

/// A whole CSV file in memory: the header, the raw text of every cell and
/// its value as a number (NaN when empty or not a number).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub cells: Vec<Vec<String>>,
    /// `values[row][column]`.
    pub values: Vec<Vec<f64>>,
    pub layout: Layout,
}

impl Table {
    /// Reads `path` (errors name the file).
    pub fn read(path: &Path) -> Result<Table, String> {
        Table::from_reader(open_text(path)?, &path.display().to_string())
    }

    /// Reads CSV text from `reader` (`name` names it in errors).
    pub fn from_reader(reader: impl std::io::Read, name: &str) -> Result<Table, String> {
        let mut r = reader_of(reader);
        let header = header_of(&mut r, name)?;
        let mut cells = Vec::new();
        let mut values = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(|e| format!("{name}: {e}"))?;
            let row: Vec<String> = rec.iter().map(str::to_string).collect();
            values.push(row.iter().map(|c| parse_cell(c)).collect());
            cells.push(row);
        }
        let layout = Layout::of(&header);
        Ok(Table {
            header,
            cells,
            values,
            layout,
        })
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Index of column `name`, or an error that suggests the closest name.
    pub fn require(&self, name: &str, what: &str) -> Result<usize, String> {
        self.column(name).ok_or_else(|| {
            let hint = crate::expr::closest_name(name, self.header.iter().map(String::as_str))
                .map(|c| format!(" (did you mean \"{c}\"?)"))
                .unwrap_or_default();
            format!(
                "{what}: unknown column \"{name}\"{hint}; columns: {}",
                self.header.join(", ")
            )
        })
    }

    /// Whether row `i` is stable (true when there is no `stable` column).
    pub fn is_stable(&self, i: usize) -> bool {
        match self.layout.stable {
            Some(s) => self.cells[i][s] == "true",
            None => true,
        }
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The distinct finite values of column `c` in order of first
    /// appearance.
    pub fn distinct(&self, c: usize) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        for row in &self.values {
            let v = row[c];
            if v.is_finite() && !out.contains(&v) {
                out.push(v);
            }
        }
        out
    }

    /// Value of column `name` in row `i`, if finite.
    pub fn get(&self, i: usize, name: &str) -> Option<f64> {
        let c = self.column(name)?;
        let v = self.values[i][c];
        v.is_finite().then_some(v)
    }
}

/// The header of the CSV at `path`.
pub fn read_header_of(path: &Path) -> Result<Vec<String>, String> {
    header_of(&mut csv_reader(path)?, &path.display().to_string())
}

/// A cell as a number: NaN if empty or not a number.
pub fn parse_cell(text: &str) -> f64 {
    let t = text.trim();
    if t.is_empty() {
        return f64::NAN;
    }
    t.parse().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_follows_stable_and_status() {
        let h = |s: &str| s.split(',').map(str::to_string).collect::<Vec<_>>();
        let l = Layout::of(&h("a,b,stable,status,x,y"));
        assert_eq!((l.axes, l.outputs), (vec![0, 1], vec![4, 5]));
        let l = Layout::of(&h("a,stable,x_mean,x_max"));
        assert_eq!((l.axes, l.outputs), (vec![0], vec![2, 3]));
        let l = Layout::of(&h("p,q"));
        assert_eq!((l.axes, l.outputs), (vec![], vec![0, 1]));
    }

    #[test]
    fn reads_cells_and_numbers() {
        let t = Table::from_reader(
            "a,stable,status,x\n1,true,ok,2.5\n2,false,unstable,\n".as_bytes(),
            "t",
        )
        .unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.get(0, "x"), Some(2.5));
        assert_eq!(t.get(1, "x"), None);
        assert!(t.is_stable(0) && !t.is_stable(1));
        assert_eq!(t.distinct(0), vec![1.0, 2.0]);
        let e = t.require("xx", "--y").unwrap_err();
        assert!(e.contains("did you mean \"x\""), "{e}");
    }
}
