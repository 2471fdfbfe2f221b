//! `[road]`: a random (ISO 8608 or power-law) or harmonic road, validated
//! with the key and line of any error.

use super::error::StudyError;
use super::locator::{expected_value, require, Locator};
use super::schema::RoadSection;
use crate::design::{fit_invalidity, out_of_range, RoadLevel, RoadSpec, MAX_CUTOFF, SPEED_RANGE};
use crate::road::{iso8608_gq_n0, FilterFit, HarmonicMode, HarmonicRoad};

pub(super) fn road(s: &RoadSection, cx: &Locator) -> Result<RoadSpec, StudyError> {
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
