//! One design point: vehicle, actuator and road, addressable by the dotted
//! parameter paths that study grids use (`"actuator.load_resistance"`, ...).

use crate::actuator::Actuator;
use crate::model::{Rule, Structure, Vehicle};
use crate::response::{
    harmonic_response, random_response, EvalOptions, Evaluation, Evaluator, Outputs, ACCURACY,
};
use crate::road::{gq_n0_from_power_law, FilterFit, HarmonicRoad, RandomRoad};
use crate::weighting::wk_filter;

/// Road speeds a design may have, m/s (1 mm/s to 3600 km/h): outside,
/// the fitted filter's frequencies leave the range the solvers handle.
pub const SPEED_RANGE: [f64; 2] = [1e-3, 1e3];

/// Limits of the fitted spatial band `road.band`, cycles/m.
pub const BAND_LIMITS: [f64; 2] = [1e-8, 1e8];

/// Largest `road.sections_per_decade`, 1/decade.
pub const MAX_SECTIONS_PER_DECADE: f64 = 50.0;

/// Largest number of first-order sections of a fitted road filter
/// (`ceil(decades of the band × sections_per_decade)`; the default fit has 20).
pub const MAX_ROAD_SECTIONS: f64 = 100.0;

/// Largest low-frequency cut-off `road.cutoff`, cycles/m.
pub const MAX_CUTOFF: f64 = 1e3;

/// Why `v` is not in `[lo, hi]` (a message naming `key`, the range and the
/// unit), if it is not.
pub fn out_of_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Option<String> {
    (!(v >= lo && v <= hi)).then(|| format!("{key} must lie in [{lo:e}, {hi:e}] {unit}, got {v:e}"))
}

/// Why a fitted road filter of `fit` is out of bounds, if it is. A
/// cut-off `cutoff` (cycles/m, 0 = none) starts the fit three decades
/// below it when that is lower than the band (see `RandomRoad::rational_fit`).
pub fn fit_invalidity(fit: &FilterFit, cutoff: f64) -> Option<String> {
    let [lo, hi] = fit.band;
    let [min, max] = BAND_LIMITS;
    if !(lo >= min && hi <= max && lo < hi) {
        return Some(format!(
            "road.band must be [lo, hi] with {min:e} <= lo < hi <= {max:e} cycles/m, got [{lo:e}, {hi:e}]"
        ));
    }
    let spd = fit.sections_per_decade;
    if !(spd > 0.0 && spd <= MAX_SECTIONS_PER_DECADE) {
        return Some(format!(
            "road.sections_per_decade must lie in (0, {MAX_SECTIONS_PER_DECADE}] 1/decade, got {spd:e}"
        ));
    }
    let fitted_lo = if cutoff > 0.0 {
        lo.min(1e-3 * cutoff)
    } else {
        lo
    };
    let decades = (hi / fitted_lo).log10();
    let sections = (decades * spd).ceil();
    if sections.is_nan() || sections > MAX_ROAD_SECTIONS {
        return Some(format!(
            "the road fit spans {decades:.3} decades (road.band, and 3 decades below road.cutoff): at {spd} sections per decade that is {sections} filter sections, at most {MAX_ROAD_SECTIONS} are allowed (narrow the band, raise the cut-off or lower sections_per_decade)"
        ));
    }
    None
}

/// Largest stiffness ratio ([`stiffness_ratio`]) at which the fast kernel's
/// result is written without a second route. Its rounding error grows like
/// ε·ρ² (measured: 2e-7 relative in the mean power at ρ ≈ 7.5e4, none
/// visible at ρ ≤ 1e3), so at 1e3 it stays below 1e-9.
pub const MAX_FAST_STIFFNESS_RATIO: f64 = 1e3;

