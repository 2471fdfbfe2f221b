//! Closed-form stationary covariance of the quarter car on a white
//! road-velocity input, written in cancellation-free parameter groups.
//!
//! The accurate route where the fast kernel and the dense solver both fail:
//! a nearly locked suspension (`c = c_p + c_e → ∞`, R → 0) or body
//! (`c_sky → ∞`) spreads the eigenvalues of A over up to 30 decades, and a
//! backward-stable solver then errs by `ε‖A‖` in the slow modes' damping
//! (~1e-18 ‖A‖), which decides every variance. Here the variances are
//! rational functions of the physical parameters `m1, m2, k1, k2, c, c_sky,
//! c2`, derived symbolically (sympy: the 10-unknown Lyapunov equation
//! `A P + P Aᵀ + q b bᵀ = 0` in the states `[z1, z2, w = v1 − v2, v1]`,
//! solved, cancelled and expanded). After the two groups
//!
//! ```text
//! g1 = (k1 (m1 + m2) − k2 m1)²,   g2 = (k2 m1 − k1 m2)²
//! ```
//!
//! are named, every numerator and the common denominator is a sum of
//! positive monomials (the tables below): evaluated term by term they have
//! a relative error of a few ε for any positive parameters, however
//! extreme. The signed quantities (the absorbed power, and `Y` in the Wk
//! route) carry their own error estimates ([`WhiteQuarter`]), and a caller
//! rejects a result whose estimate exceeds its tolerance.
//!
//! The Wk-weighted acceleration needs more than the covariance: with
//! `F(s) = ∫₀^∞ R_a(τ) e^{−sτ} dτ` the causal half of the acceleration
//! spectrum (`Φ_a(s) = F(s) + F(−s)`), closing the spectral integral to the
//! right gives `E[a_w²] = 2 Σ_k ρ_k W(−w_k) F(−w_k)` over the eight poles
//! `w_k` of Wk (residues `ρ_k`). `F` is a rational function whose
//! coefficients are again positive groups: `F(s) = s (f3 s² + f2 s + f1) /
//! (2Δ D(s))`, `f3 = q·AA`, `f2 = q X Y`, `f1 = q k1 k2 VV`, with `D` the
//! characteristic polynomial `m1 m2 det(sI − A)` (positive coefficients).
//! It is evaluated only in the right half-plane, far from the vehicle's
//! poles, where it is well conditioned.

use crate::weighting::wk_section_coefficients;
use num_complex::Complex64;

/// A positive monomial: coefficient and exponents of
/// `[m1, m2, k1, k2, c, c_sky, c2, g1, g2]`.
type Term = (f64, [u8; 9]);

/// `Σ coef Π v_i^{e_i}` (all terms positive: no cancellation).
fn poly(terms: &[Term], v: &[f64; 9]) -> f64 {
    poly_with_magnitude(terms, v).0
}

/// `Σ coef Π v_i^{e_i}` and `Σ |coef Π v_i^{e_i}|` (equal when every term
/// is positive; their ratio is the sum's condition number otherwise).
fn poly_with_magnitude(terms: &[Term], v: &[f64; 9]) -> (f64, f64) {
    terms
        .iter()
        .fold((0.0, 0.0), |(sum, magnitude), (coef, e)| {
            let t = e.iter().zip(v).fold(
                *coef,
                |acc, (&k, x)| {
                    if k == 0 {
                        acc
                    } else {
                        acc * x.powi(k as i32)
                    }
                },
            );
            (sum + t, magnitude + t.abs())
        })
}

/// Quarter-car parameters of the closed form (SI units): `c_p` the
/// passive and `c_e` the actuator's relative damping, `c_sky` the skyhook
/// gain, `c2` the tire damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterParameters {
    pub m1: f64,
    pub m2: f64,
    pub k1: f64,
    pub k2: f64,
    pub c_p: f64,
    pub c_e: f64,
    pub c_sky: f64,
    pub c2: f64,
}

/// The stationary second moments of the quarter car under white road
/// velocity of intensity `q` (E[u(t)u(t+τ)] = q δ(τ)), each with an
/// estimate of its absolute rounding error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhiteQuarter {
    p: QuarterParameters,
    q: f64,
    /// E\[z1²\], E\[z2²\], E\[w²\], E\[v1²\], E\[a²\] (a = v1'), E\[F²\] and
    /// E[−F w] (F = −c_e w − c_sky v1, the actuator force).
    pub travel: f64,
    pub tire: f64,
    pub rel_vel: f64,
    pub body_vel: f64,
    pub accel: f64,
    pub force: f64,
    pub absorbed: f64,
    /// Relative error estimate of the positive moments (all but
    /// `absorbed`).
    pub relative_error: f64,
    /// Absolute error estimate of `absorbed`.
    pub absorbed_error: f64,
    /// `Δ`, `X`, `Y` (see the module comment), for the Wk route.
    delta: f64,
    x: f64,
    y: f64,
}

