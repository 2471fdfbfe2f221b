//! Harmonic road y = Y sin(2π f t): every output against the direct complex
//! 2-DOF solve in tests/support (physical coordinates x1, x2), the paper's
//! Eq. (3), the pure-damper RMS power, and a study file with a grid.

mod support;

use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::road::HarmonicRoad;
use regenopt::{Evaluation, Outputs, Study};
use std::f64::consts::PI;
use support::{lib_values, rel, Car, NAMES};

const TOL: f64 = 1e-9;

fn paper_actuator() -> Actuator {
    Actuator {
        motor_constant: 209.6,
        coil_resistance: 0.0,
        load_resistance: 35.0,
        skyhook_gain: 0.0,
        damping_multiplier: 1.0,
        ..Actuator::default()
    }
}

fn design(vehicle: QuarterCar, actuator: Actuator, amplitude: f64, frequency: f64) -> Design {
    Design::new(
        vehicle,
        actuator,
        RoadSpec::Harmonic(HarmonicRoad {
            amplitude,
            frequency,
            mode: Default::default(),
        }),
    )
    .unwrap()
}

fn evaluate(d: &Design) -> Outputs {
    match d.evaluate() {
        Evaluation::Stable(o) => o,
        other => panic!("{d:?}: {other:?}"),
    }
}

/// Variations of vehicle and actuator used at every frequency.
fn variations() -> Vec<(&'static str, QuarterCar, Actuator)> {
    let v0 = QuarterCar::paper();
    let a0 = paper_actuator();
    vec![
        ("paper", v0, a0),
        (
            "sky 1500 rc 5",
            v0,
            Actuator {
                skyhook_gain: 1500.0,
                coil_resistance: 5.0,
                ..a0
            },
        ),
        (
            "c2 50 cp 300 n 2",
            QuarterCar {
                tire_damping: 50.0,
                passive_damping: 300.0,
                ..v0
            },
            Actuator {
                damping_multiplier: 2.0,
                ..a0
            },
        ),
        (
            "light damping",
            v0,
            Actuator {
                load_resistance: 2000.0,
                ..a0
            },
        ),
        (
            "heavy sky + loss",
            QuarterCar {
                sprung_mass: 450.0,
                unsprung_mass: 50.0,
                suspension_stiffness: 30_000.0,
                tire_stiffness: 250_000.0,
                tire_damping: 20.0,
                passive_damping: 1000.0,
            },
            Actuator {
                motor_constant: 80.0,
                coil_resistance: 2.0,
                load_resistance: 1.0,
                skyhook_gain: 6000.0,
                damping_multiplier: 1.0,
                ..Actuator::default()
            },
        ),
    ]
}

