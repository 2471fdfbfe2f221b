//! Special functions of the output columns.

use std::array::from_fn;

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
/// rounding of `x = 1/u` adds up to `2x²·2⁻⁵³` (1.5e-13 at x = 26). The
/// exponential is libm's, bit for bit ([`exp_lanes`]). Outside that range
/// it is `libm::erfc(1/u)`. Pure IEEE arithmetic, so the bits do not
/// depend on the platform.
pub fn erfc_recip(u: f64) -> f64 {
    erfc_recip_lanes([u])[0]
}

/// Arguments [`erfc_recip_lanes`] takes at once where the sweep engine
/// finishes a block's lift-off columns.
pub const LANES: usize = 4;

/// [`erfc_recip`] of `N` arguments at once, bit for bit the scalar's: each
/// step is written across the lanes, so their dependency chains (three
/// divisions and an exponential, ~200 cycles) overlap instead of running
/// one after another; the operations and their order per lane are the
/// scalar's (Rust never contracts a multiply and an add into an FMA), so
/// every lane rounds as the scalar does. Where a lane needs another branch
/// (`1/u` outside `[1.25, 28)`), all lanes take the scalar route.
pub fn erfc_recip_lanes<const N: usize>(u: [f64; N]) -> [f64; N] {
    let x = u.map(|u| 1.0 / u);
    if !x.iter().all(|x| (1.25..28.0).contains(x)) {
        return from_fn(|l| erfc_recip_outside(x[l], u[l]));
    }
    tail(x, u.map(|u| u * u), u)
}

/// [`erfc_recip`] lane by lane: the tail where `x` is in it, else
/// `libm::erfc(x)`.
fn erfc_recip_outside(x: f64, u: f64) -> f64 {
    if (1.25..28.0).contains(&x) {
        tail([x], [u * u], [u])[0]
    } else {
        libm::erfc(x)
    }
}

/// FreeBSD's `erfc` for `1.25 ≤ x < 28` with one exponential, given
/// `s = 1/x²` and `inv_x = 1/x`, per lane.
fn tail<const N: usize>(x: [f64; N], s: [f64; N], inv_x: [f64; N]) -> [f64; N] {
    let near: [bool; N] = x.map(|x| x < 1.0 / 0.35);
    let r = estrin(from_fn(|l| if near[l] { &RA } else { &RB }), s);
    let d = estrin(from_fn(|l| if near[l] { &SA } else { &SB }), s);
    let q: [f64; N] = from_fn(|l| 1.0 + s[l] * d[l]);
    // z is x with its low 32 bits cleared, so z² and −z² − 0.5625 are
    // exact and x² = z² + (x − z)(x + z) splits into an exact part and a
    // small one: only the final sum rounds (≤ ulp(x²)/2 in the exponent).
    let z = x.map(|x| f64::from_bits(x.to_bits() & 0xffff_ffff_0000_0000));
    let exponent: [f64; N] =
        from_fn(|l| (-z[l] * z[l] - 0.5625) + ((z[l] - x[l]) * (z[l] + x[l]) + r[l] / q[l]));
    let e = exp_lanes(exponent);
    from_fn(|l| e[l] * inv_x[l])
}

/// `c₀ + c₁s + … + c₇s⁷` per lane by Estrin's scheme: the powers and the
/// pairs in parallel, three levels deep instead of Horner's seven (the
/// tail is a latency chain on the hot path). A degree-6 polynomial has
/// `c₇ = 0`, which rounds exactly as the degree-6 scheme (`c₆ + s·0 = c₆`).
fn estrin<const N: usize>(c: [&[f64; 8]; N], s: [f64; N]) -> [f64; N] {
    let s2 = s.map(|s| s * s);
    let s4 = s2.map(|s2| s2 * s2);
    let pair = |i: usize| -> [f64; N] { from_fn(|l| c[l][i] + s[l] * c[l][i + 1]) };
    let (p01, p23, p45, p67) = (pair(0), pair(2), pair(4), pair(6));
    let low: [f64; N] = from_fn(|l| p01[l] + s2[l] * p23[l]);
    let high: [f64; N] = from_fn(|l| p45[l] + s2[l] * p67[l]);
    from_fn(|l| low[l] + s4[l] * high[l])
}

