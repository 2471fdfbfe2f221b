//! The road a design point is evaluated on, and the limits it is checked
//! against.

use crate::road::{gq_n0_from_power_law, FilterFit, HarmonicRoad, RandomRoad};

/// Road speeds a design may have, m/s (1 mm/s to 3600 km/h): outside,
/// the fitted filter's frequencies leave the range the solvers handle.
pub const SPEED_RANGE: [f64; 2] = [1e-3, 1e3];

/// Limits of the fitted spatial band `road.band`, cycles/m.
pub const BAND_LIMITS: [f64; 2] = [1e-8, 1e8];

/// Largest `road.sections_per_decade`, 1/decade.
pub const MAX_SECTIONS_PER_DECADE: f64 = 50.0;

/// Largest number of first-order sections of a fitted road filter
/// (`ceil(decades of the band × sections_per_decade)`; the default fit has 20).
pub const MAX_ROAD_SECTIONS: f64 = 100.0;

/// Largest low-frequency cut-off `road.cutoff`, cycles/m.
pub const MAX_CUTOFF: f64 = 1e3;

/// Why `v` is not in `[lo, hi]` (a message naming `key`, the range and the
/// unit), if it is not.
pub fn out_of_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Option<String> {
    (!(v >= lo && v <= hi)).then(|| format!("{key} must lie in [{lo:e}, {hi:e}] {unit}, got {v:e}"))
}

/// Why a fitted road filter of `fit` is out of bounds, if it is. A
/// cut-off `cutoff` (cycles/m, 0 = none) starts the fit three decades
/// below it when that is lower than the band (see `RandomRoad::rational_fit`).
pub fn fit_invalidity(fit: &FilterFit, cutoff: f64) -> Option<String> {
    let [lo, hi] = fit.band;
    let [min, max] = BAND_LIMITS;
    if !(lo >= min && hi <= max && lo < hi) {
        return Some(format!(
            "road.band must be [lo, hi] with {min:e} <= lo < hi <= {max:e} cycles/m, got [{lo:e}, {hi:e}]"
        ));
    }
    let spd = fit.sections_per_decade;
    if !(spd > 0.0 && spd <= MAX_SECTIONS_PER_DECADE) {
        return Some(format!(
            "road.sections_per_decade must lie in (0, {MAX_SECTIONS_PER_DECADE}] 1/decade, got {spd:e}"
        ));
    }
    let fitted_lo = if cutoff > 0.0 {
        lo.min(1e-3 * cutoff)
    } else {
        lo
    };
    let decades = (hi / fitted_lo).log10();
    let sections = (decades * spd).ceil();
    if sections.is_nan() || sections > MAX_ROAD_SECTIONS {
        return Some(format!(
            "the road fit spans {decades:.3} decades (road.band, and 3 decades below road.cutoff): at {spd} sections per decade that is {sections} filter sections, at most {MAX_ROAD_SECTIONS} are allowed (narrow the band, raise the cut-off or lower sections_per_decade)"
        ));
    }
    None
}

/// How the level of a random road is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadLevel {
    /// `G_q(n0)`, m³ (ISO 8608 form).
    GqN0(f64),
    /// Wong's `C_sp`, m³: the PSD at n = 1 cycle/m (power-law form).
    PowerLaw(f64),
}

/// The road a design point is evaluated on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadSpec {
    Random {
        level: RoadLevel,
        /// Waviness w (N), –.
        waviness: f64,
        /// Speed, m/s.
        speed: f64,
        /// Low-frequency cut-off, cycles/m (0 = none).
        cutoff: f64,
        fit: FilterFit,
    },
    Harmonic(HarmonicRoad),
}

impl RoadSpec {
    /// The random road this spec describes, if it is one.
    pub fn random_road(&self) -> Option<RandomRoad> {
        match *self {
            RoadSpec::Random {
                level,
                waviness,
                speed,
                cutoff,
                fit,
            } => Some(RandomRoad {
                gq_n0: match level {
                    RoadLevel::GqN0(g) => g,
                    RoadLevel::PowerLaw(c) => gq_n0_from_power_law(c, waviness),
                },
                waviness,
                speed,
                cutoff,
                fit,
            }),
            RoadSpec::Harmonic(_) => None,
        }
    }

    pub(super) fn invalidity(&self) -> Option<String> {
        match *self {
            RoadSpec::Random {
                level,
                waviness,
                speed,
                cutoff,
                fit,
            } => {
                let lv = match level {
                    RoadLevel::GqN0(g) | RoadLevel::PowerLaw(g) => g,
                };
                if !(lv.is_finite() && lv >= 0.0) {
                    Some("road level must be >= 0".into())
                } else if !(waviness > 1.0 && waviness < 3.0) {
                    Some("road.waviness must lie in (1, 3)".into())
                } else if let Some(why) =
                    out_of_range("road.speed", speed, SPEED_RANGE[0], SPEED_RANGE[1], "m/s")
                {
                    Some(why)
                } else if let Some(why) =
                    out_of_range("road.cutoff", cutoff, 0.0, MAX_CUTOFF, "cycles/m")
                {
                    Some(why)
                } else {
                    fit_invalidity(&fit, cutoff)
                }
            }
            RoadSpec::Harmonic(h) => {
                if !(h.amplitude.is_finite() && h.amplitude >= 0.0) {
                    Some("road.amplitude must be >= 0".into())
                } else if !(h.frequency.is_finite() && h.frequency > 0.0) {
                    Some("road.frequency must be > 0".into())
                } else {
                    None
                }
            }
        }
    }
}
