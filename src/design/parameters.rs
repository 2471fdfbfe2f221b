//! The dotted parameter paths of a design (`"actuator.load_resistance"`,
//! ...): their list and units, the accessors that resolve them, and the
//! grid setters that apply values through them.

use super::{Design, DesignError, RoadLevel, RoadSpec};
use crate::model::Vehicle;

/// The parts of a design a set of parameter paths touches: the checks a
/// change of them needs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Parts {
    pub vehicle: bool,
    pub actuator: bool,
    pub road: bool,
}

impl Parts {
    /// Every part.
    pub const ALL: Parts = Parts {
        vehicle: true,
        actuator: true,
        road: true,
    };

    /// The part the dotted parameter `path` belongs to.
    pub fn of(path: &str) -> Parts {
        Parts {
            vehicle: path.starts_with("vehicle."),
            actuator: path.starts_with("actuator."),
            road: path.starts_with("road."),
        }
    }

    /// Both sets of parts.
    pub fn union(self, o: Parts) -> Parts {
        Parts {
            vehicle: self.vehicle || o.vehicle,
            actuator: self.actuator || o.actuator,
            road: self.road || o.road,
        }
    }
}

/// Parameter setters resolved once for a list of dotted paths (a study's
/// grid axes): applying values needs no string matching, and only the parts
/// the paths touch are checked again.
#[derive(Debug, Clone)]
pub struct Setters {
    accessors: Vec<Option<Accessor>>,
    parts: Parts,
}

impl Setters {
    /// Setters of `paths` (a path this crate does not know sets nothing).
    pub fn new<'a>(paths: impl IntoIterator<Item = &'a str>) -> Setters {
        let mut parts = Parts::default();
        let accessors = paths
            .into_iter()
            .map(|p| {
                parts = parts.union(Parts::of(p));
                accessor(p)
            })
            .collect();
        Setters { accessors, parts }
    }

    /// `base` with path `k` set to `value(k)` for every path (a path the
    /// design lacks is skipped), checked where it changed.
    pub fn apply(
        &self,
        base: &Design,
        value: impl Fn(usize) -> f64,
    ) -> Result<Design, DesignError> {
        let mut d = *base;
        self.set(&mut d, value)?;
        Ok(d)
    }

    /// [`Setters::apply`] in place: `design` with path `k` set to
    /// `value(k)`, checked where it changed. On an error `design` is left
    /// as it was. A sweep keeps one design per thread and sets it per
    /// point: a [`Design`] is a few hundred bytes, and copying it in and
    /// out of every point cost the quarter car's hot loop about 5 % of its
    /// instructions.
    pub fn set(
        &self,
        design: &mut Design,
        value: impl Fn(usize) -> f64,
    ) -> Result<(), DesignError> {
        // The previous values, to restore on a failed check (a grid has few
        // axes; more than `KEPT` fall back to a copy of the design).
        const KEPT: usize = 8;
        let mut kept = [0.0; KEPT];
        let backup = if self.accessors.len() > KEPT {
            Some(*design)
        } else {
            None
        };
        for (k, access) in self.accessors.iter().enumerate() {
            if let Some(p) = access.and_then(|f| f(design)) {
                if k < KEPT {
                    kept[k] = *p;
                }
                *p = value(k);
            }
        }
        let Err(why) = design.check(self.parts) else {
            return Ok(());
        };
        match backup {
            Some(d) => *design = d,
            None => {
                // In reverse, so that a path set twice gets its first value.
                for (k, access) in self.accessors.iter().enumerate().rev() {
                    if let Some(p) = access.and_then(|f| f(design)) {
                        *p = kept[k];
                    }
                }
            }
        }
        Err(why)
    }
}

