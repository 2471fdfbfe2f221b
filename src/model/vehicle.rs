//! The models behind one interface: what the rest of regenopt knows of a
//! vehicle.

use super::axles::AxleSetup;
use super::columns::OutputSet;
use super::full7dof::FullCar7;
use super::half2dof::HalfCar2;
use super::half4dof::HalfCar4;
use super::quarter::QuarterCar;
use super::rig::Rig;
use super::wheels::Wheels;
use super::VehicleSystem;
use crate::actuator::Actuator;
use crate::road::HarmonicMode;
use num_complex::Complex64;

/// A vehicle model with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Vehicle {
    /// The paper's quarter car (Fig. 1): `model = "quarter"`.
    Quarter(QuarterCar),
    /// The paper's 2-DOF half car (Fig. 2): `model = "half-2dof"`.
    Half2Dof(HalfCar2),
    /// The paper's regenerative rig (Sec. IV): `model = "rig"`.
    Rig(Rig),
    /// The 4-DOF half car: `model = "half-4dof"`.
    Half4Dof(HalfCar4),
    /// The 7-DOF full car: `model = "full-7dof"`.
    Full7Dof(FullCar7),
}

/// The structure a model declares, which picks its covariance kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Structure {
    /// Four states in the quarter car's pattern, one road input, no
    /// feedthrough: the closed-form kinematic kernel applies.
    QuarterCar,
    /// Anything else: the general dense route.
    General,
}

/// Names of the models, as `vehicle.model` spells them.
pub const MODEL_NAMES: [&str; 5] = ["quarter", "half-2dof", "rig", "half-4dof", "full-7dof"];

/// Every model's output set.
fn output_sets() -> [OutputSet; 5] {
    [
        super::quarter::COLUMNS,
        super::half2dof::COLUMNS,
        super::rig::COLUMNS,
        super::half4dof::COLUMNS,
        super::full7dof::COLUMNS,
    ]
}

/// Every output column name of every model (for tables not known to come
/// from one model).
pub fn all_output_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = Vec::new();
    for c in output_sets().iter().flat_map(|s| s.iter()) {
        if !names.contains(&c.name) {
            names.push(c.name);
        }
    }
    names
}

/// The first model column named `name` (its unit and meaning), if any
/// model has one.
pub fn output_column(name: &str) -> Option<&'static super::Column> {
    output_sets()
        .into_iter()
        .flat_map(|s| s.iter())
        .find(|c| c.name == name)
}

impl From<QuarterCar> for Vehicle {
    fn from(q: QuarterCar) -> Self {
        Vehicle::Quarter(q)
    }
}

impl Vehicle {
    /// The quarter car, if this is one.
    pub fn quarter(&self) -> Option<&QuarterCar> {
        match self {
            Vehicle::Quarter(q) => Some(q),
            _ => None,
        }
    }

