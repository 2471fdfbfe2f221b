//! regenopt — design optimiser for regenerative (energy-harvesting) vehicle
//! suspensions.
//!
//! Data flows one way: study file ([`study`]) → design points ([`design`]) →
//! per point: vehicle model ([`model`]) with its actuator ([`actuator`]),
//! road shaping filter ([`road`]) and ISO 2631 weighting ([`weighting`]) →
//! stationary covariance ([`covariance`]) → outputs ([`response`]) → the
//! sweep engine ([`engine`]) → CSV ([`output`]).

pub mod actuator;
pub mod bandlimited;
pub mod bench;
pub mod cluster;
pub mod columnar;
pub mod conditions;
pub mod covariance;
pub mod design;
pub mod dispose;
pub mod engine;
pub mod expr;
pub mod figures;
pub mod grouped;
pub mod life;
pub mod linalg;
pub mod lock;
pub mod mapped;
pub mod model;
pub mod optim;
pub mod output;
pub mod pareto;
pub mod points_file;
pub mod postrun;
pub mod report;
pub mod reproduce;
pub mod response;
pub mod road;
pub mod run;
pub mod rundir;
pub mod schedule;
pub mod simd;
pub mod special;
pub mod statespace;
pub mod study;
pub mod table;
pub mod warnings;
pub mod weighting;

pub use design::Design;
pub use response::{Evaluation, Outputs};
pub use study::{Study, StudyError};
