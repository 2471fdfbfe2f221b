//! The paper's 2-DOF half car (Fig. 2): body heave and rotation, no
//! unsprung masses, a spring, an optional parallel damper and an actuator
//! from each end of the body to the road.
//!
//! Used for pitch (ends front and rear) and, with a = b, for roll (ends
//! left and right). States `x = [z_f, z_r, v, ω]`: end deflections
//! `z_f = x_b + aθ − y_f`, `z_r = x_b − bθ − y_r`, heave and rotation
//! rates. Inputs `u = [ẏ_f, ẏ_r]`, the road velocities under the ends.
//! The end forces on the body are
//! `F_tot = −k z − (c_p + n c_e) ż − c_sky v_end`, so acceleration, force
//! and power read the road velocity directly (feedthrough): a white road
//! gives them infinite variance.
//!
//! `M v' = F_f,tot + F_r,tot`, `I ω' = a F_f,tot − b F_r,tot`.

use super::columns::{column, OutputSet, Rule};
use super::VehicleSystem;
use crate::actuator::Actuator;

/// Half-car (2-DOF) parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfCar2 {
    /// Body mass M, kg.
    pub body_mass: f64,
    /// Pitch (or roll) inertia I about the CG, kg m².
    pub inertia: f64,
    /// CG to the front (or left) end a, m.
    pub front_distance: f64,
    /// CG to the rear (or right) end b, m.
    pub rear_distance: f64,
    /// Front spring k_f, N/m.
    pub front_stiffness: f64,
    /// Rear spring k_r, N/m.
    pub rear_stiffness: f64,
    /// Front parallel viscous damper, N s/m.
    pub front_passive_damping: f64,
    /// Rear parallel viscous damper, N s/m.
    pub rear_passive_damping: f64,
}

impl HalfCar2 {
    /// The paper's Ford Focus (Sec. III): M = 1120 kg, I = 1720 kg m²,
    /// k_f = 16 kN/m, k_r = 20 kN/m, a = 1.056 m, b = 1.584 m (a/b as
    /// DESIGN.md §4's example), no parallel dampers.
    pub fn paper() -> Self {
        HalfCar2 {
            body_mass: 1120.0,
            inertia: 1720.0,
            front_distance: 1.056,
            rear_distance: 1.584,
            front_stiffness: 16_000.0,
            rear_stiffness: 20_000.0,
            front_passive_damping: 0.0,
            rear_passive_damping: 0.0,
        }
    }

