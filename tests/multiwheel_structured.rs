//! The multi-wheel models' structured route (left/right blocks, each
//! solved with its road precomputed; `model::wheels::modal`) against the
//! general dense route (one Lyapunov solve of the whole augmented system,
//! `Design::evaluate_reference`) over the parameter domain: every output
//! column to 1e-10 relative.

mod full_car;

use full_car::{iso_c, study_text, Car};
use regenopt::design::Design;
use regenopt::response::{EvalOptions, Evaluation, Evaluator};
use regenopt::study::Study;

/// Relative agreement asserted (and the scale below which an output is
/// compared absolutely: travel and loads are O(1e-3..1)).
const TOLERANCE: f64 = 1e-10;

fn outputs(e: Evaluation) -> regenopt::response::Outputs {
    match e {
        Evaluation::Stable(o) => o,
        other => panic!("not stable: {other:?}"),
    }
}

/// The worst relative difference of any column, with and without Wk,
/// and its name.
fn worst_difference(d: &Design) -> (f64, String) {
    let mut worst = (0.0f64, String::new());
    let mut differs = false;
    for weighted in [true, false] {
        let options = EvalOptions {
            weighted_acceleration: weighted,
        };
        let fast = outputs(d.evaluate_with(&mut Evaluator::with_options(options)));
        let dense = outputs(d.evaluate_with(&mut Evaluator::dense_reference(options)));
        differs |= fast
            .values()
            .iter()
            .zip(dense.values())
            .any(|(x, y)| x.to_bits() != y.to_bits());
        let w = worst_between(&fast, &dense);
        if w.0 > worst.0 || w.0.is_nan() {
            worst = w;
        }
    }
    // With Wk the routes' arithmetic differs (the dense route solves Wk's
    // states with the vehicle's): equal bits in every column, with and
    // without it, would mean the structured route was not taken. (Without
    // Wk and road states, on the half car, both solve the same equation
    // with the same solver.)
    assert!(differs, "the structured route was not taken");
    worst
}

/// The worst relative difference between two evaluations.
fn worst_between(
    fast: &regenopt::response::Outputs,
    dense: &regenopt::response::Outputs,
) -> (f64, String) {
    let mut worst = (0.0f64, String::new());
    for ((c, x), y) in fast.columns().iter().zip(fast.values()).zip(dense.values()) {
        if x.is_nan() && y.is_nan() {
            continue;
        }
        // On identical tracks the antisymmetric block is not excited: the
        // structured route's roll is exactly zero, the dense route's its
        // round-off (√ of a variance at ~1e-11 of the pitch's: up to
        // 1e-5 of the pitch acceleration).
        if *x == 0.0 && c.name == "roll_acc_rms" {
            let pitch = fast.get("pitch_acc_rms").expect("pitch");
            assert!(y.abs() < 1e-4 * pitch, "dense roll {y:e}, pitch {pitch:e}");
            continue;
        }
        let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
        if rel > worst.0 || rel.is_nan() {
            worst = (rel, format!("{} fast {x:e} dense {y:e}", c.name));
        }
    }
    worst
}

/// A seeded sequence in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Log-uniform in [lo, hi].
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.next() * (hi / lo).ln()).exp()
    }

    /// Zero with probability `none`, else log-uniform in [lo, hi].
    fn maybe(&mut self, none: f64, lo: f64, hi: f64) -> f64 {
        if self.next() < none {
            0.0
        } else {
            self.log(lo, hi)
        }
    }
}

/// A random full car: masses, inertias, geometry, springs, dampers,
/// anti-roll bars, actuators with coil resistance and skyhook, seat.
fn random_car(rng: &mut Lcg) -> Car {
    Car {
        m: rng.log(600.0, 2500.0),
        ip: rng.log(800.0, 4000.0),
        ir: rng.log(200.0, 900.0),
        a: rng.log(0.8, 1.6),
        b: rng.log(0.8, 1.8),
        tf: rng.log(1.3, 1.7),
        tr: rng.log(1.3, 1.7),
        mwf: rng.log(20.0, 60.0),
        mwr: rng.log(20.0, 60.0),
        ksf: rng.log(8e3, 6e4),
        ksr: rng.log(8e3, 6e4),
        ktf: rng.log(8e4, 4e5),
        ktr: rng.log(8e4, 4e5),
        ct: rng.maybe(0.5, 10.0, 500.0),
        cpf: rng.maybe(0.3, 50.0, 3000.0),
        cpr: rng.log(50.0, 3000.0),
        arbf: rng.maybe(0.3, 1e3, 3e4),
        arbr: rng.maybe(0.5, 1e3, 3e4),
        front: [
            rng.log(50.0, 400.0),
            rng.log(0.1, 5.0),
            rng.log(2.0, 500.0),
            rng.log(1.0, 3000.0),
        ],
        rear: [
            rng.log(50.0, 400.0),
            rng.log(0.1, 5.0),
            rng.log(2.0, 500.0),
            0.0,
        ],
        seat: [rng.next() - 0.5, rng.next() - 0.5],
    }
}

fn design(car: &Car, road: &str) -> Design {
    Study::from_toml(&study_text(car, road), "t.toml")
        .unwrap_or_else(|e| panic!("{e}\n{road}"))
        .base
}

