//! Four design points through the kernel's lanes (`Design::evaluate_lanes`,
//! what the sweep engine runs) are each of them alone
//! (`Design::evaluate_with`) bit for bit: every output value, and the same
//! verdict and message where a point is unstable or ill-conditioned. Over
//! random quarter cars far beyond the paper's (masses, springs, tire,
//! resistance from nearly locked to nearly open, skyhook, no damping at
//! all), on white and fitted roads with and without Wk, with groups whose
//! roads differ (the one-by-one fallback) and harmonic roads among them.

use regenopt::bench::{cases, paper_design};
use regenopt::design::{Design, RoadSpec};
use regenopt::lanes::LANES;
use regenopt::response::{Evaluation, Evaluator};
use regenopt::road::{HarmonicMode, HarmonicRoad};

struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        lo * (hi / lo).powf(self.unit())
    }
}

/// A random quarter car on `base`'s road.
fn random_design(base: &Design, g: &mut Lcg) -> Design {
    let mut d = *base;
    let set = |d: &mut Design, key: &str, v: f64| *d = d.with(key, v).unwrap();
    set(&mut d, "vehicle.sprung_mass", g.log(80.0, 1500.0));
    set(&mut d, "vehicle.unsprung_mass", g.log(8.0, 150.0));
    set(&mut d, "vehicle.suspension_stiffness", g.log(2e3, 2e5));
    set(&mut d, "vehicle.tire_stiffness", g.log(2e4, 2e6));
    set(&mut d, "actuator.load_resistance", g.log(1e-3, 1e5));
    let sky = if g.unit() < 0.4 { 0.0 } else { g.log(1.0, 1e6) };
    set(&mut d, "actuator.skyhook_gain", sky);
    if g.unit() < 0.1 {
        // No damping at all, or none but the skyhook's.
        set(&mut d, "actuator.damping_multiplier", 0.0);
    }
    d
}

/// Kind, message and every value's bits.
fn fingerprint(e: &Evaluation) -> (String, Vec<u64>) {
    match e {
        Evaluation::Stable(o) => (
            "stable".into(),
            o.values().iter().map(|v| v.to_bits()).collect(),
        ),
        other => (format!("{other:?}"), Vec::new()),
    }
}

#[test]
fn four_designs_at_once_are_each_alone_bit_for_bit() {
    let mut g = Lcg(2026);
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for case in cases() {
        let mut lanes = Evaluator::with_options(case.options);
        let mut alone = Evaluator::with_options(case.options);
        for group in 0..600 {
            let mut designs: [Design; LANES] =
                std::array::from_fn(|_| random_design(&case.design, &mut g));
            match group % 10 {
                // One lane on another road, or on a harmonic one.
                7 => designs[2] = designs[2].with("road.speed", 12.0).unwrap(),
                9 => designs[1] = paper_design_harmonic(),
                _ => {}
            }
            let together = Design::evaluate_lanes(&designs, &mut lanes);
            for (d, e) in designs.iter().zip(&together) {
                let reference = d.evaluate_with(&mut alone);
                assert_eq!(
                    fingerprint(e),
                    fingerprint(&reference),
                    "{}: {d:?}",
                    case.name
                );
                let kind = fingerprint(e).0;
                let kind = kind.split('(').next().unwrap_or("").to_string();
                *kinds.entry(kind).or_default() += 1;
            }
        }
    }
    println!("{kinds:?}");
    assert!(
        kinds["stable"] > 5000 && kinds["Unstable"] > 100,
        "{kinds:?}"
    );
}

/// The paper's car on a harmonic road (not a random one: never in lanes).
fn paper_design_harmonic() -> Design {
    let road = RoadSpec::Harmonic(HarmonicRoad {
        amplitude: 0.01,
        frequency: 1.3,
        mode: HarmonicMode::default(),
    });
    paper_design(2.0).with_road(road).unwrap()
}
