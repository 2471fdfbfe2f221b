//! Resistance schedules (`[schedule]`, issue 5): band-limited outputs
//! against independent adaptive quadrature, per-band optima against dense
//! scans, the refinement QP against a brute-force active-set enumeration,
//! study-file errors, infeasible bands and the written files.
//!
//! The reference code here is independent of the library: the quarter car
//! is solved in physical coordinates (x1, x2), Wk is written from its
//! section formulas, the road PSD from its definition, the power moments by
//! Isserlis' theorem, and the quadrature is an adaptive Gauss–Kronrod (G7K15)
//! written below.

use num_complex::Complex64 as C;
use rayon::prelude::*;
use regenopt::design::Design;
use regenopt::schedule::*;
use regenopt::Study;
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------------------
// Study texts
// ---------------------------------------------------------------------------

const BASE: &str = r#"name = "schedule-test"

[vehicle]
model = "quarter"
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
coil_resistance = 3.0
load_resistance = 35.0

[road]
kind = "power-law"
roughness = 4.8e-7
waviness = 2.1
speed = 30.0

[baseline]
"actuator.load_resistance" = 35.0
"#;

const SMOOTH_HIGHWAY: &str = r#"
[schedule]
bands = [[0.5, 1.5], [1.5, 4.0], [4.0, 8.0], [8.0, 15.0], [15.0, 30.0]]
bounds = [1.0, 500.0]
maximize = "power_mean"
constraints = ["a_w_rms <= 1.05 * baseline.a_w_rms", "tire_load_ratio <= 0.333"]
"#;

fn study(schedule: &str) -> Study {
    Study::from_toml(&format!("{BASE}{schedule}"), "test.toml").expect("valid study")
}

fn spec_of(schedule: &str) -> ScheduleSpec {
    ScheduleSpec::from_study(&study(schedule)).expect("valid schedule")
}

fn optimum(outcome: &BandOutcome) -> &BandOptimum {
    match outcome {
        BandOutcome::Feasible(o) => o,
        BandOutcome::Infeasible(why) => panic!("unexpectedly infeasible: {why}"),
    }
}

// ---------------------------------------------------------------------------
// Independent reference: adaptive Gauss–Kronrod
// ---------------------------------------------------------------------------

const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights of the 7-point rule at XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// G7K15 on [a, b] for a vector integrand: (Kronrod, |Kronrod − Gauss|).
fn gk15(f: &impl Fn(f64) -> Vec<f64>, a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let center = f(mid);
    let mut k: Vec<f64> = center.iter().map(|v| v * WGK[7]).collect();
    let mut g: Vec<f64> = center.iter().map(|v| v * WG[3]).collect();
    for i in 0..7 {
        let (l, r) = (f(mid - half * XGK[i]), f(mid + half * XGK[i]));
        for c in 0..k.len() {
            let s = l[c] + r[c];
            k[c] += WGK[i] * s;
            if i % 2 == 1 {
                g[c] += WG[i / 2] * s;
            }
        }
    }
    let err = k
        .iter()
        .zip(&g)
        .map(|(k, g)| (k - g).abs() * half)
        .collect();
    (k.into_iter().map(|v| v * half).collect(), err)
}

/// Adaptive bisection: every component to `rel` of its own total.
fn adaptive(f: &impl Fn(f64) -> Vec<f64>, a: f64, b: f64, rel: f64) -> Vec<f64> {
    let (whole, _) = gk15(f, a, b);
    let scale: Vec<f64> = whole.iter().map(|v| v.abs().max(1e-300)).collect();
    fn go(
        f: &impl Fn(f64) -> Vec<f64>,
        a: f64,
        b: f64,
        rel: f64,
        scale: &[f64],
        depth: usize,
    ) -> Vec<f64> {
        let (k, err) = gk15(f, a, b);
        let ok = err.iter().zip(scale).all(|(e, s)| *e <= rel * s);
        if ok || depth > 40 {
            assert!(ok, "adaptive quadrature did not converge on [{a}, {b}]");
            return k;
        }
        let m = 0.5 * (a + b);
        let (l, r) = (
            go(f, a, m, rel, scale, depth + 1),
            go(f, m, b, rel, scale, depth + 1),
        );
        l.iter().zip(&r).map(|(x, y)| x + y).collect()
    }
    go(f, a, b, rel, &scale, 0)
}

#[test]
fn reference_wk_matches_the_standard_table() {
    for (f, w) in [(1.0, 0.482), (5.0, 1.039), (6.3, 1.054), (16.0, 0.768)] {
        assert!(
            (wk2(f).sqrt() - w).abs() < 0.002,
            "|Wk({f} Hz)| = {}",
            wk2(f).sqrt()
        );
    }
}

#[test]
fn gauss_kronrod_constants_are_exact_on_polynomials() {
    for p in 0..=22 {
        let f = |x: f64| vec![x.powi(p)];
        let (k, _) = gk15(&f, 0.0, 1.0);
        assert!((k[0] - 1.0 / (p + 1) as f64).abs() < 1e-15, "x^{p}");
        let (k, err) = gk15(&f, -1.0, 1.0);
        let exact = if p % 2 == 1 {
            0.0
        } else {
            2.0 / (p + 1) as f64
        };
        assert!((k[0] - exact).abs() < 1e-15);
        if p <= 13 {
            assert!(err[0] < 1e-15, "the Gauss rule is exact to degree 13");
        }
    }
}

// ---------------------------------------------------------------------------
// Independent reference: physical-coordinate quarter car
// ---------------------------------------------------------------------------