/// `libm::exp` of `N` arguments, bit for bit: musl's (FreeBSD's)
/// algorithm step by step across the lanes for `1.5 ln 2 < |x| < 708.39`
/// (every exponent of the lift-off tail but the subnormal end), and
/// `libm::exp` itself for all lanes where one is outside that range.
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    let high_word = |x: f64| (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    if !x
        .iter()
        .all(|&x| (0x3ff0_a2b2..0x4086_232b).contains(&high_word(x)))
    {
        return x.map(libm::exp);
    }
    // Argument reduction: x = k ln 2 + r, with ln 2 in two parts so that
    // k·ln2hi is exact.
    let k: [i32; N] = x.map(|x| (INVLN2 * x + if x < 0.0 { -0.5 } else { 0.5 }) as i32);
    let kf = k.map(f64::from);
    let hi: [f64; N] = from_fn(|l| x[l] - kf[l] * LN2HI);
    let lo = kf.map(|k| k * LN2LO);
    let r: [f64; N] = from_fn(|l| hi[l] - lo[l]);
    let rr = r.map(|r| r * r);
    let c: [f64; N] =
        from_fn(|l| r[l] - rr[l] * (P1 + rr[l] * (P2 + rr[l] * (P3 + rr[l] * (P4 + rr[l] * P5)))));
    let y: [f64; N] = from_fn(|l| 1.0 + (r[l] * c[l] / (2.0 - c[l]) - lo[l] + hi[l]));
    // |x| < 708.39 keeps k within 2⁻¹⁰²²…2¹⁰²³: 2^k is a normal number
    // and libm's scalbn is the one multiplication.
    from_fn(|l| y[l] * f64::from_bits(((0x3ff + k[l]) as u64) << 52))
}

// musl's (FreeBSD's) exp constants, as in libm's exp.rs.
#[allow(clippy::excessive_precision)]
const LN2HI: f64 = 6.93147180369123816490e-01;
#[allow(clippy::excessive_precision)]
const LN2LO: f64 = 1.90821492927058770002e-10;
/// 1/ln 2 (musl's 0x3ff71547_652b82fe, the same double).
const INVLN2: f64 = std::f64::consts::LOG2_E;
#[allow(clippy::excessive_precision)]
const P1: f64 = 1.66666666666666019037e-01;
#[allow(clippy::excessive_precision)]
const P2: f64 = -2.77777777770155933842e-03;
#[allow(clippy::excessive_precision)]
const P3: f64 = 6.61375632143793436117e-05;
#[allow(clippy::excessive_precision)]
const P4: f64 = -1.65339022054652515390e-06;
#[allow(clippy::excessive_precision)]
const P5: f64 = 4.13813679705723846039e-08;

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
/// erfc on [1/0.35, 28]: numerator (degree 6; the eighth coefficient is
/// zero, see [`estrin`]).
const RB: [f64; 8] = [
    -9.86494292470009928597e-03,
    -7.99283237680523006574e-01,
    -1.77579549177547519889e+01,
    -1.60636384855821916062e+02,
    -6.37566443368389627722e+02,
    -1.02509513161107724954e+03,
    -4.83519191608651397019e+02,
    0.0,
];
#[allow(clippy::excessive_precision)]
/// erfc on [1/0.35, 28]: denominator (degree 6, as `RB`).
const SB: [f64; 8] = [
    3.03380607434824582924e+01,
    3.25792512996573918826e+02,
    1.53672958608443695994e+03,
    3.19985821950859553908e+03,
    2.55305040643316442583e+03,
    4.74528541206955367215e+02,
    -2.24409524465858183362e+01,
    0.0,
];

#[cfg(test)]
mod tests {
    use super::{erfc_recip, erfc_recip_lanes, exp_lanes, LANES};

    /// A seeded uniform sequence on [0, 1).
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The lane exponential is libm's `exp` bit for bit, in its own range,
    /// at its edges and where it hands over to libm (lanes mixed).
    #[test]
    fn lane_exponential_is_libms_bit_for_bit() {
        let mut next = uniform(7);
        let edges = [
            -745.2, -745.0, -708.4, -708.39, -1.04, -1.0397, 1.0397, 1.04, 0.3, 0.0, 700.0, 709.7,
            709.8,
        ];
        for k in 0..200_000 {
            let x: [f64; LANES] = std::array::from_fn(|l| match (k + l) % 7 {
                0 => edges[(k / 7 + l) % edges.len()] * (1.0 + 1e-12 * next()),
                1 => 1500.0 * next() - 750.0,
                _ => -800.0 * next() * next() - 1.0,
            });
            let got = exp_lanes(x);
            for l in 0..LANES {
                assert_eq!(got[l].to_bits(), libm::exp(x[l]).to_bits(), "exp({})", x[l]);
            }
        }
    }

    /// Four lanes give the scalar's bits, lanes mixed in and out of the
    /// tail's range.
    #[test]
    fn lanes_are_the_scalar_bit_for_bit() {
        let mut next = uniform(11);
        for _ in 0..100_000 {
            let u: [f64; LANES] = std::array::from_fn(|_| {
                if next() < 0.1 {
                    4.0 * next()
                } else {
                    1.0 / (1.25 + 27.0 * next())
                }
            });
            let got = erfc_recip_lanes(u);
            for l in 0..LANES {
                assert_eq!(got[l].to_bits(), erfc_recip(u[l]).to_bits(), "u = {}", u[l]);
            }
        }
    }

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
