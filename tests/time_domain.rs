//! Time-domain reference (DESIGN.md §3.3): a long simulation of the quarter
//! car on a white-velocity road (w = 2), exactly discretised, reproduces the
//! library's covariance-based RMS values within their statistical error.
//!
//! The state matrices are written here from the equations of DESIGN.md §2
//! (not taken from the library). The discretisation is exact for white-noise
//! input: Van Loan's method gives `Φ = e^{A dt}` and the discrete noise
//! covariance `Qd = ∫₀^dt e^{As} B q Bᵀ e^{Aᵀs} ds`, so the sampled chain
//! `x_{k+1} = Φ x_k + chol(Qd) w_k` has exactly the stationary covariance of
//! the continuous system at the sample instants (zero-order hold would be
//! wrong: white noise is not piecewise constant). Standard errors come from
//! batch means over batches much longer than the slowest correlation time.
//! Every run is seeded, so the test is deterministic.
// Dense matrix code (exponentials, Cholesky, covariances) reads best with explicit indices;
// NaN-rejecting `!(x < y)` checks are intended.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod common_td;

use common_td::{
    cholesky, discrete_stationary_covariance, expm, identity, matmul, max_abs_diff, scale,
    van_loan, Mat,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::road::FilterFit;
use regenopt::{Evaluation, Outputs};
use std::f64::consts::PI;

/// ISO 8608 reference spatial frequency, cycles/m.
const N0: f64 = 0.1;
/// Sampling step, s.
const DT: f64 = 2e-3;
/// Discarded start-up, steps (50 s: > 50 body-mode decay times).
const WARMUP: usize = 25_000;
/// Batches for the batch-means standard errors.
const BATCHES: usize = 100;
/// Steps per batch (120 s: > 100 body-mode decay times).
const BATCH_LEN: usize = 60_000;

/// One test case: vehicle, actuator and a white-velocity road.
#[derive(Clone, Copy)]
struct Case {
    name: &'static str,
    vehicle: QuarterCar,
    actuator: Actuator,
    /// G_q(n0), m³ (w = 2).
    gq_n0: f64,
    /// Speed, m/s.
    speed: f64,
    seed: u64,
}

fn paper_vehicle() -> QuarterCar {
    QuarterCar {
        sprung_mass: 280.0,
        unsprung_mass: 28.0,
        suspension_stiffness: 16_000.0,
        tire_stiffness: 128_000.0,
        tire_damping: 0.0,
        passive_damping: 0.0,
    }
}

/// The paper's baseline on a class C road at 30 m/s.
fn baseline() -> Case {
    Case {
        name: "baseline",
        vehicle: paper_vehicle(),
        actuator: Actuator {
            motor_constant: 209.6,
            coil_resistance: 0.0,
            load_resistance: 35.0,
            skyhook_gain: 0.0,
            damping_multiplier: 1.0,
            ..Actuator::default()
        },
        gq_n0: 256e-6,
        speed: 30.0,
        seed: 0x5eed_0001,
    }
}

/// Skyhook 1500 N·s/m, coil resistance 5 Ω, tire damping 100 N·s/m.
fn skyhook() -> Case {
    Case {
        name: "skyhook",
        vehicle: QuarterCar {
            tire_damping: 100.0,
            ..paper_vehicle()
        },
        actuator: Actuator {
            motor_constant: 209.6,
            coil_resistance: 5.0,
            load_resistance: 35.0,
            skyhook_gain: 1500.0,
            damping_multiplier: 1.0,
            ..Actuator::default()
        },
        gq_n0: 256e-6,
        speed: 30.0,
        seed: 0x5eed_0002,
    }
}

/// Every parameter away from the baseline: parallel damper, damping
/// multiplier, coil loss, skyhook, tire damping, class B at 20 m/s.
fn mixed() -> Case {
    Case {
        name: "mixed",
        vehicle: QuarterCar {
            sprung_mass: 350.0,
            unsprung_mass: 40.0,
            suspension_stiffness: 22_000.0,
            tire_stiffness: 180_000.0,
            tire_damping: 50.0,
            passive_damping: 400.0,
        },
        actuator: Actuator {
            motor_constant: 150.0,
            coil_resistance: 2.0,
            load_resistance: 20.0,
            skyhook_gain: 800.0,
            damping_multiplier: 0.7,
            ..Actuator::default()
        },
        gq_n0: 64e-6,
        speed: 20.0,
        seed: 0x5eed_0003,
    }
}

/// White-velocity intensity q: E[u(t)u(t+τ)] = q δ(τ), q = 2π² G_q(n0) n0² V.
fn intensity(case: &Case) -> f64 {
    2.0 * PI * PI * case.gq_n0 * N0 * N0 * case.speed
}

/// The model of DESIGN.md §2, written from its equations.
/// States x = [z1, z2, v1, v2], input u = road velocity.
struct Model {
    a: Mat<4>,
    b: [f64; 4],
    /// Body acceleration v1' = accel · x (no feedthrough from u).
    accel: [f64; 4],
    /// Actuator force F = force · x.
    force: [f64; 4],
    /// Coil loss coefficient r_c / k_a²: p = -F (v1 - v2) - (r_c/k_a²) F².
    loss: f64,
}

impl Model {
    fn new(case: &Case) -> Model {
        let v = case.vehicle;
        let act = case.actuator;
        let (m1, m2) = (v.sprung_mass, v.unsprung_mass);
        let (k1, k2, c2, cp) = (
            v.suspension_stiffness,
            v.tire_stiffness,
            v.tire_damping,
            v.passive_damping,
        );
        let ka = act.motor_constant;
        // c_e = n k_a² / (r_c + R)
        let ce = act.damping_multiplier * ka * ka / (act.coil_resistance + act.load_resistance);
        let csky = act.skyhook_gain;
        // F = -c_e (v1 - v2) - c_sky v1
        let force = [0.0, 0.0, -ce - csky, ce];
        // m1 v1' = -k1 z1 - c_p (v1 - v2) + F
        let body = [-k1 / m1, 0.0, (-cp + force[2]) / m1, (cp + force[3]) / m1];
        // m2 v2' = k1 z1 + c_p (v1 - v2) - F - k2 z2 - c2 (v2 - u)
        let wheel = [
            k1 / m2,
            -k2 / m2,
            (cp - force[2]) / m2,
            (-cp - force[3] - c2) / m2,
        ];
        let a = [
            [0.0, 0.0, 1.0, -1.0], // z1' = v1 - v2
            [0.0, 0.0, 0.0, 1.0],  // z2' = v2 - u
            body,
            wheel,
        ];
        let b = [0.0, -1.0, 0.0, c2 / m2];
        Model {
            a,
            b,
            accel: body,
            force,
            loss: act.coil_resistance / (ka * ka),
        }
    }

    fn power(&self, x: &[f64; 4]) -> f64 {
        let f = dot(&self.force, x);
        -f * (x[2] - x[3]) - self.loss * f * f
    }

    /// Symmetric Q with p = xᵀ Q x.
    fn power_form(&self) -> Mat<4> {
        let g = [0.0, 0.0, 1.0, -1.0];
        let f = self.force;
        let mut q = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                q[i][j] = -0.5 * (f[i] * g[j] + g[i] * f[j]) - self.loss * f[i] * f[j];
            }
        }
        q
    }
}

