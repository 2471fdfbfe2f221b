//! Sec. VI: the quarter car on the smooth highway at 30 m/s with the
//! damping scaled by the control parameter n (c = n c_eq,
//! `actuator.damping_multiplier = n`), and the static tire deflection of
//! Sec. VI C.

use super::error::{column, stable, ReproduceError};
use super::paper;
use crate::actuator::Actuator;
use crate::design::Design;
use crate::model::G;

/// The quarter car's random-road outputs at one n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomRoadPoint {
    pub n: f64,
    pub rel_vel_rms: f64,
    pub a_rms: f64,
    pub a_w_rms: f64,
    pub tire_defl_rms: f64,
    pub tire_load_ratio: f64,
    pub power_mean: f64,
    pub power_rms: f64,
}

/// The design of Sec. VI at control parameter `n` (and `actuator` as given).
pub fn design(n: f64, actuator: Actuator) -> Result<Design, ReproduceError> {
    Ok(Design::new(
        paper::quarter_car(),
        Actuator {
            damping_multiplier: n,
            ..actuator
        },
        paper::smooth_highway(),
    )?)
}

/// Sec. VI E at `n`: lossless damper c_eq = 2ζ√(k1 m1), c = n c_eq.
pub fn random_road(n: f64) -> Result<RandomRoadPoint, ReproduceError> {
    random_road_with(n, paper::lossless_damper(paper::c_eq()))
}

/// Sec. VI E at `n` with another actuator (the 35 Ω reading).
pub fn random_road_with(n: f64, actuator: Actuator) -> Result<RandomRoadPoint, ReproduceError> {
    let what = format!("quarter car on the smooth highway, n = {n}");
    let o = stable(design(n, actuator)?.evaluate(), &what)?;
    let c = |name: &str| column(&o, name, &what);
    Ok(RandomRoadPoint {
        n,
        rel_vel_rms: c("rel_vel_rms")?,
        a_rms: c("a_rms")?,
        a_w_rms: c("a_w_rms")?,
        tire_defl_rms: c("tire_defl_rms")?,
        tire_load_ratio: c("tire_load_ratio")?,
        power_mean: c("power_mean")?,
        power_rms: c("power_rms")?,
    })
}

/// The paper's static tire deflection x0 = (m1 + m2)/k2 (Sec. VI C: no g;
/// the result is kg/(N/m), not a length).
pub fn static_tire_deflection_paper() -> f64 {
    (paper::M1 + paper::M2) / paper::K2
}

/// The static tire deflection (m1 + m2) g / k2, m.
pub fn static_tire_deflection() -> f64 {
    (paper::M1 + paper::M2) * G / paper::K2
}