/// The cheap accuracy check of the fast kernel: the spread of the
/// eigenvalue scales of A, `max(|c1|, |c2|^½, |c3|^⅓) / |c4|^¼` for
/// `det(sI − A) = s⁴ + c1 s³ + c2 s² + c3 s + c4` (about 3 for the paper's
/// car; huge when the suspension is nearly locked, R → 0, or the body is,
/// c_sky → ∞). Infinite for a matrix without the quarter car's pattern.
pub fn stiffness_ratio(system: &crate::model::VehicleSystem) -> f64 {
    match crate::covariance::kinematic::KinematicQuarter::from_row_major(&system.a) {
        Some(q) => {
            let [_, c1, c2, c3, c4] = q.characteristic_polynomial();
            let scale = c1.abs().max(c2.abs().sqrt()).max(c3.abs().cbrt());
            let ratio = scale / c4.abs().powf(0.25);
            if ratio.is_nan() {
                f64::INFINITY
            } else {
                ratio
            }
        }
        None => f64::INFINITY,
    }
}

/// `stiffness_ratio(system) <= MAX_FAST_STIFFNESS_RATIO` without roots:
/// `|c1|⁴, c2², |c3|^{4/3}` against `T⁴ |c4|` (a few multiplications per
/// point, the only cost the check adds to the common regime).
fn within_fast_range(system: &crate::model::VehicleSystem) -> bool {
    let Some(q) = crate::covariance::kinematic::KinematicQuarter::from_row_major(&system.a) else {
        return false;
    };
    let [_, c1, c2, c3, c4] = q.characteristic_polynomial();
    let t2 = MAX_FAST_STIFFNESS_RATIO * MAX_FAST_STIFFNESS_RATIO;
    let bound = t2 * t2 * c4.abs();
    let c1sq = c1 * c1;
    // |c3|^{4/3} <= bound  <=>  c3⁴ <= bound³.
    let c3sq = c3 * c3;
    c1sq * c1sq <= bound && c2 * c2 <= bound && c3sq * c3sq <= bound * bound * bound
}

/// Whether `e` is a stable result with every output it should have: all
/// finite, `a_w_rms` included when Wk is on.
fn complete(e: &Evaluation, options: EvalOptions) -> bool {
    match e {
        // Every value is admissible already (`Outputs::from_values` checks
        // it); what remains is that a requested Wk RMS was computed.
        Evaluation::Stable(o) => {
            !options.weighted_acceleration
                || o.columns()
                    .iter()
                    .zip(o.values())
                    .all(|(c, v)| c.rule != Rule::WeightedRms || v.is_finite())
        }
        _ => true,
    }
}

/// Whether two results agree to [`ACCURACY`] in every output (relative to
/// the larger magnitude; NaN where both are NaN).
fn agree(a: &Outputs, b: &Outputs) -> bool {
    a.values().iter().zip(b.values()).all(|(x, y)| {
        x == y || (x.is_nan() && y.is_nan()) || (x - y).abs() <= ACCURACY * x.abs().max(y.abs())
    })
}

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
                } else if let Some(why) =
                    out_of_range("road.speed", speed, SPEED_RANGE[0], SPEED_RANGE[1], "m/s")
                {
                    Some(why)
                } else if let Some(why) =
                    out_of_range("road.cutoff", cutoff, 0.0, MAX_CUTOFF, "cycles/m")
                {
                    Some(why)
                } else {
                    fit_invalidity(&fit, cutoff)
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

/// A complete, valid design point: vehicle, actuator and road whose
/// parameters are all physical (every constructor checks; there is no
/// other way to build one), so evaluating it needs no further checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    vehicle: Vehicle,
    actuator: Actuator,
    road: RoadSpec,
}

