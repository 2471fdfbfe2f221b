//! Design points evaluated in pairs (`Design::evaluate_pair_with`, as the
//! sweep engine evaluates a grid) give the results of each point evaluated
//! alone, bit for bit: the pair's road-filter cascades run side by side, and
//! every other step is each point's own.
//!
//! Random quarter cars over the domain a study grid reaches (stiff and
//! nearly locked suspensions included, so that some points take the
//! cross-checked route or are withheld), on fitted roads of several
//! wavinesses with and without a cut-off, on white roads, and in pairs
//! whose two roads differ; with and without Wk, and with the lift-off
//! column deferred and finished over the block as the engine does.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use regenopt::bench::paper_design;
use regenopt::design::Design;
use regenopt::response::{finish_all, EvalOptions, Evaluation, Evaluator};

fn log_uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    lo * (hi / lo).powf(rng.random::<f64>())
}

/// `base` with its suspension and actuator drawn at random (each parameter
/// set to zero with probability ¼ where zero is physical), at road speed
/// `speed` (m/s).
fn random_point(rng: &mut StdRng, base: &Design, speed: f64) -> Design {
    let ranges = [
        ("vehicle.sprung_mass", 150.0, 600.0, false),
        ("vehicle.unsprung_mass", 15.0, 80.0, false),
        ("vehicle.suspension_stiffness", 5e3, 5e4, false),
        ("vehicle.tire_stiffness", 8e4, 4e5, false),
        ("vehicle.tire_damping", 10.0, 500.0, true),
        ("vehicle.passive_damping", 1.0, 5e4, true),
        ("actuator.motor_constant", 20.0, 400.0, false),
        ("actuator.load_resistance", 1e-3, 1e5, false),
        ("actuator.skyhook_gain", 10.0, 2e5, true),
    ];
    let mut d = *base;
    for (key, lo, hi, may_vanish) in ranges {
        let value = if may_vanish && rng.random::<f64>() < 0.25 {
            0.0
        } else {
            log_uniform(rng, lo, hi)
        };
        d = d.with(key, value).expect("a physical value");
    }
    d.with("road.speed", speed).expect("a physical speed")
}

/// The evaluation's every value and verdict, to compare bit for bit
/// (`Debug` prints each f64 in its shortest exact form; NaN equals NaN).
fn bits(e: &Evaluation) -> String {
    format!("{e:?}")
}

#[test]
fn pairs_give_the_single_points_bits() {
    let mut rng = StdRng::seed_from_u64(15);
    let mut verdicts = [0usize; 4];
    let bases: Vec<Design> = [2.1, 2.5, 1.8, 2.0]
        .into_iter()
        .map(paper_design)
        .chain([paper_design(2.1).with("road.cutoff", 0.02).unwrap()])
        .collect();
    for weighted in [true, false] {
        let options = EvalOptions {
            weighted_acceleration: weighted,
        };
        for (b, base) in bases.iter().enumerate() {
            let (mut alone, mut paired) = (
                Evaluator::with_options(options),
                Evaluator::with_options(options).deferring_liftoff(),
            );
            let mut want = Vec::new();
            let mut got = Vec::new();
            for i in 0..120 {
                // Every fourth pair on the same road at two speeds (evaluated
                // one after the other); the rest at one speed.
                let speed = log_uniform(&mut rng, 5.0, 60.0);
                let other = if i % 4 == 0 { 0.5 * speed } else { speed };
                let first = random_point(&mut rng, base, speed);
                let second = random_point(&mut rng, base, other);
                want.push(first.evaluate_with(&mut alone));
                want.push(second.evaluate_with(&mut alone));
                got.extend(Design::evaluate_pair_with([&first, &second], &mut paired));
            }
            finish_all(&mut got);
            for (k, (w, g)) in want.iter().zip(&got).enumerate() {
                assert_eq!(bits(g), bits(w), "base {b}, Wk {weighted}, point {k}");
                verdicts[match w {
                    Evaluation::Stable(_) => 0,
                    Evaluation::Unstable => 1,
                    Evaluation::Invalid(_) => 2,
                    Evaluation::IllConditioned(_) => 3,
                }] += 1;
            }
        }
    }
    // Stable points dominate; the domain's edges reach the other verdicts.
    println!("stable, unstable, invalid, ill-conditioned: {verdicts:?}");
    assert!(verdicts[0] > 1500, "{verdicts:?}");
    assert!(verdicts[1] + verdicts[3] > 0, "{verdicts:?}");
}
