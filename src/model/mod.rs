//! Vehicle models: parameters in; state-space form, output set and declared
//! structure out.

pub mod axles;
pub mod columns;
pub mod corners;
pub mod full7dof;
pub mod half2dof;
pub mod half4dof;
pub mod pade;
pub mod quarter;
pub mod rig;
pub mod system;
pub mod vehicle;
pub mod wheels;

pub use columns::{Column, OutputSet, Rule};
pub use system::{ActuatorSignals, VehicleSystem};
pub use vehicle::{all_output_names, output_column, Structure, Vehicle, MODEL_NAMES};

/// Standard gravity, m/s².
pub const G: f64 = 9.80665;

/// The first parameter that is not `> 0` (of `positive`) or not `>= 0`
/// (of `nonnegative`), as a message naming its key.
pub fn first_invalid(positive: &[(&str, f64)], nonnegative: &[(&str, f64)]) -> Option<String> {
    for (key, v) in positive {
        if !(v.is_finite() && *v > 0.0) {
            return Some(format!("{key} must be > 0"));
        }
    }
    for (key, v) in nonnegative {
        if !(v.is_finite() && *v >= 0.0) {
            return Some(format!("{key} must be >= 0"));
        }
    }
    None
}
