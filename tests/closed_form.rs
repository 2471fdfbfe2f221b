//! Closed-form power balance (DESIGN.md §3.1).
//!
//! Quarter car with c2 = 0 on a white-velocity road (w = 2, no cut-off):
//! the road feeds the wheel through the tire spring only, and the mean power
//! it delivers is E[k2 z2 · (−u)] = k2 q / 2 (z2' = v2 − u and E[u(t)u(t+τ)] =
//! q δ(τ) give E[z2 u] = −q/2), with q = 2 π² G_q(n0) n0² V. In steady state
//! it all leaves through the suspension's dissipators, whatever the masses,
//! springs and dampers:
//!
//!   c_p E[(v1−v2)²] + E[−F (v1−v2)] = k2 q / 2,
//!   E[−F (v1−v2)] = power_mean + (r_c/k_a²) E[F²].

mod support;

use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::road::FilterFit;
use regenopt::{Evaluation, Outputs};
use std::f64::consts::PI;
use support::{rel, Car, RefRoad, SplitMix};

const TOL: f64 = 1e-9;

fn white_road(gq_n0: f64, speed: f64) -> RoadSpec {
    RoadSpec::Random {
        level: RoadLevel::GqN0(gq_n0),
        waviness: 2.0,
        speed,
        cutoff: 0.0,
        fit: FilterFit::default(),
    }
}

/// k2 q / 2 with q = 2 π² G_q(n0) n0² V, written out independently.
fn closed_form(k2: f64, gq_n0: f64, speed: f64) -> f64 {
    let q = 2.0 * PI * PI * gq_n0 * 0.1 * 0.1 * speed;
    k2 * q / 2.0
}

#[derive(Debug, Clone, Copy)]
struct Case {
    m1: f64,
    m2: f64,
    k1: f64,
    k2: f64,
    cp: f64,
    /// Electrical damping n k_a²/(r_c + R) aimed at.
    ce: f64,
    ka: f64,
    rc: f64,
    n: f64,
    csky: f64,
    gq: f64,
    speed: f64,
}

impl Case {
    fn design(&self) -> Design {
        // R chosen so that n k_a² / (r_c + R) = ce.
        let load = self.n * self.ka * self.ka / self.ce - self.rc;
        assert!(load > 0.0, "bad case {self:?}");
        Design::new(
            QuarterCar {
                sprung_mass: self.m1,
                unsprung_mass: self.m2,
                suspension_stiffness: self.k1,
                tire_stiffness: self.k2,
                tire_damping: 0.0,
                passive_damping: self.cp,
            },
            Actuator {
                motor_constant: self.ka,
                coil_resistance: self.rc,
                load_resistance: load,
                skyhook_gain: self.csky,
                damping_multiplier: self.n,
                ..Actuator::default()
            },
            white_road(self.gq, self.speed),
        )
        .unwrap()
    }

    fn evaluate(&self) -> Outputs {
        match self.design().evaluate() {
            Evaluation::Stable(o) => o,
            other => panic!("case {self:?} not stable: {other:?}"),
        }
    }

    fn expected(&self) -> f64 {
        closed_form(self.k2, self.gq, self.speed)
    }
}

fn base() -> Case {
    Case {
        m1: 280.0,
        m2: 28.0,
        k1: 16_000.0,
        k2: 128_000.0,
        cp: 0.0,
        ce: 1255.0,
        ka: 209.6,
        rc: 0.0,
        n: 1.0,
        csky: 0.0,
        gq: 256e-6,
        speed: 30.0,
    }
}

