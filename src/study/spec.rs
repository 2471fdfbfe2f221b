//! Study files (TOML): schema, validation with key paths and lines, and the
//! design grid.
//!
//! A study fixes a base [`Design`] and a grid: the cartesian product of the
//! `[grid]` axes in file order, the last axis varying fastest (like nested
//! loops). Base values are validated strictly (an error names the key and
//! its line); values a grid produces are evaluated per point, and a point
//! that is not physical is reported as such in its row.

use super::error::StudyError;
use super::locator::{expected_value, require, Locator};
use crate::actuator::Actuator;
use crate::design::{
    fit_invalidity, out_of_range, Design, DesignError, RoadLevel, RoadSpec, Setters, MAX_CUTOFF,
    PARAMETERS, SPEED_RANGE,
};
use crate::response::EvalOptions;
use crate::road::{iso8608_gq_n0, FilterFit, HarmonicMode, HarmonicRoad};
use serde::Deserialize;
use std::path::Path;

/// Version of [`Study::fingerprint`] (its `vN-` prefix).
pub const FINGERPRINT_VERSION: u32 = 3;

/// Largest grid a study may define (points): a product of axis lengths
/// beyond it, or one that does not fit in the index type, is a study error.
pub const MAX_GRID_POINTS: usize = 1_000_000_000_000;

/// Largest number of values of one grid axis (a `{ start, stop, count }`
/// range or a list).
pub const MAX_AXIS_VALUES: usize = 10_000_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: String,
    #[serde(default)]
    description: Option<String>,
    vehicle: toml::Table,
    actuator: ActuatorSection,
    road: RoadSection,
    #[serde(default)]
    outputs: OutputsSection,
    #[serde(default)]
    grid: Option<toml::Table>,
    #[serde(default)]
    baseline: Option<toml::Table>,
    #[serde(default)]
    objectives: Option<toml::Table>,
    #[serde(default)]
    constraints: Option<toml::Table>,
    #[serde(default)]
    schedule: Option<toml::Table>,
    #[serde(default)]
    conditions: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputsSection {
    #[serde(default = "yes")]
    weighted_acceleration: bool,
    #[serde(default)]
    seat: Option<Vec<f64>>,
}

impl Default for OutputsSection {
    fn default() -> Self {
        OutputsSection {
            weighted_acceleration: true,
            seat: None,
        }
    }
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorSection {
    motor_constant: f64,
    #[serde(default)]
    coil_resistance: f64,
    load_resistance: f64,
    #[serde(default)]
    skyhook_gain: f64,
    #[serde(default = "one")]
    damping_multiplier: f64,
    #[serde(default = "gsx20_rating")]
    dynamic_load_rating: f64,
    #[serde(default = "gsx20_lead")]
    lead: f64,
    #[serde(default)]
    preload: f64,
    #[serde(default)]
    front: Option<AxleActuatorSection>,
    #[serde(default)]
    rear: Option<AxleActuatorSection>,
}

/// `[actuator.front]` / `[actuator.rear]`: keys of `[actuator]` that this
/// axle overrides (multi-wheel models).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxleActuatorSection {
    motor_constant: Option<f64>,
    coil_resistance: Option<f64>,
    load_resistance: Option<f64>,
    skyhook_gain: Option<f64>,
    damping_multiplier: Option<f64>,
    dynamic_load_rating: Option<f64>,
    lead: Option<f64>,
    preload: Option<f64>,
}

fn gsx20_rating() -> f64 {
    crate::life::GSX20_DYNAMIC_LOAD_RATING
}

fn gsx20_lead() -> f64 {
    crate::life::GSX20_LEAD
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoadSection {
    kind: String,
    class: Option<String>,
    gq_n0: Option<f64>,
    roughness: Option<f64>,
    waviness: Option<f64>,
    speed: Option<f64>,
    cutoff: Option<f64>,
    band: Option<Vec<f64>>,
    sections_per_decade: Option<f64>,
    amplitude: Option<f64>,
    frequency: Option<f64>,
    mode: Option<String>,
    tracks: Option<String>,
    wheelbase_delay: Option<bool>,
    pade_order: Option<i64>,
}

/// One axis of the design grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridAxis {
    /// Dotted parameter path, e.g. `actuator.load_resistance`.
    pub key: String,
    pub values: Vec<f64>,
}

