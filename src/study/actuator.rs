//! `[actuator]`, its per-axle overrides and the other multi-wheel keys:
//! validated values with the key and line of any error.

use super::error::StudyError;
use super::locator::{require, Locator};
use super::schema::{ActuatorSection, StudyFile};
use crate::actuator::Actuator;

pub(super) fn actuator(s: &ActuatorSection, cx: &Locator) -> Result<Actuator, StudyError> {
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
pub(super) fn axle_setup(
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
