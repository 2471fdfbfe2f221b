//! Outputs of one design point and how every column of a model's output
//! set follows from the second-order statistics of its response.

use crate::life::{
    gaussian_cubic_mean, gaussian_mean_speed, life_hours, sinusoid_cubic_mean, sinusoid_mean_speed,
};
use crate::model::columns::admissible;
use crate::model::{quarter, ActuatorSignals, OutputSet, Rule, VehicleSystem};
use crate::special::LANES;
use smallvec::SmallVec;
use std::f64::consts::SQRT_2;

/// Columns an [`Outputs`] holds without a heap allocation: the quarter
/// car's, so that its hot loop does not allocate (larger models spill).
pub const INLINE_COLUMNS: usize = 11;

/// Whether every value is admissible for its column ([`admissible`]),
/// reading a column's rule only for a value that is not finite.
fn all_admissible(columns: OutputSet, values: &[f64]) -> bool {
    // The rule is read only for a value that is not finite (an uncomputed
    // a_w_rms is NaN on every unweighted point).
    columns
        .iter()
        .zip(values)
        .all(|(c, v)| v.is_finite() || admissible(c, *v))
}

/// Stationary outputs of a stable design point: one value per column of
/// its model's output set (SI units, see [`crate::model::Column::unit`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    columns: OutputSet,
    values: SmallVec<[f64; INLINE_COLUMNS]>,
}

/// The placeholder of a deferred lift-off column ([`Evaluation::finish`]):
/// no probability is negative. A mark in the value rather than a field,
/// so that deferring costs the result no space (every point's
/// [`Evaluation`] is moved into the sweep's buffers).
///
/// Why defer: the lift-off probability (a division, two rational
/// polynomials and an exponential) is the last link of a point's
/// dependency chain, and its latency is more than the reorder buffer hides
/// behind the next point; computed for a block of finished points, four
/// at a time ([`finish_all`]), the chains overlap.
const DEFERRED: f64 = -1.0;

impl Outputs {
    /// The outputs `values` of `columns` (one each), or
    /// [`Evaluation::Invalid`] if a value is not admissible (non-finite).
    pub fn from_values(columns: OutputSet, values: &[f64]) -> Evaluation {
        debug_assert_eq!(columns.len(), values.len());
        if all_admissible(columns, values) {
            Evaluation::Stable(Outputs {
                columns,
                values: SmallVec::from_slice(values),
            })
        } else {
            Evaluation::Invalid("non-finite output".into())
        }
    }

    /// [`Outputs::from_values`] for an output set of exactly
    /// [`INLINE_COLUMNS`] columns (the quarter car's), moved in without a
    /// copy loop.
    pub fn from_inline(columns: OutputSet, values: [f64; INLINE_COLUMNS]) -> Evaluation {
        debug_assert_eq!(columns.len(), INLINE_COLUMNS);
        if all_admissible(columns, &values) {
            Evaluation::Stable(Outputs {
                columns,
                values: SmallVec::from_buf(values),
            })
        } else {
            Evaluation::Invalid("non-finite output".into())
        }
    }

    /// The quarter car's outputs ([`quarter::COLUMNS`]) with the lift-off
    /// column left to [`Evaluation::finish`], which computes it from the
    /// tire-load ratio (`values[quarter::LIFTOFF_COLUMN]` is ignored).
    pub(crate) fn quarter_deferring_liftoff(mut values: [f64; INLINE_COLUMNS]) -> Evaluation {
        values[quarter::LIFTOFF_COLUMN] = DEFERRED;
        Self::from_inline(quarter::COLUMNS, values)
    }

    /// The tire-load ratio a deferred lift-off column follows from (None
    /// when there is none).
    fn deferred_ratio(&self) -> Option<f64> {
        let deferred = std::ptr::eq(self.columns, quarter::COLUMNS)
            && self.values[quarter::LIFTOFF_COLUMN] == DEFERRED;
        deferred.then(|| self.values[quarter::LOAD_RATIO_COLUMN])
    }

    /// Computes a deferred lift-off column (nothing if there is none).
    fn finish(&mut self) {
        if let Some(ratio) = self.deferred_ratio() {
            self.values[quarter::LIFTOFF_COLUMN] = liftoff(ratio, Distribution::Gaussian);
        }
    }

    /// Values in the order of [`Outputs::columns`].
    pub fn values(&self) -> &[f64] {
        debug_assert!(
            self.deferred_ratio().is_none(),
            "read before Evaluation::finish"
        );
        &self.values
    }

    /// The values as they stand: a deferred lift-off column holds its
    /// placeholder (for checks of the other columns before
    /// [`Evaluation::finish`]).
    pub(crate) fn provisional_values(&self) -> &[f64] {
        &self.values
    }

    /// The output set these values belong to.
    pub fn columns(&self) -> OutputSet {
        self.columns
    }

