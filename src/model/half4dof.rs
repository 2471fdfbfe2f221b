//! The 4-DOF half car: body heave and pitch on a front and a rear
//! unsprung mass with their own tires, an actuator at each end. Corners
//! `_front` at `+a`, `_rear` at `−b` (DESIGN.md §2 "More models"); the
//! equations and states are those of [`super::corners`] (8 states, 2 road
//! inputs). A body of two DOF on two wheels has no warp: every deflection
//! is stationary on every road the quarter car takes.

use super::axles::AxleSetup;
use super::columns::{column, Column, OutputSet, Rule};
use super::corners::{self, corner_block, corner_names, Body, Corner, CORNER_COLUMNS};
use super::{VehicleSystem, G};
use crate::actuator::Actuator;

/// Half-car (4-DOF) parameters (SI units; per-axle values per wheel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfCar4 {
    /// Sprung mass, kg.
    pub body_mass: f64,
    /// Pitch inertia about the CG, kg m².
    pub inertia: f64,
    /// a: CG to the front axle, m.
    pub front_distance: f64,
    /// b: CG to the rear axle, m.
    pub rear_distance: f64,
    /// Front unsprung mass, kg.
    pub front_unsprung_mass: f64,
    /// Rear unsprung mass, kg.
    pub rear_unsprung_mass: f64,
    /// Front suspension stiffness, N/m.
    pub front_suspension_stiffness: f64,
    /// Rear suspension stiffness, N/m.
    pub rear_suspension_stiffness: f64,
    /// Front tire stiffness, N/m.
    pub front_tire_stiffness: f64,
    /// Rear tire stiffness, N/m.
    pub rear_tire_stiffness: f64,
    /// Tire damping of both wheels, N s/m.
    pub tire_damping: f64,
    /// Front parallel viscous damping, N s/m.
    pub front_passive_damping: f64,
    /// Rear parallel viscous damping, N s/m.
    pub rear_passive_damping: f64,
    /// Per-axle actuators, multi-wheel road, seat point.
    pub setup: AxleSetup,
}

impl HalfCar4 {
    /// The paper's Ford Focus half car (M = 1120 kg, I = 1720 kg m²,
    /// a = 1.056 m, b = 1.584 m, k_f = 16 kN/m, k_r = 20 kN/m) on unsprung
    /// masses of 30 and 28 kg with 128 kN/m tires (DESIGN.md §4).
    pub fn paper() -> Self {
        HalfCar4 {
            body_mass: 1120.0,
            inertia: 1720.0,
            front_distance: 1.056,
            rear_distance: 1.584,
            front_unsprung_mass: 30.0,
            rear_unsprung_mass: 28.0,
            front_suspension_stiffness: 16_000.0,
            rear_suspension_stiffness: 20_000.0,
            front_tire_stiffness: 128_000.0,
            rear_tire_stiffness: 128_000.0,
            tire_damping: 0.0,
            front_passive_damping: 0.0,
            rear_passive_damping: 0.0,
            setup: AxleSetup::default(),
        }
    }

    /// Why these parameters are not a physical half car, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let positive = [
            ("vehicle.body_mass", self.body_mass),
            ("vehicle.inertia", self.inertia),
            ("vehicle.front_distance", self.front_distance),
            ("vehicle.rear_distance", self.rear_distance),
            ("vehicle.front_unsprung_mass", self.front_unsprung_mass),
            ("vehicle.rear_unsprung_mass", self.rear_unsprung_mass),
            (
                "vehicle.front_suspension_stiffness",
                self.front_suspension_stiffness,
            ),
            (
                "vehicle.rear_suspension_stiffness",
                self.rear_suspension_stiffness,
            ),
            ("vehicle.front_tire_stiffness", self.front_tire_stiffness),
            ("vehicle.rear_tire_stiffness", self.rear_tire_stiffness),
        ];
        let nonnegative = [
            ("vehicle.tire_damping", self.tire_damping),
            ("vehicle.front_passive_damping", self.front_passive_damping),
            ("vehicle.rear_passive_damping", self.rear_passive_damping),
        ];
        super::first_invalid(&positive, &nonnegative)
    }

    /// Whether damping acts at both ends.
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        let (f, r) = self.setup.actuators(actuator);
        let axle = |a: &Actuator, cp: f64| {
            a.electrical_damping() > 0.0 || cp > 0.0 || self.tire_damping > 0.0
        };
        axle(&f, self.front_passive_damping) && axle(&r, self.rear_passive_damping)
    }

    /// The two corners `[front, rear]` with their actuators.
    pub fn corners(&self, actuator: &Actuator) -> [Corner; 2] {
        let (front, rear) = self.setup.actuators(actuator);
        let (a, b) = (self.front_distance, self.rear_distance);
        let weight = self.body_mass * G;
        [
            Corner {
                px: a,
                py: 0.0,
                suspension_stiffness: self.front_suspension_stiffness,
                passive_damping: self.front_passive_damping,
                unsprung_mass: self.front_unsprung_mass,
                tire_stiffness: self.front_tire_stiffness,
                tire_damping: self.tire_damping,
                static_load: weight * b / (a + b) + self.front_unsprung_mass * G,
                actuator: front,
            },
            Corner {
                px: -b,
                py: 0.0,
                suspension_stiffness: self.rear_suspension_stiffness,
                passive_damping: self.rear_passive_damping,
                unsprung_mass: self.rear_unsprung_mass,
                tire_stiffness: self.rear_tire_stiffness,
                tire_damping: self.tire_damping,
                static_load: weight * a / (a + b) + self.rear_unsprung_mass * G,
                actuator: rear,
            },
        ]
    }

    /// The body.
    pub fn body(&self) -> Body {
        Body {
            mass: self.body_mass,
            pitch_inertia: self.inertia,
            roll_inertia: None,
        }
    }

    /// Writes the state-space form into `sys` (8 states, 2 inputs).
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        corners::build(
            &self.body(),
            &self.corners(actuator),
            &[],
            self.setup.seat,
            sys,
        );
    }
}

