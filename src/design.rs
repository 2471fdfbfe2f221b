//! One design point: vehicle, actuator and road, addressable by the dotted
//! parameter paths that study grids use (`"actuator.load_resistance"`, ...).

use crate::actuator::Actuator;
use crate::model::quarter::QuarterCar;
use crate::response::{harmonic_response, random_response, Evaluation, Evaluator};
use crate::road::{gq_n0_from_power_law, FilterFit, HarmonicRoad, RandomRoad};
use crate::weighting::wk_filter;

/// How the level of a random road is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadLevel {
    /// `G_q(n0)`, m³ (ISO 8608 form).
    GqN0(f64),
    /// Wong's `C_sp`, m³: the PSD at n = 1 cycle/m (power-law form).
    PowerLaw(f64),
}

/// The road a design point is evaluated on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadSpec {
    Random {
        level: RoadLevel,
        /// Waviness w (N), –.
        waviness: f64,
        /// Speed, m/s.
        speed: f64,
        /// Low-frequency cut-off, cycles/m (0 = none).
        cutoff: f64,
        fit: FilterFit,
    },
    Harmonic(HarmonicRoad),
}

impl RoadSpec {
    /// The random road this spec describes, if it is one.
    pub fn random_road(&self) -> Option<RandomRoad> {
        match *self {
            RoadSpec::Random {
                level,
                waviness,
                speed,
                cutoff,
                fit,
            } => Some(RandomRoad {
                gq_n0: match level {
                    RoadLevel::GqN0(g) => g,
                    RoadLevel::PowerLaw(c) => gq_n0_from_power_law(c, waviness),
                },
                waviness,
                speed,
                cutoff,
                fit,
            }),
            RoadSpec::Harmonic(_) => None,
        }
    }

    fn invalidity(&self) -> Option<String> {
        match *self {
            RoadSpec::Random {
                level,
                waviness,
                speed,
                cutoff,
                fit,
            } => {
                let lv = match level {
                    RoadLevel::GqN0(g) | RoadLevel::PowerLaw(g) => g,
                };
                if !(lv.is_finite() && lv >= 0.0) {
                    Some("road level must be >= 0".into())
                } else if !(waviness > 1.0 && waviness < 3.0) {
                    Some("road.waviness must lie in (1, 3)".into())
                } else if !(speed.is_finite() && speed > 0.0) {
                    Some("road.speed must be > 0".into())
                } else if !(cutoff.is_finite() && cutoff >= 0.0) {
                    Some("road.cutoff must be >= 0".into())
                } else if fit.band[0].is_nan()
                    || fit.band[0] <= 0.0
                    || fit.band[1].is_nan()
                    || fit.band[1] <= fit.band[0]
                {
                    Some("road.band must be [lo, hi] with 0 < lo < hi".into())
                } else if fit.sections_per_decade.is_nan() || fit.sections_per_decade <= 0.0 {
                    Some("road.sections_per_decade must be > 0".into())
                } else {
                    None
                }
            }
            RoadSpec::Harmonic(h) => {
                if !(h.amplitude.is_finite() && h.amplitude >= 0.0) {
                    Some("road.amplitude must be >= 0".into())
                } else if !(h.frequency.is_finite() && h.frequency > 0.0) {
                    Some("road.frequency must be > 0".into())
                } else {
                    None
                }
            }
        }
    }
}

/// A complete design point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    pub vehicle: QuarterCar,
    pub actuator: Actuator,
    pub road: RoadSpec,
}

/// Every scalar parameter path a grid may sweep, with its unit.
pub const PARAMETERS: [(&str, &str); 19] = [
    ("vehicle.sprung_mass", "kg"),
    ("vehicle.unsprung_mass", "kg"),
    ("vehicle.suspension_stiffness", "N/m"),
    ("vehicle.tire_stiffness", "N/m"),
    ("vehicle.tire_damping", "N s/m"),
    ("vehicle.passive_damping", "N s/m"),
    ("actuator.motor_constant", "N/A"),
    ("actuator.coil_resistance", "ohm"),
    ("actuator.load_resistance", "ohm"),
    ("actuator.skyhook_gain", "N s/m"),
    ("actuator.damping_multiplier", "-"),
    ("road.gq_n0", "m^3"),
    ("road.roughness", "m^3"),
    ("road.waviness", "-"),
    ("road.speed", "m/s"),
    ("road.cutoff", "cycles/m"),
    ("road.sections_per_decade", "1/decade"),
    ("road.amplitude", "m"),
    ("road.frequency", "Hz"),
];

impl Design {
    /// Why this point is not physical, if it is not.
    pub fn invalidity(&self) -> Option<String> {
        self.vehicle
            .invalidity()
            .or_else(|| self.actuator.invalidity())
            .or_else(|| self.road.invalidity())
    }

    /// Evaluates the point: stationary random-road statistics or the
    /// harmonic steady state. Never panics on unphysical parameters.
    pub fn evaluate(&self) -> Evaluation {
        self.evaluate_with(&mut Evaluator::new())
    }

