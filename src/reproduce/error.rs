//! The one error type of `regenopt reproduce`, and the checks that turn a
//! design point's evaluation into numbers.

use crate::response::{Evaluation, Outputs};
use std::path::PathBuf;

/// Why the reproduction failed.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A design point the reproduction needs did not evaluate to outputs.
    #[error("{what}: evaluation gave status {status}{reason}")]
    Evaluation {
        what: String,
        status: &'static str,
        reason: String,
    },
    /// A design point the reproduction builds is not physical.
    #[error("{0}")]
    Design(#[from] crate::design::DesignError),
    /// A root or minimum could not be found.
    #[error("{what}: {reason}")]
    Search { what: String, reason: String },
    /// A figure could not be drawn.
    #[error("figure {name}: {reason}")]
    Plot { name: String, reason: String },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The outputs of a stable evaluation, or an error naming `what`.
pub fn stable(e: Evaluation, what: &str) -> Result<Outputs, ReproduceError> {
    let status = e.status();
    match e {
        Evaluation::Stable(o) => Ok(o),
        Evaluation::Invalid(r) | Evaluation::IllConditioned(r) => Err(ReproduceError::Evaluation {
            what: what.to_string(),
            status,
            reason: format!(" ({r})"),
        }),
        Evaluation::Unstable => Err(ReproduceError::Evaluation {
            what: what.to_string(),
            status,
            reason: String::new(),
        }),
    }
}

/// Column `name` of `o`, finite, or an error naming `what`.
pub fn column(o: &Outputs, name: &str, what: &str) -> Result<f64, ReproduceError> {
    match o.get(name) {
        Some(v) if v.is_finite() => Ok(v),
        other => Err(ReproduceError::Evaluation {
            what: what.to_string(),
            status: "ok",
            reason: format!(" but column {name} is {other:?}"),
        }),
    }
}