/// |Wk(j2πf)|² from the four section formulas (ISO 2631-1).
fn wk2(f: f64) -> f64 {
    let s = C::new(0.0, 2.0 * PI * f);
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let (q1, q2, q4, q5, q6) = (1.0 / 2f64.sqrt(), 1.0 / 2f64.sqrt(), 0.63, 0.91, 0.91);
    let hp = s * s / (s * s + s * w1 / q1 + w1 * w1);
    let lp = w2 * w2 / (s * s + s * w2 / q2 + w2 * w2);
    let tr = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let st = (s * s + s * w5 / q5 + w5 * w5) / (s * s + s * w6 / q6 + w6 * w6);
    (hp * lp * tr * st).norm_sqr()
}

/// One-sided road-velocity PSD from its definition.
fn road_velocity_psd(d: &Design, f: f64) -> f64 {
    let regenopt::design::RoadSpec::Random {
        level,
        waviness,
        speed,
        cutoff,
        ..
    } = *d.road()
    else {
        panic!("random road")
    };
    let n0 = 0.1;
    let gq_n0 = match level {
        regenopt::design::RoadLevel::GqN0(g) => g,
        regenopt::design::RoadLevel::PowerLaw(c) => c * n0_pow(n0, waviness),
    };
    let n = f / speed;
    let gq = gq_n0 * (n0 * n0 / (n * n + cutoff * cutoff)).powf(waviness / 2.0);
    (2.0 * PI * f).powi(2) * gq / speed
}

fn n0_pow(n0: f64, w: f64) -> f64 {
    n0.powf(-w)
}

/// Band-limited outputs by adaptive quadrature of the 2-DOF response.
fn reference_outputs(d: &Design, band: [f64; 2]) -> Vec<(&'static str, f64)> {
    let v = d.vehicle().quarter().expect("a quarter car");
    let a = d.actuator();
    let (m1, m2, k1, k2, c2, cp) = (
        v.sprung_mass,
        v.unsprung_mass,
        v.suspension_stiffness,
        v.tire_stiffness,
        v.tire_damping,
        v.passive_damping,
    );
    let ce =
        a.damping_multiplier * a.motor_constant.powi(2) / (a.coil_resistance + a.load_resistance);
    let csky = a.skyhook_gain;
    let loss = a.coil_resistance / a.motor_constant.powi(2);
    // Integrands in t = ln f: [accel², weighted², z2², z1², vrel², F², Re(F vrel*)].
    let integrand = |t: f64| -> Vec<f64> {
        let f = t.exp();
        let s = C::new(0.0, 2.0 * PI * f);
        let y = 1.0 / s; // per unit road velocity
        let a11 = m1 * s * s + k1 + (cp + ce + csky) * s;
        let a12 = -k1 - (cp + ce) * s;
        let a21 = -k1 - (cp + ce + csky) * s;
        let a22 = m2 * s * s + k1 + (cp + ce) * s + k2 + c2 * s;
        let rhs2 = (k2 + c2 * s) * y;
        let det = a11 * a22 - a12 * a21;
        let x1 = -a12 * rhs2 / det;
        let x2 = a11 * rhs2 / det;
        let acc = s * s * x1;
        let z1 = x1 - x2;
        let z2 = x2 - y;
        let vrel = s * z1;
        let force = -ce * vrel - csky * s * x1;
        let g = road_velocity_psd(d, f) * f;
        vec![
            acc.norm_sqr() * g,
            acc.norm_sqr() * wk2(f) * g,
            z2.norm_sqr() * g,
            z1.norm_sqr() * g,
            vrel.norm_sqr() * g,
            force.norm_sqr() * g,
            (force * vrel.conj()).re * g,
        ]
    };
    let r = adaptive(&integrand, band[0].ln(), band[1].ln(), 1e-13);
    let (saa, sww, sz2, sz1, svv, sff, sfv) = (r[0], r[1], r[2], r[3], r[4], r[5], r[6]);
    let power_mean = -sfv - loss * sff;
    // p = -F v - l F² with (F, v) jointly Gaussian (Isserlis).
    let p2 =
        sff * svv + 2.0 * sfv * sfv + 2.0 * loss * 3.0 * sff * sfv + loss * loss * 3.0 * sff * sff;
    let tire = sz2.sqrt();
    vec![
        ("a_rms", saa.sqrt()),
        ("a_w_rms", sww.sqrt()),
        ("tire_defl_rms", tire),
        ("tire_load_ratio", k2 * tire / ((m1 + m2) * 9.80665)),
        ("travel_rms", sz1.sqrt()),
        ("rel_vel_rms", svv.sqrt()),
        ("force_rms", sff.sqrt()),
        ("power_mean", power_mean),
        ("power_rms", p2.sqrt()),
    ]
}

/// What the README claims for the band-limited outputs against this
/// quadrature (relative; `power_mean` relative to `force_rms · rel_vel_rms`,
/// since it can pass through zero under skyhook).
const BAND_LIMITED_TOLERANCE: f64 = 1e-13;

