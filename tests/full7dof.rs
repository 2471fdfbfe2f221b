//! The 7-DOF full car against independent references (tests/multiwheel_ref):
//! harmonic modes against a direct complex solve of its equations of
//! motion, random-road covariances against quadrature of the exact
//! cross-spectral matrix with the exact wheelbase delay, the decoupling
//! limit, the power identity and the warp refusals.

mod full_car;
mod multiwheel_ref;

use full_car::{corner_quarter_text, iso_c, paper, study_text, Car};
use multiwheel_ref::{random_moments, random_moments_in, RefCar, RefCorner, RefRoad};
use num_complex::Complex64 as C;
use regenopt::response::Evaluation;
use regenopt::study::Study;
use std::f64::consts::PI;

/// A car with every feature on: anti-roll bars, skyhook, coil
/// resistance, tire and passive damping, an off-centre seat.
fn loaded() -> Car {
    Car {
        ct: 150.0,
        cpf: 300.0,
        cpr: 150.0,
        arbf: 9000.0,
        arbr: 4000.0,
        front: [209.6, 2.0, 30.0, 600.0],
        rear: [180.0, 1.0, 45.0, 0.0],
        seat: [0.3, 0.35],
        ..paper()
    }
}

fn evaluate(car: &Car, road: &str) -> regenopt::response::Outputs {
    let study = Study::from_toml(&study_text(car, road), "t.toml").expect("study loads");
    match study.base.evaluate() {
        Evaluation::Stable(o) => o,
        other => panic!("not stable: {other:?}"),
    }
}

fn reference(car: &Car) -> RefCar {
    let corner = |px: f64, py: f64, rear: bool| {
        let [ka, rc, r, sky] = if rear { car.rear } else { car.front };
        RefCorner {
            px,
            py,
            ks: if rear { car.ksr } else { car.ksf },
            cp: if rear { car.cpr } else { car.cpf },
            ce: ka * ka / (rc + r),
            csky: sky,
            loss: rc / (ka * ka),
            mw: if rear { car.mwr } else { car.mwf },
            kt: if rear { car.ktr } else { car.ktf },
            ct: car.ct,
        }
    };
    RefCar {
        m: car.m,
        i_theta: car.ip,
        i_phi: Some(car.ir),
        corners: vec![
            corner(car.a, car.tf / 2.0, false),
            corner(car.a, -car.tf / 2.0, false),
            corner(-car.b, car.tr / 2.0, true),
            corner(-car.b, -car.tr / 2.0, true),
        ],
        arb: vec![(0, 1, car.arbf), (2, 3, car.arbr)],
        seat: car.seat,
    }
}

const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// |got − want| within `tol` of `scale`.
fn close(name: &str, got: f64, want: f64, scale: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * scale,
        "{name}: {got:e} vs {want:e} (error {:e} of {scale:e})",
        (got - want).abs() / scale
    );
}

#[test]
fn harmonic_modes_match_a_direct_solve_of_the_equations_of_motion() {
    let car = loaded();
    let r = reference(&car);
    let amplitude = 0.01;
    let signs = [
        ("bounce", [1.0, 1.0, 1.0, 1.0]),
        ("pitch", [1.0, 1.0, -1.0, -1.0]),
        ("roll", [1.0, -1.0, 1.0, -1.0]),
        ("warp", [1.0, -1.0, -1.0, 1.0]),
    ];
    for (mode, sign) in signs {
        for f in [0.7, 1.5, 4.0, 11.0, 25.0] {
            let road = format!(
                "kind = \"harmonic\"\namplitude = {amplitude}\nfrequency = {f}\nmode = \"{mode}\""
            );
            let o = evaluate(&car, &road);
            let omega = 2.0 * PI * f;
            let u: Vec<C> = sign
                .iter()
                .map(|s| C::new(0.0, omega * amplitude * s))
                .collect();
            let a = r.amplitudes(omega, &u);
            let rms = |z: C| z.norm() / 2f64.sqrt();
            let acc_scale = rms(a.seat_acc)
                .max(rms(a.pitch_acc))
                .max(rms(a.roll_acc))
                .max(1e-12);
            let tol = 1e-9;
            let at = |n: &str| o.get(n).unwrap_or_else(|| panic!("column {n}"));
            close("a_rms", at("a_rms"), rms(a.seat_acc), acc_scale, tol);
            close(
                "pitch",
                at("pitch_acc_rms"),
                rms(a.pitch_acc),
                acc_scale,
                tol,
            );
            close("roll", at("roll_acc_rms"), rms(a.roll_acc), acc_scale, tol);
            let wk = multiwheel_ref::wk(omega).norm();
            close(
                "a_w_rms",
                at("a_w_rms"),
                wk * rms(a.seat_acc),
                acc_scale,
                tol,
            );
            let mut total = 0.0;
            for (c, name) in CORNERS.iter().enumerate() {
                let v = &a.corner[c];
                let k = &r.corners[c];
                let power = -0.5 * (v[4] * v[3].conj()).re - 0.5 * k.loss * v[4].norm_sqr();
                total += power;
                let cols = [
                    "a_rms",
                    "tire_defl_rms",
                    "travel_rms",
                    "rel_vel_rms",
                    "force_rms",
                ];
                for (s, col) in cols.iter().enumerate() {
                    let scale = (0..4).map(|j| rms(a.corner[j][s])).fold(1e-300, f64::max);
                    let key = format!("{col}_{name}");
                    close(
                        &format!("{mode} {f} Hz {key}"),
                        at(&key),
                        rms(v[s]),
                        scale,
                        tol,
                    );
                }
                let key = format!("power_mean_{name}");
                close(&key, at(&key), power, power.abs().max(1e-9), tol);
            }
            close("power_mean", at("power_mean"), total, total.abs(), tol);
        }
    }
}

