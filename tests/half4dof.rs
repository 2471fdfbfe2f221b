//! The 4-DOF half car against independent references
//! (tests/multiwheel_ref): harmonic bounce and pitch against a direct
//! complex solve of its equations of motion, random-road covariances
//! against quadrature with the exact wheelbase delay, and the power
//! identity.

mod multiwheel_ref;

use multiwheel_ref::{random_moments, RefCar, RefCorner, RefRoad};
use num_complex::Complex64 as C;
use regenopt::response::{Evaluation, Outputs};
use regenopt::study::Study;
use std::f64::consts::PI;

/// Study values: body, per-end (front, rear) mechanics and actuators.
#[derive(Clone, Debug)]
struct Car {
    m: f64,
    i: f64,
    a: f64,
    b: f64,
    mw: [f64; 2],
    ks: [f64; 2],
    kt: [f64; 2],
    cp: [f64; 2],
    ct: f64,
    /// (k_a, r_c, R, c_sky) front and rear.
    act: [[f64; 4]; 2],
    seat_x: f64,
}

fn loaded() -> Car {
    Car {
        m: 1120.0,
        i: 1720.0,
        a: 1.056,
        b: 1.584,
        mw: [30.0, 28.0],
        ks: [16000.0, 20000.0],
        kt: [128000.0, 140000.0],
        cp: [200.0, 0.0],
        ct: 100.0,
        act: [[209.6, 1.0, 30.0, 500.0], [180.0, 0.0, 50.0, 0.0]],
        seat_x: 0.4,
    }
}

fn study_text(car: &Car, road: &str) -> String {
    let [f, r] = car.act;
    format!(
        "name = \"h\"\n[vehicle]\nmodel = \"half-4dof\"\nbody_mass = {:?}\ninertia = {:?}\nfront_distance = {:?}\nrear_distance = {:?}\nfront_unsprung_mass = {:?}\nrear_unsprung_mass = {:?}\nfront_suspension_stiffness = {:?}\nrear_suspension_stiffness = {:?}\nfront_tire_stiffness = {:?}\nrear_tire_stiffness = {:?}\ntire_damping = {:?}\nfront_passive_damping = {:?}\nrear_passive_damping = {:?}\n[actuator]\nmotor_constant = 1.0\nload_resistance = 1.0\n[actuator.front]\nmotor_constant = {:?}\ncoil_resistance = {:?}\nload_resistance = {:?}\nskyhook_gain = {:?}\n[actuator.rear]\nmotor_constant = {:?}\ncoil_resistance = {:?}\nload_resistance = {:?}\nskyhook_gain = {:?}\n[outputs]\nseat = [{:?}, 0.0]\n[road]\n{road}\n",
        car.m, car.i, car.a, car.b, car.mw[0], car.mw[1], car.ks[0], car.ks[1], car.kt[0],
        car.kt[1], car.ct, car.cp[0], car.cp[1], f[0], f[1], f[2], f[3], r[0], r[1], r[2], r[3],
        car.seat_x,
    )
}

fn evaluate(car: &Car, road: &str) -> Outputs {
    let study = Study::from_toml(&study_text(car, road), "h.toml").expect("study loads");
    match study.base.evaluate() {
        Evaluation::Stable(o) => o,
        other => panic!("not stable: {other:?}"),
    }
}

fn reference(car: &Car) -> RefCar {
    let corner = |e: usize, px: f64| {
        let [ka, rc, r, sky] = car.act[e];
        RefCorner {
            px,
            py: 0.0,
            ks: car.ks[e],
            cp: car.cp[e],
            ce: ka * ka / (rc + r),
            csky: sky,
            loss: rc / (ka * ka),
            mw: car.mw[e],
            kt: car.kt[e],
            ct: car.ct,
        }
    };
    RefCar {
        m: car.m,
        i_theta: car.i,
        i_phi: None,
        corners: vec![corner(0, car.a), corner(1, -car.b)],
        arb: vec![],
        seat: [car.seat_x, 0.0],
    }
}

const ENDS: [&str; 2] = ["front", "rear"];
const COLS: [&str; 5] = [
    "a_rms",
    "tire_defl_rms",
    "travel_rms",
    "rel_vel_rms",
    "force_rms",
];

fn close(name: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{name}: {got:e} vs {want:e} (error {:e})",
        (got - want).abs() / scale
    );
}

#[test]
fn harmonic_bounce_and_pitch_match_a_direct_solve() {
    let car = loaded();
    let r = reference(&car);
    let y = 0.01;
    for (mode, sign) in [("bounce", [1.0, 1.0]), ("pitch", [1.0, -1.0])] {
        for f in [0.6, 1.3, 3.0, 9.0, 30.0] {
            let road =
                format!("kind = \"harmonic\"\namplitude = {y}\nfrequency = {f}\nmode = \"{mode}\"");
            let o = evaluate(&car, &road);
            let omega = 2.0 * PI * f;
            let u: Vec<C> = sign.iter().map(|s| C::new(0.0, omega * y * s)).collect();
            let a = r.amplitudes(omega, &u);
            let rms = |z: C| z.norm() / 2f64.sqrt();
            let body = rms(a.seat_acc).max(rms(a.pitch_acc));
            close(
                "a_rms",
                o.get("a_rms").unwrap(),
                rms(a.seat_acc),
                body,
                1e-9,
            );
            close(
                "pitch",
                o.get("pitch_acc_rms").unwrap(),
                rms(a.pitch_acc),
                body,
                1e-9,
            );
            let wk = multiwheel_ref::wk(omega).norm();
            close(
                "a_w_rms",
                o.get("a_w_rms").unwrap(),
                wk * rms(a.seat_acc),
                body,
                1e-9,
            );
            for (e, end) in ENDS.iter().enumerate() {
                let v = &a.corner[e];
                for (s, col) in COLS.iter().enumerate() {
                    let scale = rms(a.corner[0][s]).max(rms(a.corner[1][s]));
                    close(
                        &format!("{mode} {f} {col}_{end}"),
                        o.get(&format!("{col}_{end}")).unwrap(),
                        rms(v[s]),
                        scale,
                        1e-9,
                    );
                }
                let p = -0.5 * (v[4] * v[3].conj()).re - 0.5 * r.corners[e].loss * v[4].norm_sqr();
                close(
                    "power",
                    o.get(&format!("power_mean_{end}")).unwrap(),
                    p,
                    p.abs(),
                    1e-9,
                );
            }
        }
    }
}

