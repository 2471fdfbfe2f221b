//! Issue 10 item 4: no wrong number is written as a result. Over wide
//! log-ranges of every quarter-car parameter (R 1e-9…1e9 Ω, c_sky 0…1e12
//! N·s/m, k_a 1e-3…1e5 N/A, masses, springs), on a white road with c2 = 0
//! and no skyhook or coil loss, the mean power is exactly k2·q/2 whatever
//! the damping (DESIGN.md §3.1): every point the evaluator calls `ok` must
//! have it to 1e-6, and every other stable point must be
//! `ill_conditioned` (no numbers), never a wrong value. With skyhook (no
//! closed form) every point must be stable and an `ok` point complete
//! (`a_w_rms` present when Wk is on).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::response::{EvalOptions, Evaluator};
use regenopt::road::FilterFit;
use regenopt::Evaluation;
use std::f64::consts::PI;

/// k2 q / 2, q = 2 π² G_q(n0) n0² V, written out independently.
fn exact_power(k2: f64, gq: f64, speed: f64) -> f64 {
    k2 * (2.0 * PI * PI * gq * 0.1 * 0.1 * speed) / 2.0
}

fn log_range(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.log10()..hi.log10()).prop_map(|e| 10f64.powf(e))
}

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

fn design(p: &Params, csky: f64) -> Design {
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
            skyhook_gain: csky,
            damping_multiplier: 1.0,
            ..Actuator::default()
        },
        RoadSpec::Random {
            level: RoadLevel::GqN0(256e-6),
            waviness: 2.0,
            speed: 30.0,
            cutoff: 0.0,
            fit: FilterFit::default(),
        },
    )
    .unwrap()
}

fn evaluate(d: &Design, wk: bool) -> Evaluation {
    let mut ev = Evaluator::with_options(EvalOptions {
        weighted_acceleration: wk,
    });
    d.evaluate_with(&mut ev)
}

fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: 3000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[10; 32]),
    )
}

#[test]
fn ok_rows_have_the_exact_mean_power_and_others_are_flagged() {
    let (ok, flagged) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner()
        .run(&params(), |p| {
            let d = design(&p, 0.0);
            let exact = exact_power(p.k2, 256e-6, 30.0);
            match evaluate(&d, p.wk) {
                Evaluation::Stable(o) => {
                    ok.set(ok.get() + 1);
                    let err = (o.power_mean() - exact).abs() / exact;
                    prop_assert!(
                        err <= 1e-6,
                        "{p:?}: power_mean {} vs exact {exact} ({err:e})",
                        o.power_mean()
                    );
                    prop_assert!(
                        o.values()
                            .iter()
                            .enumerate()
                            .all(|(i, v)| v.is_finite() || (i == 1 && !p.wk)),
                        "{p:?}: {o:?}"
                    );
                }
                Evaluation::IllConditioned(_) => flagged.set(flagged.get() + 1),
                other => prop_assert!(
                    false,
                    "{p:?}: a damped quarter car is stable, got {other:?}"
                ),
            }
            Ok(())
        })
        .unwrap();
    let (ok, flagged) = (ok.get(), flagged.get());
    println!("{ok} ok, {flagged} ill_conditioned");
    // Before the closed-form route (src/covariance/closed_form.rs) about a
    // third were withheld; now 1 of 3000 is.
    assert!(
        flagged * 100 <= ok + flagged,
        "the fast, closed-form or dense route should cover all but 1% of the domain: {flagged} ill_conditioned"
    );
}

#[test]
fn skyhook_rows_are_stable_and_complete() {
    runner()
        .run(&params(), |p| {
            let d = design(&p, p.csky);
            let e = evaluate(&d, p.wk);
            prop_assert!(e.is_stable(), "{p:?}: {e:?}");
            if let Evaluation::Stable(o) = e {
                prop_assert!(o
                    .values()
                    .iter()
                    .enumerate()
                    .all(|(i, v)| v.is_finite() || (i == 1 && !p.wk)));
                // (Agreement with the general dense route is not asserted:
                // at stiff-tire extremes, k2 ~ 1e8 N/m with c_sky ~ 5e6,
                // the two differ by 1e-3 and the general route is no
                // better a reference there; see the closing note.)
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_issue_reproductions_give_no_wrong_number() {
    let paper = Params {
        m1: 280.0,
        m2: 28.0,
        k1: 16_000.0,
        k2: 128_000.0,
        ka: 209.6,
        r: 1e-7,
        csky: 0.0,
        wk: true,
    };
    let exact = exact_power(paper.k2, 256e-6, 30.0);
    assert!((exact - 97.022).abs() < 1e-3);
    for r in [1e-9, 1e-8, 1e-7, 1e-5] {
        let e = evaluate(&design(&Params { r, ..paper }, 0.0), true);
        assert!(e.is_stable(), "R = {r}: {e:?}");
        if let Evaluation::Stable(o) = e {
            assert!(
                (o.power_mean() - exact).abs() <= 1e-6 * exact,
                "R = {r}: {}",
                o.power_mean()
            );
        }
    }
    // Skyhook 1e12 with k_a = 1e4 (R = 35): a_rms 0.899 per the issue, never 96 720.
    let e = evaluate(
        &design(
            &Params {
                ka: 1e4,
                r: 35.0,
                ..paper
            },
            1e12,
        ),
        true,
    );
    assert!(e.is_stable(), "{e:?}");
    if let Evaluation::Stable(o) = e {
        assert!((o.a_rms() - 0.899).abs() < 1e-3, "a_rms {}", o.a_rms());
    }
}
