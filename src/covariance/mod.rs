//! Stationary covariances: Lyapunov solvers.

pub mod lyapunov;
pub mod structured;