#[test]
fn band_limited_outputs_match_adaptive_quadrature() {
    let smooth = study(SMOOTH_HIGHWAY).base;
    let iso = Study::from_toml(
        &BASE.replace(
            "kind = \"power-law\"\nroughness = 4.8e-7\nwaviness = 2.1\nspeed = 30.0",
            "kind = \"iso8608\"\nclass = \"C\"\nwaviness = 2.0\nspeed = 20.0",
        ),
        "iso.toml",
    )
    .unwrap()
    .base;
    let wavy = Study::from_toml(
        &BASE.replace(
            "waviness = 2.1\nspeed = 30.0",
            "waviness = 2.5\nspeed = 12.0\ncutoff = 0.02",
        ),
        "wavy.toml",
    )
    .unwrap()
    .base;
    let with = |mut d: Design, r: f64, csky: f64, c2: f64, cp: f64, n: f64| {
        d = d.with("actuator.load_resistance", r).unwrap();
        d = d.with("actuator.skyhook_gain", csky).unwrap();
        d = d.with("vehicle.tire_damping", c2).unwrap();
        d = d.with("vehicle.passive_damping", cp).unwrap();
        d = d.with("actuator.damping_multiplier", n).unwrap();
        d
    };
    let cases = [
        (with(smooth, 35.0, 0.0, 0.0, 0.0, 1.0), [0.5, 1.5]),
        (with(smooth, 35.0, 0.0, 0.0, 0.0, 1.0), [8.0, 15.0]),
        // Lightly damped (ζ ≈ 0.02): both resonances sharp inside the band.
        (with(smooth, 500.0, 0.0, 0.0, 0.0, 1.0), [0.5, 1.5]),
        (with(smooth, 500.0, 0.0, 0.0, 0.0, 1.0), [8.0, 15.0]),
        (with(smooth, 2.0, 0.0, 0.0, 0.0, 1.0), [0.8, 30.0]),
        // Skyhook (net power can be negative), tire and parallel damping.
        (with(iso, 20.0, 1500.0, 150.0, 300.0, 1.5), [1.5, 4.0]),
        (with(iso, 60.0, 3000.0, 0.0, 0.0, 1.0), [0.5, 1.5]),
        (with(wavy, 35.0, 500.0, 0.0, 200.0, 1.0), [0.2, 12.0]),
    ];
    let mut worst: f64 = 0.0;
    for (d, band) in cases {
        let got = regenopt::bandlimited::band_response(&d, band, true);
        let got = got.outputs().expect("stable").clone();
        let want = reference_outputs(&d, band);
        let power_scale = got.force_rms() * got.rel_vel_rms();
        for (name, w) in want {
            let g = got.get(name).expect("a quarter-car column");
            let scale = if name == "power_mean" {
                power_scale
            } else {
                w.abs()
            };
            let err = (g - w).abs() / scale;
            worst = worst.max(err);
            assert!(
                err <= BAND_LIMITED_TOLERANCE,
                "{name} on {band:?} Hz (R = {}, c_sky = {}): {g} vs {w} (rel {err:.1e})",
                d.actuator().load_resistance,
                d.actuator().skyhook_gain
            );
        }
    }
    println!("worst relative difference to adaptive Gauss–Kronrod: {worst:.1e}");
}

#[test]
fn band_limited_covariances_add_over_adjacent_bands() {
    let d = study(SMOOTH_HIGHWAY).base;
    let road = d.road().random_road().unwrap();
    let sys = d.vehicle().state_space(d.actuator());
    let cov = |band: [f64; 2]| {
        regenopt::bandlimited::BandQuadrature::new(&road, band, true)
            .covariance(d.vehicle(), &sys)
            .unwrap()
    };
    let (a, b, whole) = (cov([0.5, 1.5]), cov([1.5, 4.0]), cov([0.5, 4.0]));
    // The covariance of [x; u]: four states and the road velocity.
    for i in 0..25 {
        let scale = (whole.p[(i / 5) * 6] * whole.p[(i % 5) * 6]).sqrt();
        assert!((a.p[i] + b.p[i] - whole.p[i]).abs() <= 1e-12 * scale);
    }
    assert!((a.a_w_var + b.a_w_var - whole.a_w_var).abs() <= 1e-12 * whole.a_w_var);
}

// ---------------------------------------------------------------------------
// Per-band optima against dense scans
// ---------------------------------------------------------------------------