impl WhiteQuarter {
    /// The moments, if the parameters are positive (masses, springs) and
    /// some damping acts (otherwise `Δ = 0`: no stationary response).
    pub fn new(p: QuarterParameters, q: f64) -> Option<Self> {
        let QuarterParameters {
            m1,
            m2,
            k1,
            k2,
            c_p,
            c_e,
            c_sky,
            c2,
        } = p;
        let c = c_p + c_e;
        let positive = [m1, m2, k1, k2, q]
            .iter()
            .all(|v| *v > 0.0 && v.is_finite());
        let damping = [c_p, c_e, c_sky, c2]
            .iter()
            .all(|v| *v >= 0.0 && v.is_finite());
        if !(positive && damping) {
            return None;
        }
        let (d1, d2) = (k1 * (m1 + m2) - k2 * m1, k2 * m1 - k1 * m2);
        let vars = |g1: f64, g2: f64| [m1, m2, k1, k2, c, c_sky, c2, g1, g2];
        let v = vars(d1 * d1, d2 * d2);
        // The groups' own rounding (a difference, then squared), as an
        // upper perturbation: how much it moves each polynomial is that
        // polynomial's error beyond the few ε of positive sums.
        let widen = |d: f64, scale: f64| {
            let e = d.abs() + 4.0 * f64::EPSILON * scale;
            e * e
        };
        let v_hi = vars(
            widen(d1, k1 * (m1 + m2) + k2 * m1),
            widen(d2, k2 * m1 + k1 * m2),
        );
        let mut worst = 0.0f64;
        let mut eval = |terms: &[Term]| {
            let (lo, hi) = (poly(terms, &v), poly(terms, &v_hi));
            worst = worst.max((hi - lo).abs() / lo);
            lo
        };
        let delta = eval(DELTA);
        let [zz1, zz2, ww, vv, aa, x, y] = [ZZ1, ZZ2, WW, VV, AA, X, Y].map(&mut eval);
        if !(delta > 0.0 && delta.is_finite()) {
            return None;
        }
        let relative_error = 2.0 * worst + 64.0 * f64::EPSILON;
        let h = q / (2.0 * delta);
        // The actuator's moments in [m1, m2, k1, k2, c_p, c_e, c_sky, c2].
        let va = [m1, m2, k1, k2, c_p, c_e, c_sky, c2, 1.0];
        let force = poly(FF, &va) * h / m2;
        let (absorbed, magnitude) = poly_with_magnitude(PW, &va);
        let absorbed_error = magnitude * h / m2 * (relative_error + 16.0 * f64::EPSILON);
        Some(WhiteQuarter {
            p,
            q,
            travel: zz1 * h / k1,
            tire: zz2 * h,
            rel_vel: ww * h / m2,
            body_vel: vv * h,
            accel: aa * h / (m1 * m2),
            force,
            absorbed: absorbed * h / m2,
            relative_error,
            absorbed_error,
            delta,
            x,
            y,
        })
    }

    /// `F(s)` (module comment) at `s`, and a bound on its relative
    /// rounding error: the condition of its polynomials at `s`.
    fn causal_spectrum(&self, s: Complex64) -> (Complex64, f64) {
        let QuarterParameters {
            m1,
            m2,
            k1,
            k2,
            c_p,
            c_e,
            c_sky,
            c2,
        } = self.p;
        let c = c_p + c_e;
        let m = m1 * m2;
        let f3 = self.accel * (2.0 * self.delta) * m / self.q;
        let (f2, f1) = (
            self.x * self.y,
            k1 * k2 * self.body_vel * 2.0 * self.delta / self.q,
        );
        let d = [
            m,
            c * (m1 + m2) + c2 * m1 + c_sky * m2,
            c * (c2 + c_sky) + c2 * c_sky + k1 * (m1 + m2) + k2 * m1,
            c * k2 + c2 * k1 + c_sky * (k1 + k2),
            k1 * k2,
        ];
        let horner = |coefs: &[f64]| {
            let (mut v, mut bound) = (Complex64::new(0.0, 0.0), 0.0);
            for &a in coefs {
                v = v * s + a;
                bound = bound * s.norm() + a.abs();
            }
            (v, bound)
        };
        let (num, num_bound) = horner(&[f3, f2, f1]);
        let (den, den_bound) = horner(&d);
        let value = s * num * self.q / (den * 2.0 * self.delta);
        let condition = num_bound / num.norm() + den_bound / den.norm();
        (value, 8.0 * f64::EPSILON * condition + self.relative_error)
    }