/// Extreme corners and a seeded log-uniform sweep of the stated ranges.
fn sweep_cases(seed: u64, random: usize) -> Vec<Case> {
    let mut cases = Vec::new();
    for &cp in &[0.0, 100.0, 20_000.0] {
        for &ce in &[100.0, 20_000.0] {
            for &k1 in &[5_000.0, 50_000.0] {
                for &m1 in &[150.0, 600.0] {
                    for &m2 in &[15.0, 80.0] {
                        cases.push(Case {
                            m1,
                            m2,
                            k1,
                            k2: 8.0 * k1,
                            cp,
                            ce,
                            ..base()
                        });
                    }
                }
            }
        }
    }
    let mut rng = SplitMix(seed);
    for i in 0..random {
        let ka = rng.log_uniform(20.0, 400.0);
        let ce = rng.log_uniform(100.0, 20_000.0);
        let n = [1.0, 0.5, 2.0][i % 3];
        cases.push(Case {
            m1: rng.log_uniform(150.0, 600.0),
            m2: rng.log_uniform(15.0, 80.0),
            k1: rng.log_uniform(5_000.0, 50_000.0),
            k2: rng.log_uniform(60_000.0, 400_000.0),
            // A quarter of the points have no passive damper.
            cp: if i % 4 == 0 {
                0.0
            } else {
                rng.log_uniform(100.0, 20_000.0)
            },
            ce,
            ka,
            rc: 0.0,
            n,
            csky: 0.0,
            gq: [16e-6, 256e-6, 4096e-6][i % 3],
            speed: rng.log_uniform(5.0, 60.0),
        });
    }
    cases
}

#[test]
fn closed_form_constant_matches_hand_value() {
    // Class C at 30 m/s with the paper's tire: q = 2π² · 256e-6 · 0.01 · 30.
    let q = 2.0 * PI * PI * 256e-6 * 0.01 * 30.0;
    assert!(rel(q, 1.515_971_236_007_325e-3) < 1e-12, "q = {q}");
    let road = RefRoad::iso(256e-6, 2.0, 30.0, 0.0);
    assert!(rel(road.q(), q) < 1e-15);
    assert!(rel(closed_form(128_000.0, 256e-6, 30.0), 128_000.0 * q / 2.0) < 1e-15);
}

#[test]
fn dissipated_power_is_k2_q_over_2_across_parameter_sweep() {
    let cases = sweep_cases(0x5eed_0001, 400);
    let mut worst = (0.0f64, None);
    let mut worst_pm = (0.0f64, None);
    for c in &cases {
        let o = c.evaluate();
        let dissipated = (c.cp + c.ce) * o.rel_vel_rms() * o.rel_vel_rms();
        let e = rel(dissipated, c.expected());
        if e > worst.0 {
            worst = (e, Some(*c));
        }
        if c.cp == 0.0 {
            // The actuator is the only dissipator and r_c = 0.
            let e = rel(o.power_mean(), c.expected());
            if e > worst_pm.0 {
                worst_pm = (e, Some(*c));
            }
        } else {
            // Only the electrical share is harvested.
            let e = rel(o.power_mean(), c.ce * o.rel_vel_rms() * o.rel_vel_rms());
            assert!(e < TOL, "power_mean ≠ c_e σ_rv²: {e:e} for {c:?}");
        }
    }
    println!(
        "{} cases: worst (c_p + n c_e) σ_rv² vs k2 q/2: {:.3e} at {:?}",
        cases.len(),
        worst.0,
        worst.1
    );
    println!(
        "worst power_mean vs k2 q/2 (c_p = 0): {:.3e} at {:?}",
        worst_pm.0, worst_pm.1
    );
    assert!(worst.0 < TOL, "worst {:e} at {:?}", worst.0, worst.1);
    assert!(
        worst_pm.0 < TOL,
        "worst {:e} at {:?}",
        worst_pm.0,
        worst_pm.1
    );
}

#[test]
fn dissipated_power_independent_of_damping_from_very_low_to_very_high() {
    // A dense one-parameter scan: 100 … 20 000 N s/m of electrical damping
    // alone (c_p = 0, r_c = 0), power_mean must stay at k2 q / 2.
    for i in 0..=40 {
        let ce = 100.0 * 200f64.powf(i as f64 / 40.0);
        for &(m1, m2, k1) in &[(150.0, 80.0, 50_000.0), (600.0, 15.0, 5_000.0)] {
            let c = Case {
                m1,
                m2,
                k1,
                k2: 8.0 * k1,
                ce,
                ..base()
            };
            let o = c.evaluate();
            let e = rel(o.power_mean(), c.expected());
            assert!(e < TOL, "c_e = {ce}: power_mean rel err {e:e} ({c:?})");
        }
    }
}

