//! Vehicle models: parameters in, state-space form out.

pub mod quarter;

/// Standard gravity, m/s².
pub const G: f64 = 9.80665;

/// Linear state-space form of a vehicle with its actuator closed in:
/// `x' = A x + b u`, `u` the road velocity, m/s. Every output is a row over
/// the states (no feedthrough from `u`), and the harvested power is a
/// quadratic form. Matrices are row-major so that models can refill a
/// system in place without allocating.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleSystem {
    /// System matrix A, n×n row-major.
    pub a: Vec<f64>,
    /// Road-velocity input column, n.
    pub b: Vec<f64>,
    /// Body acceleration, m/s².
    pub body_accel: Vec<f64>,
    /// Dynamic tire deflection, m.
    pub tire_deflection: Vec<f64>,
    /// Suspension deflection (travel), m.
    pub travel: Vec<f64>,
    /// Relative (suspension) velocity, m/s.
    pub relative_velocity: Vec<f64>,
    /// Actuator force on the body, N.
    pub force: Vec<f64>,
    /// Instantaneous electrical power `p = xᵀ Q x`, W (Q symmetric, row-major).
    pub power: Vec<f64>,
    /// `k2 / ((m1 + m2) g)`: converts tire deflection (m) to the ratio of
    /// dynamic to static tire load.
    pub tire_load_per_deflection: f64,
}

impl VehicleSystem {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// Entry (i, j) of A.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.order() + j]
    }

    /// Entry (i, j) of Q.
    pub fn q(&self, i: usize, j: usize) -> f64 {
        self.power[i * self.order() + j]
    }

    /// A as a faer matrix (for the general solvers).
    pub fn a_mat(&self) -> faer::Mat<f64> {
        faer::Mat::from_fn(self.order(), self.order(), |i, j| self.a(i, j))
    }
}
