//! Fronts of Parquet results files, by column: each row group's objective,
//! `stable` and constraint columns are decoded (no other column, no text)
//! in parallel, every row is classified as the CSV readers classify it, a
//! front is built per group and the groups' fronts are merged (the front
//! of a union is the front of the parts' fronts). Then only the front rows
//! are read again, every column (picked out of the groups that hold them),
//! and rendered as the records the CSV readers would give. Chunks of plain
//! numbers and flags are read in place ([`crate::columnar::plain`]): a
//! front row's cell is read where it lies, no column is copied.
//!
//! The same front, counts and background as the CSV readers give for the
//! `points.csv` of the same rows: an empty CSV cell is a null here (a
//! number `None`), numbers are the values the CSV text parses back to, and
//! `stable` reads `false` where the CSV cell does.

use super::front_csv::{Counts, FrontOptions, FrontResult, FrontRow, RowPlan};
use super::grid::DominanceGrid;
use super::nondominated::{front_positions, FrontSet};
use super::parallel_csv::add_counts;
use super::selection::Selection;
use crate::columnar::decode::{listed_records, ChunkCells, ParquetTable};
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
    let grid = sample_grid(&table, &plan)?;
    let parts = (0..table.groups())
        .into_par_iter()
        .map_init(Scratch::default, |scratch, g| {
            let group = Group {
                index: g,
                first_row: first_row[g],
                keep_background,
                grid: grid.as_ref(),
            };
            group_front(&table, &plan, &group, scratch)
        })
        .collect::<Result<Vec<Part>, String>>()?;
    let k = plan.objectives();
    let mut counts = Counts::default();
    let mut background = keep_background.then(Vec::new);
    // One front of all the groups' fronts together (merging them one by
    // one would sort the growing front again for every group), their
    // points laid end to end in buffers sized once.
    let points: usize = parts.iter().map(|p| p.front.len()).sum();
    let (mut minforms, mut ids) = (Vec::with_capacity(points * k), Vec::with_capacity(points));
    for p in &parts {
        for (values, id, _) in p.front.iter() {
            minforms.extend_from_slice(values);
            ids.push(id);
        }
        counts = add_counts(counts, p.counts);
        if let Some(b) = &mut background {
            b.extend_from_slice(&p.background);
        }
    }
    let front = FrontSet::from_slices(k, &minforms, &ids, |i| ids[i]);
    crate::dispose::drop_in_background((parts, minforms, ids));
    let mut by_id: Vec<(u64, Option<FrontRow>)> =
        front_rows(&table, &plan, &first_row, front.ids())?
            .into_iter()
            .map(|row| (row.id, Some(row)))
            .collect();
    by_id.sort_unstable_by_key(|(id, _)| *id);
    let front = front.map(|id, _| {
        let at = by_id
            .binary_search_by_key(&id, |(i, _)| *i)
            .expect("every front row rendered");
        (id, by_id[at].1.take().expect("each front row taken once"))
    });
    let header = table.header.clone();
    // Unmapping the file (most of its pages were read) takes a while.
    crate::dispose::drop_in_background(table);
    Ok(FrontResult {
        header,
        rows: front.into_items(),
        counts,
        background,
        refined_column: false,
    })
}

/// The cells a row's classification reads, one column after another: the
/// numbers the CSV readers parse (NaN for none) and whether the text is
/// `false`, per wanted column (empty for the others). Kept per thread, so
/// that a group's columns are laid out in memory already touched.
#[derive(Default)]
struct Dense {
    numbers: Vec<Vec<f64>>,
    falses: Vec<Vec<bool>>,
}

impl Dense {
    /// The wanted `cells` of a group (decoded for all its rows).
    fn fill(&mut self, cells: &[Option<ChunkCells>]) {
        self.numbers.resize_with(cells.len(), Vec::new);
        self.falses.resize_with(cells.len(), Vec::new);
        for (c, cell) in cells.iter().enumerate() {
            self.numbers[c].clear();
            self.falses[c].clear();
            if let Some(cell) = cell {
                cell.numbers_into(&mut self.numbers[c]);
                cell.falses_into(&mut self.falses[c]);
            }
        }
    }
}

/// A thread's buffers, kept from one row group to the next (memory
/// already touched): the group's cells laid out by column, and its
/// feasible rows' objectives (minimisation form) and ids.
#[derive(Default)]
struct Scratch {
    dense: Dense,
    minforms: Vec<f64>,
    ids: Vec<u64>,
}

/// What a row group's front needs to know besides its cells.
struct Group<'a> {
    index: usize,
    /// The file's row number of the group's first row (its rows' ids).
    first_row: u64,
    /// Whether its feasible rows' objective values are kept (the picture's
    /// background).
    keep_background: bool,
    /// Pivots that rows may be dropped against before the sorts.
    grid: Option<&'a DominanceGrid>,
}

/// Rows apart in the pre-filter's sample: every 64th row of each group.
const SAMPLE_STRIDE: usize = 64;
/// Cells along each side of the pre-filter's grid.
const GRID_SIDE: usize = 256;