/// Every scalar parameter path a grid may sweep, with its unit (each
/// model and road kind has a subset: [`Design::has_parameter`]).
pub const PARAMETERS: [(&str, &str); 61] = [
    ("vehicle.sprung_mass", "kg"),
    ("vehicle.unsprung_mass", "kg"),
    ("vehicle.suspension_stiffness", "N/m"),
    ("vehicle.tire_stiffness", "N/m"),
    ("vehicle.tire_damping", "N s/m"),
    ("vehicle.passive_damping", "N s/m"),
    ("vehicle.body_mass", "kg"),
    ("vehicle.inertia", "kg m^2"),
    ("vehicle.front_distance", "m"),
    ("vehicle.rear_distance", "m"),
    ("vehicle.front_stiffness", "N/m"),
    ("vehicle.rear_stiffness", "N/m"),
    ("vehicle.front_passive_damping", "N s/m"),
    ("vehicle.rear_passive_damping", "N s/m"),
    ("vehicle.mass", "kg"),
    ("vehicle.stiffness", "N/m"),
    ("vehicle.rectifier_efficiency", "-"),
    ("actuator.motor_constant", "N/A"),
    ("actuator.coil_resistance", "ohm"),
    ("actuator.load_resistance", "ohm"),
    ("actuator.skyhook_gain", "N s/m"),
    ("actuator.damping_multiplier", "-"),
    ("actuator.dynamic_load_rating", "N"),
    ("actuator.lead", "m"),
    ("actuator.preload", "N"),
    ("road.gq_n0", "m^3"),
    ("road.roughness", "m^3"),
    ("road.waviness", "-"),
    ("road.speed", "m/s"),
    ("road.cutoff", "cycles/m"),
    ("road.sections_per_decade", "1/decade"),
    ("road.amplitude", "m"),
    ("road.frequency", "Hz"),
    ("vehicle.pitch_inertia", "kg m^2"),
    ("vehicle.roll_inertia", "kg m^2"),
    ("vehicle.front_track", "m"),
    ("vehicle.rear_track", "m"),
    ("vehicle.front_unsprung_mass", "kg"),
    ("vehicle.rear_unsprung_mass", "kg"),
    ("vehicle.front_suspension_stiffness", "N/m"),
    ("vehicle.rear_suspension_stiffness", "N/m"),
    ("vehicle.front_tire_stiffness", "N/m"),
    ("vehicle.rear_tire_stiffness", "N/m"),
    ("vehicle.front_antiroll_stiffness", "N/m"),
    ("vehicle.rear_antiroll_stiffness", "N/m"),
    ("actuator.front.motor_constant", "N/A"),
    ("actuator.front.coil_resistance", "ohm"),
    ("actuator.front.load_resistance", "ohm"),
    ("actuator.front.skyhook_gain", "N s/m"),
    ("actuator.front.damping_multiplier", "-"),
    ("actuator.front.dynamic_load_rating", "N"),
    ("actuator.front.lead", "m"),
    ("actuator.front.preload", "N"),
    ("actuator.rear.motor_constant", "N/A"),
    ("actuator.rear.coil_resistance", "ohm"),
    ("actuator.rear.load_resistance", "ohm"),
    ("actuator.rear.skyhook_gain", "N s/m"),
    ("actuator.rear.damping_multiplier", "-"),
    ("actuator.rear.dynamic_load_rating", "N"),
    ("actuator.rear.lead", "m"),
    ("actuator.rear.preload", "N"),
];

impl Design {
    /// A mutable reference to the parameter at `path`, if this design has it.
    fn parameter_mut(&mut self, path: &str) -> Option<&mut f64> {
        accessor(path)?(self)
    }

    /// Whether `path` names a parameter of this design.
    pub fn has_parameter(&self, path: &str) -> bool {
        let mut d = *self;
        d.parameter_mut(path).is_some()
    }

    /// The value of the parameter at `path`.
    /// A per-axle actuator key (`actuator.front.K`) that is not
    /// overridden has the value of `actuator.K`.
    pub fn get(&self, path: &str) -> Option<f64> {
        let mut d = *self;
        let v = d.parameter_mut(path).map(|p| *p)?;
        if v.is_nan() {
            let base = path
                .strip_prefix("actuator.front.")
                .or_else(|| path.strip_prefix("actuator.rear."));
            if let Some(key) = base {
                return self.get(&format!("actuator.{key}"));
            }
        }
        Some(v)
    }
}

/// A resolved parameter path: the parameter of a design, if the design has
/// it (`road.gq_n0` exists only on an ISO 8608-level random road, ...).
/// Resolving once lets the sweep set grid values without matching strings.
type Accessor = fn(&mut Design) -> Option<&mut f64>;

fn quarter(d: &mut Design) -> Option<&mut crate::model::quarter::QuarterCar> {
    match &mut d.vehicle {
        Vehicle::Quarter(q) => Some(q),
        _ => None,
    }
}