/// The best feasible value of a dense scan of 10⁴ + 1 values of ln R, and
/// the scan's step.
fn dense_scan(p: &BandProblem<'_>, spec: &ScheduleSpec, c_sky: f64) -> (f64, f64, f64) {
    let n = 10_001;
    let [lo, hi] = spec.variable.search;
    let step = (hi - lo) / (n - 1) as f64;
    let sign = spec.goal.sign();
    let best = (0..n)
        .into_par_iter()
        .filter_map(|i| {
            let x = lo + step * i as f64;
            let r = x.exp();
            let o = p.outputs(r, c_sky).unwrap();
            let feasible = p.slacks(&o, r, c_sky).iter().all(|s| *s >= 0.0);
            feasible.then(|| (x, sign * p.goal_value(&o, r, c_sky)))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a feasible scan point");
    (best.0, best.1, step)
}

fn check_against_scan(schedule: &str, band: usize, expect: &str) {
    let spec = spec_of(schedule);
    let p = spec.band_problem(0, 0, band).unwrap();
    let outcome = p.optimise().unwrap();
    let o = optimum(&outcome);
    let (x_scan, phi_scan, step) = dense_scan(&p, &spec, o.other);
    let r = o.load_resistance();
    assert!(p.is_feasible(r, o.other).unwrap(), "optimum infeasible");
    let phi = spec.goal.sign() * o.objective;
    println!(
        "{expect}: band {:?}: x* = {:.6} (R = {:.4}), scan {:.6}, step {:.1e}; objective {} vs scan {}",
        p.band, o.ln_r, r, x_scan, step, o.objective, spec.goal.sign() * phi_scan
    );
    assert!(
        (o.ln_r - x_scan).abs() <= step,
        "x* = {} but the scan's best is {x_scan} (step {step})",
        o.ln_r
    );
    assert!(
        phi <= phi_scan + 1e-12 * phi_scan.abs(),
        "the optimum is worse than the scan: {phi} vs {phi_scan}"
    );
    let limits = format!("{:?}", o.limits);
    match expect {
        "interior" => assert!(o.ln_r > o.interval[0] + 1e-3 && o.ln_r < o.interval[1] - 1e-3),
        "constraint" => assert!(limits.contains("Constraints"), "{limits}"),
        "bound" => assert!(
            (o.ln_r - spec.variable.search[1]).abs() < 1e-9
                || (o.ln_r - spec.variable.search[0]).abs() < 1e-9
        ),
        _ => unreachable!(),
    }
}

#[test]
fn per_band_optimum_matches_a_dense_scan_interior() {
    // Harvesting alone in 1.5–4 Hz peaks at an interior R (~5 ohm).
    let s = SMOOTH_HIGHWAY.replace(
        "constraints = [\"a_w_rms <= 1.05 * baseline.a_w_rms\", \"tire_load_ratio <= 0.333\"]",
        "",
    );
    check_against_scan(&s, 1, "interior");
    // Comfort alone in the wheel-hop band: an interior optimum damping.
    let s = s.replace("maximize = \"power_mean\"", "minimize = \"a_w_rms\"");
    check_against_scan(&s, 3, "interior");
}

#[test]
fn per_band_optimum_matches_a_dense_scan_at_a_constraint() {
    check_against_scan(SMOOTH_HIGHWAY, 1, "constraint");
    check_against_scan(SMOOTH_HIGHWAY, 0, "constraint");
}

#[test]
fn per_band_optimum_matches_a_dense_scan_at_a_bound() {
    check_against_scan(SMOOTH_HIGHWAY, 3, "bound");
}

#[test]
fn skyhook_optimum_is_feasible_and_beats_a_grid() {
    let s = SMOOTH_HIGHWAY.replace(
        "bounds = [1.0, 500.0]",
        "bounds = [1.0, 500.0]\nalso = \"actuator.skyhook_gain\"\nalso_bounds = [0.0, 3000.0]",
    );
    let spec = spec_of(&s);
    let p = spec.band_problem(0, 0, 0).unwrap();
    let outcome = p.optimise().unwrap();
    let o = optimum(&outcome);
    assert!(p.is_feasible(o.load_resistance(), o.other).unwrap());
    assert!((0.0..=3000.0).contains(&o.other));
    // A 41 × 31 grid over (ln R, c_sky): the optimum is at least as good
    // as its best feasible point.
    let [lo, hi] = spec.variable.search;
    let best = (0..41 * 31)
        .into_par_iter()
        .filter_map(|k| {
            let x = lo + (hi - lo) * (k / 31) as f64 / 40.0;
            let c = 3000.0 * (k % 31) as f64 / 30.0;
            let o = p.outputs(x.exp(), c).unwrap();
            let ok = p.slacks(&o, x.exp(), c).iter().all(|s| *s >= 0.0);
            ok.then(|| p.goal_value(&o, x.exp(), c))
        })
        .reduce(|| f64::NEG_INFINITY, f64::max);
    println!(
        "skyhook: R* = {:.3} ohm, c_sky* = {:.1} N s/m, power {:.6} W (grid best {best:.6}; without skyhook {:.6})",
        o.load_resistance(),
        o.other,
        o.objective,
        optimum(&spec_of(SMOOTH_HIGHWAY).band_problem(0, 0, 0).unwrap().optimise().unwrap()).objective
    );
    assert!(o.objective >= best - 1e-9 * best.abs());
}

// ---------------------------------------------------------------------------
// Refinement QP
// ---------------------------------------------------------------------------

/// A small deterministic generator (no external state).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_problem(rng: &mut Lcg, n: usize, smoothing: f64, max_step: Option<f64>) -> RefineProblem {
    let mut p = RefineProblem {
        target: Vec::new(),
        curvature: Vec::new(),
        lower: Vec::new(),
        upper: Vec::new(),
        smoothing,
        max_step,
        spacing: vec![1.0; n - 1],
    };
    for _ in 0..n {
        let lo = rng.next() * 2.0;
        let hi = lo + 1.5 + rng.next() * 2.0;
        p.lower.push(lo);
        p.upper.push(hi);
        p.target.push(lo + (hi - lo) * rng.next());
        p.curvature.push(10f64.powf(-3.0 + 3.0 * rng.next()));
    }
    if n > 2 {
        p.spacing[1] = 2.0; // an infeasible band in between
    }
    p
}

/// The exact minimiser by enumerating active sets: for every subset of the
/// inequality rows, the equality-constrained minimiser (a KKT solve); the
/// best feasible one is the global minimiser of the convex QP.
fn brute_force(p: &RefineProblem) -> Vec<f64> {
    let n = p.target.len();
    // ½ xᵀ H x + gᵀ x
    let mut h = vec![vec![0.0; n]; n];
    let mut g = vec![0.0; n];
    for i in 0..n {
        h[i][i] += p.curvature[i];
        g[i] = -p.curvature[i] * p.target[i];
    }
    for i in 0..n - 1 {
        let w = 2.0 * p.smoothing / p.spacing[i];
        h[i][i] += w;
        h[i + 1][i + 1] += w;
        h[i][i + 1] -= w;
        h[i + 1][i] -= w;
    }
    // Rows G x ≤ e.
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..n {
        let mut r = vec![0.0; n];
        r[i] = 1.0;
        rows.push((r.clone(), p.upper[i]));
        r[i] = -1.0;
        rows.push((r, -p.lower[i]));
    }
    if let Some(d) = p.max_step {
        for i in 0..n - 1 {
            let mut r = vec![0.0; n];
            r[i + 1] = 1.0;
            r[i] = -1.0;
            rows.push((r.clone(), d * p.spacing[i]));
            rows.push((r.iter().map(|v| -v).collect(), d * p.spacing[i]));
        }
    }
    let m = rows.len();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for mask in 0u32..(1 << m) {
        let active: Vec<usize> = (0..m).filter(|k| mask >> k & 1 == 1).collect();
        if active.len() > n {
            continue;
        }
        let dim = n + active.len();
        let mut a = vec![vec![0.0; dim + 1]; dim];
        for (i, (row, hi)) in a.iter_mut().zip(&h).enumerate() {
            row[..n].copy_from_slice(hi);
            row[dim] = -g[i];
        }
        for (k, &r) in active.iter().enumerate() {
            for (i, &v) in rows[r].0.iter().enumerate() {
                a[i][n + k] = v;
                a[n + k][i] = v;
            }
            a[n + k][dim] = rows[r].1;
        }
        // Gaussian elimination with partial pivoting; skip singular sets.
        let mut singular = false;
        for c in 0..dim {
            let piv = (c..dim)
                .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
                .unwrap();
            if a[piv][c].abs() < 1e-12 {
                singular = true;
                break;
            }
            a.swap(c, piv);
            let pivot_row = a[c].clone();
            for (i, row) in a.iter_mut().enumerate() {
                if i != c {
                    let f = row[c] / pivot_row[c];
                    for (v, p) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                        *v -= f * p;
                    }
                }
            }
        }
        if singular {
            continue;
        }
        let x: Vec<f64> = (0..n).map(|i| a[i][dim] / a[i][i]).collect();
        let feasible = rows
            .iter()
            .all(|(r, e)| r.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>() <= e + 1e-12);
        if feasible {
            let obj = p.objective(&x);
            if best.as_ref().is_none_or(|(b, _)| obj < *b) {
                best = Some((obj, x));
            }
        }
    }
    best.expect("a feasible active set").1
}

