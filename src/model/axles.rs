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

/// `road.pade_order` when the study gives none: the order follows the
/// delay ([`pade_order_for`]).
pub const AUTO_PADE_ORDER: usize = 0;

/// Largest `road.pade_order`.
pub const MAX_PADE_ORDER: usize = 20;

/// Longest wheelbase delay τ (s) for which the automatic order is verified
/// to reach 1e-3 on every output (tests/full7dof.rs: the paper's car down
/// to 4 m/s, τ = 0.66 s, at order 20).
pub const MAX_AUTO_DELAY: f64 = 0.66;

/// The Padé order used for a delay of `tau` s when the study gives none:
/// the even order at or above `3.4 + 24 τ/s`. Measured against quadrature
/// with the exact delay (tests/full7dof.rs, the paper's car with every
/// feature on), the worst relative error over every output is 5.1e-5 at
/// order 6 and τ = 0.088 s (30 m/s), 3.4e-4 at order 8 and 0.176 s
/// (15 m/s) but 2.2e-3 at order 8 and 0.22 s (12 m/s), 4.3e-4 at order
/// 10 and 0.264 s (10 m/s), 2.3e-4 at order 16 and 0.528 s (5 m/s) and
/// 7.7e-5 at order 20 and 0.66 s (4 m/s); the error grows like τ^(2N+1),
/// and this rule keeps it below 1e-3 with a margin (odd orders are no
/// better than the even order below them).
pub fn pade_order_for(tau: f64) -> usize {
    let n = (3.4 + 24.0 * tau).ceil() as usize;
    (n + n % 2).clamp(2, MAX_PADE_ORDER)
}

/// How a random road reaches the wheels of a multi-wheel model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelRoad {
    /// `road.tracks`.
    pub tracks: Tracks,
    /// `road.wheelbase_delay`: the rear wheels see the front's track
    /// `τ = (a + b)/V` later.
    pub wheelbase_delay: bool,
    /// `road.pade_order`: order N of the diagonal [N/N] Padé approximant
    /// of the delay in covariance computations ([`AUTO_PADE_ORDER`]: from
    /// the delay, [`pade_order_for`]).
    pub pade_order: usize,
}

impl WheelRoad {
    /// The Padé order for a delay of `tau` s.
    pub fn order_for(&self, tau: f64) -> usize {
        if self.pade_order == AUTO_PADE_ORDER {
            pade_order_for(tau)
        } else {
            self.pade_order
        }
    }
}

impl Default for WheelRoad {
    fn default() -> Self {
        WheelRoad {
            tracks: Tracks::Independent,
            wheelbase_delay: true,
            pade_order: AUTO_PADE_ORDER,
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
    pub fn actuator_invalidity(&self, base: &Actuator) -> Option<(&'static str, String)> {
        let (f, r) = self.actuators(base);
        [("front", f), ("rear", r)]
            .into_iter()
            .find_map(|(axle, a)| Some((axle, a.invalidity()?)))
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
