//! Fronts of CSV files: streamed in chunks, under constraints.

use super::nondominated::FrontBuilder;
use super::objective::Sense;
use super::selection::Selection;

use std::collections::HashMap;
use std::path::Path;

/// Row counts of a front computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Data rows read.
    pub rows: u64,
    /// Rows with `stable = false`.
    pub unstable: u64,
    /// Stable rows with an empty or non-finite objective value.
    pub missing: u64,
    /// Rows that violate a constraint (or lack a value one needs).
    pub infeasible: u64,
    /// Feasible rows considered for the front.
    pub feasible: u64,
}

/// One row of a front.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontRow {
    /// Row number in the input (0-based, grid order for `points.csv`);
    /// refined rows get ids after the last input row.
    pub id: u64,
    /// The row's fields, as read (or, for a refined row, as formatted).
    pub record: csv::ByteRecord,
    /// Objective values as written (not negated).
    pub objectives: Vec<f64>,
    /// Whether the row comes from refinement.
    pub refined: bool,
}

/// A front: its rows (sorted by the first objective, best first; ties by the
/// others, then by row), the input header and the counts.
#[derive(Debug, Clone)]
pub struct FrontResult {
    pub header: Vec<String>,
    pub rows: Vec<FrontRow>,
    pub counts: Counts,
    /// Objective values (as written, `k` per row) of every feasible row, if
    /// the input had at most [`FrontOptions::background_limit`] rows.
    pub background: Option<Vec<f64>>,
    /// Whether the output gets a `refined` column (only when refining).
    pub refined_column: bool,
}

/// How a CSV is streamed.
#[derive(Debug, Clone, Copy)]
pub struct FrontOptions {
    /// Rows per chunk front.
    pub chunk_rows: usize,
    /// Keep all feasible points for the picture's background up to this
    /// many input rows.
    pub background_limit: u64,
}

impl Default for FrontOptions {
    fn default() -> Self {
        FrontOptions {
            chunk_rows: 65_536,
            background_limit: 100_000,
        }
    }
}

pub(super) fn parse_number(field: &[u8]) -> Option<f64> {
    std::str::from_utf8(field).ok()?.trim().parse().ok()
}

/// Reads the header of a CSV file.
pub fn read_header(path: &Path) -> Result<Vec<String>, String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let h = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(h.iter().map(str::to_string).collect())
}

/// The front of the CSV file at `path` under `selection`.
pub fn front_of_csv(
    path: &Path,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    front_of_reader(
        std::io::BufReader::with_capacity(1 << 20, file),
        &path.display().to_string(),
        selection,
        options,
    )
}

/// The front of CSV text read from `reader` (`name` names it in errors).
pub fn front_of_reader(
    reader: impl std::io::Read,
    name: &str,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(reader);
    let header: Vec<String> = r
        .headers()
        .map_err(|e| format!("{name}: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let index: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    let missing = |col: &str, what: &str| {
        format!(
            "{name}: no column \"{col}\" (needed by {what}); columns: {}",
            header.join(", ")
        )
    };
    let mut obj_cols = Vec::new();
    for o in &selection.objectives {
        obj_cols.push(
            *index
                .get(o.column.as_str())
                .ok_or_else(|| missing(&o.column, "an objective"))?,
        );
    }
    let baseline: HashMap<&str, f64> = selection
        .baseline
        .iter()
        .flatten()
        .map(|(n, v)| (n.as_str(), *v))
        .collect();
    for c in &selection.constraints {
        for v in c.constraint.variables() {
            let is_baseline = v
                .strip_prefix("baseline.")
                .is_some_and(|rest| baseline.contains_key(rest));
            if !index.contains_key(v) && !is_baseline {
                return Err(missing(v, &format!("constraint \"{}\"", c.constraint.text)));
            }
        }
    }
    let stable_col = index.get("stable").copied();
    let k = selection.objectives.len();
    let senses: Vec<Sense> = selection.objectives.iter().map(|o| o.sense).collect();
    let mut builder: FrontBuilder<FrontRow> = FrontBuilder::new(k, options.chunk_rows);
    let mut counts = Counts::default();
    let mut background: Option<Vec<f64>> = Some(Vec::new());
    let mut record = csv::ByteRecord::new();
    let mut user = vec![0.0; k];
    let mut minform = vec![0.0; k];
    while r
        .read_byte_record(&mut record)
        .map_err(|e| format!("{name}: {e}"))?
    {
        let id = counts.rows;
        counts.rows += 1;
        if counts.rows > options.background_limit {
            background = None;
        }
        if stable_col.is_some_and(|c| record.get(c) == Some(b"false".as_slice())) {
            counts.unstable += 1;
            continue;
        }
        let mut complete = true;
        for j in 0..k {
            match record.get(obj_cols[j]).and_then(parse_number) {
                Some(v) if v.is_finite() => {
                    user[j] = v;
                    minform[j] = senses[j].to_min(v);
                }
                _ => complete = false,
            }
        }
        if !complete {
            counts.missing += 1;
            continue;
        }
        let lookup = |var: &str| -> Option<f64> {
            match index.get(var) {
                Some(&c) => record.get(c).and_then(parse_number),
                None => baseline.get(var.strip_prefix("baseline.")?).copied(),
            }
        };
        if !selection
            .constraints
            .iter()
            .all(|c| c.constraint.holds(&lookup))
        {
            counts.infeasible += 1;
            continue;
        }
        counts.feasible += 1;
        if let Some(b) = &mut background {
            b.extend_from_slice(&user);
        }
        let row = FrontRow {
            id,
            record: record.clone(),
            objectives: user.clone(),
            refined: false,
        };
        builder.push(&minform, id, row);
    }
    Ok(FrontResult {
        header,
        rows: builder.finish().into_items(),
        counts,
        background,
        refined_column: false,
    })
}

impl FrontResult {
    /// The front as CSV text: the input header (plus `refined` if the front
    /// was refined), then the rows in order.
    pub fn to_csv(&self) -> Vec<u8> {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        let mut header = csv::ByteRecord::new();
        for h in &self.header {
            header.push_field(h.as_bytes());
        }
        if self.refined_column {
            header.push_field(b"refined");
        }
        w.write_byte_record(&header).expect("in-memory write");
        for row in &self.rows {
            if self.refined_column {
                let mut rec = row.record.clone();
                rec.push_field(if row.refined { b"true" } else { b"false" });
                w.write_byte_record(&rec).expect("in-memory write");
            } else {
                w.write_byte_record(&row.record).expect("in-memory write");
            }
        }
        w.into_inner().expect("in-memory write")
    }

    /// Index of column `name` in the header.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The number in column `name` of `row` (None if empty or absent).
    pub fn value(&self, row: &FrontRow, name: &str) -> Option<f64> {
        row.record.get(self.column(name)?).and_then(parse_number)
    }
}
