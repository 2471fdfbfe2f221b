//! Study files (TOML): schema, validation with key paths and lines, and the
//! design grid.
//!
//! A study fixes a base [`Design`] and a grid: the cartesian product of the
//! `[grid]` axes in file order, the last axis varying fastest (like nested
//! loops). Base values are validated strictly (an error names the key and
//! its line); values a grid produces are evaluated per point, and a point
//! that is not physical is reported as such in its row.

use super::actuator::{actuator, axle_setup};
use super::error::StudyError;
use super::grid::{grid, number, GridAxis, GridPoints};
use super::locator::Locator;
use super::road::road;
use super::schema::StudyFile;
use crate::design::{Design, DesignError, RoadLevel, RoadSpec, PARAMETERS};
use crate::response::EvalOptions;
use std::path::Path;

/// Version of [`Study::fingerprint`] (its `vN-` prefix).
pub const FINGERPRINT_VERSION: u32 = 3;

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
        format!(
            "v{FINGERPRINT_VERSION}-{:016x}",
            fnv1a(canonical.as_bytes())
        )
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
        GridPoints::new(&self.axes, &self.base)
    }
}

/// 64-bit FNV-1a of `bytes`: the fingerprint's hash (short text; the
/// fingerprints of earlier runs stay valid).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