    /// [`Design::evaluate`] with a reusable per-thread [`Evaluator`]: the
    /// structured covariance kernel, allocation-free once warm.
    pub fn evaluate_with(&self, ev: &mut Evaluator) -> Evaluation {
        if let Some(reason) = self.invalidity() {
            return Evaluation::Invalid(reason);
        }
        self.vehicle
            .state_space_into(&self.actuator, ev.system_mut());
        match self.road {
            RoadSpec::Harmonic(h) => ev.harmonic_response(&h),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                ev.random_response(&road)
            }
        }
    }

    /// The same outputs by the general route (one dense faer Lyapunov solve
    /// of the whole augmented system): the reference for the fast kernel.
    pub fn evaluate_reference(&self) -> Evaluation {
        if let Some(reason) = self.invalidity() {
            return Evaluation::Invalid(reason);
        }
        let system = self.vehicle.state_space(&self.actuator);
        let wk = wk_filter();
        match self.road {
            RoadSpec::Harmonic(h) => harmonic_response(&system, &h, Some(&wk)),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                random_response(&system, &road, Some(&wk))
            }
        }
    }

    /// A mutable reference to the parameter at `path`, if this design has it.
    fn parameter_mut(&mut self, path: &str) -> Option<&mut f64> {
        accessor(path)?(self)
    }

    /// Whether `path` names a parameter of this design.
    pub fn has_parameter(&self, path: &str) -> bool {
        let mut d = *self;
        d.parameter_mut(path).is_some()
    }

    /// Sets the parameter at `path`. Returns false if there is none.
    pub fn set(&mut self, path: &str, value: f64) -> bool {
        match self.parameter_mut(path) {
            Some(p) => {
                *p = value;
                true
            }
            None => false,
        }
    }

    /// The value of the parameter at `path`.
    pub fn get(&self, path: &str) -> Option<f64> {
        let mut d = *self;
        d.parameter_mut(path).map(|p| *p)
    }
}

/// A resolved parameter path: the parameter of a design, if the design has
/// it (`road.gq_n0` exists only on an ISO 8608-level random road, ...).
/// Resolving once lets the sweep set grid values without matching strings.
pub type Accessor = fn(&mut Design) -> Option<&mut f64>;

/// The accessor of the parameter at `path` (one of [`PARAMETERS`]).
pub fn accessor(path: &str) -> Option<Accessor> {
    // The expected type gives each closure the higher-ranked signature.
    fn of(f: Accessor) -> Accessor {
        f
    }
    Some(match path {
        "vehicle.sprung_mass" => of(|d| Some(&mut d.vehicle.sprung_mass)),
        "vehicle.unsprung_mass" => of(|d| Some(&mut d.vehicle.unsprung_mass)),
        "vehicle.suspension_stiffness" => of(|d| Some(&mut d.vehicle.suspension_stiffness)),
        "vehicle.tire_stiffness" => of(|d| Some(&mut d.vehicle.tire_stiffness)),
        "vehicle.tire_damping" => of(|d| Some(&mut d.vehicle.tire_damping)),
        "vehicle.passive_damping" => of(|d| Some(&mut d.vehicle.passive_damping)),
        "actuator.motor_constant" => of(|d| Some(&mut d.actuator.motor_constant)),
        "actuator.coil_resistance" => of(|d| Some(&mut d.actuator.coil_resistance)),
        "actuator.load_resistance" => of(|d| Some(&mut d.actuator.load_resistance)),
        "actuator.skyhook_gain" => of(|d| Some(&mut d.actuator.skyhook_gain)),
        "actuator.damping_multiplier" => of(|d| Some(&mut d.actuator.damping_multiplier)),
        "road.gq_n0" => of(|d| match &mut d.road {
            RoadSpec::Random {
                level: RoadLevel::GqN0(g),
                ..
            } => Some(g),
            _ => None,
        }),
        "road.roughness" => of(|d| match &mut d.road {
            RoadSpec::Random {
                level: RoadLevel::PowerLaw(c),
                ..
            } => Some(c),
            _ => None,
        }),
        "road.waviness" => of(|d| match &mut d.road {
            RoadSpec::Random { waviness, .. } => Some(waviness),
            _ => None,
        }),
        "road.speed" => of(|d| match &mut d.road {
            RoadSpec::Random { speed, .. } => Some(speed),
            _ => None,
        }),
        "road.cutoff" => of(|d| match &mut d.road {
            RoadSpec::Random { cutoff, .. } => Some(cutoff),
            _ => None,
        }),
        "road.sections_per_decade" => of(|d| match &mut d.road {
            RoadSpec::Random { fit, .. } => Some(&mut fit.sections_per_decade),
            _ => None,
        }),
        "road.amplitude" => of(|d| match &mut d.road {
            RoadSpec::Harmonic(h) => Some(&mut h.amplitude),
            _ => None,
        }),
        "road.frequency" => of(|d| match &mut d.road {
            RoadSpec::Harmonic(h) => Some(&mut h.frequency),
            _ => None,
        }),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_parameter_has_an_accessor_and_nothing_else_does() {
        for (path, _) in PARAMETERS {
            assert!(accessor(path).is_some(), "{path}");
        }
        assert!(accessor("vehicle.mass").is_none());
        assert!(accessor("road.speed ").is_none());
    }

    #[test]
    fn accessors_reach_the_field_they_name() {
        let mut d = crate::bench::paper_design(2.0);
        assert!(d.set("actuator.load_resistance", 12.5));
        assert_eq!(d.actuator.load_resistance, 12.5);
        assert!(d.set("road.speed", 7.0));
        assert!(matches!(d.road, RoadSpec::Random { speed, .. } if speed == 7.0));
        // A power-law level is not an ISO 8608 level, a random road has no amplitude.
        assert!(!d.set("road.roughness", 1e-6));
        assert!(!d.set("road.amplitude", 0.01));
        assert_eq!(d.get("vehicle.sprung_mass"), Some(280.0));
    }
}