    /// `vehicle.model` of this model.
    pub fn name(&self) -> &'static str {
        match self {
            Vehicle::Quarter(_) => "quarter",
            Vehicle::Half2Dof(_) => "half-2dof",
            Vehicle::Rig(_) => "rig",
            Vehicle::Half4Dof(_) => "half-4dof",
            Vehicle::Full7Dof(_) => "full-7dof",
        }
    }

    /// The output columns this model writes, in CSV order.
    pub fn columns(&self) -> OutputSet {
        match self {
            Vehicle::Quarter(_) => super::quarter::COLUMNS,
            Vehicle::Half2Dof(_) => super::half2dof::COLUMNS,
            Vehicle::Rig(_) => super::rig::COLUMNS,
            Vehicle::Half4Dof(_) => super::half4dof::COLUMNS,
            Vehicle::Full7Dof(_) => super::full7dof::COLUMNS,
        }
    }

    /// The declared structure (which kernel evaluates it).
    pub fn structure(&self) -> Structure {
        match self {
            Vehicle::Quarter(_) => Structure::QuarterCar,
            _ => Structure::General,
        }
    }

    /// Why the parameters are not physical, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        match self {
            Vehicle::Quarter(q) => q.invalidity(),
            Vehicle::Half2Dof(h) => h.invalidity(),
            Vehicle::Rig(r) => r.invalidity(),
            Vehicle::Half4Dof(h) => h.invalidity(),
            Vehicle::Full7Dof(f) => f.invalidity(),
        }
    }

    /// Whether damping acts on every mode (the model is then
    /// asymptotically stable).
    pub fn is_damped(&self, actuator: &Actuator) -> bool {
        match self {
            Vehicle::Quarter(q) => q.is_damped(actuator),
            Vehicle::Half2Dof(h) => h.is_damped(actuator),
            Vehicle::Rig(r) => r.is_damped(actuator),
            Vehicle::Half4Dof(h) => h.is_damped(actuator),
            Vehicle::Full7Dof(f) => f.is_damped(actuator),
        }
    }

    /// Writes the state-space form with `actuator` at every suspension.
    pub fn state_space_into(&self, actuator: &Actuator, sys: &mut VehicleSystem) {
        match self {
            Vehicle::Quarter(q) => q.state_space_into(actuator, sys),
            Vehicle::Half2Dof(h) => h.state_space_into(actuator, sys),
            Vehicle::Rig(r) => r.state_space_into(actuator, sys),
            Vehicle::Half4Dof(h) => h.state_space_into(actuator, sys),
            Vehicle::Full7Dof(f) => f.state_space_into(actuator, sys),
        }
    }

    /// The state-space form (allocating).
    pub fn state_space(&self, actuator: &Actuator) -> VehicleSystem {
        let mut sys = VehicleSystem::default();
        self.state_space_into(actuator, &mut sys);
        sys
    }

    /// Number of road inputs.
    pub fn road_inputs(&self) -> usize {
        match self {
            Vehicle::Half2Dof(_) | Vehicle::Half4Dof(_) => 2,
            Vehicle::Full7Dof(_) => 4,
            _ => 1,
        }
    }

    /// The harmonic modes this model can be excited in.
    pub fn modes(&self) -> &'static [HarmonicMode] {
        match self {
            Vehicle::Half2Dof(_) => &[
                HarmonicMode::Bounce,
                HarmonicMode::Pitch,
                HarmonicMode::Roll,
            ],
            Vehicle::Half4Dof(_) => &[HarmonicMode::Bounce, HarmonicMode::Pitch],
            Vehicle::Full7Dof(_) => &[
                HarmonicMode::Bounce,
                HarmonicMode::Pitch,
                HarmonicMode::Roll,
                HarmonicMode::Warp,
            ],
            _ => &[HarmonicMode::Bounce],
        }
    }

    /// Road velocity at each input per unit road velocity at the first,
    /// for a harmonic excitation in `mode` (the shaker rig: no delay).
    pub fn harmonic_inputs(&self, mode: HarmonicMode, out: &mut [Complex64]) {
        let one = Complex64::new(1.0, 0.0);
        out[0] = one;
        match self {
            Vehicle::Half2Dof(_) => {
                out[1] = match mode {
                    HarmonicMode::Bounce | HarmonicMode::Warp => one,
                    HarmonicMode::Pitch | HarmonicMode::Roll => -one,
                };
            }
            Vehicle::Half4Dof(_) => super::wheels::mode_pattern(false, mode, out),
            Vehicle::Full7Dof(_) => super::wheels::mode_pattern(true, mode, out),
            _ => {}
        }
    }

    /// Number of independent road processes a random road drives this
    /// model with: one track, or a multi-wheel model's independent tracks
    /// and axles ([`crate::model::wheels::Wheels::processes`]).
    pub fn random_processes(&self) -> usize {
        self.wheels().map_or(1, |w| w.processes())
    }

    /// Road velocity at each input per unit velocity of road process
    /// `process` (< [`Vehicle::random_processes`]) on a random road at
    /// `speed` (m/s), at angular frequency `omega`: 1 where the process
    /// arrives first, `e^{−jωτ}` with `τ = (a + b)/V` exactly where it
    /// arrives a wheelbase later (the half car's rear end; a multi-wheel
    /// model's rear wheels with `road.wheelbase_delay`), 0 at the wheels
    /// other processes feed. The processes are independent, so spectra add.
    pub fn random_inputs(&self, speed: f64, omega: f64, process: usize, out: &mut [Complex64]) {
        let one = Complex64::new(1.0, 0.0);
        out[0] = one;
        if let Vehicle::Half2Dof(h) = self {
            let tau = (h.front_distance + h.rear_distance) / speed;
            out[1] = Complex64::from_polar(1.0, -omega * tau);
        }
        if let Some(w) = self.wheels() {
            let late = match w.delay(speed) {
                Some(tau) => Complex64::from_polar(1.0, -omega * tau),
                None => one,
            };
            for (c, o) in out.iter_mut().enumerate().take(w.count()) {
                *o = match w.source(c) {
                    (k, _) if k != process => Complex64::new(0.0, 0.0),
                    (_, true) => late,
                    (_, false) => one,
                };
            }
        }
    }

    /// The per-axle setup of a multi-wheel model.
    pub fn setup(&self) -> Option<&AxleSetup> {
        match self {
            Vehicle::Half4Dof(h) => Some(&h.setup),
            Vehicle::Full7Dof(f) => Some(&f.setup),
            _ => None,
        }
    }

    /// The per-axle setup of a multi-wheel model, for writing.
    pub fn setup_mut(&mut self) -> Option<&mut AxleSetup> {
        match self {
            Vehicle::Half4Dof(h) => Some(&mut h.setup),
            Vehicle::Full7Dof(f) => Some(&mut f.setup),
            _ => None,
        }
    }

    /// What the multi-wheel road realisation needs of this model, if it
    /// is a multi-wheel model.
    pub fn wheels(&self) -> Option<Wheels> {
        match self {
            Vehicle::Half4Dof(h) => Some(Wheels {
                full: false,
                wheelbase: h.front_distance + h.rear_distance,
                road: h.setup.road,
                warp: None,
            }),
            Vehicle::Full7Dof(f) => Some(Wheels {
                full: true,
                wheelbase: f.front_distance + f.rear_distance,
                road: f.setup.road,
                warp: Some(f.warp()),
            }),
            _ => None,
        }
    }
}
