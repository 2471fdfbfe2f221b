//! The 7-DOF full car: body heave, pitch and roll on four unsprung masses
//! with their own tires, an actuator at every corner, optional anti-roll
//! bars. Corners `fl (+a, +t_f/2)`, `fr (+a, −t_f/2)`, `rl (−b, +t_r/2)`,
//! `rr (−b, −t_r/2)` (DESIGN.md §2 "More models"); the equations and
//! states are those of [`super::corners`] (15 states, 4 road inputs).

use super::axles::AxleSetup;
use super::columns::{column, Column, OutputSet, Rule};
use super::corners::{self, corner_block, corner_names, Body, Corner, CORNER_COLUMNS};
use super::{VehicleSystem, G};
use crate::actuator::Actuator;

/// Full-car parameters (SI units; per-axle values are per corner or wheel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullCar7 {
    /// Sprung mass, kg.
    pub body_mass: f64,
    /// Pitch inertia about the CG, kg m².
    pub pitch_inertia: f64,
    /// Roll inertia about the CG, kg m².
    pub roll_inertia: f64,
    /// a: CG to the front axle, m.
    pub front_distance: f64,
    /// b: CG to the rear axle, m.
    pub rear_distance: f64,
    /// Front track (wheel centre to wheel centre), m.
    pub front_track: f64,
    /// Rear track, m.
    pub rear_track: f64,
    /// Unsprung mass of each front wheel, kg.
    pub front_unsprung_mass: f64,
    /// Unsprung mass of each rear wheel, kg.
    pub rear_unsprung_mass: f64,
    /// Suspension stiffness of each front corner, N/m.
    pub front_suspension_stiffness: f64,
    /// Suspension stiffness of each rear corner, N/m.
    pub rear_suspension_stiffness: f64,
    /// Tire stiffness of each front wheel, N/m.
    pub front_tire_stiffness: f64,
    /// Tire stiffness of each rear wheel, N/m.
    pub rear_tire_stiffness: f64,
    /// Tire damping of every wheel, N s/m.
    pub tire_damping: f64,
    /// Parallel viscous damping of each front corner, N s/m.
    pub front_passive_damping: f64,
    /// Parallel viscous damping of each rear corner, N s/m.
    pub rear_passive_damping: f64,
    /// Front anti-roll bar, N/m between the left and right deflections.
    pub front_antiroll_stiffness: f64,
    /// Rear anti-roll bar, N/m.
    pub rear_antiroll_stiffness: f64,
    /// Per-axle actuators, multi-wheel road, seat point.
    pub setup: AxleSetup,
}

impl FullCar7 {
    /// The paper's Ford Focus (its half-car values, M = 1120 kg,
    /// I = 1720 kg m², a = 1.056 m, b = 1.584 m, k_f = 16 kN/m,
    /// k_r = 20 kN/m) as a full car with DESIGN.md §4's roll inertia,
    /// tracks, unsprung masses and tires (k_t = 8 × 16 kN/m).
    pub fn paper() -> Self {
        FullCar7 {
            body_mass: 1120.0,
            pitch_inertia: 1720.0,
            roll_inertia: 450.0,
            front_distance: 1.056,
            rear_distance: 1.584,
            front_track: 1.49,
            rear_track: 1.48,
            front_unsprung_mass: 30.0,
            rear_unsprung_mass: 28.0,
            front_suspension_stiffness: 16_000.0,
            rear_suspension_stiffness: 20_000.0,
            front_tire_stiffness: 128_000.0,
            rear_tire_stiffness: 128_000.0,
            tire_damping: 0.0,
            front_passive_damping: 0.0,
            rear_passive_damping: 0.0,
            front_antiroll_stiffness: 0.0,
            rear_antiroll_stiffness: 0.0,
            setup: AxleSetup::default(),
        }
    }

