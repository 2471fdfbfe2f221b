//! Sec. V: the self-powered balance. The quarter car on the smooth
//! highway with the GSX20 driven by a linear skyhook term on top of its
//! electrical damping, `F = −c_e ż − c_sky ẋ1` (DESIGN §2): the net mean
//! electrical power `E[−F ż − (F/k_a)² r_c]` against the skyhook gain, and
//! the gain where it crosses zero (beyond it the actuator needs more than
//! it harvests: the paper's Eq. 15–16 with P_c > 0).

use super::error::{column, stable, ReproduceError};
use super::paper;
use crate::actuator::Actuator;
use crate::design::Design;

/// The actuator of the balance: k_a = 209.6 N/A, coil `coil` Ω and a load
/// such that `k_a²/(r_c + R) = c_eq` (the paper's r is the whole circuit).
pub fn actuator(coil: f64, skyhook: f64) -> Actuator {
    Actuator {
        motor_constant: paper::MOTOR_CONSTANT,
        coil_resistance: coil,
        load_resistance: paper::load_for(paper::c_eq()) - coil,
        skyhook_gain: skyhook,
        damping_multiplier: 1.0,
        ..Actuator::default()
    }
}

/// (net mean power W, Wk-weighted RMS acceleration m/s²) at `skyhook`.
pub fn balance(coil: f64, skyhook: f64) -> Result<(f64, f64), ReproduceError> {
    let design = Design::new(
        paper::quarter_car(),
        actuator(coil, skyhook),
        paper::smooth_highway(),
    )?;
    let what = format!("self-powered balance, r_c = {coil} ohm, c_sky = {skyhook} N s/m");
    let o = stable(design.evaluate(), &what)?;
    Ok((
        column(&o, "power_mean", &what)?,
        column(&o, "a_w_rms", &what)?,
    ))
}

/// The balance curves and the crossing.
#[derive(Debug, Clone, PartialEq)]
pub struct Balance {
    pub gains: Vec<f64>,
    /// With the assumed coil resistance: net mean power, W.
    pub net_power: Vec<f64>,
    /// With a lossless coil (r_c = 0): net mean power, W.
    pub lossless_power: Vec<f64>,
    /// Wk-weighted RMS acceleration (the same for every coil), m/s².
    pub a_w_rms: Vec<f64>,
    /// (coil resistance Ω, skyhook gain N s/m where the net power is zero,
    /// if the scanned range holds a sign change), for each coil studied.
    pub crossings: Vec<(f64, Option<f64>)>,
    /// Wk-weighted RMS acceleration at the assumed coil's crossing, m/s².
    pub a_w_at_crossing: Option<f64>,
}

/// Net power at every gain with coil resistance `coil`.
fn scan(coil: f64, gains: &[f64]) -> Result<Vec<f64>, ReproduceError> {
    gains
        .iter()
        .map(|&g| balance(coil, g).map(|v| v.0))
        .collect()
}

/// The zero of the net power in the first scanned cell where it changes
/// sign (Brent, argmin, to 1e-12).
fn crossing(coil: f64, gains: &[f64], values: &[f64]) -> Result<Option<f64>, ReproduceError> {
    let Some(k) = (1..values.len()).find(|&k| values[k - 1] > 0.0 && values[k] <= 0.0) else {
        return Ok(None);
    };
    let f = |g: f64| balance(coil, g).map(|v| v.0).map_err(|e| e.to_string());
    crate::optim::root_1d(f, gains[k - 1], gains[k])
        .map(Some)
        .map_err(|reason| ReproduceError::Search {
            what: format!("zero of the net power, r_c = {coil} ohm"),
            reason,
        })
}

/// Coil resistances whose crossing is reported (Ω): the assumed 3 Ω and
/// a factor of about 3 either side, since the paper gives none.
pub const COILS: [f64; 3] = [1.0, paper::COIL_RESISTANCE, 10.0];

/// The scan 0..=`max` N s/m in `count` steps and the crossings.
pub fn balance_curves(max: f64, count: usize) -> Result<Balance, ReproduceError> {
    let gains: Vec<f64> = (0..count)
        .map(|k| max * k as f64 / (count - 1) as f64)
        .collect();
    let (mut net_power, mut a_w_rms) = (Vec::new(), Vec::new());
    for &g in &gains {
        let (p, a) = balance(paper::COIL_RESISTANCE, g)?;
        net_power.push(p);
        a_w_rms.push(a);
    }
    let lossless_power = scan(0.0, &gains)?;
    let mut crossings = Vec::new();
    for coil in COILS {
        let values = if coil == paper::COIL_RESISTANCE {
            net_power.clone()
        } else {
            scan(coil, &gains)?
        };
        crossings.push((coil, crossing(coil, &gains, &values)?));
    }
    crossings.push((0.0, crossing(0.0, &gains, &lossless_power)?));
    let assumed = crossings
        .iter()
        .find(|c| c.0 == paper::COIL_RESISTANCE)
        .and_then(|c| c.1);
    let a_w_at_crossing = match assumed {
        Some(g) => Some(balance(paper::COIL_RESISTANCE, g)?.1),
        None => None,
    };
    Ok(Balance {
        a_w_at_crossing,
        gains,
        net_power,
        lossless_power,
        a_w_rms,
        crossings,
    })
}
