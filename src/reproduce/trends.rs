//! Table II: how damping (the control parameter n, c = n c_eq) moves body
//! acceleration, tire deflection and harvested power of the quarter car
//! on a harmonic road, per frequency range (harmonic, n = 0.5, 1, 5).
//!
//! The ranges are fixed by the model, not chosen to fit the table: low
//! from the sweep's 0.5 Hz to the body mode, mid from the body mode to the
//! wheel-hop mode, high from the wheel-hop mode to 20 Hz (undamped natural
//! frequencies of Fig. 1's two masses; the sweep is Sec. III's).

use super::error::{column, stable, ReproduceError};
use super::modes::log_space;
use super::paper;
use crate::actuator::Actuator;
use crate::design::{Design, RoadSpec};
use crate::road::{HarmonicMode, HarmonicRoad};
use std::f64::consts::PI;

/// The quantities of Table II, as regenopt columns.
pub const QUANTITIES: [(&str, &str); 3] = [
    ("a_rms", "body acceleration"),
    ("tire_defl_rms", "tire deflection"),
    ("power_mean", "harvested power"),
];

/// The paper's claim in one cell: `outputs(n = hi) > outputs(n = lo)`
/// (indices into [`paper::TABLE2_N`]) per frequency range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    /// Index into [`QUANTITIES`].
    pub quantity: usize,
    /// The paper's ordering, per range: (larger n index, smaller n index),
    /// i.e. the quantity at `.0` exceeds the quantity at `.1`.
    pub larger: [(usize, usize); 3],
    /// The paper's words per range.
    pub words: [&'static str; 3],
}

/// Table II as the paper prints it (n indices: 0 → 0.5, 1 → 1, 2 → 5).
pub const CLAIMS: [Claim; 3] = [
    // x1'' (n=5) < x1'' (n=0.5) at low; (n=0.5) < (n=5) at mid and high.
    Claim {
        quantity: 0,
        larger: [(0, 2), (2, 0), (2, 0)],
        words: [
            "a(n=5) < a(n=0.5): higher damping better",
            "a(n=0.5) < a(n=5): lower damping better",
            "a(n=0.5) < a(n=5): lower damping better",
        ],
    },
    // x0(n=1) > x0(n=5) at low and high; x0(n=5) > x0(n=1) at mid.
    Claim {
        quantity: 1,
        larger: [(1, 2), (2, 1), (1, 2)],
        words: [
            "x0(n=1) > x0(n=5)",
            "x0(n=5) > x0(n=1)",
            "x0(n=1) > x0(n=5)",
        ],
    },
    // P(n=5) > P(n=0.5) everywhere ("except at the natural frequency" mid).
    Claim {
        quantity: 2,
        larger: [(2, 0), (2, 0), (2, 0)],
        words: [
            "P(n=5) > P(n=0.5)",
            "P(n=5) > P(n=0.5) (except at the natural frequency)",
            "P(n=5) > P(n=0.5)",
        ],
    },
];

/// Undamped natural frequencies of the quarter car (body, wheel hop), Hz.
pub fn natural_frequencies() -> (f64, f64) {
    let (m1, m2, k1, k2) = (paper::M1, paper::M2, paper::K1, paper::K2);
    // m1 m2 ω⁴ − (k1 m2 + (k1 + k2) m1) ω² + k1 k2 = 0.
    let b = k1 * m2 + (k1 + k2) * m1;
    let disc = (b * b - 4.0 * m1 * m2 * k1 * k2).sqrt();
    let lo = 2.0 * k1 * k2 / (b + disc); // the small root, without cancellation
    let hi = (b + disc) / (2.0 * m1 * m2);
    (lo.sqrt() / (2.0 * PI), hi.sqrt() / (2.0 * PI))
}

/// Frequency ranges (low, mid, high), Hz.
pub fn ranges() -> [[f64; 2]; 3] {
    let (fb, fw) = natural_frequencies();
    [[paper::SWEEP[0], fb], [fb, fw], [fw, paper::SWEEP[1]]]
}

/// Harmonic responses over frequency for each n.
#[derive(Debug, Clone, PartialEq)]
pub struct TrendCurves {
    pub frequencies: Vec<f64>,
    /// `values[n][quantity][k]`, n in [`paper::TABLE2_N`] order.
    pub values: Vec<[Vec<f64>; 3]>,
}

/// The quarter car at `frequency`, Y = 5 mm, c = n c_eq.
fn point(n: f64, frequency: f64) -> Result<[f64; 3], ReproduceError> {
    let design = Design::new(
        paper::quarter_car(),
        Actuator {
            damping_multiplier: n,
            ..paper::lossless_damper(paper::c_eq())
        },
        RoadSpec::Harmonic(HarmonicRoad {
            amplitude: paper::AMPLITUDE,
            frequency,
            mode: HarmonicMode::Bounce,
        }),
    )?;
    let what = format!("quarter car, harmonic {frequency} Hz, n = {n}");
    let o = stable(design.evaluate(), &what)?;
    let mut out = [0.0; 3];
    for (v, (name, _)) in out.iter_mut().zip(QUANTITIES) {
        *v = column(&o, name, &what)?;
    }
    Ok(out)
}

/// The curves over Sec. III's sweep, `count` log-spaced frequencies.
pub fn curves(count: usize) -> Result<TrendCurves, ReproduceError> {
    let frequencies = log_space(paper::SWEEP[0], paper::SWEEP[1], count);
    let mut values = Vec::new();
    for n in paper::TABLE2_N {
        let mut per: [Vec<f64>; 3] = Default::default();
        for &f in &frequencies {
            let p = point(n, f)?;
            for q in 0..3 {
                per[q].push(p[q]);
            }
        }
        values.push(per);
    }
    Ok(TrendCurves {
        frequencies,
        values,
    })
}

/// One cell of Table II as regenopt finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellVerdict {
    /// Share of the range (in log frequency, by the curve's samples) where
    /// the paper's ordering holds, 0–1.
    pub share: f64,
    /// The ratio quantity(first n) / quantity(second n) at the range's
    /// geometric centre.
    pub ratio_at_centre: f64,
    pub centre_hz: f64,
}

/// Evaluates every claim on the curves (the centre point is computed
/// exactly, not read off the samples).
pub fn verdicts(c: &TrendCurves) -> Result<[[CellVerdict; 3]; 3], ReproduceError> {
    let ranges = ranges();
    let mut out = [[CellVerdict {
        share: 0.0,
        ratio_at_centre: 0.0,
        centre_hz: 0.0,
    }; 3]; 3];
    for (qi, claim) in CLAIMS.iter().enumerate() {
        let q = claim.quantity;
        for (ri, range) in ranges.iter().enumerate() {
            let (big, small) = claim.larger[ri];
            let inside: Vec<usize> = (0..c.frequencies.len())
                .filter(|&k| c.frequencies[k] >= range[0] && c.frequencies[k] <= range[1])
                .collect();
            let holds = inside
                .iter()
                .filter(|&&k| c.values[big][q][k] > c.values[small][q][k])
                .count();
            let centre = (range[0] * range[1]).sqrt();
            let (pb, ps) = (
                point(paper::TABLE2_N[big], centre)?,
                point(paper::TABLE2_N[small], centre)?,
            );
            out[qi][ri] = CellVerdict {
                share: holds as f64 / inside.len().max(1) as f64,
                ratio_at_centre: pb[q] / ps[q],
                centre_hz: centre,
            };
        }
    }
    Ok(out)
}
