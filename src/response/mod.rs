//! Outputs of one design point (DESIGN.md §2), from the stationary covariance
//! of a random-road response or from the steady state of a harmonic one.

pub mod closed_form;
pub mod harmonic;
pub mod outputs;
pub mod random;

pub use harmonic::*;
pub use outputs::*;
pub use random::*;