#[test]
fn lossless_skyhook_actuator_still_harvests_all_input_power() {
    // r_c = 0, c_p = 0, c_sky > 0: the actuator (between body and wheel) is
    // the only dissipator, so E[p] = E[-F (v1 - v2)] = k2 q / 2.
    let mut rng = SplitMix(0x5eed_0002);
    for i in 0..60 {
        let c = Case {
            m1: rng.log_uniform(150.0, 600.0),
            m2: rng.log_uniform(15.0, 80.0),
            k1: rng.log_uniform(5_000.0, 50_000.0),
            k2: rng.log_uniform(60_000.0, 400_000.0),
            ce: rng.log_uniform(100.0, 20_000.0),
            csky: [300.0, 1500.0, 5000.0, 20_000.0][i % 4],
            ..base()
        };
        let o = c.evaluate();
        let e = rel(o.power_mean(), c.expected());
        assert!(e < TOL, "power_mean rel err {e:e} for {c:?}");
    }
}

#[test]
fn coil_loss_is_subtracted_from_input_power() {
    // c_p = 0, r_c > 0: E[p] = k2 q / 2 − (r_c / k_a²) E[F²], with and without
    // skyhook (with a strong skyhook the balance can go negative).
    let mut rng = SplitMix(0x5eed_0003);
    let mut negative = 0;
    for i in 0..80 {
        let ka = rng.log_uniform(50.0, 300.0);
        let rc = rng.log_uniform(0.5, 10.0);
        let c = Case {
            m1: rng.log_uniform(150.0, 600.0),
            m2: rng.log_uniform(15.0, 80.0),
            k1: rng.log_uniform(5_000.0, 50_000.0),
            k2: rng.log_uniform(60_000.0, 400_000.0),
            // keep R > 0: c_e < n k_a² / r_c
            ce: rng.log_uniform(100.0, (ka * ka / rc * 0.9).min(20_000.0)),
            ka,
            rc,
            csky: [0.0, 1500.0, 10_000.0, 40_000.0][i % 4],
            ..base()
        };
        let o = c.evaluate();
        let loss = rc / (ka * ka) * o.force_rms() * o.force_rms();
        let expected = c.expected() - loss;
        // Relative to the input power (expected may be near zero).
        let e = (o.power_mean() - expected).abs() / c.expected();
        assert!(
            e < TOL,
            "power_mean {} vs k2q/2 - loss {} (rel err {e:e}) for {c:?}",
            o.power_mean(),
            expected
        );
        if o.power_mean() < 0.0 {
            negative += 1;
        }
    }
    assert!(negative > 0, "sweep should contain a self-powering deficit");
}

#[test]
fn general_balance_with_every_dissipator() {
    // c_p σ_rv² + power_mean + (r_c/k_a²) σ_F² = k2 q / 2 for any mix of
    // passive damper, coil loss, multiplier and skyhook (still c2 = 0).
    let mut rng = SplitMix(0x5eed_0004);
    for i in 0..100 {
        let ka = rng.log_uniform(50.0, 300.0);
        let rc = if i % 2 == 0 {
            0.0
        } else {
            rng.log_uniform(0.5, 5.0)
        };
        let n = [1.0, 0.3, 3.0][i % 3];
        let ce_max = if rc > 0.0 {
            (n * ka * ka / rc * 0.9).min(20_000.0)
        } else {
            20_000.0
        };
        let c = Case {
            m1: rng.log_uniform(150.0, 600.0),
            m2: rng.log_uniform(15.0, 80.0),
            k1: rng.log_uniform(5_000.0, 50_000.0),
            k2: rng.log_uniform(60_000.0, 400_000.0),
            cp: rng.log_uniform(100.0, 20_000.0),
            ce: rng.log_uniform(100.0, ce_max),
            ka,
            rc,
            n,
            csky: rng.log_uniform(10.0, 5000.0),
            gq: 64e-6,
            speed: rng.log_uniform(5.0, 60.0),
        };
        let o = c.evaluate();
        let total = c.cp * o.rel_vel_rms() * o.rel_vel_rms()
            + o.power_mean()
            + rc / (ka * ka) * o.force_rms() * o.force_rms();
        let e = rel(total, c.expected());
        assert!(e < TOL, "balance rel err {e:e} for {c:?}");
    }
}