/// Every w = 2 road model the structured route takes: identical and
/// independent tracks, with and without the wheelbase delay (Padé orders
/// 2 to 8), white road velocity or first-order tracks with a cut-off; the
/// equal-track requirement of the delayed independent tracks without a
/// cut-off is met by making them equal (the bool). And fitted (w ≠ 2)
/// tracks without a cut-off, whose fit's low-frequency deficit enters as
/// its quasi-static term (both routes add it).
fn roads() -> Vec<(String, bool)> {
    vec![
        (
            iso_c(30.0, "tracks = \"identical\"\nwheelbase_delay = false"),
            false,
        ),
        (iso_c(30.0, "tracks = \"identical\""), false),
        (iso_c(15.0, "tracks = \"identical\"\npade_order = 8"), false),
        (iso_c(30.0, ""), true),
        (iso_c(22.0, "pade_order = 2"), true),
        (iso_c(30.0, "wheelbase_delay = false\ncutoff = 0.01"), false),
        (iso_c(18.0, "cutoff = 0.05\npade_order = 5"), false),
        (iso_c(30.0, "tracks = \"identical\"\nwaviness = 2.1"), false),
        (
            iso_c(
                30.0,
                "tracks = \"identical\"\nwaviness = 2.5\nwheelbase_delay = false",
            ),
            false,
        ),
        (iso_c(24.0, "waviness = 2.3"), true),
    ]
}

/// Fitted (w ≠ 2) tracks with a cut-off: with the delay the dense
/// route itself is accurate only to a few 1e-6 (against a brute-force
/// Kronecker solve of the same augmented system, the structured route was
/// within 1e-8 where the dense one was 2.8e-6 off), so the two are held
/// to 1e-4 of each other.
fn fitted_roads() -> Vec<String> {
    vec![
        iso_c(25.0, "cutoff = 0.02\nwaviness = 2.4"),
        iso_c(
            30.0,
            "cutoff = 0.01\ntracks = \"identical\"\nwaviness = 1.8",
        ),
        iso_c(
            30.0,
            "cutoff = 0.01\nwaviness = 2.2\nwheelbase_delay = false",
        ),
    ]
}

#[test]
fn full_car_structured_route_equals_the_dense_route() {
    let mut rng = Lcg(20261218);
    let mut worst = (0.0f64, String::new());
    for (road, equal_tracks) in roads() {
        for _ in 0..6 {
            let mut car = random_car(&mut rng);
            if equal_tracks {
                car.tr = car.tf;
            }
            let (w, name) = worst_difference(&design(&car, &road));
            if w > worst.0 {
                worst = (w, format!("{name} on\n{road}\n{car:?}"));
            }
        }
    }
    eprintln!("worst relative difference {:e}: {}", worst.0, worst.1);
    assert!(worst.0 <= TOLERANCE, "{:e}: {}", worst.0, worst.1);
}

#[test]
fn fitted_roads_agree_to_the_dense_routes_own_accuracy() {
    let mut rng = Lcg(7);
    for road in fitted_roads() {
        for _ in 0..4 {
            let car = random_car(&mut rng);
            let (w, name) = worst_difference(&design(&car, &road));
            assert!(w <= 1e-4, "{w:e}: {name} on\n{road}\n{car:?}");
        }
    }
}

/// The half car is one block of its own (no mirror split): the same
/// agreement, with the delay (its automatic Padé order over 10–32 m/s)
/// and without it, with skyhook.
#[test]
fn half_car_structured_route_equals_the_dense_route() {
    let delayed = regenopt::bench::wheel_cases()[1].design;
    let text = "name = \"h\"\n[vehicle]\nmodel = \"half-4dof\"\nbody_mass = 1120.0\ninertia = 1720.0\nfront_distance = 1.056\nrear_distance = 1.584\nfront_unsprung_mass = 30.0\nrear_unsprung_mass = 28.0\nfront_suspension_stiffness = 16000.0\nrear_suspension_stiffness = 20000.0\nfront_tire_stiffness = 128000.0\nrear_tire_stiffness = 140000.0\ntire_damping = 80.0\nfront_passive_damping = 300.0\n[actuator]\nmotor_constant = 209.6\ncoil_resistance = 0.7\nload_resistance = 35.0\n[outputs]\nseat = [0.4, 0.0]\n[road]\nkind = \"iso8608\"\nclass = \"C\"\nspeed = 20.0\nwheelbase_delay = false\n";
    let undelayed = Study::from_toml(text, "h.toml")
        .expect("half car loads")
        .base;
    let mut rng = Lcg(11);
    for base in [delayed, undelayed] {
        for k in 0..12 {
            let d = base
                .with("actuator.load_resistance", rng.log(1.0, 300.0))
                .unwrap()
                .with("actuator.skyhook_gain", rng.log(1.0, 3000.0))
                .unwrap()
                .with("road.speed", 10.0 + 2.0 * k as f64)
                .unwrap();
            let (w, name) = worst_difference(&d);
            assert!(w <= TOLERANCE, "{w:e}: {name}");
        }
    }
}
