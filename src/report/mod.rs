//! `regenopt report DIR`: one self-contained HTML page (inline SVG and CSS,
//! no scripts, no network) with the study, the run summary, the warnings,
//! every figure of DIR, and the front, constraint, design and schedule
//! tables.

mod html;
mod page;

pub use self::html::*;
pub use self::page::*;
