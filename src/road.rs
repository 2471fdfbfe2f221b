//! Road excitation: random roads (ISO 8608 classes or a power law) realised
//! as shaping filters driven by unit white noise, and harmonic input.
//!
//! Conventions (DESIGN.md §2): the spatial displacement PSD is one-sided, in
//! cycles/m, `G_q(n) = G_q(n0) (n/n0)^-w` with `n0 = 0.1` cycles/m. With an
//! optional cut-off `n_c` it becomes `G_q(n0) (n0² / (n² + n_c²))^(w/2)`.
//! The vehicle is driven by the road *velocity* `u = ẏ`, whose one-sided
//! temporal PSD (Hz) at speed `V` is
//!
//! `G_u(f) = 2 q (f²/(f² + f_c²)) (f0² / (f² + f_c²))^((w-2)/2)`,
//! `q = 2 π² G_q(n0) n0² V`, `f0 = V n0`, `f_c = V n_c`.
//!
//! For `w = 2` and no cut-off `u` is white with `E[u(t)u(t+τ)] = q δ(τ)`.

use crate::statespace::Siso;
use std::f64::consts::PI;

/// Reference spatial frequency of ISO 8608, cycles/m.
pub const N0: f64 = 0.1;

/// ISO 8608 class geometric-mean `G_q(n0)` (m³) for classes A…H (w = 2).
pub fn iso8608_gq_n0(class: &str) -> Option<f64> {
    let idx = ["A", "B", "C", "D", "E", "F", "G", "H"]
        .iter()
        .position(|c| c.eq_ignore_ascii_case(class))?;
    Some(16e-6 * 4f64.powi(idx as i32))
}

/// Converts Wong's power law `S(n) = C_sp n^-N` (n in cycles/m) to `G_q(n0)`.
pub fn gq_n0_from_power_law(c_sp: f64, waviness: f64) -> f64 {
    c_sp * N0.powf(-waviness)
}

/// How a non-rational (w ≠ 2) spectrum is fitted by first-order sections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterFit {
    /// Spatial band (cycles/m) over which the fractional slope is fitted.
    /// Outside it the filter's gain is flat.
    pub band: [f64; 2],
    /// Pole–zero pairs per decade of the band.
    pub sections_per_decade: f64,
}

impl Default for FilterFit {
    /// 1e-4 … 1e4 cycles/m at 2.5 sections per decade (20 sections). The
    /// fitted PSD is within 1.5e-5 (w = 2.1) to 7e-5 (w = 2.5) of the exact
    /// one from two decades above the lower edge to two below the upper one
    /// (the ripple of a 2.5/decade grid; the truncated product deviates like
    /// (f/f_edge)² near the edges); with a cut-off (n_c = 0.01 cycles/m),
    /// within 1e-4 from 1e-4 Hz up. The upper edge is high because the tire
    /// deflection keeps an f^-w tail (z2 → -y above wheel hop): at 5 m/s it
    /// still lies at 5·10⁴ Hz. Below the lower edge the missing variance is
    /// added as a quasi-static term ([`RandomRoad::low_frequency_deficit`]).
    /// With these defaults every quarter-car output agrees with quadrature of
    /// the exact spectrum to ≤ 6e-5 for 1.8 ≤ w ≤ 2.5 and 5–60 m/s
    /// (tests/quadrature.rs).
    fn default() -> Self {
        FilterFit {
            band: [1e-4, 1e4],
            sections_per_decade: 2.5,
        }
    }
}

/// A stationary random road seen at constant speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomRoad {
    /// `G_q(n0)`, m³ (one-sided spatial PSD at n0 = 0.1 cycles/m).
    pub gq_n0: f64,
    /// Waviness `w` (Wong's `N`), dimensionless.
    pub waviness: f64,
    /// Vehicle speed `V`, m/s.
    pub speed: f64,
    /// Optional low-frequency cut-off `n_c`, cycles/m (0 = none).
    pub cutoff: f64,
    /// Fit of the fractional part for w ≠ 2.
    pub fit: FilterFit,
}

impl RandomRoad {
    /// White-velocity intensity `q = 2 π² G_q(n0) n0² V` (m²/s).
    pub fn white_intensity(&self) -> f64 {
        2.0 * PI * PI * self.gq_n0 * N0 * N0 * self.speed
    }

    /// Exact one-sided spatial displacement PSD (m³), n in cycles/m.
    pub fn spatial_psd(&self, n: f64) -> f64 {
        self.gq_n0 * (N0 * N0 / (n * n + self.cutoff * self.cutoff)).powf(self.waviness / 2.0)
    }

