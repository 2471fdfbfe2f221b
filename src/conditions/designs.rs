//! `designs.csv`: `points.csv` aggregated over the operating conditions.
//!
//! One row per design — a combination of the design axes' values — in grid
//! order of the design axes (the last varying fastest), whatever the
//! position of the condition axes in the grid. Columns: the design axes
//! (their text as in `points.csv`), `stable` (true only if the design is
//! stable under every condition), then for every output column of
//! `points.csv` (every column after `status`) `<col>_mean`, the
//! duty-weighted mean `Σ_c w_c x_c` over the conditions (weights from
//! `[conditions]`, normalised, a product across axes; summed in grid
//! order), and `<col>_max`, the largest value over the conditions. A cell
//! is empty when any condition's value is (the design is unstable, not
//! physical or ill-conditioned there, or the column is not computed), so a
//! mean is never taken over part of the duty cycle.
//!
//! `designs.csv` is a pure function of the complete `points.csv` and the
//! conditions, written atomically at the end of `run` (an unsharded run)
//! and of `merge`: its determinism, resume, shard and merge guarantees are
//! those of `points.csv`.

use super::spec::{Conditions, DESIGNS_FILE};
use crate::output::{push_f64, write_atomic};
use crate::table::Layout;
use std::path::Path;

/// What [`write_designs`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DesignsSummary {
    pub designs: usize,
    pub conditions: usize,
    /// Designs stable under every condition.
    pub stable: usize,
    /// Designs with every aggregated value present.
    pub complete: usize,
}

/// Mixed-radix position of a row: its design index, condition index and
/// condition weight.
struct Radix {
    counts: Vec<usize>,
    row_strides: Vec<usize>,
    /// Stride of each axis in the design index (0 for a condition axis).
    design_strides: Vec<usize>,
    weights: Vec<Option<Vec<f64>>>,
}

impl Radix {
    fn new(c: &Conditions) -> Radix {
        let counts: Vec<usize> = c.grid.iter().map(|a| a.count).collect();
        let mut row_strides = vec![0; counts.len()];
        let mut design_strides = vec![0; counts.len()];
        let (mut rs, mut ds) = (1usize, 1usize);
        for k in (0..counts.len()).rev() {
            row_strides[k] = rs;
            rs *= counts[k];
            if c.grid[k].weights.is_none() {
                design_strides[k] = ds;
                ds *= counts[k];
            }
        }
        Radix {
            counts,
            row_strides,
            design_strides,
            weights: c.grid.iter().map(|a| a.weights.clone()).collect(),
        }
    }

    /// (design index, weight, whether this is the design's first condition).
    fn locate(&self, row: usize) -> (usize, f64, bool) {
        let (mut d, mut w, mut first) = (0, 1.0, true);
        for k in 0..self.counts.len() {
            let i = (row / self.row_strides[k]) % self.counts[k];
            match &self.weights[k] {
                None => d += i * self.design_strides[k],
                Some(ws) => {
                    w *= ws[i];
                    first &= i == 0;
                }
            }
        }
        (d, w, first)
    }
}

/// Reads `DIR/points.csv` (complete) and writes `DIR/designs.csv`
/// atomically. Errors if `points.csv` does not match the conditions' grid.
pub fn write_designs(dir: &Path, c: &Conditions) -> Result<DesignsSummary, String> {
    let points = crate::points_file::points_file(dir);
    let name = points.display().to_string();
    let mut r = crate::table::csv_reader(&points)?;
    let header = crate::table::header_of(&mut r, &name)?;
    let layout = Layout::of(&header);
    let axis_names: Vec<&str> = layout.axes.iter().map(|&i| header[i].as_str()).collect();
    let expected: Vec<&str> = c.grid.iter().map(|a| a.key.as_str()).collect();
    if axis_names != expected || layout.stable.is_none() {
        return Err(format!(
            "{name}: its grid columns ({}) are not those of the operating conditions ({})",
            axis_names.join(", "),
            expected.join(", ")
        ));
    }
    let stable_col = layout.stable.expect("checked");
    let outs = &layout.outputs;
    let (nd, m) = (c.design_count(), outs.len());
    let radix = Radix::new(c);
    let mut sum = vec![0.0f64; nd * m];
    let mut max = vec![f64::NEG_INFINITY; nd * m];
    let mut missing = vec![false; nd * m];
    let mut stable = vec![true; nd];
    let mut axis_text: Vec<Vec<u8>> = vec![Vec::new(); nd];
    let design_cols: Vec<usize> = c
        .grid
        .iter()
        .enumerate()
        .filter(|(_, a)| a.weights.is_none())
        .map(|(k, _)| layout.axes[k])
        .collect();
    let total: usize = radix.counts.iter().product();
    let mut rows = 0usize;
    let mut rec = csv::ByteRecord::new();
    while r
        .read_byte_record(&mut rec)
        .map_err(|e| format!("{name}: {e}"))?
    {
        if rows >= total {
            return Err(format!("{name}: more rows than the grid's {total}"));
        }
        let (d, w, first) = radix.locate(rows);
        if first {
            let t = &mut axis_text[d];
            for &col in &design_cols {
                t.extend_from_slice(&rec[col]);
                t.push(b',');
            }
        }
        stable[d] &= &rec[stable_col] == b"true";
        for (j, &col) in outs.iter().enumerate() {
            let at = d * m + j;
            match crate::table::parse_cell(std::str::from_utf8(&rec[col]).unwrap_or("")) {
                v if v.is_finite() => {
                    sum[at] += w * v;
                    max[at] = max[at].max(v);
                }
                _ => missing[at] = true,
            }
        }
        rows += 1;
    }
    if rows != total {
        return Err(format!(
            "{name}: {rows} rows, but the grid has {total}: points.csv is not complete"
        ));
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(c.designs_header(&header))
        .map_err(|e| e.to_string())?;
    let mut out = w.into_inner().map_err(|e| e.to_string())?;
    let mut complete = 0;
    for d in 0..nd {
        out.extend_from_slice(&axis_text[d]);
        out.extend_from_slice(if stable[d] { b"true" } else { b"false" });
        let mut all = true;
        for j in 0..m {
            let at = d * m + j;
            out.push(b',');
            if !missing[at] {
                push_f64(&mut out, sum[at]);
            }
            out.push(b',');
            if !missing[at] {
                push_f64(&mut out, max[at]);
            }
            all &= !missing[at];
        }
        complete += usize::from(all);
        out.push(b'\n');
    }
    let path = dir.join(DESIGNS_FILE);
    write_atomic(&path, &out).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(DesignsSummary {
        designs: nd,
        conditions: c.condition_count(),
        stable: stable.iter().filter(|s| **s).count(),
        complete,
    })
}

/// The end of a run or merge into `dir`: with conditions, writes
/// `conditions.toml` and, if `dir` holds the whole grid (`whole`: not a
/// shard), `designs.csv`. Nothing without conditions.
pub fn finish(
    dir: &Path,
    conditions: Option<&Conditions>,
    whole: bool,
) -> Result<Option<DesignsSummary>, String> {
    let Some(c) = conditions else {
        return Ok(None);
    };
    c.write(dir)?;
    if !whole {
        return Ok(None);
    }
    write_designs(dir, c).map(Some)
}