    /// Why these parameters are not a physical full car, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let positive = [
            ("vehicle.body_mass", self.body_mass),
            ("vehicle.pitch_inertia", self.pitch_inertia),
            ("vehicle.roll_inertia", self.roll_inertia),
            ("vehicle.front_distance", self.front_distance),
            ("vehicle.rear_distance", self.rear_distance),
            ("vehicle.front_track", self.front_track),
            ("vehicle.rear_track", self.rear_track),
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
            (
                "vehicle.front_antiroll_stiffness",
                self.front_antiroll_stiffness,
            ),
            (
                "vehicle.rear_antiroll_stiffness",
                self.rear_antiroll_stiffness,
            ),
        ];
        super::first_invalid(&positive, &nonnegative)
    }

    /// Whether damping acts at every corner (the system is then
    /// asymptotically stable).
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        let (f, r) = self.setup.actuators(actuator);
        let axle = |a: &Actuator, cp: f64| {
            a.electrical_damping() > 0.0 || cp > 0.0 || self.tire_damping > 0.0
        };
        axle(&f, self.front_passive_damping) && axle(&r, self.rear_passive_damping)
    }

    /// The four corners `[fl, fr, rl, rr]` with the actuators of their axles.
    pub fn corners(&self, actuator: &Actuator) -> [Corner; 4] {
        let (front, rear) = self.setup.actuators(actuator);
        let (a, b) = (self.front_distance, self.rear_distance);
        let weight = self.body_mass * G;
        let corner = |px: f64, py: f64, rear_axle: bool| {
            let (share, act) = if rear_axle {
                (a / (a + b), rear)
            } else {
                (b / (a + b), front)
            };
            let (ks, cp, mw, kt) = if rear_axle {
                (
                    self.rear_suspension_stiffness,
                    self.rear_passive_damping,
                    self.rear_unsprung_mass,
                    self.rear_tire_stiffness,
                )
            } else {
                (
                    self.front_suspension_stiffness,
                    self.front_passive_damping,
                    self.front_unsprung_mass,
                    self.front_tire_stiffness,
                )
            };
            Corner {
                px,
                py,
                suspension_stiffness: ks,
                passive_damping: cp,
                unsprung_mass: mw,
                tire_stiffness: kt,
                tire_damping: self.tire_damping,
                static_load: 0.5 * share * weight + mw * G,
                actuator: act,
            }
        };
        let (tf, tr) = (0.5 * self.front_track, 0.5 * self.rear_track);
        [
            corner(a, tf, false),
            corner(a, -tf, false),
            corner(-b, tr, true),
            corner(-b, -tr, true),
        ]
    }

    /// The body.
    pub fn body(&self) -> Body {
        Body {
            mass: self.body_mass,
            pitch_inertia: self.pitch_inertia,
            roll_inertia: Some(self.roll_inertia),
        }
    }

    /// The road warp per unit wheel displacement `[fl, fr, rl, rr]`, 1/m:
    /// `W = (y_fl − y_fr)/t_f − (y_rl − y_rr)/t_r`, the one combination of
    /// the four wheel displacements no rigid-body motion produces.
    pub fn warp(&self) -> [f64; 4] {
        let (f, r) = (1.0 / self.front_track, 1.0 / self.rear_track);
        [f, -f, -r, r]
    }

    /// Writes the state-space form into `sys` (15 states, 4 inputs).
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        let antiroll = [
            (0, 1, self.front_antiroll_stiffness),
            (2, 3, self.rear_antiroll_stiffness),
        ];
        corners::build(
            &self.body(),
            &self.corners(actuator),
            &antiroll,
            self.setup.seat,
            sys,
        );
    }
}

/// Vehicle columns before the per-corner blocks.
const VEHICLE: usize = 13;

/// Index of per-corner column `k` of corner `c`.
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
        "roll_acc_rms",
        "rad/s^2",
        "RMS roll acceleration",
        Rule::Rms(2),
    ),
    column(
        "tire_defl_rms",
        "m",
        "RMS tire deflection (largest corner)",
        Rule::Max(&[at(0, 1), at(1, 1), at(2, 1), at(3, 1)]),
    ),
    column(
        "tire_load_ratio",
        "-",
        "dynamic / static tire load (largest corner)",
        Rule::Max(&[at(0, 2), at(1, 2), at(2, 2), at(3, 2)]),
    ),
    column(
        "travel_rms",
        "m",
        "RMS suspension travel (largest corner)",
        Rule::Max(&[at(0, 3), at(1, 3), at(2, 3), at(3, 3)]),
    ),
    column(
        "rel_vel_rms",
        "m/s",
        "RMS relative velocity (largest corner)",
        Rule::Max(&[at(0, 4), at(1, 4), at(2, 4), at(3, 4)]),
    ),
    column(
        "force_rms",
        "N",
        "RMS actuator force (largest corner)",
        Rule::Max(&[at(0, 5), at(1, 5), at(2, 5), at(3, 5)]),
    ),
    column(
        "power_mean",
        "W",
        "mean harvested power (sum over corners)",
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
        "actuator L10 travel life (shortest corner)",
        Rule::Min(&[at(0, 8), at(1, 8), at(2, 8), at(3, 8)]),
    ),
    column(
        "liftoff_probability",
        "-",
        "probability a tire leaves the road (largest corner)",
        Rule::Max(&[at(0, 9), at(1, 9), at(2, 9), at(3, 9)]),
    ),
];

const ALL: [Column; VEHICLE + 4 * CORNER_COLUMNS] = {
    let blocks = [
        corner_block(corner_names!("fl", "front left corner"), 3, 0),
        corner_block(corner_names!("fr", "front right corner"), 3, 1),
        corner_block(corner_names!("rl", "rear left corner"), 3, 2),
        corner_block(corner_names!("rr", "rear right corner"), 3, 3),
    ];
    let mut out = [VEHICLE_COLUMNS[0]; VEHICLE + 4 * CORNER_COLUMNS];
    let mut i = 0;
    while i < VEHICLE {
        out[i] = VEHICLE_COLUMNS[i];
        i += 1;
    }
    let mut c = 0;
    while c < 4 {
        let mut k = 0;
        while k < CORNER_COLUMNS {
            out[at(c, k)] = blocks[c][k];
            k += 1;
        }
        c += 1;
    }
    out
};

/// The full car's output columns: vehicle columns (seat-point
/// acceleration, body angular accelerations, the largest or the sum over
/// corners), then per corner `_fl`, `_fr`, `_rl`, `_rr`.
pub static COLUMNS: OutputSet = &ALL;

#[cfg(test)]
mod tests {
    use super::*;

    /// The folded vehicle columns name the per-corner columns of the same
    /// quantity (the indices are written by hand).
    #[test]
    fn folded_columns_point_at_their_per_corner_columns() {
        let mut folded = 0;
        for c in COLUMNS.iter() {
            if let Rule::Max(of) | Rule::Min(of) = c.rule {
                let names: Vec<&str> = of.iter().map(|&i| COLUMNS[i].name).collect();
                let want: Vec<String> = ["fl", "fr", "rl", "rr"]
                    .iter()
                    .map(|s| format!("{}_{s}", c.name))
                    .collect();
                assert_eq!(names, want, "{}", c.name);
                folded += 1;
            }
        }
        assert_eq!(folded, 7);
        let mut names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), COLUMNS.len(), "column names are unique");
    }
}