/// Vehicle columns before the per-end blocks.
const VEHICLE: usize = 12;

/// Index of per-end column `k` of end `c` (0 front, 1 rear).
const fn at(c: usize, k: usize) -> usize {
    VEHICLE + CORNER_COLUMNS * c + k
}

const VEHICLE_COLUMNS: [Column; VEHICLE] = [
    column(
        "a_rms",
        "m/s^2",
        "RMS vertical acceleration at the seat point",
        Rule::Rms(0),
    ),
    column(
        "a_w_rms",
        "m/s^2",
        "Wk-weighted RMS acceleration at the seat point",
        Rule::WeightedRms,
    ),
    column(
        "pitch_acc_rms",
        "rad/s^2",
        "RMS pitch acceleration",
        Rule::Rms(1),
    ),
    column(
        "tire_defl_rms",
        "m",
        "RMS tire deflection (largest end)",
        Rule::Max(&[at(0, 1), at(1, 1)]),
    ),
    column(
        "tire_load_ratio",
        "-",
        "dynamic / static tire load (largest end)",
        Rule::Max(&[at(0, 2), at(1, 2)]),
    ),
    column(
        "travel_rms",
        "m",
        "RMS suspension travel (largest end)",
        Rule::Max(&[at(0, 3), at(1, 3)]),
    ),
    column(
        "rel_vel_rms",
        "m/s",
        "RMS relative velocity (largest end)",
        Rule::Max(&[at(0, 4), at(1, 4)]),
    ),
    column(
        "force_rms",
        "N",
        "RMS actuator force (largest end)",
        Rule::Max(&[at(0, 5), at(1, 5)]),
    ),
    column(
        "power_mean",
        "W",
        "mean harvested power (sum over ends)",
        Rule::PowerMean(0),
    ),
    column(
        "power_rms",
        "W",
        "RMS of the summed instantaneous power",
        Rule::PowerRms(0),
    ),
    column(
        "life_hours",
        "h",
        "actuator L10 travel life (shorter end)",
        Rule::Min(&[at(0, 8), at(1, 8)]),
    ),
    column(
        "liftoff_probability",
        "-",
        "probability a tire leaves the road (larger end)",
        Rule::Max(&[at(0, 9), at(1, 9)]),
    ),
];

const ALL: [Column; VEHICLE + 2 * CORNER_COLUMNS] = {
    let blocks = [
        corner_block(corner_names!("front", "front end"), 2, 0),
        corner_block(corner_names!("rear", "rear end"), 2, 1),
    ];
    let mut out = [VEHICLE_COLUMNS[0]; VEHICLE + 2 * CORNER_COLUMNS];
    let mut i = 0;
    while i < VEHICLE {
        out[i] = VEHICLE_COLUMNS[i];
        i += 1;
    }
    let mut c = 0;
    while c < 2 {
        let mut k = 0;
        while k < CORNER_COLUMNS {
            out[at(c, k)] = blocks[c][k];
            k += 1;
        }
        c += 1;
    }
    out
};

/// The 4-DOF half car's output columns: vehicle columns, then per end
/// `_front`, `_rear`.
pub static COLUMNS: OutputSet = &ALL;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folded_columns_point_at_their_per_end_columns() {
        let mut folded = 0;
        for c in COLUMNS.iter() {
            if let Rule::Max(of) | Rule::Min(of) = c.rule {
                let names: Vec<&str> = of.iter().map(|&i| COLUMNS[i].name).collect();
                let want = [format!("{}_front", c.name), format!("{}_rear", c.name)];
                assert_eq!(names, want, "{}", c.name);
                folded += 1;
            }
        }
        assert_eq!(folded, 7);
    }
}