    /// Exact one-sided temporal PSD of the road velocity, (m/s)²/Hz, f in Hz.
    pub fn velocity_psd(&self, f: f64) -> f64 {
        let w = 2.0 * PI * f;
        w * w * self.spatial_psd(f / self.speed) / self.speed
    }

    /// Whether the velocity spectrum is rational (realised exactly).
    pub fn is_rational(&self) -> bool {
        self.waviness == 2.0
    }

    /// The rational approximation of the velocity spectrum (exact for w = 2).
    pub fn rational_fit(&self) -> RationalFit {
        let omega_c = 2.0 * PI * self.speed * self.cutoff;
        let mut fit = RationalFit {
            omega_c,
            pairs: Vec::new(),
            gain: self.white_intensity().sqrt(),
            low_edge: 0.0,
        };
        if !self.is_rational() {
            let alpha = (self.waviness - 2.0) / 2.0;
            let omega0 = 2.0 * PI * self.speed * N0;
            let mut band = self.fit.band.map(|n| 2.0 * PI * self.speed * n);
            if omega_c > 0.0 {
                // Near s' = ω_c (real) the truncated product errs to first
                // order in ω_lo/|s'|, not second as on the imaginary axis:
                // start the grid three decades below the cut-off.
                band[0] = band[0].min(1e-3 * omega_c);
            }
            let (pairs, k) = fractional_pairs(alpha, band, self.fit.sections_per_decade);
            fit.pairs = pairs;
            fit.gain *= k * omega0.powf(alpha);
            fit.low_edge = band[0] / (2.0 * PI);
        }
        fit
    }

    /// Shaping filter from unit white noise `ξ` (E[ξ(t)ξ(t+τ)] = δ(τ)) to the
    /// road velocity `u`, so that `2 |H(j2πf)|² ≈ G_u(f)`. Exact for w = 2;
    /// otherwise a cascade of first-order sections (see [`fractional_pairs`]).
    pub fn shaping_filter(&self) -> Siso {
        self.rational_fit().filter()
    }

    /// Road-velocity variance (m²/s²) that the fitted spectrum misses below
    /// the frequency where its fit is claimed: `∫_0^{f_m} (G_u − G_fit) df`
    /// with `f_m` = 30 × the lowest fitted frequency.
    ///
    /// Below the fitted band the filter is flat while a w > 2 spectrum keeps
    /// rising towards 0 Hz, and outputs with a quasi-static response to the
    /// road *velocity* (suspension travel under skyhook: k1 z1 ≈ −c_sky u)
    /// integrate it all the way down. At such low frequencies every state
    /// responds with its DC gain `x_dc = −A⁻¹ b`, so the missing covariance
    /// is `x_dc x_dcᵀ` times this variance (see `response`). It is zero for
    /// rational (w = 2) roads.
    pub fn low_frequency_deficit(&self) -> f64 {
        if self.is_rational() {
            return 0.0;
        }
        let fit = self.rational_fit();
        let f_m = 30.0 * fit.low_edge;
        // Gauss–Legendre in ln f over 16 decades below f_m, then the rest
        // in closed form (the fit is flat there; the exact spectrum is a
        // power law, or vanishes like f² with a cut-off).
        let f_min = f_m * 1e-16;
        let deficit = gauss_legendre_log(f_min, f_m, |f| self.velocity_psd(f) - fit.psd(f));
        let below_exact = if self.cutoff > 0.0 {
            0.0
        } else {
            self.velocity_psd(f_min) * f_min / (3.0 - self.waviness)
        };
        deficit + below_exact - fit.psd(f_min) * f_min
    }
}