fn half(d: &mut Design) -> Option<&mut crate::model::half2dof::HalfCar2> {
    match &mut d.vehicle {
        Vehicle::Half2Dof(h) => Some(h),
        _ => None,
    }
}

fn full7(d: &mut Design) -> Option<&mut crate::model::full7dof::FullCar7> {
    match &mut d.vehicle {
        Vehicle::Full7Dof(f) => Some(f),
        _ => None,
    }
}

/// The field of a per-axle parameter of the multi-wheel models: the same
/// name in both (`front_distance`, ...).
macro_rules! axle_field {
    ($d:expr, $field:ident $(, $pat:pat => $e:expr)*) => {
        match &mut $d.vehicle {
            $($pat => $e,)*
            Vehicle::Half4Dof(h) => Some(&mut h.$field),
            Vehicle::Full7Dof(f) => Some(&mut f.$field),
            _ => None,
        }
    };
}

/// The per-axle actuator override `axle.key` of a multi-wheel model.
fn axle_actuator<'a>(d: &'a mut Design, rear: bool, key: &str) -> Option<&'a mut f64> {
    let setup = d.vehicle.setup_mut()?;
    let o = if rear {
        &mut setup.rear
    } else {
        &mut setup.front
    };
    o.field_mut(key)
}

fn rig(d: &mut Design) -> Option<&mut crate::model::rig::Rig> {
    match &mut d.vehicle {
        Vehicle::Rig(r) => Some(r),
        _ => None,
    }
}

