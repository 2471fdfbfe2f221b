//! What the multi-wheel models (`half-4dof`, `full-7dof`) carry beside
//! their mechanical parameters: the per-axle actuator overrides
//! (`[actuator.front]`, `[actuator.rear]`), how the random road reaches
//! the wheels (`road.tracks`, `road.wheelbase_delay`, `road.pade_order`)
//! and the seat point (`outputs.seat`).
//!
//! These live with the model (not with the road or the actuator) so that a
//! design point stays one `Copy` value and the quarter-car types need not
//! know about axles.

use crate::actuator::Actuator;

/// Per-axle actuator keys that override `[actuator]`: NaN means "inherit
/// the `[actuator]` value". Units as [`Actuator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorOverride {
    pub motor_constant: f64,
    pub coil_resistance: f64,
    pub load_resistance: f64,
    pub skyhook_gain: f64,
    pub damping_multiplier: f64,
    pub dynamic_load_rating: f64,
    pub lead: f64,
    pub preload: f64,
}

/// The actuator keys an axle may override, as `[actuator.front]` spells them.
pub const ACTUATOR_KEYS: [&str; 8] = [
    "motor_constant",
    "coil_resistance",
    "load_resistance",
    "skyhook_gain",
    "damping_multiplier",
    "dynamic_load_rating",
    "lead",
    "preload",
];

impl Default for ActuatorOverride {
    /// Nothing overridden.
    fn default() -> Self {
        ActuatorOverride {
            motor_constant: f64::NAN,
            coil_resistance: f64::NAN,
            load_resistance: f64::NAN,
            skyhook_gain: f64::NAN,
            damping_multiplier: f64::NAN,
            dynamic_load_rating: f64::NAN,
            lead: f64::NAN,
            preload: f64::NAN,
        }
    }
}

impl ActuatorOverride {
    /// The field named `key` (one of [`ACTUATOR_KEYS`]).
    pub fn field_mut(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "motor_constant" => &mut self.motor_constant,
            "coil_resistance" => &mut self.coil_resistance,
            "load_resistance" => &mut self.load_resistance,
            "skyhook_gain" => &mut self.skyhook_gain,
            "damping_multiplier" => &mut self.damping_multiplier,
            "dynamic_load_rating" => &mut self.dynamic_load_rating,
            "lead" => &mut self.lead,
            "preload" => &mut self.preload,
            _ => return None,
        })
    }

    /// Whether the key `key` is overridden.
    pub fn overrides(&self, key: &str) -> bool {
        let mut o = *self;
        o.field_mut(key).is_some_and(|v| !v.is_nan())
    }

    /// `base` with the overridden keys replaced.
    pub fn apply(&self, base: &Actuator) -> Actuator {
        let pick = |o: f64, b: f64| if o.is_nan() { b } else { o };
        Actuator {
            motor_constant: pick(self.motor_constant, base.motor_constant),
            coil_resistance: pick(self.coil_resistance, base.coil_resistance),
            load_resistance: pick(self.load_resistance, base.load_resistance),
            skyhook_gain: pick(self.skyhook_gain, base.skyhook_gain),
            damping_multiplier: pick(self.damping_multiplier, base.damping_multiplier),
            dynamic_load_rating: pick(self.dynamic_load_rating, base.dynamic_load_rating),
            lead: pick(self.lead, base.lead),
            preload: pick(self.preload, base.preload),
        }
    }
}

/// How left and right tracks of a random road are related.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tracks {
    /// Left and right tracks are independent realisations of the same
    /// spectrum (`"independent"`, the default).
    #[default]
    Independent,
    /// Left equals right on each axle (`"identical"`).
    Identical,
}

impl Tracks {
    /// The study-file name.
    pub fn name(self) -> &'static str {
        match self {
            Tracks::Independent => "independent",
            Tracks::Identical => "identical",
        }
    }

    /// The variant named `name`.
    pub fn from_name(name: &str) -> Option<Tracks> {
        [Tracks::Independent, Tracks::Identical]
            .into_iter()
            .find(|t| t.name() == name)
    }
}

/// Default `road.pade_order` when the study gives none.
pub const DEFAULT_PADE_ORDER: usize = 6;

/// Largest `road.pade_order`.
pub const MAX_PADE_ORDER: usize = 12;

/// How a random road reaches the wheels of a multi-wheel model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelRoad {
    /// `road.tracks`.
    pub tracks: Tracks,
    /// `road.wheelbase_delay`: the rear wheels see the front's track
    /// `τ = (a + b)/V` later.
    pub wheelbase_delay: bool,
    /// `road.pade_order`: order N of the diagonal [N/N] Padé approximant
    /// of the delay in covariance computations.
    pub pade_order: usize,
}

impl Default for WheelRoad {
    fn default() -> Self {
        WheelRoad {
            tracks: Tracks::Independent,
            wheelbase_delay: true,
            pade_order: DEFAULT_PADE_ORDER,
        }
    }
}

/// Everything a multi-wheel model carries besides its mechanics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxleSetup {
    /// `[actuator.front]`.
    pub front: ActuatorOverride,
    /// `[actuator.rear]`.
    pub rear: ActuatorOverride,
    /// The multi-wheel road keys of `[road]`.
    pub road: WheelRoad,
    /// `outputs.seat = [p_x, p_y]`, m from the CG (x forward, y left).
    pub seat: [f64; 2],
}

impl Default for AxleSetup {
    fn default() -> Self {
        AxleSetup {
            front: ActuatorOverride::default(),
            rear: ActuatorOverride::default(),
            road: WheelRoad::default(),
            seat: [0.0, 0.0],
        }
    }
}

impl AxleSetup {
    /// The front and rear actuators built from `base` (`[actuator]`).
    pub fn actuators(&self, base: &Actuator) -> (Actuator, Actuator) {
        (self.front.apply(base), self.rear.apply(base))
    }

    /// Why the per-axle actuators are not physical, if they are not (the
    /// message names the axle).
    pub fn actuator_invalidity(&self, base: &Actuator) -> Option<String> {
        let (f, r) = self.actuators(base);
        for (axle, a) in [("front", f), ("rear", r)] {
            if let Some(why) = a.invalidity() {
                return Some(format!("[actuator.{axle}] (with [actuator]): {why}"));
            }
        }
        None
    }

    /// The axle (`"front"` or `"rear"`) whose override sets `key`, if any.
    pub fn overriding_axle(&self, key: &str) -> Option<&'static str> {
        if self.front.overrides(key) {
            Some("front")
        } else if self.rear.overrides(key) {
            Some("rear")
        } else {
            None
        }
    }
}