/// ∫ g(f) df over [a, b] by 8-point Gauss–Legendre panels of a quarter
/// decade in ln f.
fn gauss_legendre_log(a: f64, b: f64, g: impl Fn(f64) -> f64) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let panels = ((b / a).log10() * 4.0).ceil().max(1.0) as usize;
    let h = (b / a).ln() / panels as f64;
    (0..panels)
        .map(|k| {
            let mid = a.ln() + (k as f64 + 0.5) * h;
            X.iter()
                .zip(W)
                .flat_map(|(&x, w)| [mid - 0.5 * h * x, mid + 0.5 * h * x].map(move |t| (t, w)))
                .map(|(t, w)| {
                    let f = t.exp();
                    w * g(f) * f
                })
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// A rational road-velocity spectrum: `u = H ξ` with
/// `H(s) = gain · [s/(s + ω_c)] · ∏ (s + ω_c + z_i)/(s + ω_c + p_i)`
/// (the cut-off factor only when ω_c > 0).
#[derive(Debug, Clone, PartialEq)]
pub struct RationalFit {
    /// Cut-off, rad/s (0 = none).
    pub omega_c: f64,
    /// Zero–pole pairs (z_i, p_i), rad/s, before the shift by ω_c.
    pub pairs: Vec<(f64, f64)>,
    pub gain: f64,
    /// Lowest fitted frequency, Hz (0 for an exact realisation).
    pub low_edge: f64,
}

impl RationalFit {
    /// The filter as a cascade of first-order sections.
    pub fn filter(&self) -> Siso {
        let mut sections = Vec::new();
        if self.omega_c > 0.0 {
            // s / (s + ω_c): the derivative of the first-order displacement filter.
            sections.push(Siso::first_order(0.0, self.omega_c));
        }
        sections.extend(
            self.pairs
                .iter()
                .map(|&(z, p)| Siso::first_order(self.omega_c + z, self.omega_c + p)),
        );
        Siso::cascade(sections.iter()).scaled(self.gain)
    }

    /// One-sided PSD of `u` for unit white `ξ`, `2 |H(j2πf)|²`, (m/s)²/Hz.
    pub fn psd(&self, f: f64) -> f64 {
        let w2 = (2.0 * PI * f).powi(2);
        let c = self.omega_c;
        let cut = if c > 0.0 { w2 / (w2 + c * c) } else { 1.0 };
        let product: f64 = self
            .pairs
            .iter()
            .map(|&(z, p)| (w2 + (c + z).powi(2)) / (w2 + (c + p).powi(2)))
            .product();
        2.0 * self.gain * self.gain * cut * product
    }
}

/// Zero–pole pairs whose product approximates `s^-α` for `|s|` in `band`
/// (rad/s), and the gain `k` that fixes the level:
/// `k ∏ (s + z_i)/(s + p_i) ≈ s^-α`.
///
/// Poles `p_i` are spaced geometrically with ratio `r`, each zero sits at
/// `z_i = p_i r^α` (an Oustaloup-type recursive distribution): each section
/// contributes a step of `-α log r` in log-gain spread over its own ratio, so
/// the mean slope is `-α` and the ripple falls like `exp(-π²/ln r)`. With a
/// cut-off the same pairs are used in the variable `s + ω_c`, which realises
/// `(s + ω_c)^-α` and hence the cut-off spectrum.
pub fn fractional_pairs(alpha: f64, band: [f64; 2], per_decade: f64) -> (Vec<(f64, f64)>, f64) {
    let decades = (band[1] / band[0]).log10();
    let count = (decades * per_decade).ceil().max(1.0) as usize;
    let ratio = (band[1] / band[0]).powf(1.0 / count as f64);
    let pairs: Vec<(f64, f64)> = (0..count)
        .map(|i| {
            let pole = band[0] * ratio.powf(i as f64 + 0.5 - alpha / 2.0);
            (pole * ratio.powf(alpha), pole)
        })
        .collect();
    // Level: geometric mean of |∏(jσ)| σ^α over one ratio period at mid band,
    // where the ripple averages out.
    let mid = (band[0] * band[1]).sqrt();
    let samples = 64;
    let mean_log = (0..samples)
        .map(|j| {
            let sigma = mid * ratio.powf(j as f64 / samples as f64);
            let log_mag: f64 = pairs
                .iter()
                .map(|&(z, p)| 0.5 * ((sigma * sigma + z * z) / (sigma * sigma + p * p)).ln())
                .sum();
            log_mag + alpha * sigma.ln()
        })
        .sum::<f64>()
        / samples as f64;
    (pairs, (-mean_log).exp())
}

/// Harmonic road input `y = Y sin(2π f t)` at each wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicRoad {
    /// Zero-to-peak amplitude `Y`, m.
    pub amplitude: f64,
    /// Excitation frequency, Hz.
    pub frequency: f64,
    /// Relative phases of the wheels (the shaker rig's modes).
    pub mode: HarmonicMode,
}

/// How a harmonic excitation is phased across the wheels (DESIGN.md §2):
/// all in phase, or front against rear (`Pitch`; with a = b the same
/// system read as left against right is `Roll`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HarmonicMode {
    #[default]
    Bounce,
    Pitch,
    Roll,
    /// Diagonal corners against each other (full car: fl and rr against
    /// fr and rl).
    Warp,
}

