//! Stationary covariances: Lyapunov solvers.

pub mod lyapunov;