/// A validated study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    pub name: String,
    pub description: Option<String>,
    /// The design every grid point starts from.
    pub base: Design,
    /// Grid axes in file order (the last varies fastest).
    pub axes: Vec<GridAxis>,
    /// What to compute per point (`[outputs]`).
    pub options: EvalOptions,
    /// Sections validated by the modules that use them (`pareto`,
    /// `schedule`): `[baseline]`, `[objectives]`, `[constraints]`,
    /// `[schedule]`, as written. Use [`Study::locator`] for their lines.
    pub sections: Sections,
    /// The study file's text, for provenance and error locations.
    pub source: String,
    /// The file name used in errors.
    pub file: String,
}

/// Raw study sections that other modules validate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sections {
    pub baseline: Option<toml::Table>,
    pub objectives: Option<toml::Table>,
    pub constraints: Option<toml::Table>,
    pub schedule: Option<toml::Table>,
    /// `[conditions]`: grid axes that are operating conditions
    /// (validated by `crate::conditions`).
    pub conditions: Option<toml::Table>,
}

impl Study {
    /// Reads and validates a study file.
    pub fn from_file(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError {
            file: path.display().to_string(),
            line: None,
            key: None,
            message: format!("cannot read study file: {e}"),
        })?;
        Study::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates study text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Study, StudyError> {
        let cx = Locator::new(text, file)?;
        let de = toml::Deserializer::parse(text).map_err(|e| cx.toml_error(&e, None))?;
        let raw: StudyFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            cx.toml_error(e.inner(), Some(path))
        })?;
        let mut vehicle = super::vehicle::vehicle(&raw.vehicle, &cx)?;
        axle_setup(&raw, &mut vehicle, &cx)?;
        let base = Design::new(
            vehicle,
            actuator(&raw.actuator, &cx)?,
            road(&raw.road, &cx)?,
        )
        .map_err(|e| {
            // Field checks above name the key; this catches combinations.
            let key = match &e {
                DesignError::Vehicle(_) => "vehicle",
                DesignError::AxleActuator { axle: "front", .. } => "actuator.front",
                DesignError::AxleActuator { .. } => "actuator.rear",
                DesignError::Actuator(_) => "actuator",
                DesignError::Mode(_) => "road.mode",
                DesignError::Delay(_) => "road.speed",
                DesignError::Warp(_) if raw.road.tracks.is_some() => "road.tracks",
                DesignError::Warp(_) => "road.kind",
                DesignError::Road(_) | DesignError::UnknownParameter(_) => "road",
            };
            cx.error(key, e.to_string())
        })?;
        let axes = match &raw.grid {
            Some(table) => grid(table, &base, &cx)?,
            None => Vec::new(),
        };
        let study = Study {
            name: raw.name,
            description: raw.description,
            base,
            axes,
            options: EvalOptions {
                weighted_acceleration: raw.outputs.weighted_acceleration,
            },
            sections: Sections {
                baseline: raw.baseline,
                objectives: raw.objectives,
                constraints: raw.constraints,
                schedule: raw.schedule,
                conditions: raw.conditions,
            },
            file: file.to_string(),
            source: text.to_string(),
        };
        study.baseline()?;
        Ok(study)
    }

    /// Identity of what this study computes: `v2-` and a 64-bit FNV-1a hash
    /// of a canonical text of its validated content (road kind, every
    /// parameter value by path and bit pattern, the fitted band, options,
    /// grid axes and values), so comments and formatting do not matter, and
    /// neither does how the types hold the values. Shards and resumed runs
    /// are checked against it; the prefix is [`FINGERPRINT_VERSION`].
    pub fn fingerprint(&self) -> String {
        use std::fmt::Write as _;
        let d = &self.base;
        let kind = match d.road() {
            RoadSpec::Harmonic(_) => "harmonic",
            RoadSpec::Random {
                level: RoadLevel::GqN0(_),
                ..
            } => "iso8608",
            RoadSpec::Random { .. } => "power-law",
        };
        let mut canonical = format!(
            "regenopt-study-v{FINGERPRINT_VERSION}|vehicle.model={}|road.kind={kind}",
            d.vehicle().name()
        );
        if let RoadSpec::Harmonic(h) = d.road() {
            let _ = write!(canonical, "|road.mode={}", h.mode.name());
        }
        for (path, _) in PARAMETERS {
            if let Some(v) = d.get(path) {
                let _ = write!(canonical, "|{path}={:016x}", v.to_bits());
            }
        }
        if let RoadSpec::Random { fit, .. } = d.road() {
            let [lo, hi] = fit.band.map(f64::to_bits);
            let _ = write!(canonical, "|road.band={lo:016x},{hi:016x}");
        }
        if let Some(setup) = d.vehicle().setup() {
            let r = setup.road;
            let [x, y] = setup.seat.map(f64::to_bits);
            let _ = write!(
                canonical,
                "|road.tracks={}|road.wheelbase_delay={}|road.pade_order={}|outputs.seat={x:016x},{y:016x}",
                r.tracks.name(),
                r.wheelbase_delay,
                r.pade_order
            );
        }
        let _ = write!(
            canonical,
            "|outputs.weighted_acceleration={}",
            self.options.weighted_acceleration
        );
        for axis in &self.axes {
            let _ = write!(canonical, "|grid.{}=", axis.key);
            for v in &axis.values {
                let _ = write!(canonical, "{:016x},", v.to_bits());
            }
        }
        let mut hash = crate::output::ContentHash::default();
        hash.update(canonical.as_bytes());
        format!("v{FINGERPRINT_VERSION}-{}", hash.hex())
    }

    /// Line index of the study source, for errors about its sections.
    pub fn locator(&self) -> Locator {
        Locator::new(&self.source, &self.file).expect("the source parsed before")
    }

    /// The base design with the `[baseline]` overrides (dotted parameter
    /// paths, like grid keys), if the study names a baseline design.
    pub fn baseline(&self) -> Result<Option<Design>, StudyError> {
        let Some(table) = &self.sections.baseline else {
            return Ok(None);
        };
        let cx = self.locator();
        let mut d = self.base;
        for (key, value) in table {
            let path = format!("baseline.{key}");
            let v = number(value)
                .ok_or_else(|| cx.error(&path, format!("expected a number, found {value}")))?;
            d = d.with(key, v).map_err(|e| match e {
                DesignError::UnknownParameter(_) => cx.error(&path, "not a parameter of this study (use a dotted path like \"actuator.skyhook_gain\")"),
                other => cx.error("baseline", other.to_string()),
            })?;
        }
        Ok(Some(d))
    }

    /// Why `run` cannot evaluate this study, if it cannot: a random road on
    /// a model whose outputs read the road velocity directly (infinite
    /// variances). An error at `road.kind` and its line.
    pub fn random_road_refusal(&self) -> Option<StudyError> {
        let why = self.base.random_road_refusal()?;
        Some(self.locator().error("road.kind", why))
    }

    /// The output columns of the study's model, in CSV order.
    pub fn columns(&self) -> crate::model::OutputSet {
        self.base.vehicle().columns()
    }

    /// The output column names of the study's model, in CSV order.
    pub fn output_names(&self) -> Vec<&'static str> {
        self.columns().iter().map(|c| c.name).collect()
    }

    /// Number of grid points (1 for a study without a grid).
    pub fn point_count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Grid values of point `index` (one per axis, in axis order).
    pub fn grid_values(&self, index: usize) -> Vec<f64> {
        (0..self.axes.len())
            .map(|k| self.grid_value(index, k))
            .collect()
    }

    /// Value of axis `k` at grid point `index` (no allocation).
    pub fn grid_value(&self, index: usize, k: usize) -> f64 {
        let stride: usize = self.axes[k + 1..].iter().map(|a| a.values.len()).product();
        let axis = &self.axes[k].values;
        axis[(index / stride) % axis.len()]
    }

    /// The design at grid point `index`, or why its parameters are not
    /// physical.
    pub fn design(&self, index: usize) -> Result<Design, DesignError> {
        self.points().design(index)
    }

    /// The grid resolved for per-point access in hot loops.
    pub fn points(&self) -> GridPoints<'_> {
        let mut stride = 1;
        let mut strides = vec![0; self.axes.len()];
        for (s, axis) in strides.iter_mut().zip(&self.axes).rev() {
            *s = stride;
            stride *= axis.values.len();
        }
        GridPoints {
            study: self,
            strides,
            setters: Setters::new(self.axes.iter().map(|a| a.key.as_str())),
        }
    }
}

