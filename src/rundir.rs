//! What a result directory holds, read generically for pictures, warnings
//! and the report: the small files in memory (`pareto.csv`, `pareto.toml`,
//! `conditions.toml`, `schedule.csv`, `schedule_loss.csv`, `run.toml`, the
//! study copy), the large ones (`points.csv`, `designs.csv`) streamed.

use crate::conditions::{Conditions, DESIGNS_FILE};
use crate::pareto::{knee_index, FrontRow, Selection, Sense, SELECTION_FILE};
use crate::table::Table;
use std::path::{Path, PathBuf};

/// The copy of the study file that `run` leaves in its directory.
pub const STUDY_COPY: &str = "run-study.toml";

/// A result directory (of `run`, `merge` or `schedule`).
#[derive(Debug, Clone)]
pub struct RunDir {
    pub dir: PathBuf,
    /// `pareto.toml`.
    pub selection: Option<Selection>,
    /// `conditions.toml`.
    pub conditions: Option<Conditions>,
    /// `pareto.csv`.
    pub front: Option<Table>,
    /// `schedule.csv`.
    pub schedule: Option<Table>,
    /// `schedule_loss.csv`.
    pub schedule_loss: Option<Table>,
    /// `run.toml`, as text.
    pub manifest: Option<String>,
    /// The study file as run ([`STUDY_COPY`]).
    pub study: Option<String>,
}

fn read_text(path: &Path) -> Result<Option<String>, String> {
    if !path.exists() {
        return Ok(None);
    }
    std::fs::read_to_string(path)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn read_table(path: &Path) -> Result<Option<Table>, String> {
    if !path.exists() {
        return Ok(None);
    }
    Table::read(path).map(Some)
}

impl RunDir {
    /// Reads the small files of `dir` (an error if `dir` is not a
    /// directory).
    pub fn open(dir: &Path) -> Result<RunDir, String> {
        if !dir.is_dir() {
            return Err(format!("{}: not a directory", dir.display()));
        }
        let selection = match read_text(&dir.join(SELECTION_FILE))? {
            Some(t) => Some(Selection::from_toml(
                &t,
                &dir.join(SELECTION_FILE).display().to_string(),
            )?),
            None => None,
        };
        Ok(RunDir {
            dir: dir.to_path_buf(),
            selection,
            conditions: Conditions::read(dir)?,
            front: read_table(&dir.join("pareto.csv"))?,
            schedule: read_table(&dir.join("schedule.csv"))?,
            schedule_loss: read_table(&dir.join("schedule_loss.csv"))?,
            manifest: read_text(&dir.join("run.toml"))?,
            study: read_text(&dir.join(STUDY_COPY))?,
        })
    }

    /// `DIR/name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether `DIR/name` exists.
    pub fn has(&self, name: &str) -> bool {
        self.path(name).exists()
    }

    /// The file the front is over (`points.csv` or `designs.csv`), else
    /// `designs.csv` if there is one, else `points.csv`.
    pub fn main_input(&self) -> PathBuf {
        match &self.selection {
            Some(s) => self.front_input(s),
            None if self.has(DESIGNS_FILE) => self.path(DESIGNS_FILE),
            None => crate::points_file::points_file(&self.dir),
        }
    }

    /// The file of this directory that `sel`'s front is over: its
    /// [`Selection::input`], the grid points being `points.csv` or
    /// `points.parquet`, whichever the run wrote.
    pub fn front_input(&self, sel: &Selection) -> PathBuf {
        crate::points_file::resolve(&self.dir, &sel.input)
    }

    /// Objective values of front row `i` (as written).
    fn objectives(&self, front: &Table, sel: &Selection, i: usize) -> Option<Vec<f64>> {
        sel.objectives
            .iter()
            .map(|o| front.get(i, &o.column))
            .collect()
    }

    /// Index in `pareto.csv` of the knee (see `pareto::knee_index`).
    pub fn knee(&self) -> Option<usize> {
        let (front, sel) = (self.front.as_ref()?, self.selection.as_ref()?);
        let rows: Vec<FrontRow> = (0..front.len())
            .filter_map(|i| {
                Some(FrontRow {
                    id: i as u64,
                    record: csv::ByteRecord::new(),
                    objectives: self.objectives(front, sel, i)?,
                    refined: false,
                })
            })
            .collect();
        let senses: Vec<Sense> = sel.objectives.iter().map(|o| o.sense).collect();
        knee_index(&rows, &senses).map(|k| rows[k].id as usize)
    }

    /// Index in `pareto.csv` of the best row in objective `j` (the first
    /// on ties).
    pub fn best(&self, j: usize) -> Option<usize> {
        let (front, sel) = (self.front.as_ref()?, self.selection.as_ref()?);
        let o = sel.objectives.get(j)?;
        let mut best: Option<(usize, f64)> = None;
        for i in 0..front.len() {
            if let Some(v) = front.get(i, &o.column) {
                let v = o.sense.to_min(v);
                if best.is_none_or(|(_, b)| v < b) {
                    best = Some((i, v));
                }
            }
        }
        best.map(|(i, _)| i)
    }
}