#[test]
fn quadrature_reference_reproduces_closed_form() {
    // Validates the one-sided PSD factors of the independent reference
    // (tests/support) against the same closed form: E[p] = k2 q / 2.
    for &(ce, csky, m1, k1) in &[
        (1255.0, 0.0, 280.0, 16_000.0),
        (100.0, 0.0, 600.0, 5_000.0),
        (20_000.0, 0.0, 150.0, 50_000.0),
        (800.0, 2500.0, 280.0, 16_000.0),
    ] {
        let c = Case {
            m1,
            k1,
            k2: 8.0 * k1,
            ce,
            csky,
            ..base()
        };
        let d = c.design();
        let car = Car::new(d.vehicle().quarter().unwrap(), d.actuator());
        let road = RefRoad::iso(c.gq, 2.0, c.speed, 0.0);
        let r = support::random_reference(&car, &road);
        let e = rel(r.get("power_mean"), c.expected());
        println!("quadrature E[p] vs k2 q/2: {e:.2e} (c_e = {ce}, c_sky = {csky})");
        assert!(e < 1e-9, "reference E[p] rel err {e:e} for {c:?}");
    }
}

/// The closed-form route itself (`response::closed_form::white_road_outputs`,
/// the fallback for extreme damping), every output it writes — `a_w_rms`
/// by its residues at the Wk poles, `power_rms` by its Gaussian moments —
/// against frequency-domain quadrature of the 2-DOF response in physical
/// coordinates (tests/support), on moderate designs where both are exact:
/// with skyhook and coil loss too (with skyhook, Wk is declined).
#[test]
fn closed_form_route_matches_quadrature_in_every_output() {
    let mut cases = sweep_cases(7, 12);
    cases.extend([
        Case {
            csky: 2500.0,
            ..base()
        },
        Case { rc: 0.5, ..base() },
        Case {
            rc: 2.0,
            csky: 800.0,
            cp: 300.0,
            ..base()
        },
    ]);
    for c in cases.iter().step_by(3) {
        let d = c.design();
        let car = d.vehicle().quarter().unwrap();
        let road = d.road().random_road().unwrap();
        // With skyhook the route declines Wk (a known disagreement, see
        // src/response/closed_form.rs); its other outputs are checked.
        let weighted = c.csky == 0.0;
        if !weighted {
            let declined =
                regenopt::response::closed_form::white_road_outputs(car, d.actuator(), &road, true);
            assert!(
                declined.is_none(),
                "{c:?}: Wk with skyhook must be declined"
            );
        }
        let Some(Evaluation::Stable(o)) =
            regenopt::response::closed_form::white_road_outputs(car, d.actuator(), &road, weighted)
        else {
            panic!("{c:?}: the closed form does not apply");
        };
        let reference = support::random_reference(
            &Car::new(car, d.actuator()),
            &RefRoad::iso(c.gq, 2.0, c.speed, 0.0),
        );
        let got = support::lib_values(&o);
        for (k, name) in support::NAMES.iter().enumerate() {
            if *name == "a_w_rms" && !weighted {
                continue;
            }
            let e = rel(got[k], reference.values[k]);
            assert!(
                e < 1e-8,
                "{c:?}: {name} {} vs {} ({e:e})",
                got[k],
                reference.values[k]
            );
        }
    }
}
