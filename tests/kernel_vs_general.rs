//! The structured per-point kernel (what `regenopt run` uses) against the
//! general route: one dense Lyapunov solve of the whole augmented system
//! (the certified sign iteration, else Bartels–Stewart), over the whole
//! domain a study grid can reach. The two share no code beyond the system
//! matrices. (With Bartels–Stewart alone, the fitted roads agreed only to
//! 1.5e-9 at worst; on this path they agree to about 2e-13.)

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::road::FilterFit;
use regenopt::Evaluation;

fn log_uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    (rng.random::<f64>() * (hi / lo).ln()).exp() * lo
}

/// A random design in the domain studies sweep: electrical damping
/// 100–40 000 N s/m (R derived from it), passive up to 5 000, skyhook up to 5 000.
fn random_design(rng: &mut StdRng, waviness: f64, cutoff: f64) -> Design {
    let motor_constant = log_uniform(rng, 20.0, 400.0);
    let damping_multiplier = log_uniform(rng, 0.2, 5.0);
    let coil_resistance = if rng.random::<bool>() {
        0.0
    } else {
        log_uniform(rng, 0.01, 2.0)
    };
    let c_e = log_uniform(rng, 100.0, 40_000.0);
    let load_resistance =
        (damping_multiplier * motor_constant * motor_constant / c_e - coil_resistance).max(0.01);
    Design::new(
        QuarterCar {
            sprung_mass: log_uniform(rng, 150.0, 600.0),
            unsprung_mass: log_uniform(rng, 15.0, 80.0),
            suspension_stiffness: log_uniform(rng, 5e3, 5e4),
            tire_stiffness: log_uniform(rng, 8e4, 4e5),
            tire_damping: if rng.random::<bool>() {
                0.0
            } else {
                log_uniform(rng, 10.0, 500.0)
            },
            passive_damping: if rng.random::<bool>() {
                0.0
            } else {
                log_uniform(rng, 100.0, 5000.0)
            },
        },
        Actuator {
            motor_constant,
            coil_resistance,
            load_resistance,
            skyhook_gain: if rng.random::<bool>() {
                0.0
            } else {
                log_uniform(rng, 10.0, 5000.0)
            },
            damping_multiplier,
            ..Actuator::default()
        },
        RoadSpec::Random {
            level: RoadLevel::GqN0(log_uniform(rng, 16e-6, 4096e-6)),
            waviness,
            speed: log_uniform(rng, 5.0, 60.0),
            cutoff,
            fit: FilterFit::default(),
        },
    )
    .unwrap()
}

fn compare(d: &Design, tol: f64) -> f64 {
    let fast = d.evaluate();
    let reference = d.evaluate_reference();
    match (&fast, &reference) {
        (Evaluation::Stable(f), Evaluation::Stable(r)) => {
            let mut worst: f64 = 0.0;
            for (k, (a, b)) in f.values().iter().zip(r.values()).enumerate() {
                let err = (a - b).abs() / b.abs().max(1e-300);
                assert!(
                    err <= tol,
                    "{}: kernel {a:e} vs general {b:e} (rel {err:e}) for {d:?}",
                    f.columns()[k].name
                );
                worst = worst.max(err);
            }
            worst
        }
        _ => panic!("kernel {fast:?} vs general {reference:?} for {d:?}"),
    }
}

#[test]
fn white_road_kernel_matches_general_solver() {
    let mut rng = StdRng::seed_from_u64(11);
    let worst = (0..400)
        .map(|_| compare(&random_design(&mut rng, 2.0, 0.0), 1e-11))
        .fold(0.0, f64::max);
    println!("white road: worst relative difference {worst:.2e}");
}

#[test]
fn fitted_and_cutoff_roads_kernel_matches_general_solver() {
    let mut rng = StdRng::seed_from_u64(12);
    let mut worst: f64 = 0.0;
    for (w, nc) in [(2.1, 0.0), (2.5, 0.0), (1.8, 0.0), (2.0, 0.01), (2.1, 0.02)] {
        for _ in 0..40 {
            worst = worst.max(compare(&random_design(&mut rng, w, nc), 1e-11));
        }
    }
    println!("fitted roads: worst relative difference {worst:.2e}");
}

#[test]
fn extreme_damping_sweep_kernel_matches_general_solver() {
    // Passive damping 200–40 000 N s/m: the range where an unbalanced solve lost digits.
    let mut rng = StdRng::seed_from_u64(13);
    let mut d = random_design(&mut rng, 2.0, 0.0);
    d = d.with_vehicle(QuarterCar::paper()).unwrap();
    d = d.with("actuator.skyhook_gain", 0.0).unwrap();
    for i in 0..=40 {
        d = d
            .with(
                "vehicle.passive_damping",
                200.0 * 200f64.powf(i as f64 / 40.0),
            )
            .unwrap();
        compare(&d, 1e-11);
    }
}

#[test]
fn stability_verdicts_agree() {
    // No damping at all: marginally stable (undamped modes) -> unstable verdict from both.
    let mut rng = StdRng::seed_from_u64(14);
    let mut d = random_design(&mut rng, 2.0, 0.0);
    d = d.with("vehicle.passive_damping", 0.0).unwrap();
    d = d.with("vehicle.tire_damping", 0.0).unwrap();
    d = d.with("actuator.skyhook_gain", 0.0).unwrap();
    d = d.with("actuator.damping_multiplier", 0.0).unwrap();
    assert_eq!(d.evaluate(), Evaluation::Unstable);
    assert_eq!(d.evaluate_reference(), Evaluation::Unstable);
    for w in [2.0, 2.1] {
        d = d.with("road.waviness", w).unwrap();
        assert_eq!(d.evaluate(), Evaluation::Unstable);
        assert_eq!(d.evaluate_reference(), Evaluation::Unstable);
    }
}

#[test]
fn routh_hurwitz_agrees_with_schur_eigenvalues_on_random_matrices() {
    use regenopt::covariance::lyapunov::spectral_abscissa;
    use regenopt::covariance::structured::is_hurwitz;
    let mut rng = StdRng::seed_from_u64(15);
    let (mut poly, mut tmp) = (Vec::new(), Vec::new());
    let mut decided = [0usize; 2];
    for trial in 0..4000 {
        let n = [2, 3, 4, 4, 5, 6][trial % 6];
        let scale = 10f64.powf(rng.random_range(-3.0..3.0));
        let a: Vec<f64> = (0..n * n)
            .map(|_| rng.random_range(-1.0..1.0) * scale)
            .collect();
        let m = faer::Mat::from_fn(n, n, |i, j| a[i * n + j]);
        let abscissa = spectral_abscissa(m.as_ref()).unwrap();
        if abscissa.abs() < 1e-6 * scale {
            continue; // too close to marginal for either verdict to be meaningful
        }
        let verdict = is_hurwitz(&a, n, &mut poly, &mut tmp);
        assert_eq!(
            verdict,
            abscissa < 0.0,
            "n = {n}, abscissa {abscissa:e}, A = {a:?}"
        );
        decided[verdict as usize] += 1;
    }
    assert!(
        decided[0] > 100 && decided[1] > 100,
        "both verdicts exercised: {decided:?}"
    );
}
