//! Issue 10 item 4, the extreme-damping route: nearly locked suspensions
//! (R → 0) and bodies (c_sky → ∞) are computed, not withheld, and right.
//!
//! The reference is independent of src: the quarter car's stationary
//! covariance in its original states `[z1, z2, v1, v2]` by an exact
//! rational solve of the 10-unknown Lyapunov equation (every f64 parameter
//! is an exact rational; BigRational Gaussian elimination has no rounding),
//! rounded to f64 only at the end. Power is also checked against the closed
//! form k2·q/2 (DESIGN.md §3.1).

// Exact arithmetic reads clearest with index loops over small arrays.
#![allow(clippy::needless_range_loop)]

use num_rational::BigRational;
use num_traits::{FromPrimitive, One, ToPrimitive, Zero};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::response::{EvalOptions, Evaluator};
use regenopt::road::FilterFit;
use regenopt::Evaluation;
use std::f64::consts::PI;

type Q = BigRational;

fn r(v: f64) -> Q {
    Q::from_f64(v).expect("finite")
}

/// Exact stationary moments of the quarter car (original states) under
/// white road velocity of intensity `q`: `[E a², E z2², E z1², E w², E F²,
/// E p]` with F = −c_e w − c_sky v1 and p = −F w (no coil loss).
fn exact_moments(p: &Params, q: f64) -> [f64; 6] {
    let (m1, m2, k1, k2) = (r(p.m1), r(p.m2), r(p.k1), r(p.k2));
    let ce = r(p.ka) * r(p.ka) / r(p.r);
    let cs = r(p.csky);
    let zero = Q::zero();
    // m1 v1' = −k1 z1 − c_e (v1 − v2) − c_sky v1;
    // m2 v2' =  k1 z1 + c_e (v1 − v2) + c_sky v1 − k2 z2.
    let body = [-k1.clone(), zero.clone(), -(&ce + &cs), ce.clone()].map(|v| v / &m1);
    let wheel = [k1.clone(), -k2.clone(), &ce + &cs, -ce.clone()].map(|v| v / &m2);
    let one = Q::one();
    let a: [[Q; 4]; 4] = [
        [zero.clone(), zero.clone(), one.clone(), -one.clone()],
        [zero.clone(), zero.clone(), zero.clone(), one.clone()],
        body.clone(),
        wheel,
    ];
    let b = [zero.clone(), -one.clone(), zero.clone(), zero.clone()];
    // Unknowns P_ij, i ≤ j; equation (i, j), i ≤ j, of A P + P Aᵀ + q b bᵀ = 0.
    let idx = |i: usize, j: usize| {
        let (i, j) = (i.min(j), i.max(j));
        i * 4 - i * (i + 1) / 2 + j
    };
    let mut m = vec![vec![zero.clone(); 11]; 10];
    for i in 0..4 {
        for j in i..4 {
            let row = &mut m[idx(i, j)];
            for k in 0..4 {
                row[idx(k, j)] += &a[i][k];
                row[idx(i, k)] += &a[j][k];
            }
            row[10] = -(r(q) * &b[i] * &b[j]);
        }
    }
    for col in 0..10 {
        let piv = (col..10)
            .find(|&i| !m[i][col].is_zero())
            .expect("nonsingular");
        m.swap(col, piv);
        let inv = Q::one() / &m[col][col];
        for v in m[col].iter_mut() {
            *v *= &inv;
        }
        let pivot_row = m[col].clone();
        for (i, row) in m.iter_mut().enumerate() {
            if i != col && !row[col].is_zero() {
                let f = row[col].clone();
                for (v, pv) in row.iter_mut().zip(&pivot_row) {
                    *v -= &f * pv;
                }
            }
        }
    }
    let pm = |i: usize, j: usize| m[idx(i, j)][10].clone();
    let quad = |row: &[Q; 4]| {
        let mut acc = Q::zero();
        for i in 0..4 {
            for j in 0..4 {
                acc += &row[i] * &row[j] * pm(i, j);
            }
        }
        acc
    };
    let f = |v: Q| v.to_f64().expect("finite");
    let w = [zero.clone(), zero.clone(), one.clone(), -one.clone()];
    let force = [zero.clone(), zero.clone(), -(&ce + &cs), ce.clone()];
    // −F w as a quadratic form: E[−F w] = −Σ force_i w_j P_ij.
    let mut power = Q::zero();
    for i in 0..4 {
        for j in 0..4 {
            power -= &force[i] * &w[j] * pm(i, j);
        }
    }
    [
        f(quad(&body)),
        f(pm(1, 1)),
        f(pm(0, 0)),
        f(quad(&w)),
        f(quad(&force)),
        f(power),
    ]
}

/// k2 q / 2, q = 2 π² G_q(n0) n0² V.
fn white_q(gq: f64, speed: f64) -> f64 {
    2.0 * PI * PI * gq * 0.1 * 0.1 * speed
}

const GQ: f64 = 256e-6;
const SPEED: f64 = 30.0;

#[derive(Debug, Clone, Copy)]
struct Params {
    m1: f64,
    m2: f64,
    k1: f64,
    k2: f64,
    ka: f64,
    r: f64,
    csky: f64,
    wk: bool,
}

