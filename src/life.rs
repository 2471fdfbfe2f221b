//! Travel life of the actuator's roller screw (paper Eq. 7, DESIGN.md §2).
//!
//! L10 travel `L = (C / F_m)³ · S · 10⁶` (the unit of the lead `S`),
//! `F_m = (E|F_0 + F|³)^{1/3}` the cubic-mean load about the static
//! preload `F_0`, and hours `L / (E|ż| · 3600)`.

use std::f64::consts::{FRAC_2_PI, PI, SQRT_2};

/// Pound-force, N.
pub const LBF: f64 = 4.448_221_615_260_5;

/// Inch, m.
pub const INCH: f64 = 0.0254;

/// Exlar GSX20 dynamic load rating from the paper: 1230 lbf, in N.
pub const GSX20_DYNAMIC_LOAD_RATING: f64 = 1230.0 * LBF;

/// Exlar GSX20 screw lead from the paper: 0.4 in, in m.
pub const GSX20_LEAD: f64 = 0.4 * INCH;

/// `E|μ + σ Z|³` for standard normal `Z`:
/// `σ³ [√(2/π) (2 + m²) e^{−m²/2} + m (m² + 3) erf(m/√2)]`, `m = μ/σ`.
pub fn gaussian_cubic_mean(mean: f64, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return mean.abs().powi(3);
    }
    if mean == 0.0 {
        // 2 √(2/π) σ³ (the common case: no preload).
        return 2.0 * (2.0 / PI).sqrt() * sigma * sigma * sigma;
    }
    let m = mean / sigma;
    let tail = (2.0 / PI).sqrt() * (2.0 + m * m) * (-0.5 * m * m).exp();
    let body = m * (m * m + 3.0) * libm::erf(m / SQRT_2);
    sigma.powi(3) * (tail + body)
}

/// Time average of `|μ + A sin φ|³` over a period, exactly: the cubic's
/// antiderivative on the arcs where the load keeps its sign.
pub fn sinusoid_cubic_mean(mean: f64, amplitude: f64) -> f64 {
    let (mu, a) = (mean.abs(), amplitude.abs());
    // Mean of (μ + A sin φ)³ over a period.
    let whole = mu * mu * mu + 1.5 * mu * a * a;
    if mu >= a {
        return whole;
    }
    // ∫ (μ + A sin φ)³ dφ.
    let g = |p: f64| {
        let c = p.cos();
        mu * mu * mu * p - 3.0 * mu * mu * a * c
            + 3.0 * mu * a * a * (0.5 * p - 0.25 * (2.0 * p).sin())
            + a * a * a * (c * c * c / 3.0 - c)
    };
    let p1 = (-mu / a).asin();
    let p2 = PI - p1;
    let positive = g(p2) - g(p1);
    (2.0 * positive - 2.0 * PI * whole) / (2.0 * PI)
}

/// `E|ż|` of a zero-mean Gaussian stroke velocity with RMS `sigma`.
pub fn gaussian_mean_speed(sigma: f64) -> f64 {
    (2.0 / PI).sqrt() * sigma
}

/// Period average of `|ż|` for a sinusoidal stroke velocity with RMS `rms`
/// (amplitude `√2 · rms`): `(2/π) · amplitude`.
pub fn sinusoid_mean_speed(rms: f64) -> f64 {
    FRAC_2_PI * SQRT_2 * rms
}

/// L10 life in hours from the rating `c` (N), the lead `lead` (m), the
/// cubic mean `E|F_0 + F|³` (N³) and the mean stroke speed (m/s). Infinite
/// when there is no load or no motion.
pub fn life_hours(c: f64, lead: f64, cubic_mean: f64, mean_speed: f64) -> f64 {
    let travel = c * c * c / cubic_mean * lead * 1e6;
    travel / (mean_speed * 3600.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_limits() {
        // Zero mean: 2 √(2/π) σ³; large mean: μ³ + 3 μ σ².
        let s = 3.0;
        let zero = gaussian_cubic_mean(0.0, s);
        assert!((zero - 2.0 * (2.0 / PI).sqrt() * 27.0).abs() < 1e-12 * zero);
        let big = gaussian_cubic_mean(40.0, 1.0);
        assert!((big - (64000.0 + 120.0)).abs() < 1e-9 * big);
    }

    #[test]
    fn sinusoid_limits() {
        // No preload: E|sin|³ = 4/(3π).
        let v = sinusoid_cubic_mean(0.0, 2.0);
        assert!((v - 8.0 * 4.0 / (3.0 * PI)).abs() < 1e-14);
        // Preload above the amplitude: no sign change.
        assert_eq!(sinusoid_cubic_mean(3.0, 2.0), 27.0 + 1.5 * 3.0 * 4.0);
        // Continuous where the preload meets the amplitude.
        let (below, above) = (
            sinusoid_cubic_mean(2.0 - 1e-9, 2.0),
            sinusoid_cubic_mean(2.0, 2.0),
        );
        assert!((below - above).abs() < 1e-6);
    }

    #[test]
    fn the_papers_500_newton_figure() {
        // (C / 500 N)³ · S · 10⁶ with the GSX20 defaults, in inches.
        let inches = (GSX20_DYNAMIC_LOAD_RATING / 500.0).powi(3) * 0.4 * 1e6;
        assert!((inches - 5.24e8).abs() < 0.01e8, "{inches}");
    }
}