    /// The value of the output column `name`, if the model has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = self.columns.iter().position(|c| c.name == name)?;
        Some(self.values()[i])
    }

    /// The value of column `name`, NaN if the model has none.
    fn named(&self, name: &str) -> f64 {
        self.get(name).unwrap_or(f64::NAN)
    }

    /// RMS body (or seat) acceleration, m/s².
    pub fn a_rms(&self) -> f64 {
        self.named("a_rms")
    }
    /// ISO 2631-1 Wk-weighted RMS acceleration, m/s² (NaN if not computed).
    pub fn a_w_rms(&self) -> f64 {
        self.named("a_w_rms")
    }
    /// RMS dynamic tire deflection, m (NaN for models without tires).
    pub fn tire_defl_rms(&self) -> f64 {
        self.named("tire_defl_rms")
    }
    /// RMS dynamic over static tire load, –.
    pub fn tire_load_ratio(&self) -> f64 {
        self.named("tire_load_ratio")
    }
    /// RMS suspension deflection, m.
    pub fn travel_rms(&self) -> f64 {
        self.named("travel_rms")
    }
    /// RMS relative velocity, m/s.
    pub fn rel_vel_rms(&self) -> f64 {
        self.named("rel_vel_rms")
    }
    /// RMS actuator force, N.
    pub fn force_rms(&self) -> f64 {
        self.named("force_rms")
    }
    /// Mean electrical power (net; negative = consumes), W.
    pub fn power_mean(&self) -> f64 {
        self.named("power_mean")
    }
    /// RMS of the instantaneous electrical power, W.
    pub fn power_rms(&self) -> f64 {
        self.named("power_rms")
    }
    /// L10 travel life of the actuator (the shortest), h.
    pub fn life_hours(&self) -> f64 {
        self.named("life_hours")
    }
}

/// Result of evaluating one design point.
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Stable point with its outputs.
    Stable(Outputs),
    /// Some eigenvalue of A has non-negative real part.
    Unstable,
    /// Parameters are not physical (reason given).
    Invalid(String),
    /// Stable, but no route reached the stated accuracy
    /// ([`ACCURACY`]); the outputs are withheld (reason given).
    IllConditioned(String),
}

/// Relative accuracy every written output is held to: the fast kernel's
/// result is accepted when its accuracy check passes, otherwise the
/// accurate route's, otherwise the point is [`Evaluation::IllConditioned`].
pub const ACCURACY: f64 = 1e-6;

/// [`Evaluation::finish`] of every evaluation, the deferred lift-off
/// columns [`LANES`] at a time ([`gaussian_liftoff_lanes`]): bit for bit
/// the same values, at throughput rather than at each one's latency.
pub fn finish_all<'a>(evaluations: impl IntoIterator<Item = &'a mut Evaluation>) {
    let mut pending = evaluations.into_iter().filter_map(|e| match e {
        Evaluation::Stable(o) => o.deferred_ratio().map(|ratio| (o, ratio)),
        _ => None,
    });
    loop {
        let group: [Option<(&mut Outputs, f64)>; LANES] = std::array::from_fn(|_| pending.next());
        let Some((_, first)) = group[0] else { return };
        // A short last group fills its lanes with its first ratio (the
        // lanes are independent, so that changes no other lane's bits).
        let ratios = group.each_ref().map(|g| g.as_ref().map_or(first, |g| g.1));
        for (g, p) in group.into_iter().zip(gaussian_liftoff_lanes(ratios)) {
            if let Some((o, _)) = g {
                o.values[quarter::LIFTOFF_COLUMN] = p;
            }
        }
    }
}

impl Evaluation {
    /// Completes outputs an evaluator deferred
    /// ([`crate::response::Evaluator::deferring_liftoff`]); nothing for
    /// any other evaluation. Idempotent.
    pub fn finish(&mut self) {
        if let Evaluation::Stable(o) = self {
            o.finish();
        }
    }

    /// The CSV `status`: `ok`, `unstable`, `invalid` or `ill_conditioned`.
    pub fn status(&self) -> &'static str {
        match self {
            Evaluation::Stable(_) => "ok",
            Evaluation::Unstable => "unstable",
            Evaluation::Invalid(_) => "invalid",
            Evaluation::IllConditioned(_) => "ill_conditioned",
        }
    }

    /// The CSV `stable`: every eigenvalue of A has negative real part.
    pub fn is_stable(&self) -> bool {
        matches!(self, Evaluation::Stable(_) | Evaluation::IllConditioned(_))
    }

    /// The outputs, if the point is stable.
    pub fn outputs(&self) -> Option<&Outputs> {
        match self {
            Evaluation::Stable(o) => Some(o),
            _ => None,
        }
    }
}

/// The shape of the stationary response's distribution, which decides the
/// nonlinear columns (life, lift-off) from the second moments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// Zero-mean Gaussian (random roads).
    Gaussian,
    /// A sinusoid (harmonic steady state).
    Sinusoid,
}

