//! The paper's regenerative test rig (Sec. IV, Fig. 7): one mass on
//! support springs and the actuator, the base driven by a shaker.
//!
//! States `x = [z, v]`: deflection `z = x_m − y` and mass velocity; input
//! `u = ẏ`, the shaker's velocity. `m v' = −k z − (c_p + n c_e) ż − c_sky v`
//! with `ż = v − u`. The actuator's three-phase output reaches the load
//! resistor through a rectifier, modelled as lossless in the force law (the
//! machine sees the load `R` as a resistance) with an efficiency `η` that
//! multiplies the electrical power delivered: the power columns are
//! `η` times the actuator's `p = −F ż − (F/k_a)² r_c`; force and motion do
//! not depend on `η`.

use super::columns::{column, OutputSet, Rule};
use super::VehicleSystem;
use crate::actuator::Actuator;

/// Rig parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// Moving mass m, kg (the paper's 50 kg).
    pub mass: f64,
    /// Support spring stiffness k, N/m.
    pub stiffness: f64,
    /// Parallel viscous damper c_p, N s/m.
    pub passive_damping: f64,
    /// Rectifier efficiency η in (0, 1]: multiplies the electrical power.
    pub rectifier_efficiency: f64,
}

impl Rig {
    /// Why these parameters are not a physical rig, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let positive = [
            ("vehicle.mass", self.mass),
            ("vehicle.stiffness", self.stiffness),
        ];
        let nonnegative = [("vehicle.passive_damping", self.passive_damping)];
        if let Some(why) = super::first_invalid(&positive, &nonnegative) {
            return Some(why);
        }
        let eta = self.rectifier_efficiency;
        (!(eta > 0.0 && eta <= 1.0))
            .then(|| format!("vehicle.rectifier_efficiency must lie in (0, 1], got {eta}"))
    }

    /// Whether any damping acts.
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        actuator.electrical_damping() > 0.0
            || actuator.skyhook_gain > 0.0
            || self.passive_damping > 0.0
    }

    /// Writes the state-space form into `sys`, reusing its storage.
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        let (m, k, cp) = (self.mass, self.stiffness, self.passive_damping);
        let ce = actuator.electrical_damping();
        let csky = actuator.skyhook_gain;
        // Rows over ξ = [z, v, u].
        let stroke = [0.0, 1.0, -1.0];
        let force = [0.0, -ce - csky, ce];
        let accel = [-k / m, (-cp - ce - csky) / m, (cp + ce) / m];
        sys.clear(2, 1);
        sys.a.copy_from_slice(&[0.0, 1.0, accel[0], accel[1]]);
        sys.b.copy_from_slice(&[-1.0, accel[2]]);
        for row in [accel, [1.0, 0.0, 0.0], stroke, force] {
            sys.push_signal(&row);
        }
        let q = sys.push_power();
        actuator.power_form(&force, &stroke, q);
        q.iter_mut().for_each(|v| *v *= self.rectifier_efficiency);
        sys.actuators.push(actuator.signals(3, 2));
    }
}

/// The rig's output columns.
pub static COLUMNS: OutputSet = &[
    column(
        "a_rms",
        "m/s^2",
        "RMS acceleration of the mass",
        Rule::Rms(0),
    ),
    column(
        "a_w_rms",
        "m/s^2",
        "Wk-weighted RMS body acceleration",
        Rule::WeightedRms,
    ),
    column("travel_rms", "m", "RMS suspension travel", Rule::Rms(1)),
    column("rel_vel_rms", "m/s", "RMS relative velocity", Rule::Rms(2)),
    column("force_rms", "N", "RMS actuator force", Rule::Rms(3)),
    column(
        "power_mean",
        "W",
        "mean harvested power",
        Rule::PowerMean(0),
    ),
    column(
        "power_rms",
        "W",
        "RMS instantaneous power",
        Rule::PowerRms(0),
    ),
    column(
        "life_hours",
        "h",
        "actuator L10 travel life",
        Rule::LifeHours(0),
    ),
];
