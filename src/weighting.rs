//! ISO 2631-1 frequency weighting Wk (vertical whole-body vibration).
//!
//! Wk is the product of four sections (ω_i = 2π f_i):
//! band-limiting high-pass and low-pass, the acceleration–velocity
//! transition and the upward step. It is realised as a cascade of these
//! second-order sections (8 states), never as one eighth-order companion form.

use crate::statespace::Siso;
use num_complex::Complex64;
use std::f64::consts::{PI, SQRT_2};

/// Corner frequencies (Hz) and quality factors of Wk, ISO 2631-1:1997 Table 3.
pub const F1: f64 = 0.4;
pub const F2: f64 = 100.0;
pub const Q1: f64 = 1.0 / SQRT_2;
pub const Q2: f64 = 1.0 / SQRT_2;
pub const F3: f64 = 12.5;
pub const F4: f64 = 12.5;
pub const Q4: f64 = 0.63;
pub const F5: f64 = 2.37;
pub const Q5: f64 = 0.91;
pub const F6: f64 = 3.35;
pub const Q6: f64 = 0.91;

/// Coefficients `([n2, n1, n0], [d1, d0])` of the four Wk sections
/// `(n2 s² + n1 s + n0)/(s² + d1 s + d0)`, in the order high-pass,
/// low-pass, transition, step.
pub(crate) fn wk_section_coefficients() -> [([f64; 3], [f64; 2]); 4] {
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(F1), w(F2), w(F3), w(F4), w(F5), w(F6));
    [
        ([1.0, 0.0, 0.0], [w1 / Q1, w1 * w1]),
        ([0.0, 0.0, w2 * w2], [w2 / Q2, w2 * w2]),
        // (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²) = (ω4²/ω3)(s + ω3) / (s² + ω4 s/Q4 + ω4²)
        ([0.0, w4 * w4 / w3, w4 * w4], [w4 / Q4, w4 * w4]),
        ([1.0, w5 / Q5, w5 * w5], [w6 / Q6, w6 * w6]),
    ]
}

/// The four Wk sections in the order high-pass, low-pass, transition, step.
pub fn wk_sections() -> [Siso; 4] {
    wk_section_coefficients().map(|(num, den)| Siso::second_order(num, den))
}

/// Wk as one 8-state SISO system from acceleration (m/s²) to weighted
/// acceleration (m/s²). Strictly proper (relative degree 3).
pub fn wk_filter() -> Siso {
    Siso::cascade(wk_sections().iter())
}

/// `Wk(jω)` (ω in rad/s) as the product of the sections' rational
/// functions: the same filter as [`wk_filter`], without building it (no
/// allocation; the harmonic hot path uses it).
pub fn wk_response(omega: f64) -> Complex64 {
    let s = Complex64::new(0.0, omega);
    wk_section_coefficients()
        .iter()
        .map(|([n2, n1, n0], [d1, d0])| (s * s * *n2 + s * *n1 + *n0) / (s * s + s * *d1 + *d0))
        .product()
}
