//! `regenopt reproduce --out DIR`: computes the reproduction and writes
//! `DIR/README.md`, `DIR/comparison.csv` and the figures, each atomically.

use super::compute::compute;
use super::error::ReproduceError;
use super::figures::svg;
use super::plots;
use super::readme::{readme, FIGURES};
use super::report::{csv_text, rows};
use crate::output::write_atomic;
use std::path::{Path, PathBuf};

/// Width and per-panel height of the figures, pixels.
const SIZE: (u32, u32) = (900, 480);

/// Every file of the reproduction: (file name, contents).
pub fn files() -> Result<Vec<(&'static str, String)>, ReproduceError> {
    let r = compute()?;
    let table = rows(&r);
    let csv = csv_text(&table).map_err(|reason| ReproduceError::Plot {
        name: "comparison.csv".into(),
        reason,
    })?;
    let mut out = vec![("README.md", readme(&r, &table)), ("comparison.csv", csv)];
    let panels = [
        plots::fig3(&r),
        plots::table2(&r),
        plots::self_powered(&r),
        plots::rig(&r),
    ];
    for (name, p) in FIGURES.into_iter().zip(panels) {
        let height = if p.len() > 2 { 380 } else { SIZE.1 };
        let text = svg(&p, SIZE.0, height).map_err(|reason| ReproduceError::Plot {
            name: name.into(),
            reason,
        })?;
        out.push((name, text));
    }
    Ok(out)
}

/// Writes the reproduction into `out` (created if missing); the paths
/// written, in order. Everything is computed before the first file is
/// written, so an error leaves `out` unchanged.
pub fn reproduce(out: &Path) -> Result<Vec<PathBuf>, ReproduceError> {
    let files = files()?;
    std::fs::create_dir_all(out).map_err(|source| ReproduceError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        write_atomic(&path, text.as_bytes()).map_err(|source| ReproduceError::Io {
            path: path.clone(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}