    /// `E[a_w²]`, the ISO 2631-1 Wk-weighted body acceleration's variance,
    /// and a bound on its relative error: `2 Σ_k ρ_k W(−w_k) F(−w_k)` over
    /// the eight poles of Wk.
    pub fn weighted_acceleration(&self) -> (f64, f64) {
        let sections = wk_section_coefficients();
        let section = |j: usize, s: Complex64| {
            let ([n2, n1, n0], [d1, d0]) = sections[j];
            (s * s * n2 + s * n1 + n0) / (s * s + s * d1 + d0)
        };
        let w_at = |s: Complex64| (0..4).map(|j| section(j, s)).product::<Complex64>();
        let (mut sum, mut error) = (Complex64::new(0.0, 0.0), 0.0);
        for (j, ([n2, n1, n0], [d1, d0])) in sections.iter().enumerate() {
            // Poles of s² + d1 s + d0 (complex: every Wk section has Q > ½).
            let disc = Complex64::new(d1 * d1 - 4.0 * d0, 0.0).sqrt();
            for sign in [1.0, -1.0] {
                let pole = (-d1 + sign * disc) * 0.5;
                let other = (-d1 - sign * disc) * 0.5;
                let own = (pole * pole * *n2 + pole * *n1 + *n0) / (pole - other);
                let rest: Complex64 = (0..4)
                    .filter(|&i| i != j)
                    .map(|i| section(i, pole))
                    .product();
                let (f, f_error) = self.causal_spectrum(-pole);
                let term = own * rest * w_at(-pole) * f * 2.0;
                sum += term;
                error += term.norm() * (f_error + 64.0 * f64::EPSILON);
            }
        }
        (sum.re, error / sum.re.abs())
    }
}

// The tables: generated (sympy) and checked against an exact rational
// Lyapunov solve in tests/limit_route.rs. Exponents of
// [m1, m2, k1, k2, c, c_sky, c2, g1, g2] (c = c_p + c_e), except FF and PW:
// [m1, m2, k1, k2, c_p, c_e, c_sky, c2, 1].

/// Δ, the common denominator (with 2 and the noted factors).
const DELTA: &[Term] = &[
    (1.0, [2, 0, 2, 0, 0, 0, 2, 0, 0]),
    (1.0, [2, 0, 1, 1, 1, 1, 0, 0, 0]),
    (2.0, [2, 0, 1, 1, 1, 0, 1, 0, 0]),
    (1.0, [2, 0, 1, 1, 0, 1, 1, 0, 0]),
    (1.0, [2, 0, 0, 2, 2, 0, 0, 0, 0]),
    (1.0, [2, 0, 0, 2, 1, 1, 0, 0, 0]),
    (1.0, [1, 1, 2, 0, 0, 1, 1, 0, 0]),
    (1.0, [1, 1, 1, 1, 1, 1, 0, 0, 0]),
    (1.0, [1, 1, 1, 1, 0, 2, 0, 0, 0]),
    (1.0, [1, 0, 1, 0, 2, 0, 2, 0, 0]),
    (1.0, [1, 0, 1, 0, 1, 1, 2, 0, 0]),
    (1.0, [1, 0, 1, 0, 1, 0, 3, 0, 0]),
    (1.0, [1, 0, 1, 0, 0, 1, 3, 0, 0]),
    (1.0, [1, 0, 0, 1, 3, 0, 1, 0, 0]),
    (2.0, [1, 0, 0, 1, 2, 1, 1, 0, 0]),
    (1.0, [1, 0, 0, 1, 2, 0, 2, 0, 0]),
    (1.0, [1, 0, 0, 1, 1, 2, 1, 0, 0]),
    (2.0, [1, 0, 0, 1, 1, 1, 2, 0, 0]),
    (1.0, [1, 0, 0, 1, 0, 2, 2, 0, 0]),
    (1.0, [0, 1, 1, 0, 2, 0, 2, 0, 0]),
    (2.0, [0, 1, 1, 0, 1, 1, 2, 0, 0]),
    (1.0, [0, 1, 1, 0, 0, 2, 2, 0, 0]),
    (1.0, [0, 1, 0, 1, 3, 0, 1, 0, 0]),
    (3.0, [0, 1, 0, 1, 2, 1, 1, 0, 0]),
    (3.0, [0, 1, 0, 1, 1, 2, 1, 0, 0]),
    (1.0, [0, 1, 0, 1, 0, 3, 1, 0, 0]),
    (1.0, [0, 0, 0, 0, 1, 0, 1, 1, 0]),
    (1.0, [0, 0, 0, 0, 0, 1, 1, 0, 1]),
];

