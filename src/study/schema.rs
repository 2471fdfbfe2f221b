//! The study file's schema as serde reads it (`deny_unknown_fields`: an
//! unknown key is an error at its line), before validation.

use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StudyFile {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: Option<String>,
    pub(super) vehicle: toml::Table,
    pub(super) actuator: ActuatorSection,
    pub(super) road: RoadSection,
    #[serde(default)]
    pub(super) outputs: OutputsSection,
    #[serde(default)]
    pub(super) grid: Option<toml::Table>,
    #[serde(default)]
    pub(super) baseline: Option<toml::Table>,
    #[serde(default)]
    pub(super) objectives: Option<toml::Table>,
    #[serde(default)]
    pub(super) constraints: Option<toml::Table>,
    #[serde(default)]
    pub(super) schedule: Option<toml::Table>,
    #[serde(default)]
    pub(super) conditions: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputsSection {
    #[serde(default = "yes")]
    pub(super) weighted_acceleration: bool,
    #[serde(default)]
    pub(super) seat: Option<Vec<f64>>,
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
pub(super) struct ActuatorSection {
    pub(super) motor_constant: f64,
    #[serde(default)]
    pub(super) coil_resistance: f64,
    pub(super) load_resistance: f64,
    #[serde(default)]
    pub(super) skyhook_gain: f64,
    #[serde(default = "one")]
    pub(super) damping_multiplier: f64,
    #[serde(default = "gsx20_rating")]
    pub(super) dynamic_load_rating: f64,
    #[serde(default = "gsx20_lead")]
    pub(super) lead: f64,
    #[serde(default)]
    pub(super) preload: f64,
    #[serde(default)]
    pub(super) front: Option<AxleActuatorSection>,
    #[serde(default)]
    pub(super) rear: Option<AxleActuatorSection>,
}

/// `[actuator.front]` / `[actuator.rear]`: keys of `[actuator]` that this
/// axle overrides (multi-wheel models).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AxleActuatorSection {
    pub(super) motor_constant: Option<f64>,
    pub(super) coil_resistance: Option<f64>,
    pub(super) load_resistance: Option<f64>,
    pub(super) skyhook_gain: Option<f64>,
    pub(super) damping_multiplier: Option<f64>,
    pub(super) dynamic_load_rating: Option<f64>,
    pub(super) lead: Option<f64>,
    pub(super) preload: Option<f64>,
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
pub(super) struct RoadSection {
    pub(super) kind: String,
    pub(super) class: Option<String>,
    pub(super) gq_n0: Option<f64>,
    pub(super) roughness: Option<f64>,
    pub(super) waviness: Option<f64>,
    pub(super) speed: Option<f64>,
    pub(super) cutoff: Option<f64>,
    pub(super) band: Option<Vec<f64>>,
    pub(super) sections_per_decade: Option<f64>,
    pub(super) amplitude: Option<f64>,
    pub(super) frequency: Option<f64>,
    pub(super) mode: Option<String>,
    pub(super) tracks: Option<String>,
    pub(super) wheelbase_delay: Option<bool>,
    pub(super) pade_order: Option<i64>,
}