#[test]
fn every_output_matches_direct_2dof_solve() {
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for (name, v, a) in variations() {
        let car = Car::new(&v, &a);
        let [fb, fw] = car.natural_frequencies();
        let mut freqs = vec![0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0, 30.0];
        freqs.extend([fb, 0.95 * fb, 1.05 * fb, fw, 0.95 * fw, 1.05 * fw]);
        for &f in &freqs {
            for &amp in &[0.01, 0.003] {
                let o = evaluate(&design(v, a, amp, f));
                let lib = lib_values(&o);
                let r = support::harmonic_reference(&car, amp, f);
                for k in 0..9 {
                    let e = rel(lib[k], r.values[k]);
                    worst = worst.max(e);
                    if e.is_nan() || e > TOL {
                        failures.push(format!(
                            "{name} f={f:.4} Y={amp}: {}: library {:.12e} reference {:.12e} rel {e:.2e}",
                            NAMES[k], lib[k], r.values[k]
                        ));
                    }
                }
            }
        }
    }
    println!("harmonic: worst relative error over all outputs {worst:.2e}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn reference_power_algebra_matches_time_average() {
    // p0/p2 formulas of the reference against a direct average of p(t) over
    // one period (the product of two sinusoids is a trigonometric polynomial
    // of degree 2, so 16 samples are exact).
    for (_, v, a) in variations() {
        let car = Car::new(&v, &a);
        for &f in &[0.7, 1.3, 4.0, 10.0, 25.0] {
            let r = support::harmonic_reference(&car, 0.01, f);
            let (mean, rms) = support::harmonic_power_by_sampling(&car, 0.01, f, 16);
            assert!(rel(r.get("power_mean"), mean) < 1e-12, "mean at {f}");
            assert!(rel(r.get("power_rms"), rms) < 1e-12, "rms at {f}");
        }
    }
}

#[test]
fn paper_eq3_mean_power_and_pure_damper_rms() {
    // r_c = 0, no skyhook: the actuator is a pure damper c = c_e, so
    // p(t) = c ż(t)², ż = ω |Z1| Y cos(...), hence
    //   mean  = c ω² |Z1|² Y² / 2                         (paper Eq. 3)
    //   p(t)  = (c ω² |Z1|² Y² / 2)(1 + cos 2θ)  ⇒  p0 = |p2| = c V²/2,
    //   RMS   = sqrt(p0² + p2²/2) = c V² sqrt(3/8),  V = ω |Z1| Y.
    for &(load, cp) in &[(35.0, 0.0), (10.0, 0.0), (35.0, 500.0), (300.0, 200.0)] {
        let v = QuarterCar {
            passive_damping: cp,
            ..QuarterCar::paper()
        };
        let a = Actuator {
            load_resistance: load,
            ..paper_actuator()
        };
        let c = a.motor_constant * a.motor_constant / load;
        let car = Car::new(&v, &a);
        for &f in &[0.5, 1.2, 2.0, 5.0, 9.5, 15.0, 30.0] {
            let y = 0.01;
            let omega = 2.0 * PI * f;
            let z1 = car.response(f).z1.norm();
            let o = evaluate(&design(v, a, y, f));
            let eq3 = c * omega * omega * z1 * z1 * y * y / 2.0;
            let vel = omega * z1 * y;
            let rms = c * vel * vel * (3.0f64 / 8.0).sqrt();
            assert!(
                rel(o.power_mean(), eq3) < TOL,
                "Eq. 3 at f={f} R={load} cp={cp}: {} vs {eq3}",
                o.power_mean()
            );
            assert!(
                rel(o.power_rms(), rms) < TOL,
                "pure-damper RMS at f={f}: {} vs {rms}",
                o.power_rms()
            );
            // and the relative-velocity RMS is V/√2
            assert!(rel(o.rel_vel_rms(), vel / 2f64.sqrt()) < TOL);
        }
    }
}

#[test]
fn coil_loss_takes_its_share_of_harmonic_power() {
    // c_sky = 0, r_c > 0: p = R i² = (R/(r_c+R)) · c_e (v1-v2)², mean
    // = R/(r_c+R) · c_e ω² |Z1|² Y² / 2.
    let v = QuarterCar::paper();
    let a = Actuator {
        coil_resistance: 4.0,
        load_resistance: 12.0,
        ..paper_actuator()
    };
    let car = Car::new(&v, &a);
    let ce = a.motor_constant.powi(2) / 16.0;
    for &f in &[0.8, 1.5, 3.0, 10.0, 20.0] {
        let z1 = car.response(f).z1.norm();
        let w = 2.0 * PI * f;
        let expected = 12.0 / 16.0 * ce * w * w * z1 * z1 * 1e-4 / 2.0;
        let o = evaluate(&design(v, a, 0.01, f));
        assert!(
            rel(o.power_mean(), expected) < TOL,
            "f={f}: {} vs {expected}",
            o.power_mean()
        );
    }
}

#[test]
fn outputs_scale_with_amplitude() {
    // Linear outputs ∝ Y, powers ∝ Y².
    let (_, v, a) = variations()[1];
    let o1 = lib_values(&evaluate(&design(v, a, 0.002, 3.3)));
    let o2 = lib_values(&evaluate(&design(v, a, 0.006, 3.3)));
    for k in 0..9 {
        let factor = if k >= 7 { 9.0 } else { 3.0 };
        assert!(rel(o2[k], factor * o1[k]) < 1e-12, "{}", NAMES[k]);
    }
}

const STUDY: &str = r#"
name = "harmonic-grid"

[vehicle]
model = "quarter"
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0
tire_damping = 0.0
passive_damping = 0.0

[actuator]
motor_constant = 209.6
coil_resistance = 0.5
load_resistance = 35.0
skyhook_gain = 0.0

[road]
kind = "harmonic"
amplitude = 0.01
frequency = 2.0

[grid]
"actuator.motor_constant" = [150.0, 209.6]
"actuator.load_resistance" = { start = 5.0, stop = 500.0, count = 3, scale = "log" }
"road.frequency" = { start = 1.0, stop = 4.0, count = 4 }
"#;

#[test]
fn study_grid_order_and_log_range() {
    let study = Study::from_toml(STUDY, "harmonic-grid.toml").expect("valid study");
    assert_eq!(study.point_count(), 2 * 3 * 4);
    let ka = [150.0, 209.6];
    let load = [5.0, 50.0, 500.0]; // log range: 5 · 100^(i/2)
    let freq = [1.0, 2.0, 3.0, 4.0];
    let mut index = 0;
    for &k in &ka {
        for &r in &load {
            for &f in &freq {
                let d = study.design(index).unwrap();
                assert_eq!(d.actuator().motor_constant, k, "point {index}");
                assert!(
                    rel(d.actuator().load_resistance, r) < 1e-14,
                    "point {index}: R {}",
                    d.actuator().load_resistance
                );
                match d.road() {
                    RoadSpec::Harmonic(h) => {
                        assert!(
                            rel(h.frequency, f) < 1e-14,
                            "point {index}: f {}",
                            h.frequency
                        );
                        assert_eq!(h.amplitude, 0.01);
                    }
                    _ => panic!("harmonic road expected"),
                }
                // Unswept values are the base design's.
                assert_eq!(d.actuator().coil_resistance, 0.5);
                assert_eq!(*d.vehicle(), QuarterCar::paper().into());
                // And the point evaluates to the reference.
                let o = lib_values(&evaluate(&d));
                let r_ref = support::harmonic_reference(
                    &Car::new(d.vehicle().quarter().unwrap(), d.actuator()),
                    0.01,
                    f,
                );
                for m in 0..9 {
                    assert!(
                        rel(o[m], r_ref.values[m]) < TOL,
                        "point {index}: {}",
                        NAMES[m]
                    );
                }
                index += 1;
            }
        }
    }
    // The middle of the log range is the geometric mean, to the last bits.
    let mid = study.design(4).unwrap().actuator().load_resistance;
    assert!(rel(mid, 50.0) < 1e-14, "log midpoint {mid}");
}
