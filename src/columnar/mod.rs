//! Columnar results: `points.parquet`, written by `run --format parquet`
//! with the guarantees of `points.csv` (committed row groups, resume,
//! shards, merge), and read by every command that reads results.
//!
//! - [`encode`]: the schema of a results header and row groups encoded on
//!   their own, placeable anywhere in a file;
//! - [`writer`]: the append-only, resumable file of a run;
//! - [`decode`]: row groups read back, and rendered as the CSV text the same
//!   rows have in `points.csv`.

pub mod decode;
pub mod encode;
pub mod writer;

pub use decode::{is_parquet, ParquetTable};
pub use encode::{Column, Columns};
pub use writer::{block_of, footer_path, GroupEncoder, ParquetWriter, GROUP_ROWS};