/// E[z1²] = q ZZ1 / (2 k1 Δ).
const ZZ1: &[Term] = &[
    (1.0, [3, 0, 1, 2, 1, 0, 0, 0, 0]),
    (1.0, [3, 0, 1, 2, 0, 0, 1, 0, 0]),
    (1.0, [2, 1, 1, 2, 1, 0, 0, 0, 0]),
    (1.0, [2, 1, 1, 2, 0, 1, 0, 0, 0]),
    (1.0, [2, 0, 2, 0, 0, 0, 3, 0, 0]),
    (1.0, [2, 0, 1, 1, 1, 2, 0, 0, 0]),
    (1.0, [2, 0, 1, 1, 1, 0, 2, 0, 0]),
    (1.0, [2, 0, 1, 1, 0, 2, 1, 0, 0]),
    (1.0, [2, 0, 1, 1, 0, 1, 2, 0, 0]),
    (1.0, [2, 0, 0, 2, 1, 2, 0, 0, 0]),
    (1.0, [2, 0, 0, 2, 0, 2, 1, 0, 0]),
    (2.0, [1, 1, 1, 1, 1, 2, 0, 0, 0]),
    (1.0, [1, 1, 1, 1, 0, 3, 0, 0, 0]),
    (1.0, [1, 0, 1, 0, 1, 2, 2, 0, 0]),
    (1.0, [1, 0, 1, 0, 0, 2, 3, 0, 0]),
    (1.0, [1, 0, 0, 1, 2, 2, 1, 0, 0]),
    (1.0, [1, 0, 0, 1, 1, 3, 1, 0, 0]),
    (1.0, [1, 0, 0, 1, 1, 2, 2, 0, 0]),
    (1.0, [1, 0, 0, 1, 0, 3, 2, 0, 0]),
    (1.0, [0, 2, 1, 1, 1, 2, 0, 0, 0]),
    (1.0, [0, 2, 1, 1, 0, 3, 0, 0, 0]),
    (1.0, [0, 1, 1, 0, 1, 2, 2, 0, 0]),
    (1.0, [0, 1, 1, 0, 0, 3, 2, 0, 0]),
    (1.0, [0, 1, 0, 1, 2, 2, 1, 0, 0]),
    (2.0, [0, 1, 0, 1, 1, 3, 1, 0, 0]),
    (1.0, [0, 1, 0, 1, 0, 4, 1, 0, 0]),
];

/// E[z2²] = q ZZ2 / (2 Δ).
const ZZ2: &[Term] = &[
    (1.0, [3, 0, 2, 0, 1, 0, 0, 0, 0]),
    (1.0, [3, 0, 2, 0, 0, 0, 1, 0, 0]),
    (2.0, [2, 1, 2, 0, 1, 0, 0, 0, 0]),
    (1.0, [2, 1, 2, 0, 0, 0, 1, 0, 0]),
    (1.0, [2, 1, 1, 1, 0, 1, 0, 0, 0]),
    (1.0, [2, 0, 1, 0, 2, 0, 1, 0, 0]),
    (1.0, [2, 0, 0, 1, 3, 0, 0, 0, 0]),
    (1.0, [2, 0, 0, 1, 2, 1, 0, 0, 0]),
    (1.0, [1, 2, 2, 0, 1, 0, 0, 0, 0]),
    (2.0, [1, 1, 1, 0, 2, 0, 1, 0, 0]),
    (2.0, [1, 1, 1, 0, 1, 1, 1, 0, 0]),
    (1.0, [1, 1, 1, 0, 1, 0, 2, 0, 0]),
    (1.0, [1, 1, 1, 0, 0, 1, 2, 0, 0]),
    (2.0, [1, 1, 0, 1, 3, 0, 0, 0, 0]),
    (4.0, [1, 1, 0, 1, 2, 1, 0, 0, 0]),
    (1.0, [1, 1, 0, 1, 2, 0, 1, 0, 0]),
    (2.0, [1, 1, 0, 1, 1, 2, 0, 0, 0]),
    (2.0, [1, 1, 0, 1, 1, 1, 1, 0, 0]),
    (1.0, [1, 1, 0, 1, 0, 2, 1, 0, 0]),
    (1.0, [0, 2, 1, 0, 2, 0, 1, 0, 0]),
    (2.0, [0, 2, 1, 0, 1, 1, 1, 0, 0]),
    (1.0, [0, 2, 1, 0, 0, 2, 1, 0, 0]),
    (1.0, [0, 2, 0, 1, 3, 0, 0, 0, 0]),
    (3.0, [0, 2, 0, 1, 2, 1, 0, 0, 0]),
    (3.0, [0, 2, 0, 1, 1, 2, 0, 0, 0]),
    (1.0, [0, 2, 0, 1, 0, 3, 0, 0, 0]),
    (1.0, [0, 1, 0, 0, 1, 0, 0, 1, 0]),
    (1.0, [0, 1, 0, 0, 0, 1, 0, 1, 0]),
];

