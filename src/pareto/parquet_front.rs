//! Fronts of Parquet results files, by column: each row group's objective,
//! `stable` and constraint columns are decoded (no other column, no text)
//! in parallel, every row is classified as the CSV readers classify it, a
//! front is built per group and the groups' fronts are merged (the front
//! of a union is the front of the parts' fronts). Then only the front rows
//! are read again, every column (picked out of the groups that hold them),
//! and rendered as the records the CSV readers would give.
//!
//! The same front, counts and background as the CSV readers give for the
//! `points.csv` of the same rows: an empty CSV cell is a null here (a
//! number `None`), numbers are the values the CSV text parses back to, and
//! `stable` reads `false` where the CSV cell does.

use super::front_csv::{Counts, FrontOptions, FrontResult, FrontRow, RowPlan};
use super::nondominated::{FrontBuilder, FrontSet};
use super::parallel_csv::add_counts;
use super::selection::Selection;
use crate::columnar::decode::{cell_number, row_record, ParquetTable};
use crate::columnar::Column;
use rayon::prelude::*;
use std::path::Path;

/// What one row group gave: its front (items: row ids), counts and the
/// objective values of its feasible rows (when kept).
struct Part {
    front: FrontSet<u64>,
    counts: Counts,
    background: Vec<f64>,
}

/// The front of the Parquet file at `path`; identical to the front of the
/// same rows as CSV text.
pub fn front_of_parquet(
    path: &Path,
    selection: &Selection,
    options: &FrontOptions,
) -> Result<FrontResult, String> {
    let name = path.display().to_string();
    let table = ParquetTable::open(path)?;
    let plan = RowPlan::new(&table.header, &name, selection)?;
    let keep_background = table.rows() <= options.background_limit;
    let mut first_row = Vec::with_capacity(table.groups());
    let mut rows = 0;
    for g in 0..table.groups() {
        first_row.push(rows);
        rows += table.group_rows(g);
    }
    let parts = (0..table.groups())
        .into_par_iter()
        .map(|g| group_front(&table, &plan, g, first_row[g], options, keep_background))
        .collect::<Result<Vec<Part>, String>>()?;
    let k = plan.objectives();
    let mut front = FrontSet::new(k);
    let mut counts = Counts::default();
    let mut background = keep_background.then(Vec::new);
    // One reduction of all the groups' fronts together: merging them one
    // by one would sort the growing front again for every group.
    for mut p in parts {
        front.append(&mut p.front);
        counts = add_counts(counts, p.counts);
        if let Some(b) = &mut background {
            b.extend_from_slice(&p.background);
        }
    }
    front.reduce();
    let mut records = front_records(&table, &first_row, front.ids())?;
    records.sort_unstable_by_key(|(id, _)| *id);
    let front = front.map(|id, _| {
        let at = records
            .binary_search_by_key(&id, |(i, _)| *i)
            .expect("every front row rendered");
        let record = std::mem::take(&mut records[at].1);
        // As the CSV readers take them: parsed from the row's text.
        let objectives = plan.user_values(|c| record.get(c));
        let row = FrontRow {
            id,
            record,
            objectives,
            refined: false,
        };
        (id, row)
    });
    Ok(FrontResult {
        header: table.header.clone(),
        rows: front.into_items(),
        counts,
        background,
        refined_column: false,
    })
}

/// The front, counts and background of row group `g`.
fn group_front(
    table: &ParquetTable,
    plan: &RowPlan,
    g: usize,
    first_row: u64,
    options: &FrontOptions,
    keep_background: bool,
) -> Result<Part, String> {
    let columns = table.group_columns(g, &plan.columns(table.header.len()))?;
    let k = plan.objectives();
    let mut builder = FrontBuilder::new(k, options.chunk_rows);
    let mut counts = Counts::default();
    let mut background = Vec::new();
    let (mut user, mut minform) = (vec![0.0; k], vec![0.0; k]);
    for row in 0..table.group_rows(g) as usize {
        let cells = (
            |c: usize| is_false(columns[c].as_ref(), row),
            |c: usize| number(columns[c].as_ref(), row),
        );
        if !plan.classify_cells(cells, &mut user, &mut minform, &mut counts) {
            continue;
        }
        if keep_background {
            background.extend_from_slice(&user);
        }
        let id = first_row + row as u64;
        builder.push(&minform, id, id);
    }
    Ok(Part {
        front: builder.finish(),
        counts,
        background,
    })
}

/// Whether the cell reads `false` in CSV.
fn is_false(column: Option<&Column>, row: usize) -> bool {
    match column {
        Some(Column::Flag(v)) => !v[row],
        Some(Column::Text(v)) => v[row].data() == b"false",
        _ => false,
    }
}

/// The cell's number as the CSV readers parse its text: None for a null
/// (an empty cell) and for text that is not a number.
fn number(column: Option<&Column>, row: usize) -> Option<f64> {
    column.map(|c| cell_number(c, row)).filter(|x| !x.is_nan())
}

/// The records of rows `ids`, from the row groups that hold them (in
/// parallel; only those rows picked out and rendered).
fn front_records(
    table: &ParquetTable,
    first_row: &[u64],
    ids: &[u64],
) -> Result<Vec<(u64, csv::ByteRecord)>, String> {
    let group_of = |id: u64| first_row.partition_point(|&s| s <= id) - 1;
    let mut by_group: Vec<Vec<u64>> = vec![Vec::new(); first_row.len()];
    for &id in ids {
        by_group[group_of(id)].push(id);
    }
    let parts = by_group
        .par_iter()
        .enumerate()
        .filter(|(_, ids)| !ids.is_empty())
        .map(|(g, ids)| {
            let mut rows: Vec<usize> = ids.iter().map(|&id| (id - first_row[g]) as usize).collect();
            rows.sort_unstable();
            let block = table.group_rows_listed(g, &rows)?;
            Ok(rows
                .iter()
                .enumerate()
                .map(|(i, &row)| (first_row[g] + row as u64, row_record(&block, i)))
                .collect::<Vec<_>>())
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(parts.into_iter().flatten().collect())
}