/// Why a design cannot be built: which part is not physical, and why.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// A `vehicle.*` parameter.
    Vehicle(String),
    /// An `actuator.*` parameter.
    Actuator(String),
    /// A `road.*` parameter.
    Road(String),
    /// The harmonic road's `road.mode` does not apply to the model.
    Mode(String),
    /// A per-axle actuator (`[actuator.front]` or `[actuator.rear]` merged
    /// with `[actuator]`, half-4dof and full-7dof) is not physical.
    AxleActuator { axle: &'static str, reason: String },
    /// The road's warp is not stationary on a multi-wheel model: infinite
    /// variances (the message names the cause and the remedies).
    Warp(String),
    /// The wheelbase delay is too long for the automatic Padé order.
    Delay(String),
    /// No parameter at this dotted path in this design.
    UnknownParameter(String),
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Vehicle(m)
            | DesignError::Actuator(m)
            | DesignError::Road(m)
            | DesignError::Mode(m)
            | DesignError::Warp(m)
            | DesignError::Delay(m) => f.write_str(m),
            DesignError::AxleActuator { axle, reason } => {
                write!(f, "[actuator.{axle}] (with [actuator]): {reason}")
            }
            DesignError::UnknownParameter(p) => write!(f, "no parameter {p} in this design"),
        }
    }
}

impl DesignError {
    /// The message, moved out where the error holds it (an invalid grid
    /// point's row reason without a second allocation).
    pub fn into_message(self) -> String {
        match self {
            DesignError::Vehicle(m)
            | DesignError::Actuator(m)
            | DesignError::Road(m)
            | DesignError::Mode(m)
            | DesignError::Warp(m)
            | DesignError::Delay(m) => m,
            other => other.to_string(),
        }
    }
}