/// E[w²] = q WW / (2 m2 Δ).
const WW: &[Term] = &[
    (1.0, [2, 1, 1, 2, 0, 0, 1, 0, 0]),
    (1.0, [2, 1, 0, 3, 1, 0, 0, 0, 0]),
    (1.0, [2, 1, 0, 3, 0, 1, 0, 0, 0]),
    (1.0, [2, 0, 2, 0, 0, 0, 3, 0, 0]),
    (1.0, [2, 0, 1, 1, 0, 1, 2, 0, 0]),
    (1.0, [2, 0, 0, 2, 1, 0, 2, 0, 0]),
    (1.0, [2, 0, 0, 2, 0, 1, 2, 0, 0]),
    (1.0, [1, 1, 2, 0, 0, 0, 3, 0, 0]),
    (1.0, [1, 1, 0, 2, 1, 2, 0, 0, 0]),
    (1.0, [1, 1, 0, 2, 0, 2, 1, 0, 0]),
    (1.0, [1, 0, 1, 0, 1, 0, 4, 0, 0]),
    (1.0, [1, 0, 1, 0, 0, 1, 4, 0, 0]),
    (1.0, [1, 0, 0, 1, 2, 0, 3, 0, 0]),
    (2.0, [1, 0, 0, 1, 1, 1, 3, 0, 0]),
    (1.0, [1, 0, 0, 1, 0, 2, 3, 0, 0]),
    (1.0, [0, 2, 0, 2, 1, 2, 0, 0, 0]),
    (1.0, [0, 2, 0, 2, 0, 3, 0, 0, 0]),
    (1.0, [0, 1, 1, 0, 0, 2, 3, 0, 0]),
    (1.0, [0, 1, 0, 1, 1, 2, 2, 0, 0]),
    (1.0, [0, 1, 0, 1, 0, 3, 2, 0, 0]),
];

/// E[v1²] = q VV / (2 Δ).
const VV: &[Term] = &[
    (1.0, [2, 0, 2, 1, 1, 0, 0, 0, 0]),
    (1.0, [2, 0, 2, 1, 0, 0, 1, 0, 0]),
    (1.0, [2, 0, 1, 2, 1, 0, 0, 0, 0]),
    (1.0, [2, 0, 1, 2, 0, 0, 1, 0, 0]),
    (2.0, [1, 1, 2, 1, 1, 0, 0, 0, 0]),
    (1.0, [1, 1, 2, 1, 0, 1, 0, 0, 0]),
    (1.0, [1, 0, 2, 0, 1, 0, 2, 0, 0]),
    (1.0, [1, 0, 2, 0, 0, 0, 3, 0, 0]),
    (1.0, [1, 0, 1, 1, 2, 0, 1, 0, 0]),
    (1.0, [1, 0, 1, 1, 1, 1, 1, 0, 0]),
    (1.0, [1, 0, 1, 1, 1, 0, 2, 0, 0]),
    (1.0, [1, 0, 1, 1, 0, 1, 2, 0, 0]),
    (1.0, [1, 0, 0, 2, 3, 0, 0, 0, 0]),
    (1.0, [1, 0, 0, 2, 2, 0, 1, 0, 0]),
    (1.0, [0, 2, 2, 1, 1, 0, 0, 0, 0]),
    (1.0, [0, 2, 2, 1, 0, 1, 0, 0, 0]),
    (1.0, [0, 1, 2, 0, 1, 0, 2, 0, 0]),
    (1.0, [0, 1, 2, 0, 0, 1, 2, 0, 0]),
    (1.0, [0, 1, 1, 1, 2, 0, 1, 0, 0]),
    (2.0, [0, 1, 1, 1, 1, 1, 1, 0, 0]),
    (1.0, [0, 1, 1, 1, 0, 2, 1, 0, 0]),
    (1.0, [0, 1, 0, 2, 3, 0, 0, 0, 0]),
    (1.0, [0, 1, 0, 2, 2, 1, 0, 0, 0]),
    (1.0, [0, 0, 1, 0, 2, 0, 3, 0, 0]),
    (1.0, [0, 0, 0, 1, 3, 0, 2, 0, 0]),
    (1.0, [0, 0, 0, 1, 2, 1, 2, 0, 0]),
];