impl HarmonicMode {
    /// The study-file name.
    pub fn name(self) -> &'static str {
        match self {
            HarmonicMode::Bounce => "bounce",
            HarmonicMode::Pitch => "pitch",
            HarmonicMode::Roll => "roll",
            HarmonicMode::Warp => "warp",
        }
    }

    /// The mode named `name`, if there is one.
    pub fn from_name(name: &str) -> Option<HarmonicMode> {
        [
            HarmonicMode::Bounce,
            HarmonicMode::Pitch,
            HarmonicMode::Roll,
            HarmonicMode::Warp,
        ]
        .into_iter()
        .find(|m| m.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worst relative error of the fitted velocity PSD against the exact one
    /// over `[f_lo, f_hi]` Hz.
    fn worst_psd_error(road: &RandomRoad, f_lo: f64, f_hi: f64) -> f64 {
        let h = road.shaping_filter();
        (0..=2000)
            .map(|i| f_lo * (f_hi / f_lo).powf(i as f64 / 2000.0))
            .map(|f| {
                let fitted = 2.0 * h.frequency_response(2.0 * PI * f).norm_sqr();
                (fitted / road.velocity_psd(f) - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }

    fn road(waviness: f64, speed: f64, cutoff: f64) -> RandomRoad {
        RandomRoad {
            gq_n0: 256e-6,
            waviness,
            speed,
            cutoff,
            fit: FilterFit::default(),
        }
    }

    #[test]
    fn iso_classes_quadruple() {
        assert_eq!(iso8608_gq_n0("A"), Some(16e-6));
        assert_eq!(iso8608_gq_n0("c"), Some(256e-6));
        assert_eq!(iso8608_gq_n0("H"), Some(262144e-6));
        assert_eq!(iso8608_gq_n0("I"), None);
    }

    #[test]
    fn white_road_is_exact() {
        let r = road(2.0, 30.0, 0.0);
        assert_eq!(r.shaping_filter().order(), 0);
        assert!(worst_psd_error(&r, 1e-3, 1e3) < 1e-14);
        let rc = road(2.0, 30.0, 0.01);
        assert!(worst_psd_error(&rc, 1e-4, 1e4) < 1e-12);
    }

    /// The accuracy [`FilterFit::default`] (and the README) claims for the
    /// fitted PSD two decades inside the band: 1.5e-5 for |w − 2| ≤ 0.1,
    /// 7e-5 up to |w − 2| = 0.5 (measured: 1.50e-5 at w = 1.9 and 2.1,
    /// 2.96e-5 at w = 1.8, 6.83e-5 at w = 2.5).
    fn claimed_psd_error(w: f64) -> f64 {
        if (w - 2.0).abs() <= 0.1 + 1e-12 {
            1.5e-5
        } else {
            7e-5
        }
    }

    #[test]
    fn fractional_fit_tracks_the_power_law_inside_the_band() {
        let mut failures = Vec::new();
        for &(w, v) in &[
            (2.1, 30.0),
            (2.1, 5.0),
            (2.5, 60.0),
            (1.8, 20.0),
            (1.9, 12.0),
        ] {
            let r = road(w, v, 0.0);
            // The truncated product deviates like (f/f_edge)² near the band
            // edges: the fit is claimed two decades inside them.
            let (lo, hi) = (100.0 * r.fit.band[0] * v, 0.01 * r.fit.band[1] * v);
            let err = worst_psd_error(&r, lo, hi);
            println!(
                "w = {w}, V = {v}: worst PSD error {err:.2e}, order {}",
                r.shaping_filter().order()
            );
            if err >= claimed_psd_error(w) {
                failures.push(format!("w = {w}, V = {v}: {err:e}"));
            }
        }
        // With a cut-off the fit errs most near f_c = V n_c (first order in
        // ω_lo/|s'| there): the claim is 1e-4 from 1e-4 Hz up (measured
        // 9.66e-5 at w = 2.1, n_c = 0.01 cycles/m).
        let rc = road(2.1, 30.0, 0.01);
        let err = worst_psd_error(&rc, 1e-4, 0.01 * rc.fit.band[1] * 30.0);
        println!("w = 2.1 with cut-off: worst PSD error {err:.2e}");
        if err >= 1e-4 {
            failures.push(format!("w = 2.1 with cut-off: {err:e}"));
        }
        assert!(failures.is_empty(), "{failures:?}");
    }
}