impl std::error::Error for DesignError {}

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
        for (k, access) in self.accessors.iter().enumerate() {
            if let Some(p) = access.and_then(|f| f(&mut d)) {
                *p = value(k);
            }
        }
        d.check(self.parts)?;
        Ok(d)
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

    /// The multi-wheel route (half-4dof, full-7dof): the general dense
    /// solve of the vehicle with its multi-wheel road, or the harmonic
    /// steady state, with `ev`'s options, system buffer and kept road
    /// realisations. None for the other models.
    fn evaluate_wheels(&self, ev: &mut Evaluator) -> Option<Evaluation> {
        let wheels = self.vehicle.wheels()?;
        self.vehicle
            .state_space_into(&self.actuator, ev.system_mut());
        let weighted = ev.options().weighted_acceleration;
        Some(match self.road {
            RoadSpec::Harmonic(h) => crate::model::wheels::harmonic_response(
                &self.vehicle,
                &wheels,
                ev.system(),
                &h,
                weighted,
            ),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                ev.wheels_random_response(&wheels, &road, self.vehicle.columns())
            }
        })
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

    /// Evaluates the point: stationary random-road statistics or the
    /// harmonic steady state (the design is valid by construction).
    pub fn evaluate(&self) -> Evaluation {
        self.evaluate_with(&mut Evaluator::new())
    }

    /// [`Design::evaluate`] with a reusable per-thread [`Evaluator`]: the
    /// structured covariance kernel, allocation-free once warm.
    pub fn evaluate_with(&self, ev: &mut Evaluator) -> Evaluation {
        if let Some(e) = self.evaluate_wheels(ev) {
            return e;
        }
        self.vehicle
            .state_space_into(&self.actuator, ev.system_mut());
        let columns = self.vehicle.columns();
        match self.road {
            RoadSpec::Harmonic(h) => ev.harmonic_response(&h, &self.vehicle),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                if self.vehicle.structure() == Structure::General {
                    let wk = ev.options().weighted_acceleration.then(wk_filter);
                    return random_response(ev.system(), columns, &road, wk.as_ref());
                }
                let fast = ev.random_response(&road, columns);
                let options = ev.options();
                // A damped quarter car is stable: an `Unstable` verdict for
                // one is the stability test's tolerance, not the physics.
                let plausible = !matches!(fast, Evaluation::Unstable) || !self.is_damped();
                // The kernel's own residual check.
                let accurate = !matches!(fast, Evaluation::IllConditioned(_));
                if within_fast_range(ev.system())
                    && complete(&fast, options)
                    && plausible
                    && accurate
                {
                    return fast;
                }
                self.cross_checked(fast, options, stiffness_ratio(ev.system()))
            }
        }
    }

    /// Where the fast kernel's accuracy check fails: the accurate route
    /// ([`Design::evaluate_accurate`]) must give a stable result that agrees
    /// with the fast one to [`ACCURACY`] in every output; otherwise neither
    /// is trusted and the point is ill-conditioned (stable when any damping
    /// acts, as a passive quarter car with damping always is).
    /// `ratio` is the fast system's [`stiffness_ratio`], for the message.
    fn cross_checked(&self, fast: Evaluation, options: EvalOptions, ratio: f64) -> Evaluation {
        if let Some(limit) = self.closed_form(options) {
            return limit;
        }
        let accurate = self.evaluate_accurate(options);
        if let (Evaluation::Stable(a), Evaluation::Stable(f)) = (&accurate, &fast) {
            if complete(&accurate, options) && agree(a, f) {
                return accurate;
            }
        }
        if !self.is_damped() {
            return fast;
        }
        Evaluation::IllConditioned(format!(
            "no route reached relative accuracy {ACCURACY:e} (stiffness ratio {ratio:.3e})"
        ))
    }

    /// The quarter car's closed-form route on a white road
    /// ([`crate::response::closed_form`]): exact in cancellation-free
    /// parameter groups, so accurate however nearly locked the suspension
    /// or the body is; None where it does not apply or its error estimate
    /// exceeds the tolerance.
    fn closed_form(&self, options: EvalOptions) -> Option<Evaluation> {
        let (Vehicle::Quarter(car), Some(road)) = (&self.vehicle, self.road.random_road()) else {
            return None;
        };
        crate::response::closed_form::white_road_outputs(
            car,
            &self.actuator,
            &road,
            options.weighted_acceleration,
        )
    }

    /// Whether damping acts on every mode: the model is then
    /// asymptotically stable.
    fn is_damped(&self) -> bool {
        self.vehicle.is_damped(&self.actuator)
    }

    /// The same outputs by the general route (one dense faer Lyapunov solve
    /// of the whole augmented system): the reference for the fast kernel.
    pub fn evaluate_reference(&self) -> Evaluation {
        if let Some(e) = self.evaluate_wheels(&mut Evaluator::new()) {
            return e;
        }
        let system = self.vehicle.state_space(&self.actuator);
        let wk = wk_filter();
        match self.road {
            RoadSpec::Harmonic(h) => harmonic_response(&self.vehicle, &system, &h, Some(&wk)),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                random_response(&system, self.vehicle.columns(), &road, Some(&wk))
            }
        }
    }

    /// The accurate route for random roads: the general dense Lyapunov solve
    /// (with its certificate) in the relative-velocity states of
    /// [`QuarterCar::relative_state_space_into`]. Used where the fast
    /// kernel's accuracy check fails (extreme damping); harmonic roads are
    /// solved directly and need no second route.
    pub fn evaluate_accurate(&self, options: EvalOptions) -> Evaluation {
        if let Some(e) = self.evaluate_wheels(&mut Evaluator::with_options(options)) {
            return e;
        }
        let mut system = crate::model::VehicleSystem::default();
        match &self.vehicle {
            Vehicle::Quarter(q) => q.relative_state_space_into(&self.actuator, &mut system),
            other => other.state_space_into(&self.actuator, &mut system),
        }
        let wk = options.weighted_acceleration.then(wk_filter);
        match self.road.random_road() {
            Some(road) => random_response(&system, self.vehicle.columns(), &road, wk.as_ref()),
            None => self.evaluate_with(&mut Evaluator::with_options(options)),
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
fn accessor(path: &str) -> Option<Accessor> {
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
    }
}