/// E[a²] = q AA / (2 m1 m2 Δ).
const AA: &[Term] = &[
    (1.0, [2, 1, 2, 2, 1, 0, 0, 0, 0]),
    (1.0, [2, 1, 2, 2, 0, 0, 1, 0, 0]),
    (1.0, [1, 2, 2, 2, 1, 0, 0, 0, 0]),
    (1.0, [1, 2, 2, 2, 0, 1, 0, 0, 0]),
    (1.0, [1, 1, 3, 0, 0, 0, 3, 0, 0]),
    (1.0, [1, 1, 2, 1, 1, 0, 2, 0, 0]),
    (1.0, [1, 1, 2, 1, 0, 1, 2, 0, 0]),
    (1.0, [1, 1, 1, 2, 2, 0, 1, 0, 0]),
    (1.0, [1, 1, 0, 3, 3, 0, 0, 0, 0]),
    (1.0, [1, 1, 0, 3, 2, 1, 0, 0, 0]),
    (1.0, [1, 0, 2, 0, 2, 0, 3, 0, 0]),
    (1.0, [1, 0, 1, 1, 2, 1, 2, 0, 0]),
    (1.0, [1, 0, 0, 2, 3, 0, 2, 0, 0]),
    (1.0, [1, 0, 0, 2, 2, 1, 2, 0, 0]),
    (1.0, [0, 1, 2, 0, 2, 0, 3, 0, 0]),
    (1.0, [0, 0, 1, 0, 3, 0, 4, 0, 0]),
    (1.0, [0, 0, 1, 0, 2, 1, 4, 0, 0]),
    (1.0, [0, 0, 0, 1, 4, 0, 3, 0, 0]),
    (2.0, [0, 0, 0, 1, 3, 1, 3, 0, 0]),
    (1.0, [0, 0, 0, 1, 2, 2, 3, 0, 0]),
];

/// X: f2 = q X Y.
const X: &[Term] = &[
    (1.0, [1, 0, 2, 0, 1, 0, 0, 0, 0]),
    (1.0, [1, 0, 2, 0, 0, 0, 1, 0, 0]),
    (1.0, [0, 1, 2, 0, 1, 0, 0, 0, 0]),
    (1.0, [0, 1, 2, 0, 0, 1, 0, 0, 0]),
    (1.0, [0, 0, 1, 0, 2, 0, 1, 0, 0]),
    (1.0, [0, 0, 0, 1, 3, 0, 0, 0, 0]),
    (1.0, [0, 0, 0, 1, 2, 1, 0, 0, 0]),
];

/// Y: E[w v1] = −q (c c_sky − k1 m1) Y / (2 Δ).
const Y: &[Term] = &[
    (1.0, [1, 0, 0, 2, 1, 0, 0, 0, 0]),
    (1.0, [1, 0, 0, 2, 0, 0, 1, 0, 0]),
    (1.0, [0, 1, 0, 2, 1, 0, 0, 0, 0]),
    (1.0, [0, 1, 0, 2, 0, 1, 0, 0, 0]),
    (1.0, [0, 0, 1, 0, 0, 0, 3, 0, 0]),
    (1.0, [0, 0, 0, 1, 1, 0, 2, 0, 0]),
    (1.0, [0, 0, 0, 1, 0, 1, 2, 0, 0]),
];