#[test]
fn qp_without_smoothing_or_rate_limit_returns_the_band_optima() {
    let mut rng = Lcg(7);
    for n in [1, 2, 5, 9] {
        let p = random_problem(&mut rng, n, 0.0, None);
        let r = p.solve().unwrap();
        for i in 0..n {
            assert!(
                (r.x[i] - p.target[i]).abs() <= KKT_POLISH_TOLERANCE,
                "band {i}: {} vs {}",
                r.x[i],
                p.target[i]
            );
        }
    }
    // Through the whole pipeline: refined R = per-band optimum.
    let s = spec_of(SMOOTH_HIGHWAY);
    assert_eq!((s.smoothing, s.max_step), (0.0, None));
    let schedule = compute_schedule(&study(SMOOTH_HIGHWAY)).unwrap();
    for row in &schedule.groups[0].rows {
        let o = optimum(&row.outcome);
        let r = row.refined.as_ref().unwrap();
        assert!(
            (r.load_resistance / o.load_resistance() - 1.0).abs() <= 1e-9,
            "band {:?}: {} vs {}",
            row.band,
            r.load_resistance,
            o.load_resistance()
        );
    }
}

#[test]
fn rate_limited_qp_is_feasible_and_the_true_minimiser() {
    let mut rng = Lcg(2024);
    let mut active_seen = 0;
    let mut worst: f64 = 0.0;
    for trial in 0..12 {
        let n = 3 + trial % 3;
        let smoothing = [0.0, 0.01, 0.3][trial % 3];
        let delta = 0.15 + 0.5 * rng.next();
        let p = random_problem(&mut rng, n, smoothing, Some(delta));
        let r = match p.solve() {
            Ok(r) => r,
            Err(e) => {
                // Only when the rate limit cannot connect the intervals.
                assert!(
                    e.contains("PrimalInfeasible") && e.contains("rate limit"),
                    "{e}"
                );
                continue;
            }
        };
        let d = p.max_step.unwrap();
        for i in 0..n {
            let tol = KKT_POLISH_TOLERANCE;
            assert!(r.x[i] >= p.lower[i] - tol && r.x[i] <= p.upper[i] + tol);
        }
        for i in 0..n - 1 {
            let step = (r.x[i + 1] - r.x[i]).abs();
            assert!(
                step <= d * p.spacing[i] + KKT_POLISH_TOLERANCE,
                "step {step} > {d}"
            );
            if step > d * p.spacing[i] - 1e-6 {
                active_seen += 1;
            }
        }
        let exact = brute_force(&p);
        // The interior-point point is polished by an exact solve of its
        // active set's KKT system: agreement to rounding, not to the
        // solver's 1e-10 tolerance.
        assert!(r.polished, "trial {trial}: the KKT polish was not taken");
        for (i, (x, e)) in r.x.iter().zip(&exact).enumerate() {
            worst = worst.max((x - e).abs());
            assert!(
                (x - e).abs() <= KKT_POLISH_TOLERANCE,
                "trial {trial}, band {i}: {x} vs brute force {e}"
            );
        }
        let best = p.objective(&exact);
        assert!(r.objective <= best + 1e-12 * (1.0 + best.abs()));
        assert_eq!(r.status.to_string(), "Solved");
    }
    assert!(
        active_seen >= 3,
        "the rate limit should bind in several trials"
    );
    println!("worst |x - brute force| in ln R: {worst:.1e}");
}

/// Absolute agreement in ln R of the polished QP point with the exact
/// active-set minimiser (both solve the same KKT system; ln R is O(1)).
const KKT_POLISH_TOLERANCE: f64 = 1e-12;

