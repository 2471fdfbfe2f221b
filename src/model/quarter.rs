//! The paper's quarter car (Fig. 1) with a regenerative actuator.
//!
//! States `x = [z1, z2, v1, v2]`: suspension deflection `z1 = x1 - x2`, tire
//! deflection `z2 = x2 - y`, body and wheel velocities. Input: road velocity
//! `u = ẏ`.
//!
//! `m1 v1' = -k1 z1 - c_p (v1 - v2) + F`
//! `m2 v2' =  k1 z1 + c_p (v1 - v2) - F - k2 z2 - c2 (v2 - u)`

use super::columns::{column, OutputSet, Rule};
use super::{VehicleSystem, G};
use crate::actuator::Actuator;

/// Quarter-car parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// Sprung mass m1, kg.
    pub sprung_mass: f64,
    /// Unsprung mass m2, kg.
    pub unsprung_mass: f64,
    /// Suspension stiffness k1, N/m.
    pub suspension_stiffness: f64,
    /// Tire stiffness k2, N/m.
    pub tire_stiffness: f64,
    /// Tire damping c2, N·s/m.
    pub tire_damping: f64,
    /// Parallel viscous damper c_p, N·s/m (dissipates heat, harvests nothing).
    pub passive_damping: f64,
}

impl QuarterCar {
    /// The paper's baseline: m1 = 280 kg, m2 = m1/10, k1 = 16 kN/m,
    /// k2 = 8 k1, no tire damping, no parallel damper.
    pub fn paper() -> Self {
        QuarterCar {
            sprung_mass: 280.0,
            unsprung_mass: 28.0,
            suspension_stiffness: 16_000.0,
            tire_stiffness: 128_000.0,
            tire_damping: 0.0,
            passive_damping: 0.0,
        }
    }

    /// Why these parameters are not a physical quarter car, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let positive = [
            ("vehicle.sprung_mass", self.sprung_mass),
            ("vehicle.unsprung_mass", self.unsprung_mass),
            ("vehicle.suspension_stiffness", self.suspension_stiffness),
            ("vehicle.tire_stiffness", self.tire_stiffness),
        ];
        let nonnegative = [
            ("vehicle.tire_damping", self.tire_damping),
            ("vehicle.passive_damping", self.passive_damping),
        ];
        super::first_invalid(&positive, &nonnegative)
    }

    /// Whether any damping acts (electrical, skyhook, parallel or tire): a
    /// quarter car with positive masses and springs is then asymptotically
    /// stable.
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        actuator.electrical_damping() > 0.0
            || actuator.skyhook_gain > 0.0
            || self.passive_damping > 0.0
            || self.tire_damping > 0.0
    }

    /// State-space form with the actuator closed in.
    pub fn state_space(&self, actuator: &Actuator) -> VehicleSystem {
        let mut sys = VehicleSystem::default();
        self.state_space_into(actuator, &mut sys);
        sys
    }

    /// Writes the state-space form into `sys`, reusing its storage.
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        let (m1, m2) = (self.sprung_mass, self.unsprung_mass);
        let (k1, k2, c2, cp) = (
            self.suspension_stiffness,
            self.tire_stiffness,
            self.tire_damping,
            self.passive_damping,
        );
        let (f_body, f_wheel) = actuator.force_coefficients();
        let force = [0.0, 0.0, f_body, f_wheel];
        // Net force on the body from spring, parallel damper and actuator.
        let body = [-k1, 0.0, -cp + f_body, cp + f_wheel].map(|v| v / m1);
        let wheel = [k1, -k2, cp - f_body, -cp - f_wheel - c2].map(|v| v / m2);
        let rows = [[0.0, 0.0, 1.0, -1.0], [0.0, 0.0, 0.0, 1.0], body, wheel];
        let form = Form {
            rows,
            road: [0.0, -1.0, 0.0, c2 / m2],
            body,
            relative_velocity: [0.0, 0.0, 1.0, -1.0],
            force,
        };
        self.write(actuator, &form, sys);
    }
}

