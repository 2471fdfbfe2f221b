//! Fronts of CSV files: streamed in chunks, under constraints.

use super::nondominated::FrontBuilder;
use super::objective::Sense;
use super::selection::Selection;

use std::collections::HashMap;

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

/// How a CSV is read.
#[derive(Debug, Clone, Copy)]
pub struct FrontOptions {
    /// Rows per chunk front.
    pub chunk_rows: usize,
    /// Keep all feasible points for the picture's background up to this
    /// many input rows.
    pub background_limit: u64,
    /// Bytes of text one thread parses as one task ([`super::front_of_bytes`]).
    pub piece_bytes: usize,
}

impl Default for FrontOptions {
    fn default() -> Self {
        FrontOptions {
            chunk_rows: 65_536,
            background_limit: 100_000,
            piece_bytes: 1 << 20,
        }
    }
}

pub(super) fn parse_number(field: &[u8]) -> Option<f64> {
    let text = if field.is_ascii() {
        // SAFETY: ASCII is UTF-8.
        unsafe { std::str::from_utf8_unchecked(field) }
    } else {
        std::str::from_utf8(field).ok()?
    };
    text.trim().parse().ok()
}

/// The front of CSV text read from `reader` (`name` names it in errors),
/// streamed record by record. [`front_of_bytes`](super::front_of_bytes)
/// gives the same result for text in memory, parsed in parallel.
pub fn front_of_reader(
    reader: impl std::io::Read,
    name: &str,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let mut r = crate::table::reader_of(reader);
    let header = crate::table::header_of(&mut r, name)?;
    let plan = RowPlan::new(&header, name, selection)?;
    let k = plan.objectives();
    let mut builder: FrontBuilder<FrontRow> = FrontBuilder::new(k, options.chunk_rows);
    let mut counts = Counts::default();
    let mut background: Option<Vec<f64>> = Some(Vec::new());
    let mut record = csv::ByteRecord::new();
    let (mut user, mut minform) = (vec![0.0; k], vec![0.0; k]);
    while r
        .read_byte_record(&mut record)
        .map_err(|e| format!("{name}: {e}"))?
    {
        let id = counts.rows;
        if counts.rows >= options.background_limit {
            background = None;
        }
        if !plan.classify(|c| record.get(c), &mut user, &mut minform, &mut counts) {
            continue;
        }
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

/// Where a constraint variable's value comes from.
#[derive(Debug, Clone, Copy)]
enum Source {
    Column(usize),
    Baseline(f64),
}

/// What a front needs of each row, resolved against a header once: the
/// objective columns, the `stable` column and the constraint variables.
#[derive(Debug, Clone)]
pub(super) struct RowPlan {
    objective_columns: Vec<usize>,
    senses: Vec<Sense>,
    stable: Option<usize>,
    variables: Vec<(String, Source)>,
    constraints: Vec<crate::expr::Constraint>,
}

impl RowPlan {
    /// The plan of `selection` over `header`; errors (naming `name`) if a
    /// column it needs is missing.
    pub(super) fn new(
        header: &[String],
        name: &str,
        selection: &Selection,
    ) -> Result<RowPlan, String> {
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
        let mut objective_columns = Vec::new();
        for o in &selection.objectives {
            objective_columns.push(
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
        let mut variables: Vec<(String, Source)> = Vec::new();
        for c in &selection.constraints {
            for v in c.constraint.variables() {
                let source = match index.get(v) {
                    Some(&c) => Source::Column(c),
                    None => match v.strip_prefix("baseline.").and_then(|b| baseline.get(b)) {
                        Some(&b) => Source::Baseline(b),
                        None => {
                            return Err(missing(
                                v,
                                &format!("constraint \"{}\"", c.constraint.text),
                            ))
                        }
                    },
                };
                if !variables.iter().any(|(n, _)| n == v) {
                    variables.push((v.to_string(), source));
                }
            }
        }
        Ok(RowPlan {
            objective_columns,
            senses: selection.objectives.iter().map(|o| o.sense).collect(),
            stable: index.get("stable").copied(),
            variables,
            constraints: selection
                .constraints
                .iter()
                .map(|c| c.constraint.clone())
                .collect(),
        })
    }

    /// Number of objectives.
    pub(super) fn objectives(&self) -> usize {
        self.senses.len()
    }

    /// Sorts one row (its fields by column, `None` past the last) into
    /// `counts`; true if it is feasible, with its objective values in
    /// `user` (as written) and `minform` (minimisation form).
    pub(super) fn classify<'a>(
        &self,
        field: impl Fn(usize) -> Option<&'a [u8]>,
        user: &mut [f64],
        minform: &mut [f64],
        counts: &mut Counts,
    ) -> bool {
        let cells = (
            |c| field(c) == Some(b"false".as_slice()),
            |c| field(c).and_then(parse_number),
        );
        self.classify_cells(cells, user, minform, counts)
    }

    /// The columns a row's classification reads (objectives, `stable`,
    /// constraint variables), as a mask over the header.
    pub(super) fn columns(&self, width: usize) -> Vec<bool> {
        let mut mask = vec![false; width];
        let constraint_columns = self.variables.iter().filter_map(|(_, s)| match s {
            Source::Column(c) => Some(*c),
            Source::Baseline(_) => None,
        });
        for c in self
            .objective_columns
            .iter()
            .copied()
            .chain(self.stable)
            .chain(constraint_columns)
        {
            mask[c] = true;
        }
        mask
    }

    /// [`RowPlan::classify`] of a row given by its cells: whether column
    /// `c` reads `false` (`cells.0`), and its number (`cells.1`: None where
    /// the text is empty or not a number).
    pub(super) fn classify_cells(
        &self,
        (is_false, number): (impl Fn(usize) -> bool, impl Fn(usize) -> Option<f64>),
        user: &mut [f64],
        minform: &mut [f64],
        counts: &mut Counts,
    ) -> bool {
        counts.rows += 1;
        if self.stable.is_some_and(&is_false) {
            counts.unstable += 1;
            return false;
        }
        let mut complete = true;
        for (j, &c) in self.objective_columns.iter().enumerate() {
            match number(c) {
                Some(v) if v.is_finite() => {
                    user[j] = v;
                    minform[j] = self.senses[j].to_min(v);
                }
                _ => complete = false,
            }
        }
        if !complete {
            counts.missing += 1;
            return false;
        }
        let lookup = |var: &str| -> Option<f64> {
            match self.variables.iter().find(|(n, _)| n == var)?.1 {
                Source::Column(c) => number(c),
                Source::Baseline(b) => Some(b),
            }
        };
        if !self.constraints.iter().all(|c| c.holds(&lookup)) {
            counts.infeasible += 1;
            return false;
        }
        counts.feasible += 1;
        true
    }

    /// The objective values (as written) of a row that [`RowPlan::classify`]
    /// found feasible.
    pub(super) fn user_values<'a>(&self, field: impl Fn(usize) -> Option<&'a [u8]>) -> Vec<f64> {
        self.objective_columns
            .iter()
            .map(|&c| field(c).and_then(parse_number).unwrap_or(f64::NAN))
            .collect()
    }
}

impl FrontResult {
    /// The front as CSV text: the input header (plus `refined` if the front
    /// was refined), then the rows in order; the bytes the `csv` crate's
    /// writer gives for the same records, assembled directly (its
    /// per-field state machine took as long as making the picture).
    pub fn to_csv(&self) -> Vec<u8> {
        let mut header = self.header.clone();
        if self.refined_column {
            header.push("refined".to_string());
        }
        let mut out = crate::output::csv_header_line(&header);
        let row_bytes = self
            .rows
            .first()
            .map_or(0, |r| r.record.as_slice().len() + 32);
        out.reserve(row_bytes * self.rows.len());
        for row in &self.rows {
            if !self.refined_column && row.record.as_slice().is_empty() {
                // Only empty fields: the writer's own rules (a lone empty
                // field is written quoted).
                let mut w = csv::Writer::from_writer(std::mem::take(&mut out));
                w.write_byte_record(&row.record).expect("in-memory write");
                out = w.into_inner().expect("in-memory write");
                continue;
            }
            // One vectorised search of the whole record decides for all its
            // fields whether any needs quotes (almost never: numbers).
            let bytes = row.record.as_slice();
            let plain = memchr::memchr3(b',', b'"', b'\n', bytes).is_none()
                && memchr::memchr(b'\r', bytes).is_none();
            for (i, field) in row.record.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                if plain {
                    out.extend_from_slice(field);
                } else {
                    crate::output::push_csv_field(&mut out, field);
                }
            }
            if self.refined_column {
                out.extend_from_slice(if row.refined { b",true" } else { b",false" });
            }
            out.push(b'\n');
        }
        out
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes the `csv` crate's writer gives for the same header and
    /// records (the reference `to_csv` used to be).
    fn written_by_the_csv_crate(result: &FrontResult) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = csv::ByteRecord::new();
        for h in &result.header {
            header.push_field(h.as_bytes());
        }
        if result.refined_column {
            header.push_field(b"refined");
        }
        w.write_byte_record(&header).unwrap();
        for row in &result.rows {
            let mut rec = row.record.clone();
            if result.refined_column {
                rec.push_field(if row.refined { b"true" } else { b"false" });
            }
            w.write_byte_record(&rec).unwrap();
        }
        w.into_inner().unwrap()
    }

    #[test]
    fn to_csv_is_what_the_csv_crate_writes() {
        let fields: [&[u8]; 10] = [
            b"1.5",
            b"",
            b"a,b",
            b"say \"hi\"",
            b"line\nbreak",
            b"cr\rhere",
            b" spaced ",
            b"#hash",
            b"\"",
            b"-0",
        ];
        let rows: Vec<FrontRow> = (0..40)
            .map(|i| FrontRow {
                id: i as u64,
                record: csv::ByteRecord::from(vec![fields[i % 10], fields[(i * 7 + 3) % 10]]),
                objectives: vec![1.0],
                refined: i % 3 == 0,
            })
            .chain([FrontRow {
                id: 99,
                record: csv::ByteRecord::from(vec![&b""[..], &b""[..]]),
                objectives: vec![1.0],
                refined: false,
            }])
            .collect();
        for refined_column in [false, true] {
            let result = FrontResult {
                header: vec!["x, y".to_string(), "status".to_string()],
                rows: rows.clone(),
                counts: Counts::default(),
                background: None,
                refined_column,
            };
            assert_eq!(
                String::from_utf8_lossy(&result.to_csv()),
                String::from_utf8_lossy(&written_by_the_csv_crate(&result)),
                "refined column: {refined_column}"
            );
        }
        // One column: a lone empty field is written quoted.
        let result = FrontResult {
            header: vec!["only".to_string()],
            rows: [&b""[..], b"a", b""]
                .iter()
                .enumerate()
                .map(|(i, f)| FrontRow {
                    id: i as u64,
                    record: csv::ByteRecord::from(vec![*f]),
                    objectives: vec![1.0],
                    refined: false,
                })
                .collect(),
            counts: Counts::default(),
            background: None,
            refined_column: false,
        };
        assert_eq!(result.to_csv(), written_by_the_csv_crate(&result));
        assert_eq!(result.to_csv(), b"only\n\"\"\na\n\"\"\n");
    }
}
