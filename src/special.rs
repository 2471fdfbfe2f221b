//! Special functions of the output columns.

/// `erfc(1/u)` for `u > 0`, where `erfc(x) = (2/√π) ∫ₓ^∞ e^{−t²} dt`: the
/// lift-off probability's form, `½ erfc(1/(√2 · RMS ratio))`, on the
/// quarter car's hot path. Relative error below 3e-13 wherever the result
/// is a normal number (x = 1/u < 26.5; the tests hold it there).
///
/// For `1.25 ≤ x < 28` (every lift-off probability that matters) it is
/// FreeBSD's rational approximation (`s_erf.c`, the one `libm::erfc` uses)
/// with a single exponential, `e^{−x² − 0.5625 + R/S} / x`, evaluated with
/// `1/x² = u²` and `1/x = u` (no divisions beyond `x = 1/u` and `R/S`),
/// and `R`, `S` by Estrin's scheme (three levels deep instead of Horner's
/// seven: the tail is a latency chain on the quarter car's hot path, and
/// this took 4.5 % off a white-road point; the rounding differs from
/// Horner's by a few ulps, inside the bounds below).
/// FreeBSD spreads the exponent over two exponentials to reach one ulp;
/// one exponential rounds the exponent once (absolute error ≤ ulp(x²)/2 ≈
/// 6e-14 at x = 26, which is the result's relative error), and the
/// rounding of `x = 1/u` adds up to `2x²·2⁻⁵³` (1.5e-13 at x = 26). Outside
/// that range it is `libm::erfc(1/u)`. Pure IEEE arithmetic, so the bits
/// do not depend on the platform.
pub fn erfc_recip(u: f64) -> f64 {
    let x = 1.0 / u;
    if !(1.25..28.0).contains(&x) {
        return libm::erfc(x);
    }
    tail(x, u * u, u)
}

/// FreeBSD's `erfc` for `1.25 ≤ x < 28` with one exponential, given
/// `s = 1/x²` and `inv_x = 1/x`.
fn tail(x: f64, s: f64, inv_x: f64) -> f64 {
    // Estrin's scheme: the powers and the pairs in parallel, three levels
    // deep instead of Horner's seven (the tail is a latency chain on the
    // hot path).
    let s2 = s * s;
    let s4 = s2 * s2;
    let deg7 = |c: &[f64; 8]| {
        let (p01, p23) = (c[0] + s * c[1], c[2] + s * c[3]);
        let (p45, p67) = (c[4] + s * c[5], c[6] + s * c[7]);
        (p01 + s2 * p23) + s4 * (p45 + s2 * p67)
    };
    let deg6 = |c: &[f64; 7]| {
        let (p01, p23, p45) = (c[0] + s * c[1], c[2] + s * c[3], c[4] + s * c[5]);
        (p01 + s2 * p23) + s4 * (p45 + s2 * c[6])
    };
    let (r, q) = if x < 1.0 / 0.35 {
        (deg7(&RA), 1.0 + s * deg7(&SA))
    } else {
        (deg6(&RB), 1.0 + s * deg6(&SB))
    };
    // z is x with its low 32 bits cleared, so z² and −z² − 0.5625 are
    // exact and x² = z² + (x − z)(x + z) splits into an exact part and a
    // small one: only the final sum rounds (≤ ulp(x²)/2 in the exponent).
    let z = f64::from_bits(x.to_bits() & 0xffff_ffff_0000_0000);
    libm::exp((-z * z - 0.5625) + ((z - x) * (z + x) + r / q)) * inv_x
}

// (The digits are the source's, kept so they can be compared with it.)
// Coefficients of FreeBSD /usr/src/lib/msun/src/s_erf.c:
// Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
// Developed at SunPro, a Sun Microsystems, Inc. business. Permission to
// use, copy, modify, and distribute this software is freely granted,
// provided that this notice is preserved.

#[allow(clippy::excessive_precision)]
/// erfc on [1.25, 1/0.35]: numerator.
const RA: [f64; 8] = [
    -9.86494403484714822705e-03,
    -6.93858572707181764372e-01,
    -1.05586262253232909814e+01,
    -6.23753324503260060396e+01,
    -1.62396669462573470355e+02,
    -1.84605092906711035994e+02,
    -8.12874355063065934246e+01,
    -9.81432934416914548592e+00,
];
#[allow(clippy::excessive_precision)]
/// erfc on [1.25, 1/0.35]: denominator.
const SA: [f64; 8] = [
    1.96512716674392571292e+01,
    1.37657754143519042600e+02,
    4.34565877475229228821e+02,
    6.45387271733267880336e+02,
    4.29008140027567833386e+02,
    1.08635005541779435134e+02,
    6.57024977031928170135e+00,
    -6.04244152148580987438e-02,
];
#[allow(clippy::excessive_precision)]
/// erfc on [1/0.35, 28]: numerator.
const RB: [f64; 7] = [
    -9.86494292470009928597e-03,
    -7.99283237680523006574e-01,
    -1.77579549177547519889e+01,
    -1.60636384855821916062e+02,
    -6.37566443368389627722e+02,
    -1.02509513161107724954e+03,
    -4.83519191608651397019e+02,
];
#[allow(clippy::excessive_precision)]
/// erfc on [1/0.35, 28]: denominator.
const SB: [f64; 7] = [
    3.03380607434824582924e+01,
    3.25792512996573918826e+02,
    1.53672958608443695994e+03,
    3.19985821950859553908e+03,
    2.55305040643316442583e+03,
    4.74528541206955367215e+02,
    -2.24409524465858183362e+01,
];

#[cfg(test)]
mod tests {
    use super::erfc_recip;

    /// Reference values by arbitrary-precision evaluation (mpmath at 30
    /// digits, rounded to 17), not by any f64 code; every `u` is exact in
    /// binary, so the reference is erfc(1/u) itself.
    #[test]
    #[allow(clippy::excessive_precision)] // the references as published, 17 digits
    fn matches_published_values() {
        for (u, want) in [
            (2.0, 0.479_500_122_186_953_46),
            (0.625, 0.023_651_616_655_355_984),
            (0.5, 0.004_677_734_981_047_265_8),
            (0.25, 1.541_725_790_028_001_9e-8),
            (0.125, 1.122_429_717_298_292_7e-29),
            (0.0625, 2.328_485_751_571_530_7e-113),
            (0.039_062_5, 5.292_035_239_117_209_7e-287),
        ] {
            let got = erfc_recip(u);
            assert!(
                (got - want).abs() <= 3e-13 * want,
                "erfc(1/{u}) = {got:e}, want {want:e}"
            );
        }
    }

    /// Within 1e-13 of FreeBSD's two-exponential erfc (an independent
    /// evaluation of the same approximation) at the x = 1/u it sees, across
    /// the range where the result is normal (beyond x ≈ 26.5 it is
    /// subnormal and both carry the subnormal's coarser rounding).
    #[test]
    fn within_its_stated_error_of_the_one_ulp_erfc() {
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            let u = 1.0 / (1.0 + 25.5 * k as f64 / 20_000.0);
            let want = libm::erfc(1.0 / u);
            worst = worst.max((erfc_recip(u) - want).abs() / want);
        }
        assert!(worst < 1e-13, "worst relative error {worst:e}");
    }
}
