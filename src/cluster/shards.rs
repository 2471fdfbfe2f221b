//! The directories of a cluster run in `OUT`: `OUT/shard-K` (K = 1..=N) is
//! the run directory of shard K/N (see [`crate::run`]), and the merged
//! result (`points.csv`, `run.toml`, the Pareto front) is written to `OUT`
//! itself. Reading their manifests tells which shards are still to run.

use crate::run::Manifest;
use crate::study::Study;
use std::path::{Path, PathBuf};

/// The run directory of shard `k` (1-based) in `out`.
pub fn shard_dir(out: &Path, k: usize) -> PathBuf {
    out.join(format!("shard-{k}"))
}

/// How far one shard directory has got.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardState {
    /// No manifest: never started, or stopped before it wrote one.
    NotStarted,
    /// Started: `rows_done` of its `rows` are committed (`run --resume`
    /// finishes it).
    Unfinished { rows_done: usize, rows: usize },
    /// `points.csv` is complete.
    Complete,
}

/// The state of every shard of a cluster run, and whether it is merged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClusterProgress {
    /// `states[k - 1]` is shard k's.
    pub states: Vec<ShardState>,
    /// `OUT/points.csv` holds the merged result.
    pub merged: bool,
}

impl ClusterProgress {
    /// The shards (1-based) that are not complete, in increasing order.
    pub fn pending(&self) -> Vec<usize> {
        (1..=self.states.len())
            .filter(|&k| self.states[k - 1] != ShardState::Complete)
            .collect()
    }
}

/// Reads the shard directories of `study` split into `shards` in `out`.
/// A directory that holds another study or another split is an error
/// naming it: its rows cannot be part of this run.
pub fn cluster_progress(
    study: &Study,
    out: &Path,
    shards: usize,
) -> Result<ClusterProgress, String> {
    let fingerprint = study.fingerprint();
    let states = (1..=shards)
        .map(|k| shard_state(&shard_dir(out, k), &fingerprint, k, shards))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merged(out, &fingerprint)?;
    Ok(ClusterProgress { states, merged })
}

fn shard_state(dir: &Path, fingerprint: &str, k: usize, n: usize) -> Result<ShardState, String> {
    let Some(m) = Manifest::read(dir).map_err(|e| e.to_string())? else {
        return Ok(ShardState::NotStarted);
    };
    if m.fingerprint != fingerprint || (m.shard, m.shards) != (k, n) {
        return Err(format!(
            "{} holds shard {}/{} of \"{}\" (fingerprint {}), not shard {k}/{n} of this study (fingerprint {fingerprint}): choose another --out",
            dir.display(),
            m.shard,
            m.shards,
            m.study,
            m.fingerprint
        ));
    }
    if m.complete && dir.join(m.format.file_name()).exists() {
        return Ok(ShardState::Complete);
    }
    Ok(ShardState::Unfinished {
        rows_done: m.rows_done,
        rows: m.end_point - m.first_point,
    })
}

/// Whether `out` holds the complete merged result of the study.
fn merged(out: &Path, fingerprint: &str) -> Result<bool, String> {
    let Some(m) = Manifest::read(out).map_err(|e| e.to_string())? else {
        return Ok(false);
    };
    if m.fingerprint != fingerprint {
        return Err(format!(
            "{} holds a run of \"{}\" (fingerprint {}), not of this study (fingerprint {fingerprint}): choose another --out",
            out.display(),
            m.study,
            m.fingerprint
        ));
    }
    if !(m.complete && out.join(m.format.file_name()).exists()) {
        return Err(format!(
            "{} has a run.toml but no complete {} (an interrupted merge): remove {} and run again",
            out.display(),
            m.format.file_name(),
            out.join("run.toml").display()
        ));
    }
    Ok(true)
}
