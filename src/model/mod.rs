//! Vehicle models: parameters in, state-space form out.

pub mod quarter;

use faer::Mat;

/// Standard gravity, m/s².
pub const G: f64 = 9.80665;

/// Linear state-space form of a vehicle with its actuator closed in:
/// `x' = A x + B u`, `u` the road velocity at the wheel(s), m/s. Every
/// output is a row over the states (no feedthrough from `u`), and the
/// harvested power is a quadratic form.
#[derive(Debug, Clone)]
pub struct VehicleSystem {
    /// System matrix A, n×n.
    pub a: Mat<f64>,
    /// Road-velocity input column(s), n×m.
    pub b: Mat<f64>,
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
    /// Instantaneous electrical power `p = xᵀ Q x`, W.
    pub power: Mat<f64>,
    /// `k2 / ((m1 + m2) g)`: converts tire deflection (m) to the ratio of
    /// dynamic to static tire load.
    pub tire_load_per_deflection: f64,
}

impl VehicleSystem {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }
}