#[test]
fn an_unreachable_rate_limit_is_a_clear_error() {
    let p = RefineProblem {
        target: vec![0.5, 5.0],
        curvature: vec![1.0, 1.0],
        lower: vec![0.0, 4.0],
        upper: vec![1.0, 6.0],
        smoothing: 0.0,
        max_step: Some(0.5),
        spacing: vec![1.0],
    };
    let e = p.solve().unwrap_err();
    assert!(
        e.contains("PrimalInfeasible") && e.contains("max_step = 0.5"),
        "{e}"
    );
    // tire_load_ratio <= 0.03 caps R near 25 ohm in 0.5–1.5 Hz and
    // needs R above ~28 ohm in 1.5–4 Hz: the intervals do not touch.
    let s = "\n[schedule]\nbands = [[0.5, 1.5], [1.5, 4.0]]\nbounds = [1.0, 500.0]\n\
             maximize = \"power_mean\"\nconstraints = [\"tire_load_ratio <= 0.03\"]\nmax_step = 0.01\n";
    let e = compute_schedule(&study(s)).unwrap_err().to_string();
    assert!(
        e.contains("schedule refinement QP for speed 30 m/s, road power-law"),
        "{e}"
    );
    assert!(e.contains("rate limit"), "{e}");
}

#[test]
fn rate_limited_schedule_respects_the_limit_and_reports_it() {
    let s = SMOOTH_HIGHWAY.replace(
        "bounds = [1.0, 500.0]",
        "bounds = [1.0, 500.0]\nsmoothing = 0.01\nmax_step = 0.7",
    );
    let schedule = compute_schedule(&study(&s)).unwrap();
    let rows = &schedule.groups[0].rows;
    let xs: Vec<f64> = rows
        .iter()
        .map(|r| r.refined.as_ref().unwrap().load_resistance.ln())
        .collect();
    for w in xs.windows(2) {
        assert!((w[1] - w[0]).abs() <= 0.7 + 1e-8);
    }
    for (row, x) in rows.iter().zip(&xs) {
        let o = optimum(&row.outcome);
        assert!(*x >= o.interval[0] - 1e-12 && *x <= o.interval[1] + 1e-12);
    }
    let wheel_hop = rows[3].refined.as_ref().unwrap();
    assert!(
        wheel_hop.binding.contains(&"rate limit".to_string()),
        "{:?}",
        wheel_hop.binding
    );
}

// ---------------------------------------------------------------------------
// Infeasible bands
// ---------------------------------------------------------------------------

