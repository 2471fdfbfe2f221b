//! One design point: vehicle, actuator and road, addressable by the dotted
//! parameter paths that study grids use (`"actuator.load_resistance"`, ...).
//!
//! [`Design`] and its checks live here; in submodules the road spec
//! ([`RoadSpec`]), the error ([`DesignError`]), the parameter paths and grid
//! setters ([`PARAMETERS`], [`Setters`]), and the choice of evaluation route
//! ([`Design::evaluate_with`]).

mod error;
mod parameters;
mod road_spec;
mod route;

pub use error::DesignError;
pub use parameters::{Parts, Setters, PARAMETERS};
pub use road_spec::{
    fit_invalidity, out_of_range, RoadLevel, RoadSpec, BAND_LIMITS, MAX_CUTOFF, MAX_ROAD_SECTIONS,
    MAX_SECTIONS_PER_DECADE, SPEED_RANGE,
};
pub use route::{stiffness_ratio, MAX_FAST_STIFFNESS_RATIO};

use crate::actuator::Actuator;
use crate::model::Vehicle;
use parameters::accessor;

/// A complete, valid design point: vehicle, actuator and road whose
/// parameters are all physical (every constructor checks; there is no
/// other way to build one), so evaluating it needs no further checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    vehicle: Vehicle,
    actuator: Actuator,
    road: RoadSpec,
}

impl Design {
    /// A design from its parts, if every parameter is physical and the
    /// road's mode applies to the model.
    pub fn new(
        vehicle: impl Into<Vehicle>,
        actuator: Actuator,
        road: RoadSpec,
    ) -> Result<Design, DesignError> {
        let d = Design {
            vehicle: vehicle.into(),
            actuator,
            road,
        };
        d.check(Parts::ALL)?;
        Ok(d)
    }

    /// The vehicle model and its parameters.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The actuator at every suspension.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// The road.
    pub fn road(&self) -> &RoadSpec {
        &self.road
    }

    /// This design with another vehicle (checked).
    pub fn with_vehicle(&self, vehicle: impl Into<Vehicle>) -> Result<Design, DesignError> {
        Design::new(vehicle, self.actuator, self.road)
    }

    /// This design with another actuator (only the actuator is checked
    /// again).
    pub fn with_actuator(&self, actuator: Actuator) -> Result<Design, DesignError> {
        let d = Design { actuator, ..*self };
        d.check(Parts::of("actuator."))?;
        Ok(d)
    }

    /// This design with another road (checked).
    pub fn with_road(&self, road: RoadSpec) -> Result<Design, DesignError> {
        Design::new(self.vehicle, self.actuator, road)
    }

    /// This design with the parameter at `path` set to `value` (checked).
    /// Allocation-free unless it fails.
    pub fn with(&self, path: &str, value: f64) -> Result<Design, DesignError> {
        let mut d = *self;
        let unknown = || DesignError::UnknownParameter(path.to_string());
        *accessor(path).ok_or_else(unknown)?(&mut d).ok_or_else(unknown)? = value;
        d.check(Parts::of(path))?;
        Ok(d)
    }

    /// The checks of `parts`, and the mode check if the vehicle or road
    /// changed.
    fn check(&self, parts: Parts) -> Result<(), DesignError> {
        if parts.vehicle {
            if let Some(why) = self.vehicle.invalidity() {
                return Err(DesignError::Vehicle(why));
            }
        }
        if parts.actuator {
            if let Some(why) = self.actuator.invalidity() {
                return Err(DesignError::Actuator(why));
            }
        }
        if parts.actuator || parts.vehicle {
            // Per-axle overrides (half-4dof, full-7dof) merged with [actuator].
            let axles = self.vehicle.setup();
            if let Some((axle, reason)) = axles.and_then(|s| s.actuator_invalidity(&self.actuator))
            {
                return Err(DesignError::AxleActuator { axle, reason });
            }
        }
        if parts.road {
            if let Some(why) = self.road.invalidity() {
                return Err(DesignError::Road(why));
            }
        }
        if parts.vehicle || parts.road {
            if let Some(why) = self.mode_refusal() {
                return Err(DesignError::Mode(why));
            }
            if let (Some(wheels), Some(road)) = (self.vehicle.wheels(), self.road.random_road()) {
                if let Some(why) = crate::model::wheels::warp_refusal(&wheels, &road) {
                    return Err(DesignError::Warp(why));
                }
                if let Some(why) = crate::model::wheels::delay_refusal(&wheels, &road) {
                    return Err(DesignError::Delay(why));
                }
            }
        }
        Ok(())
    }

