//! Stationary covariances: Lyapunov solvers.

pub mod kinematic;
pub mod lyapunov;
pub mod structured;