#[test]
fn an_infeasible_band_is_reported_not_clipped() {
    // On the smooth highway the wheel-hop band's dynamic tire load never
    // falls below 0.0459 of the static load for R in [1, 500] ohm.
    let s = SMOOTH_HIGHWAY
        .replace(
            "\"tire_load_ratio <= 0.333\"",
            "\"tire_load_ratio <= 0.045\"",
        )
        .replace(
            "bounds = [1.0, 500.0]",
            "bounds = [1.0, 500.0]\nsmoothing = 0.01\nmax_step = 1.5",
        );
    let schedule = compute_schedule(&study(&s)).unwrap();
    let rows = &schedule.groups[0].rows;
    let bad = &rows[3];
    match &bad.outcome {
        BandOutcome::Infeasible(why) => {
            assert!(
                why.contains("`tire_load_ratio <= 0.045` (closest: 0.04"),
                "{why}"
            );
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    assert!(bad.refined.is_none());
    for (i, row) in rows.iter().enumerate() {
        if i != 3 {
            let r = row.refined.as_ref().expect("feasible band");
            assert!(r.outputs.tire_load_ratio() <= 0.045 + 1e-12);
        }
    }
    let csv = String::from_utf8(schedule_csv(&schedule)).unwrap();
    let line = csv.lines().nth(4).unwrap();
    assert!(line.starts_with("30.0,power-law,8.0,15.0,,,"), "{line}");
    assert!(
        line.contains("infeasible: no R in [1, 500] ohm satisfies"),
        "{line}"
    );
    assert!(format_table(&schedule).contains("infeasible"));
}

// ---------------------------------------------------------------------------
// Study-file errors
// ---------------------------------------------------------------------------

fn schedule_error(schedule: &str) -> regenopt::StudyError {
    let text = format!("{BASE}{schedule}");
    let study = Study::from_toml(&text, "bad.toml").expect("the rest of the study is valid");
    ScheduleSpec::from_study(&study).expect_err("schedule must be rejected")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

fn expect_error(schedule: &str, key: &str, line_needle: &str, message: &str) {
    let e = schedule_error(schedule);
    let text = format!("{BASE}{schedule}");
    assert_eq!(e.key.as_deref(), Some(key), "{e}");
    assert_eq!(e.line, Some(line_of(&text, line_needle)), "{e}");
    assert!(e.message.contains(message), "{e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with("bad.toml:") && shown.contains(&format!("key `{key}`")),
        "{shown}"
    );
}

const GOOD_REST: &str = "bounds = [1.0, 500.0]\nmaximize = \"power_mean\"\n";

#[test]
fn bad_bands_are_clear_errors() {
    let case = |bands: &str, message: &str| {
        expect_error(
            &format!("\n[schedule]\nbands = {bands}\n{GOOD_REST}"),
            "schedule.bands",
            "bands =",
            message,
        )
    };
    case(
        "[[0.5, 1.5], [1.0, 4.0]]",
        "band 2 [1, 4] Hz overlaps band 1 [0.5, 1.5] Hz",
    );
    case("[[4.0, 1.5]]", "band 1 [4, 1.5] Hz: lo must be below hi");
    case("[[1.5, 1.5]]", "lo must be below hi");
    case("[[0.0, 1.5]]", "must be finite and > 0");
    case("[[-1.0, 1.5]]", "must be finite and > 0");
    case(
        "[[4.0, 8.0], [0.5, 1.5]]",
        "list bands in increasing frequency",
    );
    case("[[0.001, 0.5]]", "outside 0.01–1000 Hz");
    case("[[500.0, 2000.0]]", "outside 0.01–1000 Hz");
    case("[0.5, 1.5]", "band 1: expected [lo, hi]");
    case("[]", "expected a list of [lo, hi] pairs");
    case("[[1.0, 2.0, 3.0]]", "expected [lo, hi]");
    // Outside the road's spatial band (road.band, cycles/m) at the speed.
    let text = BASE.replace("speed = 30.0", "speed = 30.0\nband = [0.01, 2.0]");
    let s = format!("{text}\n[schedule]\nbands = [[15.0, 30.0], [30.0, 80.0]]\n{GOOD_REST}");
    let e = ScheduleSpec::from_study(&Study::from_toml(&s, "bad.toml").unwrap()).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("schedule.bands"));
    assert_eq!(e.line, Some(line_of(&s, "bands =")));
    assert!(
        e.message.contains("band 2 [30, 80] Hz at 30 m/s spans 1–2.6666666666666665 cycles/m, outside the road's spatial band [0.01, 2] cycles/m"),
        "{e}"
    );
    let s = format!("{text}\n[schedule]\nbands = [[0.5, 1.5]]\nspeeds = [60.0]\n{GOOD_REST}");
    let e = ScheduleSpec::from_study(&Study::from_toml(&s, "bad.toml").unwrap()).unwrap_err();
    assert!(
        e.message.contains("at 60 m/s") && e.message.contains("road.band"),
        "{e}"
    );
}

#[test]
fn bad_keys_and_values_are_clear_errors() {
    let bands = "bands = [[0.5, 1.5]]";
    let s = |body: &str| format!("\n[schedule]\n{bands}\n{body}\n");
    expect_error(
        &s(&format!("{GOOD_REST}smoothnes = 0.1")),
        "schedule.smoothnes",
        "smoothnes",
        "unknown key in [schedule]; expected one of: bands, speeds",
    );
    expect_error(
        &s("maximize = \"power_mean\""),
        "schedule.bounds",
        "[schedule]",
        "missing required key `bounds`",
    );
    expect_error(
        &s("bounds = [-1.0, 500.0]\nmaximize = \"power_mean\""),
        "schedule.bounds",
        "bounds =",
        "0 <= R_min < R_max",
    );
    expect_error(
        &s("bounds = [1.0, 500.0]"),
        "schedule.maximize",
        "[schedule]",
        "missing the goal",
    );
    expect_error(
        &s(&format!("{GOOD_REST}minimize = \"a_w_rms\"")),
        "schedule.minimize",
        "minimize",
        "either `maximize` or `minimize`",
    );
    expect_error(
        &s("bounds = [1.0, 500.0]\nmaximize = \"power_men\""),
        "schedule.maximize",
        "maximize",
        "unknown column \"power_men\"",
    );
    expect_error(
        &s(&format!(
            "{GOOD_REST}constraints = [\"tire_load_ratio <= 0.333\", \"travel <= 0.02\"]"
        )),
        "schedule.constraints",
        "constraints",
        "constraint 2: in \"travel <= 0.02\" at character 1: unknown column \"travel\"",
    );
    expect_error(
        &s(&format!(
            "{GOOD_REST}constraints = [\"tire_load_ratio = 0.333\"]"
        )),
        "schedule.constraints",
        "constraints",
        "expected a comparison",
    );
    expect_error(
        &s(&format!("{GOOD_REST}classes = [\"C\", \"Z\"]")),
        "schedule.classes",
        "classes",
        "unknown ISO 8608 class \"Z\"",
    );
    expect_error(
        &s(&format!("{GOOD_REST}speeds = [30.0, -5.0]")),
        "schedule.speeds",
        "speeds",
        "expected speeds > 0",
    );
    expect_error(
        &s(&format!(
            "{GOOD_REST}variable = \"actuator.motor_constant\""
        )),
        "schedule.variable",
        "variable",
        "cannot schedule \"actuator.motor_constant\"",
    );
    expect_error(
        &s(&format!("{GOOD_REST}also = \"actuator.skyhook_gain\"")),
        "schedule.also",
        "also =",
        "missing `also_bounds",
    );
    expect_error(
        &s(&format!(
            "{GOOD_REST}also = \"vehicle.sprung_mass\"\nalso_bounds = [0.0, 1.0]"
        )),
        "schedule.also",
        "also =",
        "expected \"actuator.skyhook_gain\"",
    );
    expect_error(
        &s(&format!("{GOOD_REST}max_step = 0.0")),
        "schedule.max_step",
        "max_step",
        "expected a number > 0",
    );
    expect_error(
        &s(&format!("{GOOD_REST}smoothing = -1.0")),
        "schedule.smoothing",
        "smoothing",
        "expected a number >= 0",
    );
    // R_min = 0: searched from 1e-3 r_c when the coil has resistance.
    let spec = spec_of(&s("bounds = [0.0, 500.0]\nmaximize = \"power_mean\""));
    assert!((spec.variable.search[0] - (3e-3f64).ln()).abs() < 1e-12);
    let text = BASE.replace("coil_resistance = 3.0", "coil_resistance = 0.0");
    let full =
        format!("{text}\n[schedule]\n{bands}\nbounds = [0.0, 500.0]\nmaximize = \"power_mean\"\n");
    let e = ScheduleSpec::from_study(&Study::from_toml(&full, "bad.toml").unwrap()).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("schedule.bounds"));
    assert!(
        e.message
            .contains("R_min = 0 needs actuator.coil_resistance > 0"),
        "{e}"
    );
    // baseline.<col> without a [baseline] section.
    let text = BASE.replace("[baseline]\n\"actuator.load_resistance\" = 35.0\n", "");
    let full = format!(
        "{text}\n[schedule]\n{bands}\n{GOOD_REST}constraints = [\"a_w_rms <= 1.05 * baseline.a_w_rms\"]\n"
    );
    let e = ScheduleSpec::from_study(&Study::from_toml(&full, "bad.toml").unwrap()).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("schedule.constraints"));
    assert_eq!(e.line, Some(line_of(&full, "constraints =")));
    assert!(e.message.contains("no [baseline] section"), "{e}");
    // a harmonic road has no spectrum to split into bands.
    let text = BASE.replace(
        "kind = \"power-law\"\nroughness = 4.8e-7\nwaviness = 2.1\nspeed = 30.0",
        "kind = \"harmonic\"\namplitude = 0.01\nfrequency = 2.0",
    );
    let full = format!("{text}\n[schedule]\n{bands}\n{GOOD_REST}");
    let e = ScheduleSpec::from_study(&Study::from_toml(&full, "bad.toml").unwrap()).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("road.kind"));
    assert_eq!(e.line, Some(line_of(&full, "kind = \"harmonic\"")));
    // No [schedule] at all.
    let e = ScheduleSpec::from_study(&Study::from_toml(BASE, "bad.toml").unwrap()).unwrap_err();
    assert!(e.message.contains("no [schedule] section"), "{e}");
}