/// An exact pre-filter for 3 objectives: the front of a sample of every
/// group's feasible rows, as a [`DominanceGrid`]. A row one of these
/// strictly dominates is not on the front, and every row that is stays,
/// so dropping such rows before the sorts leaves the front, its order and
/// its ids as they were. On a 10⁶-row study a sample of 15 625 rows
/// (front ~1 500) drops about 84 % of the rows. None for other numbers of
/// objectives, or if a wanted chunk is not read in place (decoding it
/// twice would cost more than the filter saves).
fn sample_grid(table: &ParquetTable, plan: &RowPlan) -> Result<Option<DominanceGrid>, String> {
    if plan.objectives() != 3 {
        return Ok(None);
    }
    let wanted = plan.columns(table.header.len());
    let samples = (0..table.groups())
        .into_par_iter()
        .map(|g| -> Result<Option<Vec<f64>>, String> {
            let cells = table.group_cells(g, &wanted, None)?;
            if cells
                .iter()
                .flatten()
                .any(|c| !matches!(c, ChunkCells::InPlace(_)))
            {
                return Ok(None);
            }
            let (mut user, mut minform) = ([0.0; 3], [0.0; 3]);
            let mut counts = Counts::default();
            let mut sample = Vec::new();
            for row in (0..table.group_rows(g) as usize).step_by(SAMPLE_STRIDE) {
                let cell = |c: usize| cells[c].as_ref().map(|x| x.cell(row, row));
                let feasible = classify(
                    plan,
                    |c| cell(c).map(|x| x.is_false()),
                    |c| cell(c).map(|x| x.number()),
                    (&mut user, &mut minform, &mut counts),
                );
                if feasible {
                    sample.extend_from_slice(&minform);
                }
            }
            Ok(Some(sample))
        })
        .collect::<Result<Option<Vec<Vec<f64>>>, String>>()?;
    let Some(samples) = samples else {
        return Ok(None);
    };
    let sample = samples.concat();
    let pivots: Vec<f64> = front_positions(&sample, 3, |i| i as u64)
        .into_iter()
        .flat_map(|i| sample[3 * i..3 * i + 3].iter().copied())
        .collect();
    Ok(DominanceGrid::new(&pivots, GRID_SIDE))
}

/// [`RowPlan::classify_cells`] of a row whose cell in column `c` is
/// `is_false(c)` and `number(c)` ([`crate::columnar::decode::Cell`]'s
/// readings; NaN: no number) and None for a column not read. A column
/// not read is never asked for; it reads as an empty cell would (not
/// `false`, no number).
fn classify(
    plan: &RowPlan,
    is_false: impl Fn(usize) -> Option<bool>,
    number: impl Fn(usize) -> Option<f64>,
    (user, minform, counts): (&mut [f64], &mut [f64], &mut Counts),
) -> bool {
    let row_cells = (
        |c: usize| is_false(c).unwrap_or(false),
        |c: usize| number(c).filter(|x| !x.is_nan()),
    );
    plan.classify_cells(row_cells, user, minform, counts)
}

/// The front, counts and background of row group `g`. The group is whole
/// in memory already, so its front is taken at once from its feasible
/// rows (a builder's bounded memory would buy nothing here).
fn group_front(
    table: &ParquetTable,
    plan: &RowPlan,
    group: &Group,
    scratch: &mut Scratch,
) -> Result<Part, String> {
    let g = group.index;
    let cells = table.group_cells(g, &plan.columns(table.header.len()), None)?;
    let rows = table.group_rows(g) as usize;
    let Scratch {
        dense,
        minforms,
        ids,
    } = scratch;
    dense.fill(&cells);
    let k = plan.objectives();
    minforms.clear();
    ids.clear();
    let mut counts = Counts::default();
    let mut background = Vec::new();
    let (mut user, mut minform) = (vec![0.0; k], vec![0.0; k]);
    for row in 0..rows {
        let feasible = classify(
            plan,
            |c| dense.falses[c].get(row).copied(),
            |c| dense.numbers[c].get(row).copied(),
            (&mut user, &mut minform, &mut counts),
        );
        if !feasible {
            continue;
        }
        if group.keep_background {
            background.extend_from_slice(&user);
        }
        if group.grid.is_some_and(|grid| grid.dominates(&minform)) {
            continue; // counted and drawn, but not on the front
        }
        minforms.extend_from_slice(&minform);
        ids.push(group.first_row + row as u64);
    }
    Ok(Part {
        front: FrontSet::from_slices(k, minforms, ids, |i| ids[i]),
        counts,
        background,
    })
}

/// The front rows `ids`, from the row groups that hold them (in parallel;
/// only those rows picked out and rendered).
fn front_rows(
    table: &ParquetTable,
    plan: &RowPlan,
    first_row: &[u64],
    ids: &[u64],
) -> Result<Vec<FrontRow>, String> {
    let group_of = |id: u64| first_row.partition_point(|&s| s <= id) - 1;
    let mut by_group: Vec<Vec<u64>> = vec![Vec::new(); first_row.len()];
    for &id in ids {
        by_group[group_of(id)].push(id);
    }
    let all = vec![true; table.header.len()];
    let parts = by_group
        .par_iter()
        .enumerate()
        .filter(|(_, ids)| !ids.is_empty())
        .map(|(g, ids)| {
            let mut rows: Vec<usize> = ids.iter().map(|&id| (id - first_row[g]) as usize).collect();
            rows.sort_unstable();
            let cells = table.group_cells(g, &all, Some(&rows))?;
            let cells: Vec<ChunkCells> = cells.into_iter().flatten().collect();
            Ok(rows
                .iter()
                .zip(listed_records(&cells, &rows))
                .map(|(&row, record)| {
                    FrontRow {
                        id: first_row[g] + row as u64,
                        // As the CSV readers take them: parsed from the
                        // row's text.
                        objectives: plan.user_values(|c| record.get(c)),
                        record,
                        refined: false,
                    }
                })
                .collect::<Vec<_>>())
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(parts.into_iter().flatten().collect())
}