fn worst(o: &Outputs, m: &[f64]) -> (f64, String) {
    let mut pairs = vec![
        ("a_rms".to_string(), o.get("a_rms").unwrap(), m[0].sqrt()),
        (
            "pitch_acc_rms".into(),
            o.get("pitch_acc_rms").unwrap(),
            m[1].sqrt(),
        ),
        ("a_w_rms".into(), o.get("a_w_rms").unwrap(), m[3].sqrt()),
    ];
    for (e, end) in ENDS.iter().enumerate() {
        for (s, col) in COLS.iter().enumerate() {
            let key = format!("{col}_{end}");
            pairs.push((key.clone(), o.get(&key).unwrap(), m[4 + 6 * e + s].sqrt()));
        }
        let key = format!("power_mean_{end}");
        pairs.push((key.clone(), o.get(&key).unwrap(), m[4 + 6 * e + 5]));
    }
    pairs
        .iter()
        .map(|(n, g, w)| ((g - w).abs() / w.abs(), n.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

/// Covariances against quadrature of the exact cross-spectrum: without
/// the delay (two independent tracks) exact to the quadrature's level;
/// with the delay at the default order within 1e-3 at 15 and 30 m/s, and
/// within 1e-6 at order 14.
#[test]
fn covariances_match_quadrature_with_the_exact_delay() {
    let car = loaded();
    let r = reference(&car);
    for speed in [15.0, 30.0] {
        let tau = (car.a + car.b) / speed;
        let road = |delay: bool| RefRoad {
            gq_n0: 256e-6,
            waviness: 2.0,
            speed,
            cutoff: 0.0,
            wheels: if delay {
                vec![(0, 0.0), (0, tau)]
            } else {
                vec![(0, 0.0), (1, 0.0)]
            },
            processes: if delay { 1 } else { 2 },
        };
        let iso =
            |keys: &str| format!("kind = \"iso8608\"\nclass = \"C\"\nspeed = {speed:?}\n{keys}");
        let m = random_moments(&r, &road(false), 1e-10);
        let (e, n) = worst(&evaluate(&car, &iso("wheelbase_delay = false")), &m);
        assert!(e < 1e-7, "{speed} m/s, no delay: {e:e} ({n})");
        let m = random_moments(&r, &road(true), 1e-10);
        let (e, n) = worst(&evaluate(&car, &iso("")), &m);
        assert!(e < 1e-3, "{speed} m/s, default order: {e:e} ({n})");
        let (e, n) = worst(&evaluate(&car, &iso("pade_order = 14")), &m);
        assert!(e < 1e-6, "{speed} m/s, order 14: {e:e} ({n})");
    }
}

/// Power identity: c_t = 0, no delay, no passive damping, r_c = 0 and no
/// skyhook: the harvested power is (k_t,f + k_t,r) q/2 to 1e-10.
#[test]
fn harvested_power_is_the_tire_power_input() {
    let mut car = loaded();
    car.ct = 0.0;
    car.cp = [0.0, 0.0];
    for (i, speed) in [8.0, 20.0, 35.0].into_iter().enumerate() {
        car.act = [
            [150.0 + 40.0 * i as f64, 0.0, 12.0, 0.0],
            [240.0, 0.0, 70.0 - 20.0 * i as f64, 0.0],
        ];
        car.i = 900.0 + 700.0 * i as f64;
        let o = evaluate(
            &car,
            &format!(
                "kind = \"iso8608\"\nclass = \"D\"\nspeed = {speed:?}\nwheelbase_delay = false"
            ),
        );
        let q = 2.0 * PI * PI * 1024e-6 * 0.01 * speed;
        let want = (car.kt[0] + car.kt[1]) * q / 2.0;
        close(
            "power_mean",
            o.get("power_mean").unwrap(),
            want,
            want,
            1e-10,
        );
    }
}

#[test]
fn keys_of_other_models_are_refused_with_their_line() {
    let car = loaded();
    let text = study_text(
        &car,
        "kind = \"iso8608\"\nclass = \"C\"\nspeed = 20.0\ntracks = \"identical\"",
    );
    let err = Study::from_toml(&text, "h.toml").unwrap_err().to_string();
    assert!(
        err.contains("road.tracks") && err.contains("full-7dof"),
        "{err}"
    );
    let text = study_text(&car, "kind = \"iso8608\"\nclass = \"C\"\nspeed = 20.0")
        .replace("inertia =", "roll_inertia = 400.0\ninertia =");
    let err = Study::from_toml(&text, "h.toml").unwrap_err().to_string();
    assert!(
        err.contains("vehicle.roll_inertia") && err.contains(":5"),
        "{err}"
    );
}