impl QuarterCar {
    /// The same system in the states `y = [z1, z2, w, v1]`, `w = v1 − v2`
    /// the relative velocity: the accurate route for extreme damping. Near
    /// the locked suspension (R → 0: `w` small against `v1`, `v2`) and the
    /// skyhook-locked body (c_sky → ∞: `v1` small) the quantity that
    /// vanishes is a state here, so its variance is not a difference of
    /// large covariances, and every coefficient is a sum of like-signed
    /// terms (the actuator force is `−c_e w − c_sky v1` exactly).
    pub fn relative_state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        let (m1, m2) = (self.sprung_mass, self.unsprung_mass);
        let (k1, k2, c2, cp) = (
            self.suspension_stiffness,
            self.tire_stiffness,
            self.tire_damping,
            self.passive_damping,
        );
        let (ce, csky) = (actuator.electrical_damping(), actuator.skyhook_gain);
        let force = [0.0, 0.0, -ce, -csky];
        // m1 v1' = −k1 z1 − (c_p + c_e) w − c_sky v1
        let body = [-k1 / m1, 0.0, -(cp + ce) / m1, -csky / m1];
        // m2 v2' = k1 z1 − k2 z2 + (c_p + c_e + c2) w + (c_sky − c2) v1 + c2 u
        let wheel = [k1 / m2, -k2 / m2, (cp + ce + c2) / m2, (csky - c2) / m2];
        let relative = [
            body[0] - wheel[0],
            body[1] - wheel[1],
            body[2] - wheel[2],
            body[3] - wheel[3],
        ];
        let rows = [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, -1.0, 1.0], relative, body];
        let form = Form {
            rows,
            road: [0.0, -1.0, -c2 / m2, 0.0],
            body,
            relative_velocity: [0.0, 0.0, 1.0, 0.0],
            force,
        };
        self.write(actuator, &form, sys);
    }

    /// Writes `form` into `sys` (both state choices share the deflection
    /// states `z1`, `z2` first, so travel and tire deflection read the same).
    fn write(&self, actuator: &Actuator, form: &Form, sys: &mut VehicleSystem) {
        let (m1, m2, k2) = (self.sprung_mass, self.unsprung_mass, self.tire_stiffness);
        sys.set_dynamics(form.rows.as_flattened(), &form.road, 1);
        let f = extend(form.force);
        let g = extend(form.relative_velocity);
        // Signals 0–4 over ξ: body acceleration, tire deflection, travel,
        // relative velocity, force (one write: this runs once per point).
        let rows = [
            extend(form.body),
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.0],
            g,
            f,
        ];
        sys.signals.extend_from_slice(rows.as_flattened());
        // Formed on the stack and appended: `push_power`'s zero fill was a
        // memset call per point.
        let mut q = [0.0; 25];
        actuator.power_form(&f, &g, &mut q);
        sys.push_power_form(&q);
        sys.scales.push(k2 / ((m1 + m2) * G));
        sys.actuators.push(actuator.signals(4, 3));
    }
}

/// A row over the states as a row over `ξ = [x; u]` (no feedthrough).
fn extend(row: [f64; 4]) -> [f64; 5] {
    [row[0], row[1], row[2], row[3], 0.0]
}

/// Index of `tire_load_ratio` in [`COLUMNS`].
pub const LOAD_RATIO_COLUMN: usize = 3;
/// Index of `liftoff_probability` in [`COLUMNS`].
pub const LIFTOFF_COLUMN: usize = 10;

/// The quarter car's output columns (DESIGN.md §2), in CSV order.
pub static COLUMNS: OutputSet = &[
    column("a_rms", "m/s^2", "RMS body acceleration", Rule::Rms(0)),
    column(
        "a_w_rms",
        "m/s^2",
        "Wk-weighted RMS body acceleration",
        Rule::WeightedRms,
    ),
    column("tire_defl_rms", "m", "RMS tire deflection", Rule::Rms(1)),
    column(
        "tire_load_ratio",
        "-",
        "dynamic / static tire load",
        Rule::RmsScaled(1, 0),
    ),
    column("travel_rms", "m", "RMS suspension travel", Rule::Rms(2)),
    column("rel_vel_rms", "m/s", "RMS relative velocity", Rule::Rms(3)),
    column("force_rms", "N", "RMS actuator force", Rule::Rms(4)),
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
    column(
        "liftoff_probability",
        "-",
        "probability the tire leaves the road",
        Rule::Liftoff(1, 0),
    ),
];

/// One state choice's rows over its four states.
struct Form {
    /// A, row by row.
    rows: [[f64; 4]; 4],
    /// Road-velocity input column.
    road: [f64; 4],
    /// Body acceleration, m/s².
    body: [f64; 4],
    /// Relative velocity v1 − v2, m/s.
    relative_velocity: [f64; 4],
    /// Actuator force on the body, N.
    force: [f64; 4],
}