/// The accessor of the parameter at `path` (one of [`PARAMETERS`]).
pub(super) fn accessor(path: &str) -> Option<Accessor> {
    // The expected type gives each closure the higher-ranked signature.
    fn of(f: Accessor) -> Accessor {
        f
    }
    Some(match path {
        "vehicle.sprung_mass" => of(|d| quarter(d).map(|q| &mut q.sprung_mass)),
        "vehicle.unsprung_mass" => of(|d| quarter(d).map(|q| &mut q.unsprung_mass)),
        "vehicle.suspension_stiffness" => of(|d| quarter(d).map(|q| &mut q.suspension_stiffness)),
        "vehicle.tire_stiffness" => of(|d| quarter(d).map(|q| &mut q.tire_stiffness)),
        "vehicle.tire_damping" => {
            of(|d| axle_field!(d, tire_damping, Vehicle::Quarter(q) => Some(&mut q.tire_damping)))
        }
        "vehicle.passive_damping" => of(|d| match &mut d.vehicle {
            Vehicle::Quarter(q) => Some(&mut q.passive_damping),
            Vehicle::Rig(r) => Some(&mut r.passive_damping),
            _ => None,
        }),
        "vehicle.body_mass" => {
            of(|d| axle_field!(d, body_mass, Vehicle::Half2Dof(h) => Some(&mut h.body_mass)))
        }
        "vehicle.inertia" => of(|d| match &mut d.vehicle {
            Vehicle::Half2Dof(h) => Some(&mut h.inertia),
            Vehicle::Half4Dof(h) => Some(&mut h.inertia),
            _ => None,
        }),
        "vehicle.front_distance" => of(
            |d| axle_field!(d, front_distance, Vehicle::Half2Dof(h) => Some(&mut h.front_distance)),
        ),
        "vehicle.rear_distance" => of(
            |d| axle_field!(d, rear_distance, Vehicle::Half2Dof(h) => Some(&mut h.rear_distance)),
        ),
        "vehicle.front_stiffness" => of(|d| half(d).map(|h| &mut h.front_stiffness)),
        "vehicle.rear_stiffness" => of(|d| half(d).map(|h| &mut h.rear_stiffness)),
        "vehicle.front_passive_damping" => of(
            |d| axle_field!(d, front_passive_damping, Vehicle::Half2Dof(h) => Some(&mut h.front_passive_damping)),
        ),
        "vehicle.rear_passive_damping" => of(
            |d| axle_field!(d, rear_passive_damping, Vehicle::Half2Dof(h) => Some(&mut h.rear_passive_damping)),
        ),
        "vehicle.pitch_inertia" => of(|d| full7(d).map(|f| &mut f.pitch_inertia)),
        "vehicle.roll_inertia" => of(|d| full7(d).map(|f| &mut f.roll_inertia)),
        "vehicle.front_track" => of(|d| full7(d).map(|f| &mut f.front_track)),
        "vehicle.rear_track" => of(|d| full7(d).map(|f| &mut f.rear_track)),
        "vehicle.front_antiroll_stiffness" => {
            of(|d| full7(d).map(|f| &mut f.front_antiroll_stiffness))
        }
        "vehicle.rear_antiroll_stiffness" => {
            of(|d| full7(d).map(|f| &mut f.rear_antiroll_stiffness))
        }
        "vehicle.front_unsprung_mass" => of(|d| axle_field!(d, front_unsprung_mass)),
        "vehicle.rear_unsprung_mass" => of(|d| axle_field!(d, rear_unsprung_mass)),
        "vehicle.front_suspension_stiffness" => of(|d| axle_field!(d, front_suspension_stiffness)),
        "vehicle.rear_suspension_stiffness" => of(|d| axle_field!(d, rear_suspension_stiffness)),
        "vehicle.front_tire_stiffness" => of(|d| axle_field!(d, front_tire_stiffness)),
        "vehicle.rear_tire_stiffness" => of(|d| axle_field!(d, rear_tire_stiffness)),
        "actuator.front.motor_constant" => of(|d| axle_actuator(d, false, "motor_constant")),
        "actuator.front.coil_resistance" => of(|d| axle_actuator(d, false, "coil_resistance")),
        "actuator.front.load_resistance" => of(|d| axle_actuator(d, false, "load_resistance")),
        "actuator.front.skyhook_gain" => of(|d| axle_actuator(d, false, "skyhook_gain")),
        "actuator.front.damping_multiplier" => {
            of(|d| axle_actuator(d, false, "damping_multiplier"))
        }
        "actuator.front.dynamic_load_rating" => {
            of(|d| axle_actuator(d, false, "dynamic_load_rating"))
        }
        "actuator.front.lead" => of(|d| axle_actuator(d, false, "lead")),
        "actuator.front.preload" => of(|d| axle_actuator(d, false, "preload")),
        "actuator.rear.motor_constant" => of(|d| axle_actuator(d, true, "motor_constant")),
        "actuator.rear.coil_resistance" => of(|d| axle_actuator(d, true, "coil_resistance")),
        "actuator.rear.load_resistance" => of(|d| axle_actuator(d, true, "load_resistance")),
        "actuator.rear.skyhook_gain" => of(|d| axle_actuator(d, true, "skyhook_gain")),
        "actuator.rear.damping_multiplier" => of(|d| axle_actuator(d, true, "damping_multiplier")),
        "actuator.rear.dynamic_load_rating" => {
            of(|d| axle_actuator(d, true, "dynamic_load_rating"))
        }
        "actuator.rear.lead" => of(|d| axle_actuator(d, true, "lead")),
        "actuator.rear.preload" => of(|d| axle_actuator(d, true, "preload")),
        "vehicle.mass" => of(|d| rig(d).map(|r| &mut r.mass)),
        "vehicle.stiffness" => of(|d| rig(d).map(|r| &mut r.stiffness)),
        "vehicle.rectifier_efficiency" => of(|d| rig(d).map(|r| &mut r.rectifier_efficiency)),
        "actuator.dynamic_load_rating" => of(|d| Some(&mut d.actuator.dynamic_load_rating)),
        "actuator.lead" => of(|d| Some(&mut d.actuator.lead)),
        "actuator.preload" => of(|d| Some(&mut d.actuator.preload)),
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
        assert!(accessor("vehicle.weight").is_none());
        assert!(accessor("road.speed ").is_none());
    }

    #[test]
    fn accessors_reach_the_field_they_name() {
        let d = crate::bench::paper_design(2.0);
        let d = d.with("actuator.load_resistance", 12.5).unwrap();
        assert_eq!(d.actuator().load_resistance, 12.5);
        let d = d.with("road.speed", 7.0).unwrap();
        assert!(matches!(d.road(), RoadSpec::Random { speed, .. } if *speed == 7.0));
        // A power-law level is not an ISO 8608 level, a random road has no amplitude.
        let unknown = |p: &str| DesignError::UnknownParameter(p.to_string());
        assert_eq!(
            d.with("road.roughness", 1e-6),
            Err(unknown("road.roughness"))
        );
        assert_eq!(
            d.with("road.amplitude", 0.01),
            Err(unknown("road.amplitude"))
        );
        assert_eq!(d.get("vehicle.sprung_mass"), Some(280.0));
    }
}