/// E[F²] = q FF / (2 m2 Δ), F = −c_e w − c_sky v1 (all terms positive).
const FF: &[Term] = &[
    (1.0, [2, 1, 2, 1, 1, 0, 2, 0, 0]),
    (1.0, [2, 1, 2, 1, 0, 1, 2, 0, 0]),
    (1.0, [2, 1, 2, 1, 0, 0, 2, 1, 0]),
    (2.0, [2, 1, 1, 2, 1, 1, 1, 0, 0]),
    (1.0, [2, 1, 1, 2, 1, 0, 2, 0, 0]),
    (2.0, [2, 1, 1, 2, 0, 2, 1, 0, 0]),
    (1.0, [2, 1, 1, 2, 0, 2, 0, 1, 0]),
    (1.0, [2, 1, 1, 2, 0, 1, 2, 0, 0]),
    (2.0, [2, 1, 1, 2, 0, 1, 1, 1, 0]),
    (1.0, [2, 1, 1, 2, 0, 0, 2, 1, 0]),
    (1.0, [2, 1, 0, 3, 1, 2, 0, 0, 0]),
    (1.0, [2, 1, 0, 3, 0, 3, 0, 0, 0]),
    (1.0, [2, 1, 0, 3, 0, 2, 1, 0, 0]),
    (1.0, [2, 0, 2, 0, 0, 2, 0, 3, 0]),
    (1.0, [2, 0, 1, 1, 0, 2, 1, 2, 0]),
    (1.0, [2, 0, 0, 2, 1, 2, 0, 2, 0]),
    (1.0, [2, 0, 0, 2, 0, 3, 0, 2, 0]),
    (1.0, [2, 0, 0, 2, 0, 2, 1, 2, 0]),
    (2.0, [1, 2, 2, 1, 1, 0, 2, 0, 0]),
    (2.0, [1, 2, 2, 1, 0, 1, 2, 0, 0]),
    (1.0, [1, 2, 2, 1, 0, 0, 3, 0, 0]),
    (2.0, [1, 2, 1, 2, 1, 1, 1, 0, 0]),
    (2.0, [1, 2, 1, 2, 0, 2, 1, 0, 0]),
    (2.0, [1, 2, 1, 2, 0, 1, 2, 0, 0]),
    (1.0, [1, 1, 2, 0, 1, 0, 2, 2, 0]),
    (1.0, [1, 1, 2, 0, 0, 2, 0, 3, 0]),
    (1.0, [1, 1, 2, 0, 0, 1, 2, 2, 0]),
    (2.0, [1, 1, 2, 0, 0, 1, 1, 3, 0]),
    (1.0, [1, 1, 2, 0, 0, 0, 2, 3, 0]),
    (1.0, [1, 1, 1, 1, 2, 0, 2, 1, 0]),
    (2.0, [1, 1, 1, 1, 1, 1, 2, 1, 0]),
    (2.0, [1, 1, 1, 1, 1, 1, 1, 2, 0]),
    (1.0, [1, 1, 1, 1, 1, 0, 3, 1, 0]),
    (1.0, [1, 1, 1, 1, 1, 0, 2, 2, 0]),
    (1.0, [1, 1, 1, 1, 0, 2, 2, 1, 0]),
    (2.0, [1, 1, 1, 1, 0, 2, 1, 2, 0]),
    (1.0, [1, 1, 1, 1, 0, 1, 3, 1, 0]),
    (3.0, [1, 1, 1, 1, 0, 1, 2, 2, 0]),
    (1.0, [1, 1, 1, 1, 0, 0, 3, 2, 0]),
    (1.0, [1, 1, 0, 2, 3, 0, 2, 0, 0]),
    (1.0, [1, 1, 0, 2, 2, 1, 2, 0, 0]),
    (1.0, [1, 1, 0, 2, 2, 0, 2, 1, 0]),
    (1.0, [1, 0, 1, 0, 1, 2, 0, 4, 0]),
    (1.0, [1, 0, 1, 0, 0, 3, 0, 4, 0]),
    (1.0, [1, 0, 1, 0, 0, 2, 1, 4, 0]),
    (1.0, [1, 0, 0, 1, 2, 2, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 1, 3, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 1, 2, 1, 3, 0]),
    (1.0, [1, 0, 0, 1, 0, 4, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 0, 3, 1, 3, 0]),
    (1.0, [1, 0, 0, 1, 0, 2, 2, 3, 0]),
    (1.0, [0, 3, 2, 1, 1, 0, 2, 0, 0]),
    (1.0, [0, 3, 2, 1, 0, 1, 2, 0, 0]),
    (1.0, [0, 3, 2, 1, 0, 0, 3, 0, 0]),
    (1.0, [0, 2, 2, 0, 1, 0, 2, 2, 0]),
    (1.0, [0, 2, 2, 0, 0, 1, 2, 2, 0]),
    (1.0, [0, 2, 2, 0, 0, 0, 3, 2, 0]),
    (1.0, [0, 2, 1, 1, 2, 0, 2, 1, 0]),
    (2.0, [0, 2, 1, 1, 1, 1, 2, 1, 0]),
    (2.0, [0, 2, 1, 1, 1, 0, 3, 1, 0]),
    (1.0, [0, 2, 1, 1, 0, 2, 2, 1, 0]),
    (2.0, [0, 2, 1, 1, 0, 1, 3, 1, 0]),
    (1.0, [0, 2, 1, 1, 0, 0, 4, 1, 0]),
    (1.0, [0, 2, 0, 2, 3, 0, 2, 0, 0]),
    (1.0, [0, 2, 0, 2, 2, 1, 2, 0, 0]),
    (1.0, [0, 2, 0, 2, 2, 0, 3, 0, 0]),
    (1.0, [0, 1, 1, 0, 2, 0, 2, 3, 0]),
    (1.0, [0, 1, 0, 1, 3, 0, 2, 2, 0]),
    (1.0, [0, 1, 0, 1, 2, 1, 2, 2, 0]),
    (1.0, [0, 1, 0, 1, 2, 0, 3, 2, 0]),
];

