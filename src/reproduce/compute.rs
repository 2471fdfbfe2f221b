//! Everything the report shows, computed once.

use super::error::ReproduceError;
use super::modes::{self, ModeCurves, Table1Row};
use super::paper;
use super::rig::{self, RigCurves};
use super::section6::{self, RandomRoadPoint};
use super::selfpowered::{self, Balance};
use super::trends::{self, CellVerdict, TrendCurves};
use crate::actuator::Actuator;

/// Samples of each frequency curve (log-spaced).
pub const CURVE_POINTS: usize = 121;
/// Skyhook gains of the Sec. V scan: 0 to [`SKYHOOK_MAX`] N s/m.
pub const SKYHOOK_POINTS: usize = 41;
/// Largest skyhook gain scanned, N s/m (holds the crossing of every coil
/// resistance in [`selfpowered::COILS`]).
pub const SKYHOOK_MAX: f64 = 2e5;

/// The computed reproduction.
#[derive(Debug, Clone, PartialEq)]
pub struct Results {
    pub table1: Vec<Table1Row>,
    pub fig3: ModeCurves,
    /// Sec. VI at n = 0.5, 1, 5 ([`paper::TABLE2_N`]).
    pub sec6: Vec<RandomRoadPoint>,
    /// Sec. VI at n = 1, 5 with the paper's 35 Ω (c = 1255.2 N s/m).
    pub sec6_35ohm: Vec<RandomRoadPoint>,
    pub trends: TrendCurves,
    /// `verdicts[claim][range]`.
    pub verdicts: [[CellVerdict; 3]; 3],
    pub natural_frequencies: (f64, f64),
    pub balance: Balance,
    pub rig: RigCurves,
    pub static_paper: f64,
    pub static_true: f64,
    pub l10_in: f64,
    pub l10_quoted_load: f64,
}

impl Results {
    /// Sec. VI at control parameter `n` (one of [`paper::TABLE2_N`]).
    pub fn sec6_at(&self, n: f64) -> &RandomRoadPoint {
        self.sec6.iter().find(|p| p.n == n).expect("computed n")
    }

    /// The Sec. V crossing for coil resistance `coil`.
    pub fn crossing(&self, coil: f64) -> Option<f64> {
        self.balance
            .crossings
            .iter()
            .find(|c| c.0 == coil)
            .and_then(|c| c.1)
    }
}

/// Computes the reproduction.
pub fn compute() -> Result<Results, ReproduceError> {
    let trends = trends::curves(CURVE_POINTS)?;
    let verdicts = trends::verdicts(&trends)?;
    let ohm35 = Actuator {
        motor_constant: paper::MOTOR_CONSTANT,
        coil_resistance: 0.0,
        load_resistance: paper::PAPER_RESISTANCE,
        skyhook_gain: 0.0,
        damping_multiplier: 1.0,
        ..Actuator::default()
    };
    Ok(Results {
        table1: modes::table1()?,
        fig3: modes::fig3_curves(CURVE_POINTS)?,
        sec6: paper::TABLE2_N
            .iter()
            .map(|&n| section6::random_road(n))
            .collect::<Result<_, _>>()?,
        sec6_35ohm: [1.0, 5.0]
            .iter()
            .map(|&n| section6::random_road_with(n, ohm35))
            .collect::<Result<_, _>>()?,
        trends,
        verdicts,
        natural_frequencies: trends::natural_frequencies(),
        balance: selfpowered::balance_curves(SKYHOOK_MAX, SKYHOOK_POINTS)?,
        rig: rig::curves(paper::AMPLITUDE, CURVE_POINTS)?,
        static_paper: section6::static_tire_deflection_paper(),
        static_true: section6::static_tire_deflection(),
        l10_in: rig::l10_travel_inches(),
        l10_quoted_load: rig::load_for_quoted_travel(),
    })
}