/// Second-order statistics of one design's response.
pub trait Moments {
    /// RMS of the signal `row` (over `ξ = [x; u]`).
    fn rms(&self, row: &[f64]) -> f64;
    /// Mean and mean square of the power form `q` (over `ξ`).
    fn power(&self, q: &[f64]) -> (f64, f64);
    /// Mean and mean square of power form `k` of `sys` (by default
    /// [`Moments::power`] of the form; a kernel that knows the forms'
    /// structure may compute it from fewer numbers).
    fn form(&self, sys: &VehicleSystem, k: usize) -> (f64, f64) {
        self.power(sys.power(k))
    }
    /// Wk-weighted RMS of signal 0 (NaN when not computed).
    fn weighted_rms(&self) -> f64;
    /// How the response is distributed.
    fn distribution(&self) -> Distribution;
}

/// Every column of `columns` for `sys` from its statistics `m`;
/// [`Evaluation::Invalid`] if a value is not admissible (non-finite).
pub fn evaluate_columns(sys: &VehicleSystem, columns: OutputSet, m: &impl Moments) -> Evaluation {
    // Every signal's RMS and every form's moments up front, in straight
    // loops (independent square roots overlap; several columns read one).
    const SIGNALS: usize = 16;
    const FORMS: usize = 4;
    let mut signal_rms = [0.0; SIGNALS];
    for (s, v) in signal_rms.iter_mut().enumerate().take(sys.signal_count()) {
        *v = m.rms(sys.signal(s));
    }
    let mut form = [(0.0, 0.0); FORMS];
    for (k, v) in form.iter_mut().enumerate().take(sys.power_count()) {
        *v = m.form(sys, k);
    }
    let rms = |s: usize| match signal_rms.get(s) {
        Some(v) => *v,
        None => m.rms(sys.signal(s)),
    };
    let power = |k: usize| match form.get(k) {
        Some(v) => *v,
        None => m.form(sys, k),
    };
    let distribution = m.distribution();
    let weighted = m.weighted_rms();
    let mut values: SmallVec<[f64; INLINE_COLUMNS]> = columns
        .iter()
        .map(|c| match c.rule {
            Rule::Rms(s) => rms(s),
            Rule::RmsScaled(s, k) => rms(s) * sys.scales[k],
            Rule::WeightedRms => weighted,
            Rule::PowerMean(k) => power(k).0,
            Rule::PowerRms(k) => power(k).1.max(0.0).sqrt(),
            Rule::LifeHours(k) => {
                let a = &sys.actuators[k];
                life(a, rms(a.force), rms(a.stroke_velocity), distribution)
            }
            Rule::Liftoff(s, k) => liftoff(rms(s) * sys.scales[k], distribution),
            Rule::Max(_) | Rule::Min(_) => f64::NAN,
        })
        .collect();
    for (i, c) in columns.iter().enumerate() {
        let fold = |of: &[usize], f: fn(f64, f64) -> f64, init: f64| {
            of.iter().map(|&j| values[j]).fold(init, f)
        };
        match c.rule {
            Rule::Max(of) => values[i] = fold(of, f64::max, f64::NEG_INFINITY),
            Rule::Min(of) => values[i] = fold(of, f64::min, f64::INFINITY),
            _ => {}
        }
    }
    Outputs::from_values(columns, &values)
}

/// L10 travel life of actuator `a`, hours, from the RMS of its force (N)
/// and stroke velocity (m/s).
pub fn life(a: &ActuatorSignals, force: f64, stroke: f64, distribution: Distribution) -> f64 {
    let (cubic, speed) = match distribution {
        Distribution::Gaussian => (
            gaussian_cubic_mean(a.preload, force),
            gaussian_mean_speed(stroke),
        ),
        Distribution::Sinusoid => (
            sinusoid_cubic_mean(a.preload, SQRT_2 * force),
            sinusoid_mean_speed(stroke),
        ),
    };
    life_hours(a.dynamic_load_rating, a.lead, cubic, speed)
}

/// [`liftoff`] of a Gaussian load for [`LANES`] ratios at once, bit for
/// bit ([`crate::special::erfc_recip_lanes`]).
pub fn gaussian_liftoff_lanes(ratios: [f64; LANES]) -> [f64; LANES] {
    if !ratios.iter().all(|&r| r > 0.0) {
        return ratios.map(|r| liftoff(r, Distribution::Gaussian));
    }
    crate::special::erfc_recip_lanes(ratios.map(|r| r * SQRT_2)).map(|e| 0.5 * e)
}

/// Probability that a dynamic load with RMS `ratio` (relative to the static
/// load) falls below −1: `Φ(−1/ratio)` for a Gaussian, the fraction of the
/// period with `√2·ratio·sin φ < −1` for a sinusoid.
pub fn liftoff(ratio: f64, distribution: Distribution) -> f64 {
    // No dynamic load (or a meaningless negative or NaN ratio): no lift-off.
    if ratio.is_nan() || ratio <= 0.0 {
        return 0.0;
    }
    match distribution {
        Distribution::Gaussian => 0.5 * crate::special::erfc_recip(ratio * SQRT_2),
        Distribution::Sinusoid => {
            let amplitude = SQRT_2 * ratio;
            if amplitude <= 1.0 {
                0.0
            } else {
                (1.0 / amplitude).acos() / std::f64::consts::PI
            }
        }
    }
}