/// A study's grid with axis strides and parameter accessors resolved once
/// ([`Study::points`]): grid values and designs without string matching.
#[derive(Debug, Clone)]
pub struct GridPoints<'a> {
    study: &'a Study,
    strides: Vec<usize>,
    setters: Setters,
}

impl GridPoints<'_> {
    /// Number of grid axes.
    pub fn axis_count(&self) -> usize {
        self.strides.len()
    }

    /// Value of axis `k` at grid point `index`.
    pub fn value(&self, index: usize, k: usize) -> f64 {
        let axis = &self.study.axes[k].values;
        axis[(index / self.strides[k]) % axis.len()]
    }

    /// The design at grid point `index` (an axis the base design lacks is
    /// skipped; validation rejects such studies), checked in the parts the
    /// axes touch.
    pub fn design(&self, index: usize) -> Result<Design, DesignError> {
        self.setters
            .apply(&self.study.base, |k| self.value(index, k))
    }
}

fn actuator(s: &ActuatorSection, cx: &Locator) -> Result<Actuator, StudyError> {
    let a = Actuator {
        motor_constant: require(cx, "actuator.motor_constant", s.motor_constant, true, "N/A")?,
        coil_resistance: require(
            cx,
            "actuator.coil_resistance",
            s.coil_resistance,
            false,
            "ohm",
        )?,
        load_resistance: require(
            cx,
            "actuator.load_resistance",
            s.load_resistance,
            false,
            "ohm",
        )?,
        skyhook_gain: require(cx, "actuator.skyhook_gain", s.skyhook_gain, false, "N s/m")?,
        damping_multiplier: require(
            cx,
            "actuator.damping_multiplier",
            s.damping_multiplier,
            false,
            "-",
        )?,
        dynamic_load_rating: require(
            cx,
            "actuator.dynamic_load_rating",
            s.dynamic_load_rating,
            true,
            "N",
        )?,
        lead: require(cx, "actuator.lead", s.lead, true, "m")?,
        preload: require(cx, "actuator.preload", s.preload, false, "N")?,
    };
    if a.coil_resistance + a.load_resistance <= 0.0 {
        return Err(cx.error(
            "actuator.load_resistance",
            "coil_resistance + load_resistance must be > 0 (the machine would be short-circuited with infinite damping)",
        ));
    }
    Ok(a)
}