    /// Why these parameters are not a physical half car, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let positive = [
            ("vehicle.body_mass", self.body_mass),
            ("vehicle.inertia", self.inertia),
            ("vehicle.front_distance", self.front_distance),
            ("vehicle.rear_distance", self.rear_distance),
            ("vehicle.front_stiffness", self.front_stiffness),
            ("vehicle.rear_stiffness", self.rear_stiffness),
        ];
        let nonnegative = [
            ("vehicle.front_passive_damping", self.front_passive_damping),
            ("vehicle.rear_passive_damping", self.rear_passive_damping),
        ];
        super::first_invalid(&positive, &nonnegative)
    }

    /// Whether any damping acts at both ends' motion (the system is then
    /// asymptotically stable).
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        actuator.electrical_damping() > 0.0
            || actuator.skyhook_gain > 0.0
            || (self.front_passive_damping > 0.0 && self.rear_passive_damping > 0.0)
    }

    /// Writes the state-space form into `sys`, reusing its storage.
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        let (m, i, a, b) = (
            self.body_mass,
            self.inertia,
            self.front_distance,
            self.rear_distance,
        );
        let ce = actuator.electrical_damping();
        let csky = actuator.skyhook_gain;
        // Rows over ξ = [z_f, z_r, v, ω, u_f, u_r].
        let stroke_f = [0.0, 0.0, 1.0, a, -1.0, 0.0];
        let stroke_r = [0.0, 0.0, 1.0, -b, 0.0, -1.0];
        let body_f = [0.0, 0.0, 1.0, a, 0.0, 0.0];
        let body_r = [0.0, 0.0, 1.0, -b, 0.0, 0.0];
        let actuator_force = |stroke: &[f64; 6], body: &[f64; 6]| -> [f64; 6] {
            std::array::from_fn(|k| -ce * stroke[k] - csky * body[k])
        };
        let force_f = actuator_force(&stroke_f, &body_f);
        let force_r = actuator_force(&stroke_r, &body_r);
        let total = |k: f64, cp: f64, z: usize, stroke: &[f64; 6], force: &[f64; 6]| {
            let mut row: [f64; 6] = std::array::from_fn(|j| force[j] - cp * stroke[j]);
            row[z] -= k;
            row
        };
        let end_f = total(
            self.front_stiffness,
            self.front_passive_damping,
            0,
            &stroke_f,
            &force_f,
        );
        let end_r = total(
            self.rear_stiffness,
            self.rear_passive_damping,
            1,
            &stroke_r,
            &force_r,
        );
        let heave: [f64; 6] = std::array::from_fn(|j| (end_f[j] + end_r[j]) / m);
        let rotation: [f64; 6] = std::array::from_fn(|j| (a * end_f[j] - b * end_r[j]) / i);
        sys.clear(4, 2);
        for (row, ds) in [stroke_f, stroke_r, heave, rotation].iter().enumerate() {
            sys.a[row * 4..row * 4 + 4].copy_from_slice(&ds[..4]);
            sys.b[row * 2..row * 2 + 2].copy_from_slice(&ds[4..]);
        }
        let accel_f: [f64; 6] = std::array::from_fn(|j| heave[j] + a * rotation[j]);
        let accel_r: [f64; 6] = std::array::from_fn(|j| heave[j] - b * rotation[j]);
        for row in [heave, rotation, accel_f, accel_r] {
            sys.push_signal(&row);
        }
        sys.push_signal(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        sys.push_signal(&[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        for row in [stroke_f, stroke_r, force_f, force_r] {
            sys.push_signal(&row);
        }
        let (mut front, mut rear) = ([0.0; 36], [0.0; 36]);
        actuator.power_form(&force_f, &stroke_f, &mut front);
        actuator.power_form(&force_r, &stroke_r, &mut rear);
        for (t, (f, r)) in sys.push_power().iter_mut().zip(front.iter().zip(&rear)) {
            *t = f + r;
        }
        sys.push_power().copy_from_slice(&front);
        sys.push_power().copy_from_slice(&rear);
        sys.actuators.push(actuator.signals(8, 6));
        sys.actuators.push(actuator.signals(9, 7));
    }
}

/// The half car's output columns: vehicle columns (the largest or the sum
/// over the ends, the heave and rotation of the body), then per end.
pub static COLUMNS: OutputSet = &[
    column(
        "a_rms",
        "m/s^2",
        "RMS heave acceleration at the CG",
        Rule::Rms(0),
    ),
    column(
        "a_w_rms",
        "m/s^2",
        "Wk-weighted RMS body acceleration",
        Rule::WeightedRms,
    ),
    column(
        "pitch_acc_rms",
        "rad/s^2",
        "RMS pitch (rotation) acceleration",
        Rule::Rms(1),
    ),
    column(
        "travel_rms",
        "m",
        "RMS suspension travel (largest end)",
        Rule::Max(&[10, 17]),
    ),
    column(
        "rel_vel_rms",
        "m/s",
        "RMS relative velocity (largest end)",
        Rule::Max(&[11, 18]),
    ),
    column(
        "force_rms",
        "N",
        "RMS actuator force (largest end)",
        Rule::Max(&[12, 19]),
    ),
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
        "actuator L10 travel life (shorter end)",
        Rule::Min(&[15, 22]),
    ),
    column(
        "a_rms_front",
        "m/s^2",
        "RMS vertical acceleration at the front end",
        Rule::Rms(2),
    ),
    column(
        "travel_rms_front",
        "m",
        "RMS suspension travel at the front end",
        Rule::Rms(4),
    ),
    column(
        "rel_vel_rms_front",
        "m/s",
        "RMS relative velocity at the front end",
        Rule::Rms(6),
    ),
    column(
        "force_rms_front",
        "N",
        "RMS actuator force at the front end",
        Rule::Rms(8),
    ),
    column(
        "power_mean_front",
        "W",
        "mean harvested power at the front end",
        Rule::PowerMean(1),
    ),
    column(
        "power_rms_front",
        "W",
        "RMS instantaneous power at the front end",
        Rule::PowerRms(1),
    ),
    column(
        "life_hours_front",
        "h",
        "actuator L10 travel life at the front end",
        Rule::LifeHours(0),
    ),
    column(
        "a_rms_rear",
        "m/s^2",
        "RMS vertical acceleration at the rear end",
        Rule::Rms(3),
    ),
    column(
        "travel_rms_rear",
        "m",
        "RMS suspension travel at the rear end",
        Rule::Rms(5),
    ),
    column(
        "rel_vel_rms_rear",
        "m/s",
        "RMS relative velocity at the rear end",
        Rule::Rms(7),
    ),
    column(
        "force_rms_rear",
        "N",
        "RMS actuator force at the rear end",
        Rule::Rms(9),
    ),
    column(
        "power_mean_rear",
        "W",
        "mean harvested power at the rear end",
        Rule::PowerMean(2),
    ),
    column(
        "power_rms_rear",
        "W",
        "RMS instantaneous power at the rear end",
        Rule::PowerRms(2),
    ),
    column(
        "life_hours_rear",
        "h",
        "actuator L10 travel life at the rear end",
        Rule::LifeHours(1),
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The vehicle columns that fold the ends name the per-end columns of
    /// the same quantity (the indices are written by hand).
    #[test]
    fn folded_columns_point_at_their_per_end_columns() {
        for c in COLUMNS.iter() {
            if let Rule::Max(of) | Rule::Min(of) = c.rule {
                let names: Vec<&str> = of.iter().map(|&i| COLUMNS[i].name).collect();
                let want = [format!("{}_front", c.name), format!("{}_rear", c.name)];
                assert_eq!(names, want, "{}", c.name);
            }
        }
    }
}