/// regenopt's columns and the reference moments, as (name, got, want).
fn random_pairs(o: &regenopt::response::Outputs, m: &[f64]) -> Vec<(String, f64, f64)> {
    let mut v = vec![
        ("a_rms".to_string(), o.get("a_rms").unwrap(), m[0].sqrt()),
        (
            "pitch_acc_rms".into(),
            o.get("pitch_acc_rms").unwrap(),
            m[1].sqrt(),
        ),
        (
            "roll_acc_rms".into(),
            o.get("roll_acc_rms").unwrap(),
            m[2].sqrt(),
        ),
        ("a_w_rms".into(), o.get("a_w_rms").unwrap(), m[3].sqrt()),
    ];
    let cols = [
        "a_rms",
        "tire_defl_rms",
        "travel_rms",
        "rel_vel_rms",
        "force_rms",
    ];
    for (c, name) in CORNERS.iter().enumerate() {
        for (s, col) in cols.iter().enumerate() {
            let key = format!("{col}_{name}");
            v.push((key.clone(), o.get(&key).unwrap(), m[4 + 6 * c + s].sqrt()));
        }
        let key = format!("power_mean_{name}");
        v.push((key.clone(), o.get(&key).unwrap(), m[4 + 6 * c + 5]));
    }
    v
}