/// E[−F w] = q PW / (2 m2 Δ), the mechanical power into the actuator (terms with c_p may be negative).
const PW: &[Term] = &[
    (1.0, [2, 1, 1, 2, 1, 0, 1, 0, 0]),
    (1.0, [2, 1, 1, 2, 0, 1, 1, 0, 0]),
    (1.0, [2, 1, 1, 2, 0, 1, 0, 1, 0]),
    (1.0, [2, 1, 1, 2, 0, 0, 1, 1, 0]),
    (1.0, [2, 1, 0, 3, 1, 1, 0, 0, 0]),
    (1.0, [2, 1, 0, 3, 0, 2, 0, 0, 0]),
    (1.0, [2, 1, 0, 3, 0, 1, 1, 0, 0]),
    (1.0, [2, 0, 2, 0, 0, 1, 0, 3, 0]),
    (1.0, [2, 0, 1, 1, 0, 1, 1, 2, 0]),
    (1.0, [2, 0, 0, 2, 1, 1, 0, 2, 0]),
    (1.0, [2, 0, 0, 2, 0, 2, 0, 2, 0]),
    (1.0, [2, 0, 0, 2, 0, 1, 1, 2, 0]),
    (1.0, [1, 2, 1, 2, 1, 0, 1, 0, 0]),
    (1.0, [1, 2, 1, 2, 0, 1, 1, 0, 0]),
    (1.0, [1, 2, 1, 2, 0, 0, 2, 0, 0]),
    (1.0, [1, 1, 2, 0, 0, 1, 0, 3, 0]),
    (1.0, [1, 1, 2, 0, 0, 0, 1, 3, 0]),
    (1.0, [1, 1, 1, 1, 1, 0, 1, 2, 0]),
    (1.0, [1, 1, 1, 1, 0, 1, 1, 2, 0]),
    (1.0, [1, 1, 1, 1, 0, 0, 2, 2, 0]),
    (-1.0, [1, 1, 0, 2, 2, 0, 2, 0, 0]),
    (-1.0, [1, 1, 0, 2, 1, 1, 2, 0, 0]),
    (-1.0, [1, 1, 0, 2, 1, 0, 2, 1, 0]),
    (1.0, [1, 0, 1, 0, 1, 1, 0, 4, 0]),
    (1.0, [1, 0, 1, 0, 0, 2, 0, 4, 0]),
    (1.0, [1, 0, 1, 0, 0, 1, 1, 4, 0]),
    (1.0, [1, 0, 0, 1, 2, 1, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 1, 2, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 1, 1, 1, 3, 0]),
    (1.0, [1, 0, 0, 1, 0, 3, 0, 3, 0]),
    (2.0, [1, 0, 0, 1, 0, 2, 1, 3, 0]),
    (1.0, [1, 0, 0, 1, 0, 1, 2, 3, 0]),
    (-1.0, [0, 2, 0, 2, 2, 0, 2, 0, 0]),
    (-1.0, [0, 2, 0, 2, 1, 1, 2, 0, 0]),
    (-1.0, [0, 2, 0, 2, 1, 0, 3, 0, 0]),
    (-1.0, [0, 1, 1, 0, 1, 0, 2, 3, 0]),
    (-1.0, [0, 1, 0, 1, 2, 0, 2, 2, 0]),
    (-1.0, [0, 1, 0, 1, 1, 1, 2, 2, 0]),
    (-1.0, [0, 1, 0, 1, 1, 0, 3, 2, 0]),
];