/// The multi-wheel keys (`[actuator.front]`, `[actuator.rear]`,
/// `road.tracks`, `road.wheelbase_delay`, `road.pade_order`,
/// `outputs.seat`) into the model's [`crate::model::axles::AxleSetup`];
/// an error at the key for a model without axles.
fn axle_setup(
    raw: &StudyFile,
    vehicle: &mut crate::model::Vehicle,
    cx: &Locator,
) -> Result<(), StudyError> {
    use crate::model::axles::{ActuatorOverride, Tracks, MAX_PADE_ORDER};
    let model = vehicle.name();
    let full = matches!(vehicle, crate::model::Vehicle::Full7Dof(_));
    let Some(setup) = vehicle.setup_mut() else {
        let given = [
            ("actuator.front", raw.actuator.front.is_some()),
            ("actuator.rear", raw.actuator.rear.is_some()),
            ("road.tracks", raw.road.tracks.is_some()),
            ("road.wheelbase_delay", raw.road.wheelbase_delay.is_some()),
            ("road.pade_order", raw.road.pade_order.is_some()),
            ("outputs.seat", raw.outputs.seat.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
            return Err(cx.error(
                key,
                format!("not a key of model \"{model}\" (it applies to \"half-4dof\" and \"full-7dof\")"),
            ));
        }
        return Ok(());
    };
    for (axle, section, slot) in [
        ("front", &raw.actuator.front, &mut setup.front),
        ("rear", &raw.actuator.rear, &mut setup.rear),
    ] {
        let Some(a) = section else { continue };
        let mut o = ActuatorOverride::default();
        let keys = [
            ("motor_constant", a.motor_constant, true, "N/A"),
            ("coil_resistance", a.coil_resistance, false, "ohm"),
            ("load_resistance", a.load_resistance, false, "ohm"),
            ("skyhook_gain", a.skyhook_gain, false, "N s/m"),
            ("damping_multiplier", a.damping_multiplier, false, "-"),
            ("dynamic_load_rating", a.dynamic_load_rating, true, "N"),
            ("lead", a.lead, true, "m"),
            ("preload", a.preload, false, "N"),
        ];
        for (key, v, positive, unit) in keys {
            if let Some(v) = v {
                let path = format!("actuator.{axle}.{key}");
                *o.field_mut(key).expect("an actuator key") =
                    require(cx, &path, v, positive, unit)?;
            }
        }
        *slot = o;
    }
    if let Some(t) = &raw.road.tracks {
        if !full {
            return Err(cx.error(
                "road.tracks",
                format!("not a key of model \"{model}\" (one track: it applies to \"full-7dof\")"),
            ));
        }
        setup.road.tracks = Tracks::from_name(t).ok_or_else(|| {
            cx.error(
                "road.tracks",
                format!("unknown tracks \"{t}\": expected \"independent\" or \"identical\""),
            )
        })?;
    }
    if let Some(d) = raw.road.wheelbase_delay {
        setup.road.wheelbase_delay = d;
    }
    if let Some(n) = raw.road.pade_order {
        if !(1..=MAX_PADE_ORDER as i64).contains(&n) {
            return Err(cx.error(
                "road.pade_order",
                format!("expected an integer in [1, {MAX_PADE_ORDER}] (the order N of the [N/N] Padé approximant of the wheelbase delay; leave it out to choose it from the delay), got {n}"),
            ));
        }
        setup.road.pade_order = n as usize;
    }
    if let Some(seat) = &raw.outputs.seat {
        let [x, y] = seat[..] else {
            return Err(cx.error(
                "outputs.seat",
                format!("expected two numbers [p_x, p_y] in m from the CG (x forward, y left), got {} value(s)", seat.len()),
            ));
        };
        if !(x.is_finite() && y.is_finite()) {
            return Err(cx.error("outputs.seat", "expected finite numbers [p_x, p_y] (m)"));
        }
        if !full && y != 0.0 {
            return Err(cx.error(
                "outputs.seat",
                format!("model \"{model}\" has no roll: the seat's p_y must be 0, got {y}"),
            ));
        }
        setup.seat = [x, y];
    }
    Ok(())
}

fn road(s: &RoadSection, cx: &Locator) -> Result<RoadSpec, StudyError> {
    let present: Vec<(&str, bool)> = vec![
        ("class", s.class.is_some()),
        ("gq_n0", s.gq_n0.is_some()),
        ("roughness", s.roughness.is_some()),
        ("waviness", s.waviness.is_some()),
        ("speed", s.speed.is_some()),
        ("cutoff", s.cutoff.is_some()),
        ("band", s.band.is_some()),
        ("sections_per_decade", s.sections_per_decade.is_some()),
        ("amplitude", s.amplitude.is_some()),
        ("frequency", s.frequency.is_some()),
        ("mode", s.mode.is_some()),
        ("tracks", s.tracks.is_some()),
        ("wheelbase_delay", s.wheelbase_delay.is_some()),
        ("pade_order", s.pade_order.is_some()),
    ];
    let allowed: &[&str] = match s.kind.as_str() {
        "iso8608" => &["class", "gq_n0", "waviness", "speed", "cutoff", "band", "sections_per_decade", "tracks", "wheelbase_delay", "pade_order"],
        "power-law" => &["roughness", "waviness", "speed", "cutoff", "band", "sections_per_decade", "tracks", "wheelbase_delay", "pade_order"],
        "harmonic" => &["amplitude", "frequency", "mode"],
        other => {
            return Err(cx.error(
                "road.kind",
                format!("unknown road kind \"{other}\": expected \"iso8608\", \"power-law\" or \"harmonic\""),
            ))
        }
    };
    if let Some((k, _)) = present.iter().find(|(k, p)| *p && !allowed.contains(k)) {
        return Err(cx.error(
            &format!("road.{k}"),
            format!(
                "not used by road kind \"{}\" (its keys: {})",
                s.kind,
                allowed.join(", ")
            ),
        ));
    }
    let need = |key: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            let path = format!("road.{key}");
            let message = format!(
                "missing required key `{key}` for road kind \"{}\": expected {}",
                s.kind,
                expected_value(&path)
            );
            StudyError {
                key: Some(path),
                ..cx.error("road", message)
            }
        })
    };
    if s.kind == "harmonic" {
        let mode = match &s.mode {
            None => HarmonicMode::Bounce,
            Some(name) => HarmonicMode::from_name(name).ok_or_else(|| {
                cx.error(
                    "road.mode",
                    format!("unknown mode \"{name}\": expected \"bounce\", \"pitch\", \"roll\" or \"warp\""),
                )
            })?,
        };
        return Ok(RoadSpec::Harmonic(HarmonicRoad {
            mode,
            amplitude: require(
                cx,
                "road.amplitude",
                need("amplitude", s.amplitude)?,
                false,
                "m",
            )?,
            frequency: require(
                cx,
                "road.frequency",
                need("frequency", s.frequency)?,
                true,
                "Hz",
            )?,
        }));
    }
    let level = if s.kind == "iso8608" {
        RoadLevel::GqN0(match (&s.class, s.gq_n0) {
            (Some(_), Some(_)) => {
                return Err(cx.error("road.gq_n0", "give either `class` or `gq_n0`, not both"))
            }
            (Some(c), None) => iso8608_gq_n0(c).ok_or_else(|| {
                cx.error(
                    "road.class",
                    format!(
                        "unknown ISO 8608 class \"{c}\": expected one of A, B, C, D, E, F, G, H"
                    ),
                )
            })?,
            (None, Some(g)) => require(cx, "road.gq_n0", g, false, "m^3")?,
            (None, None) => {
                return Err(cx.error("road", "iso8608 road needs `class` (A-H) or `gq_n0` (m^3)"))
            }
        })
    } else {
        RoadLevel::PowerLaw(require(
            cx,
            "road.roughness",
            need("roughness", s.roughness)?,
            false,
            "m^3",
        )?)
    };
    let waviness = s.waviness.unwrap_or(2.0);
    if !(waviness > 1.0 && waviness < 3.0) {
        return Err(cx.error(
            "road.waviness",
            format!("expected a number in (1, 3), got {waviness}"),
        ));
    }
    let mut fit = FilterFit::default();
    if let Some(band) = &s.band {
        let [lo, hi] = band[..] else {
            return Err(cx.error(
                "road.band",
                format!(
                    "expected two numbers [lo, hi] in cycles/m, got {} value(s)",
                    band.len()
                ),
            ));
        };
        fit.band = [lo, hi];
    }
    if let Some(d) = s.sections_per_decade {
        fit.sections_per_decade = d;
    }
    let speed = need("speed", s.speed)?;
    if let Some(why) = out_of_range("road.speed", speed, SPEED_RANGE[0], SPEED_RANGE[1], "m/s") {
        return Err(cx.error("road.speed", why));
    }
    let cutoff = s.cutoff.unwrap_or(0.0);
    if let Some(why) = out_of_range("road.cutoff", cutoff, 0.0, MAX_CUTOFF, "cycles/m") {
        return Err(cx.error("road.cutoff", why));
    }
    if let Some(why) = fit_invalidity(&fit, cutoff) {
        let key = if why.starts_with("road.sections_per_decade") {
            "road.sections_per_decade"
        } else if why.starts_with("road.band") || s.band.is_some() {
            "road.band"
        } else {
            "road.cutoff"
        };
        return Err(cx.error(key, why));
    }
    Ok(RoadSpec::Random {
        level,
        waviness,
        speed,
        cutoff,
        fit,
    })
}