fn dot(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

fn library(case: &Case) -> Outputs {
    let d = Design::new(
        case.vehicle,
        case.actuator,
        RoadSpec::Random {
            level: RoadLevel::GqN0(case.gq_n0),
            waviness: 2.0,
            speed: case.speed,
            cutoff: 0.0,
            fit: FilterFit::default(),
        },
    )
    .unwrap();
    match d.evaluate() {
        Evaluation::Stable(o) => o,
        other => panic!("{}: library evaluation is not stable: {other:?}", case.name),
    }
}

/// Exact discretisation of the case's model at step DT.
fn discretise(case: &Case) -> (Model, Mat<4>, Mat<4>) {
    let model = Model::new(case);
    let (phi, qd) = van_loan::<4, 8>(&model.a, &model.b, intensity(case), DT);
    (model, phi, qd)
}

/// A statistic estimated from batch means.
#[derive(Debug, Clone, Copy)]
struct Estimate {
    value: f64,
    se: f64,
    /// Lag-1 autocorrelation of the batch means (near 0 when the batches are
    /// long compared with the correlation time, as batch means assume).
    lag1: f64,
}

fn batch_estimate(batch_means: &[f64]) -> Estimate {
    let n = batch_means.len() as f64;
    let mean = batch_means.iter().sum::<f64>() / n;
    let var = batch_means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let cov1 = batch_means
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (n - 1.0);
    Estimate {
        value: mean,
        se: (var / n).sqrt(),
        lag1: cov1 / var,
    }
}

/// RMS from a mean-square estimate (delta method: se_rms = se_ms / (2 rms)).
fn rms_of(ms: Estimate) -> Estimate {
    let value = ms.value.sqrt();
    Estimate {
        value,
        se: ms.se / (2.0 * value),
        lag1: ms.lag1,
    }
}

struct Simulated {
    a_rms: Estimate,
    tire_defl_rms: Estimate,
    power_mean: Estimate,
    power_rms: Estimate,
}

fn simulate(case: &Case) -> Simulated {
    let (model, phi, qd) = discretise(case);
    let l = cholesky(&qd);
    let mut rng = StdRng::seed_from_u64(case.seed);
    let mut x = [0.0f64; 4];
    let step = |x: &mut [f64; 4], rng: &mut StdRng| {
        let w: [f64; 4] = [
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        ];
        let mut next = [0.0; 4];
        for i in 0..4 {
            let mut v = 0.0;
            for j in 0..4 {
                v += phi[i][j] * x[j];
            }
            for j in 0..=i {
                v += l[i][j] * w[j];
            }
            next[i] = v;
        }
        *x = next;
    };
    for _ in 0..WARMUP {
        step(&mut x, &mut rng);
    }
    let mut a2 = Vec::with_capacity(BATCHES);
    let mut z2 = Vec::with_capacity(BATCHES);
    let mut p1 = Vec::with_capacity(BATCHES);
    let mut p2 = Vec::with_capacity(BATCHES);
    for _ in 0..BATCHES {
        let (mut sa, mut sz, mut sp, mut spp) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..BATCH_LEN {
            step(&mut x, &mut rng);
            let acc = dot(&model.accel, &x);
            let p = model.power(&x);
            sa += acc * acc;
            sz += x[1] * x[1];
            sp += p;
            spp += p * p;
        }
        let n = BATCH_LEN as f64;
        a2.push(sa / n);
        z2.push(sz / n);
        p1.push(sp / n);
        p2.push(spp / n);
    }
    Simulated {
        a_rms: rms_of(batch_estimate(&a2)),
        tire_defl_rms: rms_of(batch_estimate(&z2)),
        power_mean: batch_estimate(&p1),
        power_rms: rms_of(batch_estimate(&p2)),
    }
}

/// Runs the simulation for `case` and checks every library value against it.
fn check_case(case: Case) {
    let lib = library(&case);
    let sim = simulate(&case);
    let rows = [
        ("a_rms", lib.a_rms(), sim.a_rms),
        ("tire_defl_rms", lib.tire_defl_rms(), sim.tire_defl_rms),
        ("power_mean", lib.power_mean(), sim.power_mean),
        ("power_rms", lib.power_rms(), sim.power_rms),
    ];
    let mut failures = Vec::new();
    for (name, lib_value, est) in rows {
        let dev = (lib_value - est.value) / est.se;
        let rel_se = est.se / est.value.abs();
        println!(
            "{:8} {:14} library {:>14.8e}  simulation {:>14.8e} ± {:.3e} (rel. s.e. {:.3}%)  deviation {:+.2} s.e.  batch lag-1 corr. {:+.2}",
            case.name,
            name,
            lib_value,
            est.value,
            est.se,
            100.0 * rel_se,
            dev,
            est.lag1
        );
        // With 100 batches the lag-1 estimate has a standard error of ~0.1;
        // a large value would mean the batches are too short and the
        // standard errors too small.
        if !(est.lag1.abs() < 0.4) {
            failures.push(format!(
                "{name}: batch means are correlated (lag-1 {:.2}): batches too short",
                est.lag1
            ));
        }
        if !(rel_se < 0.01) {
            failures.push(format!(
                "{name}: standard error {:.3e} is {:.2}% of the value (must be < 1% for a meaningful test)",
                est.se,
                100.0 * rel_se
            ));
        }
        if !(dev.abs() < 3.0) {
            failures.push(format!(
                "{name}: library {lib_value:e} vs simulation {:e} ± {:e}: {dev:+.2} standard errors",
                est.value, est.se
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{}: {}",
        case.name,
        failures.join("; ")
    );
}

#[test]
fn simulation_matches_library_baseline() {
    check_case(baseline());
}

#[test]
fn simulation_matches_library_skyhook_coil_loss_tire_damping() {
    check_case(skyhook());
}

#[test]
fn simulation_matches_library_mixed_parameters() {
    check_case(mixed());
}

/// The discrete chain's exact stationary covariance (doubling on Φ, Qd)
/// equals the continuous one at the sample instants, so the Gaussian moments
/// computed from it must match the library to solver precision. This pins
/// down the discretisation itself, independently of sampling noise.
#[test]
fn exact_discretisation_stationary_moments_match_library() {
    for case in [baseline(), skyhook(), mixed()] {
        let (model, phi, qd) = discretise(&case);
        let p = discrete_stationary_covariance(&phi, &qd);
        let var = |c: &[f64; 4]| {
            let mut s = 0.0;
            for i in 0..4 {
                for j in 0..4 {
                    s += c[i] * p[i][j] * c[j];
                }
            }
            s
        };
        let qp = matmul(&model.power_form(), &p);
        let tr: f64 = (0..4).map(|i| qp[i][i]).sum();
        let tr2: f64 = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| qp[i][j] * qp[j][i])
            .sum();
        let exact = [
            ("a_rms", var(&model.accel).sqrt()),
            ("tire_defl_rms", var(&[0.0, 1.0, 0.0, 0.0]).sqrt()),
            ("power_mean", tr),
            ("power_rms", (2.0 * tr2 + tr * tr).sqrt()),
        ];
        let lib = library(&case);
        for (name, value) in exact {
            let got = lib.get(name).unwrap();
            let rel = (got - value).abs() / value.abs();
            println!(
                "{:8} {:14} library {got:.12e} discrete-exact {value:.12e} rel. diff {rel:.1e}",
                case.name, name
            );
            assert!(
                rel < 1e-7,
                "{}: {name}: library {got:e} vs exact discrete stationary value {value:e} (rel. diff {rel:e})",
                case.name
            );
        }
    }
}

/// With c2 = 0, c_p = 0 and r_c = 0 all suspension dissipation is in R, and
/// it equals k2 q / 2 (DESIGN.md §3.1): a check that the reference model's
/// intensity and power conventions are the design's.
#[test]
fn reference_model_power_balance() {
    let case = baseline();
    let (model, phi, qd) = discretise(&case);
    let p = discrete_stationary_covariance(&phi, &qd);
    let qp = matmul(&model.power_form(), &p);
    let tr: f64 = (0..4).map(|i| qp[i][i]).sum();
    let closed = case.vehicle.tire_stiffness * intensity(&case) / 2.0;
    assert!(
        (tr - closed).abs() < 1e-8 * closed,
        "E[p] = {tr} vs k2 q / 2 = {closed}"
    );
}

// ---------------------------------------------------------------------------
// The helper's matrix exponential and Van Loan discretisation, checked on
// cases with known closed forms.

#[test]
fn expm_damped_rotation() {
    // exp([[σ, ω], [-ω, σ]] t) = e^{σt} [[cos ωt, sin ωt], [-sin ωt, cos ωt]];
    // ωt = 40 forces many squarings.
    let (sigma, omega) = (-0.3, 40.0);
    let a = [[sigma, omega], [-omega, sigma]];
    let e = expm(&a);
    let g = sigma.exp();
    let want = [
        [g * omega.cos(), g * omega.sin()],
        [-g * omega.sin(), g * omega.cos()],
    ];
    let err = max_abs_diff(&e, &want);
    assert!(err < 1e-12, "error {err:e}: {e:?} vs {want:?}");
}

#[test]
fn expm_jordan_block_8x8() {
    // exp(λ I + N) = e^λ Σ_k N^k / k!: entry (i, j) = e^λ / (j - i)!.
    let lambda = -2.5;
    let mut a = [[0.0; 8]; 8];
    for i in 0..8 {
        a[i][i] = lambda;
        if i + 1 < 8 {
            a[i][i + 1] = 1.0;
        }
    }
    let e = expm(&a);
    let mut want = [[0.0; 8]; 8];
    for i in 0..8 {
        let mut fact = 1.0;
        for j in i..8 {
            if j > i {
                fact *= (j - i) as f64;
            }
            want[i][j] = lambda.exp() / fact;
        }
    }
    let err = max_abs_diff(&e, &want);
    assert!(err < 1e-14, "error {err:e}");
}

#[test]
fn expm_similarity_8x8() {
    // A = S D S⁻¹ with S = I + U (U strictly upper, nilpotent), so
    // S⁻¹ = I - U + U² - ... exactly, and e^A = S e^D S⁻¹. Eigenvalues spread
    // over [-60, 3] like the physical blocks of a Van Loan matrix.
    let d = [-60.0, -17.0, -4.5, -1.0, 0.0, 0.7, 2.0, 3.0];
    let mut u = [[0.0; 8]; 8];
    for i in 0..8 {
        for j in i + 1..8 {
            u[i][j] = ((i * 3 + j * 5) % 7) as f64 / 7.0 - 0.4;
        }
    }
    let s = common_td::add(&identity::<8>(), &u);
    let mut s_inv = identity::<8>();
    let mut power = identity::<8>();
    for k in 1..8 {
        power = matmul(&power, &u);
        let sign = if k % 2 == 1 { -1.0 } else { 1.0 };
        s_inv = common_td::add(&s_inv, &scale(&power, sign));
    }
    assert!(max_abs_diff(&matmul(&s, &s_inv), &identity::<8>()) < 1e-14);
    let diag = |f: &dyn Fn(f64) -> f64| {
        let mut m = [[0.0; 8]; 8];
        for i in 0..8 {
            m[i][i] = f(d[i]);
        }
        m
    };
    let a = matmul(&matmul(&s, &diag(&|x| x)), &s_inv);
    let want = matmul(&matmul(&s, &diag(&f64::exp)), &s_inv);
    let e = expm(&a);
    let size = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = max_abs_diff(&e, &want) / size;
    assert!(err < 1e-12, "relative error {err:e}");
}

#[test]
fn van_loan_known_cases() {
    // Ornstein–Uhlenbeck x' = -α x + ξ: Φ = e^{-α dt}, Qd = q (1 - e^{-2α dt}) / (2α).
    let (alpha, q, dt) = (3.0, 0.7, 0.05);
    let (phi, qd) = van_loan::<1, 2>(&[[-alpha]], &[1.0], q, dt);
    assert!((phi[0][0] - (-alpha * dt).exp()).abs() < 1e-15);
    let want = q * (1.0 - (-2.0 * alpha * dt).exp()) / (2.0 * alpha);
    assert!(
        (qd[0][0] - want).abs() < 1e-14 * want,
        "{} vs {want}",
        qd[0][0]
    );

    // Double integrator x1' = x2, x2' = ξ:
    // Φ = [[1, dt], [0, 1]], Qd = q [[dt³/3, dt²/2], [dt²/2, dt]].
    let (q, dt) = (2.5, 0.02);
    let (phi, qd) = van_loan::<2, 4>(&[[0.0, 1.0], [0.0, 0.0]], &[0.0, 1.0], q, dt);
    assert!(max_abs_diff(&phi, &[[1.0, dt], [0.0, 1.0]]) < 1e-15);
    let want = [
        [q * dt.powi(3) / 3.0, q * dt * dt / 2.0],
        [q * dt * dt / 2.0, q * dt],
    ];
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (qd[i][j] - want[i][j]).abs() < 1e-13 * want[i][j].abs(),
                "Qd[{i}][{j}] = {} vs {}",
                qd[i][j],
                want[i][j]
            );
        }
    }

    // Undamped oscillator x'' + ω² x = ξ (x1 = x, x2 = x'):
    // Qd = q/(2ω³) [[ωdt - sin(ωdt)cos(ωdt), ω sin²(ωdt)],
    //               [ω sin²(ωdt), ω²(ωdt + sin(ωdt)cos(ωdt))]].
    let (w, q, dt) = (7.0, 1.3, 0.3);
    let (phi, qd) = van_loan::<2, 4>(&[[0.0, 1.0], [-w * w, 0.0]], &[0.0, 1.0], q, dt);
    let (s, c) = (w * dt).sin_cos();
    let phi_want = [[c, s / w], [-w * s, c]];
    assert!(max_abs_diff(&phi, &phi_want) < 1e-13);
    let k = q / (2.0 * w.powi(3));
    let want = [
        [k * (w * dt - s * c), k * w * s * s],
        [k * w * s * s, k * w * w * (w * dt + s * c)],
    ];
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (qd[i][j] - want[i][j]).abs() < 1e-12 * want[i][j].abs(),
                "Qd[{i}][{j}] = {} vs {}",
                qd[i][j],
                want[i][j]
            );
        }
    }
}

/// The quarter-car Qd is positive definite at DT (the Cholesky factor used
/// by the simulation exists and reproduces Qd).
#[test]
fn quarter_car_noise_covariance_factorises() {
    for case in [baseline(), skyhook(), mixed()] {
        let (_, _, qd) = discretise(&case);
        let l = cholesky(&qd);
        let llt = matmul(&l, &common_td::transpose(&l));
        let size = qd.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(max_abs_diff(&llt, &qd) < 1e-14 * size, "{}", case.name);
    }
}
