//! Sec. IV: the regenerative rig (Fig. 7) — 50 kg on springs and the
//! GSX20, base driven by a shaker, the generator on a 100 Ω load — and
//! the roller screw's L10 travel of Eq. 7.

use super::error::{column, stable, ReproduceError};
use super::modes::log_space;
use super::paper;
use crate::actuator::Actuator;
use crate::design::{Design, RoadSpec};
use crate::life::{GSX20_DYNAMIC_LOAD_RATING, GSX20_LEAD, INCH};
use crate::model::rig::Rig;
use crate::model::Vehicle;
use crate::road::{HarmonicMode, HarmonicRoad};

/// Assumption: the rig's support stiffness, N/m. The paper gives none; a
/// scaled quarter car keeps the quarter car's ω_n = 7.56 rad/s (Sec. II,
/// III): k = m ω_n² = 2857.7 N/m.
pub fn stiffness() -> f64 {
    paper::RIG_MASS * paper::OMEGA_N_QUOTED * paper::OMEGA_N_QUOTED
}

/// The rig with rectifier efficiency `eta` (multiplies the electrical
/// power, not the force).
pub fn rig(eta: f64) -> Rig {
    Rig {
        mass: paper::RIG_MASS,
        stiffness: stiffness(),
        passive_damping: 0.0,
        rectifier_efficiency: eta,
    }
}

/// The rig's actuator: GSX20 k_a (Sec. VI A), no coil resistance (not
/// given), 100 Ω load (Sec. IV B).
pub fn actuator() -> Actuator {
    Actuator {
        motor_constant: paper::MOTOR_CONSTANT,
        coil_resistance: 0.0,
        load_resistance: paper::RIG_LOAD,
        skyhook_gain: 0.0,
        damping_multiplier: 1.0,
        ..Actuator::default()
    }
}

/// The rig's curves over Sec. IV's 1–10 Hz sweep at amplitude `amplitude`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigCurves {
    pub amplitude: f64,
    pub frequencies: Vec<f64>,
    /// Mean power in the load with η = 1, W.
    pub power: Vec<f64>,
    /// With η = 0.8 (the paper's actuator efficiency), W.
    pub power_eta: Vec<f64>,
    /// Peak stroke velocity √2 · rel_vel_rms, m/s.
    pub peak_velocity: Vec<f64>,
}

fn rig_point(eta: f64, frequency: f64, amplitude: f64) -> Result<(f64, f64), ReproduceError> {
    let design = Design::new(
        Vehicle::Rig(rig(eta)),
        actuator(),
        RoadSpec::Harmonic(HarmonicRoad {
            amplitude,
            frequency,
            mode: HarmonicMode::Bounce,
        }),
    )?;
    let what = format!("rig at {frequency} Hz");
    let o = stable(design.evaluate(), &what)?;
    Ok((
        column(&o, "power_mean", &what)?,
        std::f64::consts::SQRT_2 * column(&o, "rel_vel_rms", &what)?,
    ))
}

/// Sweeps the rig.
pub fn curves(amplitude: f64, count: usize) -> Result<RigCurves, ReproduceError> {
    let frequencies = log_space(paper::RIG_SWEEP[0], paper::RIG_SWEEP[1], count);
    let (mut power, mut power_eta, mut peak_velocity) = (Vec::new(), Vec::new(), Vec::new());
    for &f in &frequencies {
        let (p, v) = rig_point(1.0, f, amplitude)?;
        power.push(p);
        peak_velocity.push(v);
        power_eta.push(rig_point(paper::ACTUATOR_EFFICIENCY, f, amplitude)?.0);
    }
    Ok(RigCurves {
        amplitude,
        frequencies,
        power,
        power_eta,
        peak_velocity,
    })
}

/// Eq. 7 as the paper states it: L10 = (C/F)³ · S in millions of inches,
/// with the GSX20's C = 1230 lbf and S = 0.4 in, at F = 500 N; in inches.
pub fn l10_travel_inches() -> f64 {
    let s_in = GSX20_LEAD / INCH;
    (GSX20_DYNAMIC_LOAD_RATING / paper::L10_LOAD).powi(3) * s_in * 1e6
}

/// The load at which Eq. 7 gives the paper's 6·10⁶ in, N.
pub fn load_for_quoted_travel() -> f64 {
    let s_in = GSX20_LEAD / INCH;
    GSX20_DYNAMIC_LOAD_RATING * (s_in * 1e6 / paper::L10_QUOTED_IN).cbrt()
}
