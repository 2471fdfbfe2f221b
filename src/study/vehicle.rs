//! The `[vehicle]` section: one schema per model, chosen by `model`.

use super::error::StudyError;
use super::locator::{expected_value, missing_field, plain_words, require, Locator};
use crate::model::axles::AxleSetup;
use crate::model::full7dof::FullCar7;
use crate::model::half2dof::HalfCar2;
use crate::model::half4dof::HalfCar4;
use crate::model::quarter::QuarterCar;
use crate::model::rig::Rig;
use crate::model::{Vehicle, MODEL_NAMES};
use serde::de::DeserializeOwned;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuarterSection {
    #[allow(dead_code)]
    model: Option<String>,
    sprung_mass: f64,
    unsprung_mass: f64,
    suspension_stiffness: f64,
    tire_stiffness: f64,
    #[serde(default)]
    tire_damping: f64,
    #[serde(default)]
    passive_damping: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HalfCar2Section {
    #[allow(dead_code)]
    model: String,
    body_mass: f64,
    inertia: f64,
    front_distance: f64,
    rear_distance: f64,
    front_stiffness: f64,
    rear_stiffness: f64,
    #[serde(default)]
    front_passive_damping: f64,
    #[serde(default)]
    rear_passive_damping: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HalfCar4Section {
    #[allow(dead_code)]
    model: String,
    body_mass: f64,
    inertia: f64,
    front_distance: f64,
    rear_distance: f64,
    front_unsprung_mass: f64,
    rear_unsprung_mass: f64,
    front_suspension_stiffness: f64,
    rear_suspension_stiffness: f64,
    front_tire_stiffness: f64,
    rear_tire_stiffness: f64,
    #[serde(default)]
    tire_damping: f64,
    #[serde(default)]
    front_passive_damping: f64,
    #[serde(default)]
    rear_passive_damping: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FullCar7Section {
    #[allow(dead_code)]
    model: String,
    body_mass: f64,
    pitch_inertia: f64,
    roll_inertia: f64,
    front_distance: f64,
    rear_distance: f64,
    front_track: f64,
    rear_track: f64,
    front_unsprung_mass: f64,
    rear_unsprung_mass: f64,
    front_suspension_stiffness: f64,
    rear_suspension_stiffness: f64,
    front_tire_stiffness: f64,
    rear_tire_stiffness: f64,
    #[serde(default)]
    tire_damping: f64,
    #[serde(default)]
    front_passive_damping: f64,
    #[serde(default)]
    rear_passive_damping: f64,
    #[serde(default)]
    front_antiroll_stiffness: f64,
    #[serde(default)]
    rear_antiroll_stiffness: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RigSection {
    #[allow(dead_code)]
    model: String,
    mass: f64,
    stiffness: f64,
    #[serde(default)]
    passive_damping: f64,
    #[serde(default = "one")]
    rectifier_efficiency: f64,
}

fn one() -> f64 {
    1.0
}

/// The vehicle of a `[vehicle]` table: its `model` (default `"quarter"`)
/// picks the schema; a key of another model, a missing key or a value out
/// of range is an error naming the key and its line.
pub fn vehicle(table: &toml::Table, cx: &Locator) -> Result<Vehicle, StudyError> {
    let model = match table.get("model") {
        None => "quarter",
        Some(toml::Value::String(m)) => m.as_str(),
        Some(other) => {
            return Err(cx.error(
                "vehicle.model",
                format!("expected a string, found {}", other.type_str()),
            ))
        }
    };
    match model {
        "quarter" => quarter(&section(table, model, cx)?, cx).map(Vehicle::Quarter),
        "half-2dof" => half2dof(&section(table, model, cx)?, cx).map(Vehicle::Half2Dof),
        "rig" => rig(&section(table, model, cx)?, cx).map(Vehicle::Rig),
        "half-4dof" => half4dof(&section(table, model, cx)?, cx).map(Vehicle::Half4Dof),
        "full-7dof" => full7dof(&section(table, model, cx)?, cx).map(Vehicle::Full7Dof),
        other => Err(cx.error(
            "vehicle.model",
            format!(
                "unknown model \"{other}\": expected one of {}",
                MODEL_NAMES.map(|m| format!("\"{m}\"")).join(", "),
            ),
        )),
    }
}

/// Deserialises the table as model `model`'s schema.
fn section<T: DeserializeOwned>(
    table: &toml::Table,
    model: &str,
    cx: &Locator,
) -> Result<T, StudyError> {
    let value = toml::Value::Table(table.clone());
    serde_path_to_error::deserialize(value).map_err(|e| {
        let message = plain_words(e.inner().message().trim());
        if let Some(field) = missing_field(&message) {
            let key = format!("vehicle.{field}");
            let mut err = cx.error(
                "vehicle",
                format!(
                    "missing required key `{field}` for model \"{model}\": expected {}",
                    expected_value(&key)
                ),
            );
            err.key = Some(key);
            return err;
        }
        if let Some(rest) = message.strip_prefix("unknown field `") {
            let field = &rest[..rest.find('`').unwrap_or(rest.len())];
            let expected = rest.find("expected").map_or("", |i| &rest[i..]);
            return cx.error(
                &format!("vehicle.{field}"),
                format!("not a key of model \"{model}\" ({expected})"),
            );
        }
        let path = e.path().to_string();
        let key = if path.is_empty() || path == "." {
            "vehicle".to_string()
        } else {
            format!("vehicle.{path}")
        };
        cx.error(&key, message)
    })
}

fn quarter(s: &QuarterSection, cx: &Locator) -> Result<QuarterCar, StudyError> {
    Ok(QuarterCar {
        sprung_mass: require(cx, "vehicle.sprung_mass", s.sprung_mass, true, "kg")?,
        unsprung_mass: require(cx, "vehicle.unsprung_mass", s.unsprung_mass, true, "kg")?,
        suspension_stiffness: require(
            cx,
            "vehicle.suspension_stiffness",
            s.suspension_stiffness,
            true,
            "N/m",
        )?,
        tire_stiffness: require(cx, "vehicle.tire_stiffness", s.tire_stiffness, true, "N/m")?,
        tire_damping: require(cx, "vehicle.tire_damping", s.tire_damping, false, "N s/m")?,
        passive_damping: require(
            cx,
            "vehicle.passive_damping",
            s.passive_damping,
            false,
            "N s/m",
        )?,
    })
}

fn half2dof(s: &HalfCar2Section, cx: &Locator) -> Result<HalfCar2, StudyError> {
    let pos = |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, true, unit);
    let nonneg =
        |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, false, unit);
    Ok(HalfCar2 {
        body_mass: pos("body_mass", s.body_mass, "kg")?,
        inertia: pos("inertia", s.inertia, "kg m^2")?,
        front_distance: pos("front_distance", s.front_distance, "m")?,
        rear_distance: pos("rear_distance", s.rear_distance, "m")?,
        front_stiffness: pos("front_stiffness", s.front_stiffness, "N/m")?,
        rear_stiffness: pos("rear_stiffness", s.rear_stiffness, "N/m")?,
        front_passive_damping: nonneg("front_passive_damping", s.front_passive_damping, "N s/m")?,
        rear_passive_damping: nonneg("rear_passive_damping", s.rear_passive_damping, "N s/m")?,
    })
}

fn half4dof(s: &HalfCar4Section, cx: &Locator) -> Result<HalfCar4, StudyError> {
    let pos = |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, true, unit);
    let nonneg =
        |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, false, unit);
    Ok(HalfCar4 {
        body_mass: pos("body_mass", s.body_mass, "kg")?,
        inertia: pos("inertia", s.inertia, "kg m^2")?,
        front_distance: pos("front_distance", s.front_distance, "m")?,
        rear_distance: pos("rear_distance", s.rear_distance, "m")?,
        front_unsprung_mass: pos("front_unsprung_mass", s.front_unsprung_mass, "kg")?,
        rear_unsprung_mass: pos("rear_unsprung_mass", s.rear_unsprung_mass, "kg")?,
        front_suspension_stiffness: pos(
            "front_suspension_stiffness",
            s.front_suspension_stiffness,
            "N/m",
        )?,
        rear_suspension_stiffness: pos(
            "rear_suspension_stiffness",
            s.rear_suspension_stiffness,
            "N/m",
        )?,
        front_tire_stiffness: pos("front_tire_stiffness", s.front_tire_stiffness, "N/m")?,
        rear_tire_stiffness: pos("rear_tire_stiffness", s.rear_tire_stiffness, "N/m")?,
        tire_damping: nonneg("tire_damping", s.tire_damping, "N s/m")?,
        front_passive_damping: nonneg("front_passive_damping", s.front_passive_damping, "N s/m")?,
        rear_passive_damping: nonneg("rear_passive_damping", s.rear_passive_damping, "N s/m")?,
        setup: AxleSetup::default(),
    })
}