fn design(p: &Params) -> Design {
    Design::new(
        QuarterCar {
            sprung_mass: p.m1,
            unsprung_mass: p.m2,
            suspension_stiffness: p.k1,
            tire_stiffness: p.k2,
            tire_damping: 0.0,
            passive_damping: 0.0,
        },
        Actuator {
            motor_constant: p.ka,
            coil_resistance: 0.0,
            load_resistance: p.r,
            skyhook_gain: p.csky,
            damping_multiplier: 1.0,
            ..Actuator::default()
        },
        RoadSpec::Random {
            level: RoadLevel::GqN0(GQ),
            waviness: 2.0,
            speed: SPEED,
            cutoff: 0.0,
            fit: FilterFit::default(),
        },
    )
    .unwrap()
}

fn evaluate(p: &Params) -> Evaluation {
    design(p).evaluate_with(&mut Evaluator::with_options(EvalOptions {
        weighted_acceleration: p.wk,
    }))
}

/// Relative differences of every reference-checked output of `o` from the
/// exact moments `x` of its design ([`exact_moments`]).
fn errors(o: &regenopt::response::Outputs, x: &[f64; 6]) -> [f64; 6] {
    let got = [
        o.a_rms().powi(2),
        o.get("tire_defl_rms").unwrap().powi(2),
        o.get("travel_rms").unwrap().powi(2),
        o.get("rel_vel_rms").unwrap().powi(2),
        o.get("force_rms").unwrap().powi(2),
        o.power_mean(),
    ];
    // Mean power against its scale σ_F σ_w (it crosses zero with skyhook:
    // a relative error there means nothing), the variances against themselves.
    let power_scale = x[5].abs().max((x[3] * x[4]).sqrt());
    std::array::from_fn(|k| {
        let scale = if k == 5 { power_scale } else { x[k].abs() };
        (got[k] - x[k]).abs() / scale
    })
}

const PAPER: Params = Params {
    m1: 280.0,
    m2: 28.0,
    k1: 16_000.0,
    k2: 128_000.0,
    ka: 209.6,
    r: 1e-7,
    csky: 0.0,
    wk: true,
};

#[test]
fn nearly_locked_suspension_has_the_exact_power_and_moments() {
    let exact = PAPER.k2 * white_q(GQ, SPEED) / 2.0;
    assert!((exact - 97.022).abs() < 1e-3);
    for r in [1e-9, 1e-8, 1e-7, 1e-5, 1e-3] {
        for wk in [false, true] {
            let p = Params { r, wk, ..PAPER };
            let Evaluation::Stable(o) = evaluate(&p) else {
                panic!("R = {r}: {:?}", evaluate(&p));
            };
            assert!(
                (o.power_mean() - exact).abs() <= 1e-9 * exact,
                "R = {r}: {}",
                o.power_mean()
            );
            let err = errors(&o, &exact_moments(&p, white_q(GQ, SPEED)));
            assert!(err.iter().all(|e| *e <= 1e-9), "R = {r}: {err:?}");
            assert_eq!(o.a_w_rms().is_finite(), wk);
        }
    }
}

#[test]
fn skyhook_locked_body_has_the_true_acceleration() {
    for wk in [false, true] {
        let p = Params {
            ka: 1e4,
            r: 35.0,
            csky: 1e12,
            wk,
            ..PAPER
        };
        let o = match evaluate(&p) {
            Evaluation::Stable(o) => o,
            // The closed form declines Wk with skyhook (its a_w_rms is off
            // by 0.5 %, src/response/closed_form.rs): withheld, not wrong.
            Evaluation::IllConditioned(_) if wk => continue,
            other => panic!("{other:?}"),
        };
        // 0.899 m/s² per the issue, never 96 720.
        assert!((o.a_rms() - 0.899).abs() < 1e-3, "a_rms {}", o.a_rms());
        let err = errors(&o, &exact_moments(&p, white_q(GQ, SPEED)));
        assert!(err.iter().all(|e| *e <= 1e-9), "{err:?}");
    }
}

/// The closed-form moments of src for `p` (white road of this file).
fn closed_form(p: &Params) -> regenopt::covariance::closed_form::WhiteQuarter {
    regenopt::covariance::closed_form::WhiteQuarter::new(
        regenopt::covariance::closed_form::QuarterParameters {
            m1: p.m1,
            m2: p.m2,
            k1: p.k1,
            k2: p.k2,
            c_p: 0.0,
            c_e: p.ka * p.ka / p.r,
            c_sky: p.csky,
            c2: 0.0,
        },
        white_q(GQ, SPEED),
    )
    .expect("damped")
}

fn log_range(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.log10()..hi.log10()).prop_map(|e| 10f64.powf(e))
}