/// Largest relative error over the pairs (relative to each value; roll
/// and pitch relative to the largest body acceleration).
fn worst(pairs: &[(String, f64, f64)]) -> (f64, String) {
    let body = pairs[..3].iter().map(|p| p.2).fold(0.0, f64::max);
    pairs
        .iter()
        .enumerate()
        .map(|(i, (n, g, w))| {
            let scale = if i < 3 { body } else { w.abs() };
            ((g - w).abs() / scale, n.clone())
        })
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

/// The reference road for the paper's class C road on `car`: processes
/// and per-wheel delays for the given track model.
fn ref_road(
    car: &Car,
    speed: f64,
    waviness: f64,
    cutoff: f64,
    tracks: &str,
    delay: bool,
) -> RefRoad {
    let tau = if delay { (car.a + car.b) / speed } else { 0.0 };
    let (wheels, processes) = match (tracks, delay) {
        ("independent", true) => (vec![(0, 0.0), (1, 0.0), (0, tau), (1, tau)], 2),
        ("identical", true) => (vec![(0, 0.0), (0, 0.0), (0, tau), (0, tau)], 1),
        ("independent", false) => (vec![(0, 0.0), (1, 0.0), (2, 0.0), (3, 0.0)], 4),
        _ => (vec![(0, 0.0), (0, 0.0), (1, 0.0), (1, 0.0)], 2),
    };
    RefRoad {
        gq_n0: 256e-6,
        waviness,
        speed,
        cutoff,
        wheels,
        processes,
    }
}

/// Worst relative error of every output against quadrature.
fn quadrature_error(car: &Car, road: &RefRoad, keys: &str) -> (f64, String) {
    let m = random_moments(&reference(car), road, 1e-10);
    let o = evaluate(
        car,
        &iso_c(
            road.speed,
            &format!("waviness = {:?}\n{keys}", road.waviness),
        ),
    );
    worst(&random_pairs(&o, &m))
}

/// Without a delay the covariance route is exact for w = 2 (white road
/// velocity, or first-order tracks with a cut-off): every output equals
/// quadrature of the exact spectrum to 1e-7 (the quadrature's own level).
#[test]
fn covariances_without_delay_equal_quadrature_of_the_exact_spectrum() {
    let car = loaded();
    let cases = [
        (
            "identical",
            0.0,
            "tracks = \"identical\"\nwheelbase_delay = false",
        ),
        (
            "independent",
            0.01,
            "cutoff = 0.01\nwheelbase_delay = false",
        ),
    ];
    for (tracks, cutoff, keys) in cases {
        for speed in [15.0, 30.0] {
            let road = ref_road(&car, speed, 2.0, cutoff, tracks, false);
            let (e, name) = quadrature_error(&car, &road, keys);
            assert!(
                e < 1e-7,
                "{tracks}, cutoff {cutoff}, {speed} m/s: {e:e} ({name})"
            );
        }
    }
}

/// Padé error per order against quadrature with the exact delay e^{−jωτ}
/// (independent tracks, equal front and rear tracks; worst relative error
/// over every output of the loaded car), measured:
///
/// | order | 15 m/s (τ = 0.176 s) | 30 m/s (τ = 0.088 s) |
/// |---|---|---|
/// | 4 | 7.7e-2 | 8.5e-3 |
/// | 6 | 8.8e-3 | 5.1e-5 |
/// | 8 | 3.4e-4 | 8.4e-7 |
/// | 10 | 1.0e-5 | 3.3e-8 |
///
/// The order that reaches 1e-3 on every output is 8 at 15 m/s and 6 at
/// 30 m/s. The bounds below are about twice the measured values.
#[test]
fn pade_error_per_order_is_bounded_at_15_and_30_m_per_s() {
    let mut car = loaded();
    car.tr = car.tf;
    let bounds: [(f64, [(usize, f64); 4]); 2] = [
        (15.0, [(4, 0.15), (6, 2e-2), (8, 7e-4), (10, 2e-5)]),
        (30.0, [(4, 2e-2), (6, 1e-4), (8, 2e-6), (10, 1e-7)]),
    ];
    for (speed, orders) in bounds {
        let road = ref_road(&car, speed, 2.0, 0.0, "independent", true);
        let m = random_moments(&reference(&car), &road, 1e-10);
        let mut reached = None;
        for (order, bound) in orders {
            let o = evaluate(&car, &iso_c(speed, &format!("pade_order = {order}")));
            let (e, name) = worst(&random_pairs(&o, &m));
            assert!(
                e <= bound,
                "{speed} m/s, order {order}: {e:e} ({name}) > {bound:e}"
            );
            if e <= 1e-3 && reached.is_none() {
                reached = Some(order);
            }
        }
        let want = if speed == 15.0 { 8 } else { 6 };
        assert_eq!(reached, Some(want), "{speed} m/s");
    }
}

/// The default order (chosen from the delay) holds every output within
/// 1e-3 of the exact delay down to the lowest speed it is offered for
/// (τ = 0.66 s: 4 m/s on this wheelbase), and below that the study is
/// refused with the remedy.
#[test]
fn the_default_pade_order_meets_1e_3_down_to_the_lowest_speed() {
    let mut car = loaded();
    car.tr = car.tf;
    for speed in [4.0, 7.0, 12.0, 22.0, 40.0] {
        let road = ref_road(&car, speed, 2.0, 0.0, "independent", true);
        let (e, name) = quadrature_error(&car, &road, "");
        assert!(e <= 1e-3, "{speed} m/s: {e:e} ({name})");
    }
    let err = Study::from_toml(&study_text(&car, &iso_c(3.9, "")), "t.toml").unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("road.pade_order") && text.contains("wheelbase_delay = false"),
        "{text}"
    );
    assert!(Study::from_toml(&study_text(&car, &iso_c(3.9, "pade_order = 16")), "t.toml").is_ok());
}