fn grid(table: &toml::Table, base: &Design, cx: &Locator) -> Result<Vec<GridAxis>, StudyError> {
    let axes = grid_axes(table, base, cx)?;
    let product = axes
        .iter()
        .try_fold(1u128, |p, a| p.checked_mul(a.values.len() as u128));
    if product.is_none_or(|p| p > MAX_GRID_POINTS as u128) {
        let sizes: Vec<String> = axes
            .iter()
            .map(|a| format!("{} ({})", a.key, a.values.len()))
            .collect();
        let product = product.map_or("more than 2^128".to_string(), |p| p.to_string());
        return Err(cx.error(
            "grid",
            format!(
                "the grid {} has {product} points, more than the maximum {MAX_GRID_POINTS}: use fewer values (or split the study)",
                sizes.join(" x ")
            ),
        ));
    }
    Ok(axes)
}

fn grid_axes(
    table: &toml::Table,
    base: &Design,
    cx: &Locator,
) -> Result<Vec<GridAxis>, StudyError> {
    table
        .iter()
        .map(|(key, spec)| {
            let path = format!("grid.{key}");
            if let Some(field) = key.strip_prefix("actuator.") {
                if let Some(axle) = base.vehicle().setup().and_then(|s| s.overriding_axle(field)) {
                    return Err(cx.error(
                        &path,
                        format!(
                            "[actuator.{axle}] sets {field}, so a grid of actuator.{field} (every corner) would not reach that axle: grid \"actuator.front.{field}\" and \"actuator.rear.{field}\" instead, or remove {field} from [actuator.{axle}]"
                        ),
                    ));
                }
            }
            if !base.has_parameter(key) {
                let known: Vec<&str> = PARAMETERS
                    .iter()
                    .map(|(p, _)| *p)
                    .filter(|p| base.has_parameter(p))
                    .collect();
                return Err(cx.error(
                    &path,
                    format!(
                        "not a parameter of this study; expected one of: {}",
                        known.join(", ")
                    ),
                ));
            }
            let values = axis_values(spec, &path, cx)?;
            Ok(GridAxis {
                key: key.clone(),
                values,
            })
        })
        .collect()
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn axis_values(spec: &toml::Value, path: &str, cx: &Locator) -> Result<Vec<f64>, StudyError> {
    match spec {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(cx.error(path, "empty list: a grid axis needs at least one value"));
            }
            if items.len() > MAX_AXIS_VALUES {
                return Err(cx.error(
                    path,
                    format!(
                        "{} values: a grid axis has at most {MAX_AXIS_VALUES}",
                        items.len()
                    ),
                ));
            }
            items
                .iter()
                .map(|v| {
                    number(v)
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| cx.error(path, format!("expected a list of numbers, found {v}")))
                })
                .collect()
        }
        toml::Value::Table(t) => range_values(t, path, cx),
        other => Err(cx.error(
            path,
            format!(
                "expected a list of numbers or {{ start, stop, count, scale = \"lin\"|\"log\" }}, found {}",
                other.type_str()
            ),
        )),
    }
}