    /// Why the harmonic road's mode does not apply to this model, if not.
    fn mode_refusal(&self) -> Option<String> {
        let RoadSpec::Harmonic(h) = self.road else {
            return None;
        };
        let modes = self.vehicle.modes();
        (!modes.contains(&h.mode)).then(|| {
            let names: Vec<&str> = modes.iter().map(|m| m.name()).collect();
            format!(
                "road.mode \"{}\" does not apply to model \"{}\" (its modes: {}); \"pitch\" and \"roll\" need model \"half-2dof\"",
                h.mode.name(),
                self.vehicle.name(),
                names.join(", ")
            )
        })
    }

    /// Why this design has no stationary random-road response of finite
    /// variance, if it has none (models whose outputs read the road velocity
    /// directly): a message naming the cause and the remedies.
    pub fn random_road_refusal(&self) -> Option<String> {
        if !matches!(self.road, RoadSpec::Random { .. }) {
            return None;
        }
        if self.vehicle.wheels().is_some() {
            // Tires filter the road; its warp was checked when the design
            // was built (DesignError::Warp).
            return None;
        }
        let system = self.vehicle.state_space(&self.actuator);
        system.has_feedthrough().then(|| {
            format!(
                "model \"{}\" on a random road: the road velocity acts on the body directly through the springs and actuators (direct feedthrough; no unsprung mass and tire filter it), so acceleration, force and power have infinite variance on a road whose velocity spectrum does not fall off (every waviness below 3); use kind = \"harmonic\", or band-limited inputs with `regenopt schedule`",
                self.vehicle.name()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_design_with_an_unphysical_part_can_be_built() {
        let d = crate::bench::paper_design(2.0);
        let e = d.with("actuator.load_resistance", -1.0).unwrap_err();
        assert!(matches!(e, DesignError::Actuator(_)), "{e:?}");
        let e = d.with("vehicle.sprung_mass", 0.0).unwrap_err();
        assert!(matches!(e, DesignError::Vehicle(_)), "{e:?}");
        let e = d.with("road.speed", 1e-310).unwrap_err();
        assert!(e.to_string().contains("road.speed"), "{e}");
        let bad = Actuator {
            motor_constant: 0.0,
            ..*d.actuator()
        };
        assert!(d.with_actuator(bad).is_err());
        assert!(Design::new(*d.vehicle(), bad, *d.road()).is_err());
        // Grid setters check only what they touch, and catch it there.
        let setters = Setters::new(["actuator.load_resistance", "road.speed"]);
        assert!(setters.apply(&d, |k| [10.0, 20.0][k]).is_ok());
        assert!(setters.apply(&d, |k| [10.0, 0.0][k]).is_err());
        assert!(setters.apply(&d, |k| [-10.0, 20.0][k]).is_err());
        // In place: set, and left as it was by a failed check.
        let mut e = d;
        setters.set(&mut e, |k| [10.0, 20.0][k]).unwrap();
        assert_eq!(e, setters.apply(&d, |k| [10.0, 20.0][k]).unwrap());
        let before = e;
        assert!(setters.set(&mut e, |k| [12.0, 0.0][k]).is_err());
        assert_eq!(e, before);
        // A path given twice gets its first value back.
        let twice = Setters::new(["actuator.load_resistance", "actuator.load_resistance"]);
        assert!(twice.set(&mut e, |k| [13.0, -1.0][k]).is_err());
        assert_eq!(e, before);
    }
}