/// A fitted (w ≠ 2) road per track with the delay: the fit's own accuracy
/// (≤ 6e-5 on the quarter car) plus the Padé error at order 12.
#[test]
fn fitted_roads_with_the_delay_match_quadrature() {
    let mut car = loaded();
    car.tr = car.tf;
    for (w, tracks, cutoff, keys) in [
        (
            2.1,
            "identical",
            0.0,
            "tracks = \"identical\"\npade_order = 12",
        ),
        (2.5, "independent", 0.0, "pade_order = 12"),
        (1.8, "independent", 0.02, "cutoff = 0.02\npade_order = 12"),
    ] {
        let road = ref_road(&car, 30.0, w, cutoff, tracks, true);
        let (e, name) = quadrature_error(&car, &road, keys);
        assert!(e < 3e-4, "w = {w}, {tracks}: {e:e} ({name})");
    }
}

/// Unequal front and rear tracks with a cut-off: the warp is stationary
/// (finite), and the delay route still matches quadrature.
#[test]
fn unequal_tracks_with_a_cut_off_match_quadrature() {
    let car = loaded();
    let road = ref_road(&car, 30.0, 2.0, 0.01, "independent", true);
    let (e, name) = quadrature_error(&car, &road, "cutoff = 0.01\npade_order = 10");
    assert!(e < 1e-6, "{e:e} ({name})");
}

fn loads(car: &Car, road: &str) -> Result<Study, String> {
    Study::from_toml(&study_text(car, road), "t.toml").map_err(|e| e.to_string())
}

/// Where the road's warp is a random walk the study is refused at load,
/// naming the cause and the remedies; a cut-off, identical tracks or (with
/// the delay) equal tracks make it finite.
#[test]
fn infinite_warp_variance_is_refused_and_its_remedies_make_it_finite() {
    let car = paper(); // t_f = 1.49 m, t_r = 1.48 m
    for keys in [
        "",
        "wheelbase_delay = false",
        "waviness = 2.3\nwheelbase_delay = false",
    ] {
        let err = loads(&car, &iso_c(30.0, keys)).unwrap_err();
        for word in ["warp", "infinite variance", "road.cutoff", "identical"] {
            assert!(err.contains(word), "{keys:?}: {err}");
        }
    }
    let mut equal = paper();
    equal.tr = equal.tf;
    for (c, keys) in [
        (&car, "cutoff = 0.01"),
        (&car, "cutoff = 0.01\nwheelbase_delay = false"),
        (&car, "tracks = \"identical\""),
        (&car, "tracks = \"identical\"\nwheelbase_delay = false"),
        (&equal, ""),
    ] {
        let study = loads(c, &iso_c(30.0, keys)).unwrap_or_else(|e| panic!("{keys:?}: {e}"));
        let o = study.base.evaluate();
        let o = o.outputs().unwrap_or_else(|| panic!("{keys:?}: {o:?}"));
        let travel = o.get("travel_rms").unwrap();
        assert!(
            travel.is_finite() && travel > 1e-4 && travel < 0.1,
            "{keys:?}: {travel}"
        );
    }
    // Equal tracks without the delay: every wheel its own track again.
    assert!(loads(&equal, &iso_c(30.0, "wheelbase_delay = false")).is_err());
    // A grid point that loses the cut-off is reported, not evaluated.
    let study = loads(&car, &iso_c(30.0, "cutoff = 0.01")).unwrap();
    match study.base.with("road.cutoff", 0.0) {
        Err(why) => assert!(why.to_string().contains("warp"), "{why}"),
        Ok(d) => panic!("{:?}", d.evaluate()),
    }
}

/// The decoupling limit: with I_θ = M a b, I_φ = M t²/4, equal tracks, no
/// anti-roll bars, identical tracks and no delay, every corner is the
/// quarter car with its share of the body mass (to 1e-10).
#[test]
fn the_decoupled_full_car_is_four_quarter_cars() {
    let mut car = paper();
    car.tr = car.tf;
    car.ip = car.m * car.a * car.b;
    car.ir = car.m * car.tf * car.tf / 4.0;
    car.ct = 120.0;
    car.cpf = 250.0;
    car.front = [209.6, 1.5, 25.0, 400.0];
    car.rear = [150.0, 0.5, 60.0, 900.0];
    let keys = "tracks = \"identical\"\nwheelbase_delay = false";
    let o = evaluate(&car, &iso_c(30.0, keys));
    for (c, name) in CORNERS.iter().enumerate() {
        let rear = c >= 2;
        let quarter = corner_quarter_text(&car, rear, &iso_c(30.0, ""));
        let q = Study::from_toml(&quarter, "q.toml")
            .unwrap()
            .base
            .evaluate_reference();
        let q = q.outputs().unwrap();
        for col in [
            "a_rms",
            "tire_defl_rms",
            "tire_load_ratio",
            "travel_rms",
            "rel_vel_rms",
            "force_rms",
            "power_mean",
            "power_rms",
            "life_hours",
        ] {
            let got = o.get(&format!("{col}_{name}")).unwrap();
            let want = q.get(col).unwrap();
            close(&format!("{col}_{name}"), got, want, want.abs(), 1e-10);
        }
    }
}