fn params() -> impl Strategy<Value = Params> {
    (
        (
            log_range(10.0, 1e4),
            log_range(1.0, 1e3),
            log_range(1e2, 1e7),
            log_range(1e3, 1e8),
        ),
        (log_range(1e-3, 1e5), log_range(1e-9, 1e9)),
        prop_oneof![Just(0.0), log_range(1e-3, 1e12)],
        any::<bool>(),
    )
        .prop_map(|((m1, m2, k1, k2), (ka, r), csky, wk)| Params {
            m1,
            m2,
            k1,
            k2,
            ka,
            r,
            csky,
            wk,
        })
}

/// The property test over the whole domain, with and without skyhook:
/// every `ok` row matches the exact moments to 1e-6 (and the closed-form
/// power without skyhook), every damped point is stable, and few rows are
/// withheld.
#[test]
fn ok_rows_match_the_exact_moments_and_few_are_withheld() {
    let (ok, withheld) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    let wrong = std::cell::Cell::new(0);
    // Rows with skyhook and Wk where the fast kernel fails have no accurate
    // route yet (the closed form declines Wk with skyhook): counted apart.
    let sky_wk = std::cell::Cell::new((0, 0));
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 800,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    );
    runner
        .run(&params(), |p| {
            match evaluate(&p) {
                Evaluation::Stable(o) => {
                    ok.set(ok.get() + 1);
                    let x = exact_moments(&p, white_q(GQ, SPEED));
                    let err = errors(&o, &x);
                    if err.iter().any(|e| *e > 1e-6) {
                        wrong.set(wrong.get() + 1);
                        println!("off: {p:?}: {err:?}");
                    }
                    // The closed form is right wherever its estimate says so.
                    let m = closed_form(&p);
                    if m.relative_error <= 1e-9 {
                        let got = [m.accel, m.tire, m.travel, m.rel_vel, m.force, m.absorbed];
                        for k in 0..6 {
                            let tol = if k == 5 {
                                m.absorbed_error + 1e-9 * x[k].abs()
                            } else {
                                1e-9 * x[k]
                            };
                            prop_assert!(
                                (got[k] - x[k]).abs() <= tol,
                                "{p:?}: moment {k}: {} vs {}",
                                got[k],
                                x[k]
                            );
                        }
                    }
                    if p.csky == 0.0 {
                        let exact = p.k2 * white_q(GQ, SPEED) / 2.0;
                        prop_assert!((o.power_mean() - exact).abs() <= 1e-6 * exact);
                    }
                    prop_assert_eq!(o.a_w_rms().is_finite(), p.wk);
                }
                Evaluation::IllConditioned(_) if p.csky > 0.0 && p.wk => {
                    let (n, w) = sky_wk.get();
                    sky_wk.set((n, w + 1));
                }
                Evaluation::IllConditioned(_) => withheld.set(withheld.get() + 1),
                other => prop_assert!(false, "{p:?}: damped, so stable: {other:?}"),
            }
            if p.csky > 0.0 && p.wk {
                let (n, w) = sky_wk.get();
                sky_wk.set((n + 1, w));
            }
            Ok(())
        })
        .unwrap();
    let (ok, withheld) = (ok.get(), withheld.get());
    let (sky_n, sky_withheld) = sky_wk.get();
    println!(
        "{ok} ok, {withheld} ill_conditioned (and {sky_withheld} of {sky_n} with skyhook and Wk); {} rows off the exact moments by more than 1e-6",
        wrong.get()
    );
    // With skyhook, stiff tires and heavy bodies the kernel's solve is not
    // backward stable: its residual check must send those rows to a route
    // that is right.
    assert_eq!(wrong.get(), 0, "ok rows off the exact moments");
    // Before the closed-form route about a third were withheld.
    let others = ok + withheld + sky_withheld - sky_n;
    assert!(withheld * 50 <= others, "{withheld} of {others}");
}

/// Without skyhook, c2 = 0 and no coil loss, the mean power is exactly
/// k2·q/2 whatever the damping (DESIGN.md §3.1): a cheap reference, so
/// the domain is drawn more densely than the exact-moment test can afford.
/// Every `ok` row has it to 1e-6, the rest are `ill_conditioned`, and at
/// most 1 % are.
#[test]
fn ok_rows_without_skyhook_have_the_exact_power_over_3000_designs() {
    let (ok, withheld) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 3000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[10; 32]),
    );
    let q = white_q(GQ, SPEED);
    runner
        .run(&params(), |p| {
            let p = Params { csky: 0.0, ..p };
            let exact = p.k2 * q / 2.0;
            match evaluate(&p) {
                Evaluation::Stable(o) => {
                    ok.set(ok.get() + 1);
                    let err = (o.power_mean() - exact).abs() / exact;
                    prop_assert!(err <= 1e-6, "{p:?}: {} vs {exact}", o.power_mean());
                    prop_assert_eq!(o.a_w_rms().is_finite(), p.wk);
                }
                Evaluation::IllConditioned(_) => withheld.set(withheld.get() + 1),
                other => prop_assert!(false, "{p:?}: damped, so stable: {other:?}"),
            }
            Ok(())
        })
        .unwrap();
    let (ok, withheld) = (ok.get(), withheld.get());
    println!("{ok} ok, {withheld} ill_conditioned");
    assert!(
        withheld * 100 <= ok + withheld,
        "{withheld} ill_conditioned"
    );
}