#[test]
fn a_bad_study_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let s = study("\n[schedule]\nbands = [[0.5, 1.5], [1.0, 4.0]]\nbounds = [1.0, 500.0]\nmaximize = \"power_mean\"\n");
    let e = run_schedule(&s, &out).unwrap_err();
    assert!(matches!(e, ScheduleError::Study(_)));
    assert!(e.to_string().starts_with("test.toml:"), "{e}");
    assert!(!out.exists(), "nothing may be written");
}

// ---------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------

#[test]
fn run_schedule_writes_csv_svg_and_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("schedule");
    let s = SMOOTH_HIGHWAY.replace(
        "bounds = [1.0, 500.0]",
        "bounds = [1.0, 500.0]\nspeeds = [20.0, 30.0]\nclasses = [\"A\", \"B\"]\nsmoothing = 0.01\nmax_step = 0.7",
    );
    let report = run_schedule(&study(&s), &out).unwrap();
    assert_eq!(report.csv, out.join("schedule.csv"));
    let csv = std::fs::read_to_string(&report.csv).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "speed,road,band_lo_hz,band_hi_hz,actuator.load_resistance_band_opt,actuator.load_resistance,c_e,\
         a_rms,a_w_rms,tire_defl_rms,tire_load_ratio,travel_rms,rel_vel_rms,force_rms,power_mean,power_rms,\
         life_hours,liftoff_probability,\
         binding,status,curvature,actuator.load_resistance_feasible_lo,actuator.load_resistance_feasible_hi"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2 * 2 * 5);
    assert!(rows[0].starts_with("20.0,A,0.5,1.5,"), "{}", rows[0]);
    assert!(rows[19].starts_with("30.0,B,15.0,30.0,"), "{}", rows[19]);
    // Round-trip floats, and c_e = k_a² / (r_c + R).
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    for rec in reader.records() {
        let rec = rec.unwrap();
        let r: f64 = rec[5].parse().unwrap();
        let ce: f64 = rec[6].parse().unwrap();
        assert!((ce - 209.6f64.powi(2) / (3.0 + r)).abs() <= 1e-12 * ce);
        assert_eq!(&rec[19], "ok");
    }
    let svg = std::fs::read_to_string(&report.svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("20 m/s, A") && svg.contains("30 m/s, B"));
    let table = report.table();
    assert!(
        table.contains("speed 20 m/s, road A (QP: Solved)"),
        "{table}"
    );
    assert!(
        table.contains("power_mean") && table.contains("a_w_rms"),
        "{table}"
    );
    assert_eq!(table.lines().filter(|l| l.contains("15–30")).count(), 4);
    // Rerunning replaces the files atomically.
    run_schedule(&study(&s), &out).unwrap();
    assert_eq!(std::fs::read_to_string(&report.csv).unwrap(), csv);
}

#[test]
fn shipped_smooth_highway_study_is_physically_sensible() {
    let study = Study::from_file(Path::new("studies/schedule-smooth-highway.toml")).unwrap();
    let schedule = compute_schedule(&study).unwrap();
    println!("{}", format_table(&schedule));
    let rows = &schedule.groups[0].rows;
    let opt: Vec<&BandOptimum> = rows.iter().map(|r| optimum(&r.outcome)).collect();
    // Body-resonance band: comfort wants more damping, harvesting less, so
    // the comfort constraint caps R from above (Table II, low frequency).
    assert!(matches!(&opt[0].limits[1], Limit::Constraints(c) if c == &vec![0]));
    assert!((opt[0].ln_r - opt[0].interval[1]).abs() < 1e-9);
    // Mid and high bands: harvesting wants more damping, comfort less, so
    // the comfort constraint bounds R from below (Table II, mid/high).
    for b in [1, 2, 4] {
        assert!(
            matches!(&opt[b].limits[0], Limit::Constraints(c) if c == &vec![0]),
            "band {b}"
        );
        assert!((opt[b].ln_r - opt[b].interval[0]).abs() < 1e-9, "band {b}");
    }
    // Wheel-hop band: harvesting is best lightly damped (the natural-
    // frequency exception of Table II), up to R_max.
    assert!((opt[3].load_resistance() - 500.0).abs() < 1e-6);
    for r in rows {
        let o = &r.refined.as_ref().unwrap().outputs;
        assert!(o.tire_load_ratio() < 0.333 && o.power_mean() > 0.0);
    }
}
