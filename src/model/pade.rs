//! The diagonal [N/N] Padé approximant of the wheelbase delay `e^{−sτ}`,
//! realised stably as a cascade of first- and second-order all-pass
//! sections (never a companion form).
//!
//! `e^{−x} ≈ P(−x)/P(x)`, `P(x) = Σ_k c_k x^k`,
//! `c_k = (2N−k)! N! / ((2N)! k! (N−k)!)`, `x = sτ`. With the roots `x_i`
//! of `P` (all in the open left half-plane),
//! `P(−x)/P(x) = (−1)^N ∏ (x + x_i)/(x − x_i)`: each factor, or each
//! conjugate pair of them, is an all-pass section, so the realisation has
//! unit gain at every frequency and only the phase is approximated.

use crate::statespace::Siso;
use num_complex::Complex64;

/// Coefficients `c_0 … c_N` of the Padé denominator polynomial `P(x)`.
pub fn coefficients(order: usize) -> Vec<f64> {
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    let n = order;
    (0..=n)
        .map(|k| fact(2 * n - k) * fact(n) / (fact(2 * n) * fact(k) * fact(n - k)))
        .collect()
}

/// Roots of `P(x)` (Aberth–Ehrlich iteration, then Newton polishing).
pub fn roots(order: usize) -> Vec<Complex64> {
    let c = coefficients(order);
    let n = order;
    if n == 0 {
        return Vec::new();
    }
    let lead = c[n];
    let monic: Vec<f64> = c.iter().map(|v| v / lead).collect();
    let eval = |z: Complex64| {
        let mut p = Complex64::new(0.0, 0.0);
        let mut dp = Complex64::new(0.0, 0.0);
        for k in (0..=n).rev() {
            dp = dp * z + p;
            p = p * z + monic[k];
        }
        (p, dp)
    };
    // Start on a circle of the roots' size (|x_i| ~ n), off the real axis.
    let radius = monic[0].abs().powf(1.0 / n as f64);
    let mut z: Vec<Complex64> = (0..n)
        .map(|k| {
            Complex64::from_polar(
                radius,
                std::f64::consts::PI * (2.0 * k as f64 + 0.5) / n as f64,
            )
        })
        .collect();
    for _ in 0..500 {
        let mut moved = 0.0f64;
        for i in 0..n {
            let (p, dp) = eval(z[i]);
            if p.norm() == 0.0 {
                continue;
            }
            let ratio = p / dp;
            let repulsion: Complex64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| Complex64::new(1.0, 0.0) / (z[i] - z[j]))
                .sum();
            let step = ratio / (Complex64::new(1.0, 0.0) - ratio * repulsion);
            z[i] -= step;
            moved = moved.max(step.norm() / z[i].norm().max(1.0));
        }
        if moved < 1e-15 {
            break;
        }
    }
    for zi in z.iter_mut() {
        for _ in 0..3 {
            let (p, dp) = eval(*zi);
            if dp.norm() > 0.0 {
                *zi -= p / dp;
            }
        }
    }
    z
}

/// The realisation of the [N/N] approximant of `e^{−sτ}` (`tau` in s,
/// `order` = N ≥ 1): N states, unit gain at every frequency.
pub fn delay(tau: f64, order: usize) -> Siso {
    let mut sections = Vec::new();
    let mut r = roots(order);
    // Pair each root in the upper half-plane with its conjugate; the real
    // roots stand alone.
    r.sort_by(|a, b| a.im.partial_cmp(&b.im).expect("finite roots"));
    let scale = 1e-9 * order as f64;
    for x in &r {
        if x.im.abs() <= scale {
            // (x + r)/(x − r) = (s + r/τ)/(s − r/τ).
            sections.push(Siso::first_order(x.re / tau, -x.re / tau));
        } else if x.im > 0.0 {
            let m = x.norm_sqr() / (tau * tau);
            let alpha = 2.0 * x.re / tau;
            sections.push(Siso::second_order([1.0, alpha, m], [-alpha, m]));
        }
    }
    let sign = if order.is_multiple_of(2) { 1.0 } else { -1.0 };
    Siso::cascade(sections.iter()).scaled(sign)
}

/// The approximant's value at `s = jω` from its polynomial, `P(−jωτ)/P(jωτ)`.
pub fn response(tau: f64, order: usize, omega: f64) -> Complex64 {
    let c = coefficients(order);
    let x = Complex64::new(0.0, omega * tau);
    let p = |x: Complex64| {
        c.iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, ck| acc * x + ck)
    };
    p(-x) / p(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_realisation_is_the_approximant_and_all_pass() {
        for order in 1..=crate::model::axles::MAX_PADE_ORDER {
            let tau = 0.088;
            let h = delay(tau, order);
            assert_eq!(h.order(), order);
            for omega in [0.1, 3.0, 30.0, 300.0, 3000.0] {
                let got = h.frequency_response(omega);
                let want = response(tau, order, omega);
                // The roots of P lose digits as N grows (their conditioning,
                // not the method): 1.3e-10 seen at N = 15, 1.1e-8 at N = 19,
                // 1.5e-7 at N = 20 (ω = 300 rad/s, ωτ = 26),
                // against a Padé error of 1e-3 at the orders a delay needs.
                let tol = if order <= 12 { 1e-10 } else { 1e-6 };
                assert!(
                    (got - want).norm() < tol,
                    "N = {order}, ω = {omega}: {got} vs {want}"
                );
                assert!((got.norm() - 1.0).abs() < 1e-10);
            }
            // Stable: every pole in the open left half-plane.
            for x in roots(order) {
                assert!(x.re < 0.0, "N = {order}: root {x}");
            }
        }
    }

    #[test]
    fn the_approximant_converges_to_the_delay() {
        // Phase error at ωτ = 1 falls steeply with the order.
        let mut last = f64::INFINITY;
        for order in 1..=8 {
            let err = (response(1.0, order, 1.0) - Complex64::from_polar(1.0, -1.0)).norm();
            assert!(err < last, "N = {order}: {err}");
            last = err;
        }
        assert!(last < 1e-12, "{last}");
    }
}
