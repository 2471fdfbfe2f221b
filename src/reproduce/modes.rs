//! Sec. II–III: harvestable power of the bounce, pitch and roll modes
//! (Fig. 3) and Table I at 20 Hz, from regenopt's `half-2dof` (the
//! paper's Fig. 2 model, Eq. 4–5) and `quarter` (Fig. 1, Eq. 3) models
//! with an equivalent lossless damper c = 2ζω_n m at every end.

use super::error::ReproduceError;
use super::paper;
use crate::design::{Design, RoadSpec};
use crate::model::half2dof::HalfCar2;
use crate::model::Vehicle;
use crate::road::{HarmonicMode, HarmonicRoad};

/// The three modes in Table I's order.
pub const MODES: [HarmonicMode; 3] = [
    HarmonicMode::Bounce,
    HarmonicMode::Pitch,
    HarmonicMode::Roll,
];

/// The half car a mode is computed on: Sec. III's car for bounce and
/// pitch, the a = b roll model for roll (with `roll_inertia`).
pub fn car_for(mode: HarmonicMode, roll_inertia: f64) -> HalfCar2 {
    match mode {
        HarmonicMode::Roll => paper::roll_car(roll_inertia),
        _ => paper::pitch_car(),
    }
}

/// Mean power of one half-2dof design on a harmonic road: (front, rear), W.
pub fn end_powers(
    car: HalfCar2,
    mode: HarmonicMode,
    frequency: f64,
    amplitude: f64,
) -> Result<(f64, f64), ReproduceError> {
    let design = Design::new(
        Vehicle::Half2Dof(car),
        paper::lossless_damper(paper::c_eq()),
        RoadSpec::Harmonic(HarmonicRoad {
            amplitude,
            frequency,
            mode,
        }),
    )?;
    let what = format!("half-2dof {} at {frequency} Hz", mode.name());
    let o = super::error::stable(design.evaluate(), &what)?;
    Ok((
        super::error::column(&o, "power_mean_front", &what)?,
        super::error::column(&o, "power_mean_rear", &what)?,
    ))
}

/// Power per wheel as Table I reports it: the average of the two ends
/// (Sec. II: "the average value of the power from the two wheels is used
/// for the roll and pitch modes"), W.
pub fn per_wheel(
    mode: HarmonicMode,
    frequency: f64,
    amplitude: f64,
    roll_inertia: f64,
) -> Result<f64, ReproduceError> {
    let (f, r) = end_powers(car_for(mode, roll_inertia), mode, frequency, amplitude)?;
    Ok(0.5 * (f + r))
}

/// Eq. 3: the quarter car with tire (Fig. 1) on a harmonic road, W.
pub fn quarter_power(frequency: f64, amplitude: f64) -> Result<f64, ReproduceError> {
    let design = Design::new(
        paper::quarter_car(),
        paper::lossless_damper(paper::c_eq()),
        RoadSpec::Harmonic(HarmonicRoad {
            amplitude,
            frequency,
            mode: HarmonicMode::Bounce,
        }),
    )?;
    let what = format!("quarter car at {frequency} Hz");
    let o = super::error::stable(design.evaluate(), &what)?;
    super::error::column(&o, "power_mean", &what)
}

/// One row of Table I as regenopt computes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1Row {
    pub mode: HarmonicMode,
    /// The paper's theoretical and experimental values, W per wheel.
    pub paper_theory: f64,
    pub paper_experiment: f64,
    /// half-2dof, Y = 5 mm zero-to-peak (Sec. II), per wheel: the
    /// reproduced value.
    pub at_5mm: f64,
    /// The same model read with Y = 10 mm zero-to-peak (Sec. III's 10 mm
    /// taken as an amplitude).
    pub at_10mm: f64,
    /// The same model read with the abstract's 5 mm peak to peak (2.5 mm).
    pub at_2_5mm: f64,
    /// Front and rear end at 5 mm.
    pub ends_5mm: (f64, f64),
    /// The quarter car of Fig. 1 (Eq. 3) at 5 mm, per wheel.
    pub quarter_5mm: f64,
    /// Roll only: with DESIGN §4's roll inertia instead of the pitch one.
    pub roll_alt_inertia_5mm: Option<f64>,
}

/// Table I at 20 Hz.
pub fn table1() -> Result<Vec<Table1Row>, ReproduceError> {
    let f = paper::TABLE1_FREQUENCY;
    let y = paper::AMPLITUDE;
    let i = paper::PITCH_INERTIA;
    let mut rows = Vec::new();
    for (k, mode) in MODES.into_iter().enumerate() {
        let ends_5mm = end_powers(car_for(mode, i), mode, f, y)?;
        rows.push(Table1Row {
            mode,
            paper_theory: paper::TABLE1_THEORY[k],
            paper_experiment: paper::TABLE1_EXPERIMENT[k],
            at_5mm: 0.5 * (ends_5mm.0 + ends_5mm.1),
            at_10mm: per_wheel(mode, f, 2.0 * y, i)?,
            at_2_5mm: per_wheel(mode, f, 0.5 * y, i)?,
            ends_5mm,
            quarter_5mm: quarter_power(f, y)?,
            roll_alt_inertia_5mm: match mode {
                HarmonicMode::Roll => Some(per_wheel(mode, f, y, paper::ROLL_INERTIA_ALT)?),
                _ => None,
            },
        });
    }
    Ok(rows)
}

/// Fig. 3's curves: power per wheel against frequency for each mode
/// (half-2dof) and the quarter car's (Eq. 3), Y = 5 mm.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCurves {
    pub frequencies: Vec<f64>,
    /// Per mode in [`MODES`] order, W per wheel.
    pub modes: [Vec<f64>; 3],
    pub quarter: Vec<f64>,
}

/// `count` log-spaced values from `lo` to `hi` inclusive.
pub fn log_space(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..count)
        .map(|k| match k {
            0 => lo,
            _ if k + 1 == count => hi,
            _ => (a + (b - a) * k as f64 / (count - 1) as f64).exp(),
        })
        .collect()
}

/// Fig. 3 over the shaker's sweep, 0.5–20 Hz.
pub fn fig3_curves(count: usize) -> Result<ModeCurves, ReproduceError> {
    let frequencies = log_space(paper::SWEEP[0], paper::SWEEP[1], count);
    let y = paper::AMPLITUDE;
    let mut modes: [Vec<f64>; 3] = Default::default();
    for (k, mode) in MODES.into_iter().enumerate() {
        modes[k] = frequencies
            .iter()
            .map(|&f| per_wheel(mode, f, y, paper::PITCH_INERTIA))
            .collect::<Result<_, _>>()?;
    }
    let quarter = frequencies
        .iter()
        .map(|&f| quarter_power(f, y))
        .collect::<Result<_, _>>()?;
    Ok(ModeCurves {
        frequencies,
        modes,
        quarter,
    })
}