fn range_values(t: &toml::Table, path: &str, cx: &Locator) -> Result<Vec<f64>, StudyError> {
    if let Some(k) = t
        .keys()
        .find(|k| !["start", "stop", "count", "scale"].contains(&k.as_str()))
    {
        return Err(cx.error(
            &format!("{path}.{k}"),
            "unknown range key: expected start, stop, count, scale",
        ));
    }
    let num = |k: &str| {
        t.get(k)
            .and_then(number)
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                cx.error(
                    &format!("{path}.{k}"),
                    format!("range needs a finite number `{k}`"),
                )
            })
    };
    let (start, stop) = (num("start")?, num("stop")?);
    let count = match t.get("count") {
        Some(toml::Value::Integer(c)) if (1..=MAX_AXIS_VALUES as i64).contains(c) => *c as usize,
        Some(v) => {
            return Err(cx.error(
                &format!("{path}.count"),
                format!("expected an integer in [1, {MAX_AXIS_VALUES}], found {v}"),
            ))
        }
        None => return Err(cx.error(path, "range needs `count` (an integer >= 1)")),
    };
    let scale = match t.get("scale") {
        None => "lin",
        Some(toml::Value::String(s)) if s == "lin" || s == "log" => s.as_str(),
        Some(v) => {
            return Err(cx.error(
                &format!("{path}.scale"),
                format!("expected \"lin\" or \"log\", found {v}"),
            ))
        }
    };
    if scale == "log" && !(start > 0.0 && stop > 0.0) {
        return Err(cx.error(path, "a log range needs start > 0 and stop > 0"));
    }
    Ok(linspace(start, stop, count, scale == "log"))
}

/// `count` values from `start` to `stop` inclusive, evenly spaced (in log if `log`).
pub fn linspace(start: f64, stop: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![start];
    }
    let (a, b) = if log {
        (start.ln(), stop.ln())
    } else {
        (start, stop)
    };
    (0..count)
        .map(|i| match i {
            // The ends exactly as written, whatever the rounding in between.
            0 => start,
            _ if i == count - 1 => stop,
            _ => {
                let x = a + (b - a) * (i as f64 / (count - 1) as f64);
                if log {
                    x.exp()
                } else {
                    x
                }
            }
        })
        .collect()
}
