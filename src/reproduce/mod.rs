//! `regenopt reproduce`: the paper's numbers and figures regenerated from
//! regenopt's models and compared with what the paper quotes
//! (`results/paper/`).
//!
//! Data flows one way: [`paper`] (cited constants) → the per-section
//! computations ([`modes`], [`section6`], [`trends`], [`selfpowered`],
//! [`rig`]) → [`compute`] (all results) → [`report`] (comparison rows,
//! CSV), [`readme`] and [`plots`] (drawn by [`figures`]) → [`run`].

pub mod compute;
pub mod error;
pub mod figures;
pub mod modes;
pub mod numbers;
pub mod paper;
pub mod plots;
pub mod readme;
pub mod report;
pub mod rig;
pub mod run;
pub mod section6;
pub mod selfpowered;
pub mod trends;

pub use error::ReproduceError;
pub use run::{files, reproduce};