fn full7dof(s: &FullCar7Section, cx: &Locator) -> Result<FullCar7, StudyError> {
    let pos = |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, true, unit);
    let nonneg =
        |key: &str, v: f64, unit: &str| require(cx, &format!("vehicle.{key}"), v, false, unit);
    Ok(FullCar7 {
        body_mass: pos("body_mass", s.body_mass, "kg")?,
        pitch_inertia: pos("pitch_inertia", s.pitch_inertia, "kg m^2")?,
        roll_inertia: pos("roll_inertia", s.roll_inertia, "kg m^2")?,
        front_distance: pos("front_distance", s.front_distance, "m")?,
        rear_distance: pos("rear_distance", s.rear_distance, "m")?,
        front_track: pos("front_track", s.front_track, "m")?,
        rear_track: pos("rear_track", s.rear_track, "m")?,
        front_unsprung_mass: pos("front_unsprung_mass", s.front_unsprung_mass, "kg")?,
        rear_unsprung_mass: pos("rear_unsprung_mass", s.rear_unsprung_mass, "kg")?,
        front_suspension_stiffness: pos(
            "front_suspension_stiffness",
            s.front_suspension_stiffness,
            "N/m",
        )?,
        rear_suspension_stiffness: pos(
            "rear_suspension_stiffness",
            s.rear_suspension_stiffness,
            "N/m",
        )?,
        front_tire_stiffness: pos("front_tire_stiffness", s.front_tire_stiffness, "N/m")?,
        rear_tire_stiffness: pos("rear_tire_stiffness", s.rear_tire_stiffness, "N/m")?,
        tire_damping: nonneg("tire_damping", s.tire_damping, "N s/m")?,
        front_passive_damping: nonneg("front_passive_damping", s.front_passive_damping, "N s/m")?,
        rear_passive_damping: nonneg("rear_passive_damping", s.rear_passive_damping, "N s/m")?,
        front_antiroll_stiffness: nonneg(
            "front_antiroll_stiffness",
            s.front_antiroll_stiffness,
            "N/m",
        )?,
        rear_antiroll_stiffness: nonneg(
            "rear_antiroll_stiffness",
            s.rear_antiroll_stiffness,
            "N/m",
        )?,
        setup: AxleSetup::default(),
    })
}

fn rig(s: &RigSection, cx: &Locator) -> Result<Rig, StudyError> {
    let eta = s.rectifier_efficiency;
    if !(eta > 0.0 && eta <= 1.0) {
        return Err(cx.error(
            "vehicle.rectifier_efficiency",
            format!("expected a number in (0, 1] (the fraction of the electrical power the rectifier delivers), got {eta}"),
        ));
    }
    Ok(Rig {
        mass: require(cx, "vehicle.mass", s.mass, true, "kg")?,
        stiffness: require(cx, "vehicle.stiffness", s.stiffness, true, "N/m")?,
        passive_damping: require(
            cx,
            "vehicle.passive_damping",
            s.passive_damping,
            false,
            "N s/m",
        )?,
        rectifier_efficiency: eta,
    })
}