/// The power identity: with c_t = 0, no delay and identical tracks, the
/// mean power the actuators absorb (r_c = 0, no skyhook, no passive
/// damping: all of it harvested) is Σ k_t q/2, q = 2π² G_q(n0) n0² V,
/// whatever the masses, springs, bars and actuators (to 1e-10).
#[test]
fn harvested_power_is_the_tire_power_input() {
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = |lo: f64, hi: f64| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        lo + (hi - lo) * (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..12 {
        let car = Car {
            m: uniform(600.0, 2500.0),
            ip: uniform(800.0, 4000.0),
            ir: uniform(200.0, 900.0),
            a: uniform(0.8, 1.8),
            b: uniform(0.8, 1.8),
            tf: uniform(1.2, 1.8),
            tr: uniform(1.2, 1.8),
            mwf: uniform(15.0, 60.0),
            mwr: uniform(15.0, 60.0),
            ksf: uniform(8e3, 6e4),
            ksr: uniform(8e3, 6e4),
            ktf: uniform(8e4, 4e5),
            ktr: uniform(8e4, 4e5),
            arbf: uniform(0.0, 3e4),
            arbr: uniform(0.0, 3e4),
            front: [uniform(50.0, 300.0), 0.0, uniform(2.0, 300.0), 0.0],
            rear: [uniform(50.0, 300.0), 0.0, uniform(2.0, 300.0), 0.0],
            seat: [uniform(-1.0, 1.0), uniform(-0.5, 0.5)],
            ..paper()
        };
        let speed = uniform(5.0, 40.0);
        let o = evaluate(
            &car,
            &iso_c(speed, "tracks = \"identical\"\nwheelbase_delay = false"),
        );
        let q = 2.0 * PI * PI * 256e-6 * 0.01 * speed;
        let want = (car.ktf + car.ktr) * q;
        close(
            "power_mean",
            o.get("power_mean").unwrap(),
            want,
            want,
            1e-10,
        );
    }
}

/// The dense Lyapunov solves of the augmented systems (14 to 60 states:
/// no road states and no Wk up to independent tracks with the delay at
/// order 20 and Wk) leave relative residuals at rounding level.
#[test]
fn lyapunov_residuals_at_the_new_sizes() {
    use regenopt::covariance::lyapunov::{relative_residual, solve_lyapunov};
    let mut car = loaded();
    car.tr = car.tf;
    let mut sizes = Vec::new();
    for (keys, weighted) in [
        ("tracks = \"identical\"\nwheelbase_delay = false", false),
        ("tracks = \"identical\"\nwheelbase_delay = false", true),
        ("pade_order = 6", true),
        ("pade_order = 20", true),
    ] {
        let study = Study::from_toml(&study_text(&car, &iso_c(30.0, keys)), "t.toml").unwrap();
        let d = study.base;
        let wheels = d.vehicle().wheels().unwrap();
        let sys = d.vehicle().state_space(d.actuator());
        let road = d.road().random_road().unwrap();
        let aug = regenopt::model::wheels::augmented(&wheels, &sys, &road, weighted);
        let q = &aug.g * aug.g.transpose();
        let p = solve_lyapunov(aug.a.as_ref(), q.as_ref()).unwrap();
        let r = relative_residual(aug.a.as_ref(), p.as_ref(), q.as_ref());
        sizes.push(aug.a.nrows());
        assert!(r < 1e-13, "{} states: residual {r:e}", aug.a.nrows());
    }
    assert_eq!(sizes, [14, 22, 34, 62]);
}

/// Band-limited outputs (`regenopt schedule`'s) of the full car on every
/// track model: the independent tracks' and axles' spectra add
/// (`Vehicle::random_inputs` per process, the exact delay e^{−jωτ}), against
/// adaptive quadrature of the exact cross-spectral matrix over the band.
#[test]
fn band_limited_outputs_match_quadrature_on_every_track_model() {
    let car = loaded();
    let cases = [
        ("independent", true, "wheelbase_delay = true"),
        (
            "identical",
            true,
            "tracks = \"identical\"\nwheelbase_delay = true",
        ),
        ("independent", false, "wheelbase_delay = false"),
        (
            "identical",
            false,
            "tracks = \"identical\"\nwheelbase_delay = false",
        ),
    ];
    for (tracks, delay, keys) in cases {
        for band in [[0.5, 20.0], [2.0, 8.0]] {
            let speed = 20.0;
            // A cut-off: the loaded car's unequal tracks make the warp
            // non-stationary otherwise, and the design is refused.
            let road = ref_road(&car, speed, 2.5, 0.01, tracks, delay);
            let m = random_moments_in(&reference(&car), &road, 1e-11, band);
            let text = study_text(
                &car,
                &iso_c(speed, &format!("waviness = 2.5\ncutoff = 0.01\n{keys}")),
            );
            let study = Study::from_toml(&text, "t.toml").expect("study loads");
            let o = match regenopt::bandlimited::band_response(&study.base, band, true) {
                Evaluation::Stable(o) => o,
                other => panic!("{tracks}, delay {delay}: {other:?}"),
            };
            // 1e-7: on identical tracks the roll is not excited, and its
            // rms (relative to the body's acceleration) is the square root
            // of rounding residue, about 2e-8, in both quadratures.
            let (e, name) = worst(&random_pairs(&o, &m));
            assert!(
                e < 1e-7,
                "{tracks}, delay {delay}, band {band:?} Hz: {e:e} ({name})"
            );
        }
    }
}

/// The per-thread dense route (road realisations kept by road and wheels
/// in the evaluator) changes no bit: one evaluator over designs whose
/// road, wheel geometry and actuator change from point to point (more
/// roads than it keeps, so realisations are also dropped and remade)
/// gives every output that a fresh evaluation of each point gives, on
/// the delayed, identical-track, fitted and deficit roads, and on the
/// half car.
#[test]
fn kept_road_realisations_change_no_bit() {
    use regenopt::response::{EvalOptions, Evaluator};
    let mut car = loaded();
    car.tr = car.tf;
    let roads = [
        iso_c(30.0, ""),
        iso_c(25.0, "tracks = \"identical\"\nwaviness = 2.1"),
        iso_c(20.0, "waviness = 2.3\ncutoff = 0.01\npade_order = 4"),
        iso_c(30.0, "wheelbase_delay = false\ntracks = \"identical\""),
    ];
    let mut designs = Vec::new();
    for road in &roads {
        let base = Study::from_toml(&study_text(&car, road), "t.toml")
            .unwrap()
            .base;
        for k in 0..20 {
            // Keys change (speed, wheelbase) every third point; between,
            // only the actuator does, so the kept realisation is reloaded
            // with another design's vehicle rows.
            let key = k / 3;
            let d = base
                .with("road.speed", 20.0 + key as f64)
                .unwrap()
                .with("vehicle.front_distance", 1.0 + 0.01 * (key % 3) as f64)
                .unwrap()
                .with("actuator.front.load_resistance", 5.0 + 7.0 * k as f64)
                .unwrap();
            designs.push(d);
        }
    }
    let half = regenopt::bench::wheel_cases()[1].design;
    designs.extend((0..5).map(|k| half.with("road.speed", 20.0 + k as f64).unwrap()));
    let bits = |e: &Evaluation| match e {
        Evaluation::Stable(o) => o.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        other => panic!("not stable: {other:?}"),
    };
    for weighted in [false, true] {
        let options = EvalOptions {
            weighted_acceleration: weighted,
        };
        let mut ev = Evaluator::with_options(options);
        // Twice over: 4 x 7 + 5 keys, more than the 16 kept, so the second
        // pass meets dropped and remade keys too.
        for d in designs.iter().chain(&designs) {
            let kept = d.evaluate_with(&mut ev);
            let fresh = d.evaluate_with(&mut Evaluator::with_options(options));
            assert_eq!(bits(&kept), bits(&fresh), "{d:?}");
        }
    }
}
