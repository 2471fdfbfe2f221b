//! Output sets: the named columns a model writes and how each follows from
//! its signals and power forms ([`super::VehicleSystem`]).

/// How one output column is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// RMS of signal `s`.
    Rms(usize),
    /// RMS of signal `s` times model constant `k` (e.g. tire load per
    /// unit deflection over the static load).
    RmsScaled(usize, usize),
    /// ISO 2631-1 Wk-weighted RMS of signal 0 (NaN when not computed).
    WeightedRms,
    /// Mean of power form `k`, W.
    PowerMean(usize),
    /// RMS of power form `k`, W.
    PowerRms(usize),
    /// L10 travel life of actuator `k`, hours (paper Eq. 7).
    LifeHours(usize),
    /// Probability that the dynamic load of signal `s` (a tire deflection)
    /// times constant `k` falls below −1 (the tire leaves the road).
    Liftoff(usize, usize),
    /// Largest of the earlier columns listed.
    Max(&'static [usize]),
    /// Smallest of the earlier columns listed.
    Min(&'static [usize]),
}

/// One output column of a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// CSV column name.
    pub name: &'static str,
    /// Unit, as written in the README (`m/s^2`, `W`, `-`, ...).
    pub unit: &'static str,
    /// What the column is, in words (axis labels, reports).
    pub meaning: &'static str,
    pub rule: Rule,
}

/// A model's output columns, in CSV order (after `stable` and `status`).
pub type OutputSet = &'static [Column];

/// Shorthand for the output-set tables of the models.
pub const fn column(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    rule: Rule,
) -> Column {
    Column {
        name,
        unit,
        meaning,
        rule,
    }
}

/// Whether `value` is an acceptable value of `column`: finite, except an
/// uncomputed weighted RMS (NaN) and an infinite life (no motion or no
/// load).
pub fn admissible(column: &Column, value: f64) -> bool {
    match column.rule {
        Rule::WeightedRms => value.is_finite() || value.is_nan(),
        Rule::LifeHours(_) => value == f64::INFINITY || value.is_finite(),
        Rule::Min(_) => value == f64::INFINITY || value.is_finite(),
        _ => value.is_finite(),
    }
}
