//! Every random-road output against adaptive quadrature of the exact road
//! PSD (DESIGN.md §3.2), with the reference in tests/support: a direct 2-DOF
//! frequency response in physical coordinates, ISO 2631-1 Wk from its
//! section formulas, and G7K15 adaptive integration in ln f over
//! 1e-12 … 1e14 Hz with power-law tail corrections.
//!
//! Tolerances: 1e-6 relative for rational roads (w = 2), 1e-4 for the
//! fitted (w ≠ 2) shaping filters. Run with `--nocapture` for the tables.

mod support;

use regenopt::actuator::Actuator;
use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::model::quarter::QuarterCar;
use regenopt::road::FilterFit;
use regenopt::Evaluation;
use support::{lib_values, rel, Car, RefRoad, StepConvention, NAMES};

const RATIONAL_TOL: f64 = 1e-6;
const FITTED_TOL: f64 = 1e-4;
const CLASS_C: f64 = 256e-6;

#[derive(Debug, Clone, Copy)]
enum Level {
    Gq(f64),
    Csp(f64),
}

#[derive(Debug, Clone, Copy)]
struct Case {
    name: &'static str,
    vehicle: QuarterCar,
    actuator: Actuator,
    level: Level,
    w: f64,
    speed: f64,
    cutoff: f64,
    fit: FilterFit,
}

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

fn case(name: &'static str, level: Level, w: f64, speed: f64, cutoff: f64) -> Case {
    Case {
        name,
        vehicle: QuarterCar::paper(),
        actuator: paper_actuator(),
        level,
        w,
        speed,
        cutoff,
        fit: FilterFit::default(),
    }
}

impl Case {
    fn with(mut self, f: impl FnOnce(&mut QuarterCar, &mut Actuator)) -> Case {
        f(&mut self.vehicle, &mut self.actuator);
        self
    }

    fn design(&self) -> Design {
        Design::new(
            self.vehicle,
            self.actuator,
            RoadSpec::Random {
                level: match self.level {
                    Level::Gq(g) => RoadLevel::GqN0(g),
                    Level::Csp(c) => RoadLevel::PowerLaw(c),
                },
                waviness: self.w,
                speed: self.speed,
                cutoff: self.cutoff,
                fit: self.fit,
            },
        )
        .unwrap()
    }

    fn road(&self) -> RefRoad {
        match self.level {
            Level::Gq(g) => RefRoad::iso(g, self.w, self.speed, self.cutoff),
            Level::Csp(c) => RefRoad::power_law(c, self.w, self.speed, self.cutoff),
        }
    }

    fn car(&self) -> Car {
        Car::new(&self.vehicle, &self.actuator)
    }
}

/// Compares every output of every case; prints a table of relative errors
/// and returns the (case, output, library, reference, error) rows that
/// exceed `tol`.
fn compare(title: &str, cases: &[Case], tol: f64) -> Vec<String> {
    println!("\n{title} (tolerance {tol:.0e}): relative error library vs quadrature");
    print!("{:<34}", "case");
    for n in NAMES {
        print!(
            " {:>10}",
            n.trim_end_matches("_rms").trim_end_matches("_ratio")
        );
    }
    println!();
    let mut failures = Vec::new();
    for c in cases {
        let lib = match c.design().evaluate() {
            Evaluation::Stable(o) => lib_values(&o),
            other => {
                failures.push(format!("{}: not stable: {other:?}", c.name));
                continue;
            }
        };
        let reference = support::random_reference(&c.car(), &c.road());
        print!("{:<34}", c.name);
        for (k, name) in NAMES.iter().enumerate() {
            let e = rel(lib[k], reference.values[k]);
            print!(" {e:>10.2e}");
            if e.is_nan() || e > tol {
                failures.push(format!(
                    "{}: {name}: library {:.12e} reference {:.12e} rel err {e:.3e}",
                    c.name, lib[k], reference.values[k]
                ));
            }
        }
        println!();
    }
    for f in &failures {
        println!("FAIL {f}");
    }
    failures
}

fn rational_cases() -> Vec<Case> {
    let c = case("paper C30", Level::Gq(CLASS_C), 2.0, 30.0, 0.0);
    vec![
        c,
        case("paper C30 cutoff 0.01", Level::Gq(CLASS_C), 2.0, 30.0, 0.01),
        c.with(|_, a| {
            a.skyhook_gain = 1500.0;
            a.coil_resistance = 5.0;
        })
        .named("sky 1500 rc 5"),
        c.with(|v, _| {
            v.tire_damping = 50.0;
            v.passive_damping = 300.0;
        })
        .named("c2 50 cp 300"),
        case(
            "all variations cutoff V=10",
            Level::Gq(CLASS_C),
            2.0,
            10.0,
            0.01,
        )
        .with(|v, a| {
            v.tire_damping = 50.0;
            v.passive_damping = 300.0;
            a.skyhook_gain = 1500.0;
            a.coil_resistance = 5.0;
        }),
        c.with(|_, a| a.damping_multiplier = 2.5)
            .named("multiplier n=2.5"),
        case(
            "class A V=60 cutoff 0.05",
            Level::Gq(16e-6),
            2.0,
            60.0,
            0.05,
        )
        .with(|v, a| {
            v.tire_damping = 50.0;
            a.load_resistance = 5.0;
        }),
        case(
            "light damping class E V=5",
            Level::Gq(4096e-6),
            2.0,
            5.0,
            0.0,
        )
        .with(|_, a| a.load_resistance = 400.0),
        case(
            "heavy damping + sky V=20",
            Level::Gq(CLASS_C),
            2.0,
            20.0,
            0.0,
        )
        .with(|v, a| {
            v.passive_damping = 3000.0;
            a.load_resistance = 2.0;
            a.coil_resistance = 1.0;
            a.skyhook_gain = 4000.0;
        }),
        case("power-law w=2 C_sp", Level::Csp(4.8e-7), 2.0, 30.0, 0.0),
    ]
}

impl Case {
    fn named(mut self, name: &'static str) -> Case {
        self.name = name;
        self
    }
}

/// The w ≠ 2 cases the default fit must meet.
fn fitted_cases() -> Vec<Case> {
    let mut v = Vec::new();
    for &speed in &[5.0, 30.0, 60.0] {
        let (n1, n2, n3) = match speed as u32 {
            5 => ("paper N=2.1 V=5", "w=2.5 V=5", "w=1.8 V=5"),
            30 => ("paper N=2.1 V=30", "w=2.5 V=30", "w=1.8 V=30"),
            _ => ("paper N=2.1 V=60", "w=2.5 V=60", "w=1.8 V=60"),
        };
        v.push(case(n1, Level::Csp(4.8e-7), 2.1, speed, 0.0));
        v.push(case(n2, Level::Gq(CLASS_C), 2.5, speed, 0.0));
        v.push(case(n3, Level::Gq(CLASS_C), 1.8, speed, 0.0));
    }
    v.push(case(
        "paper N=2.1 V=30 cutoff 0.01",
        Level::Csp(4.8e-7),
        2.1,
        30.0,
        0.01,
    ));
    v
}

/// w ≠ 2 roads combined with the actuator/vehicle variations (beyond the
/// brief's minimum, reported separately).
fn fitted_variation_cases() -> Vec<Case> {
    let sky = |v: &mut QuarterCar, a: &mut Actuator| {
        v.tire_damping = 50.0;
        v.passive_damping = 300.0;
        a.skyhook_gain = 1500.0;
        a.coil_resistance = 5.0;
    };
    vec![
        case(
            "N=2.1 V=30 all variations",
            Level::Csp(4.8e-7),
            2.1,
            30.0,
            0.0,
        )
        .with(sky),
        case(
            "w=2.5 V=5 all variations",
            Level::Gq(CLASS_C),
            2.5,
            5.0,
            0.0,
        )
        .with(sky),
        case(
            "w=1.8 V=60 all variations",
            Level::Gq(CLASS_C),
            1.8,
            60.0,
            0.0,
        )
        .with(sky),
        case(
            "w=2.5 V=30 cutoff all var.",
            Level::Gq(CLASS_C),
            2.5,
            30.0,
            0.01,
        )
        .with(sky),
    ]
}

#[test]
fn gauss_kronrod_rule_integrates_polynomials_exactly() {
    // K15 is exact to degree 22 and G7 to degree 13 on [-1, 1].
    for deg in 0..=22u32 {
        let g = |x: f64| [x.powi(deg as i32)];
        let (k, e) = support::gk15(&g, -1.0, 1.0);
        let exact = if deg % 2 == 1 {
            0.0
        } else {
            2.0 / (deg as f64 + 1.0)
        };
        assert!((k[0] - exact).abs() < 1e-14, "K15 degree {deg}: {}", k[0]);
        if deg <= 13 {
            assert!(e[0] < 1e-14, "G7 degree {deg}: |K-G| = {}", e[0]);
        }
    }
    // Adaptive integration of a sharp peak: ∫ dx/(x² + ε²) over [-1, 1].
    let eps: f64 = 1e-3;
    let q = support::integrate(
        |x| [1.0 / (x * x + eps * eps)],
        -1.0,
        1.0,
        4,
        &[],
        1e-12,
        |v| *v,
    );
    let exact = 2.0 * (1.0 / eps).atan() / eps;
    assert!(rel(q.value[0], exact) < 1e-11, "{} vs {exact}", q.value[0]);
}

/// ISO 2631-1:1997 Table 3, column Wk: the weighting factor × 1000 at the
/// nominal centre frequency of every one-third-octave band from 0.1 to
/// 400 Hz (band numbers −10 … 26). Three significant figures, as printed.
const ISO_2631_WK_TABLE: [(f64, f64); 37] = [
    (0.1, 31.2),
    (0.125, 48.6),
    (0.16, 79.0),
    (0.2, 121.0),
    (0.25, 182.0),
    (0.315, 263.0),
    (0.4, 352.0),
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
    (100.0, 88.7),
    (125.0, 54.0),
    (160.0, 28.5),
    (200.0, 15.2),
    (250.0, 7.90),
    (315.0, 3.98),
    (400.0, 1.95),
];

/// Worst difference of `wk_x1000` from the table, in units of each entry's
/// last printed digit (the entries have three significant figures).
fn worst_table_digits(wk_x1000: impl Fn(f64) -> f64) -> (f64, f64) {
    ISO_2631_WK_TABLE
        .iter()
        .map(|&(f, t)| {
            let unit = 10f64.powf(t.log10().floor() - 2.0);
            ((wk_x1000(f) - t).abs() / unit, f)
        })
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

/// The table's own rounding: half a unit of the last digit, except that
/// the printed 1.25 Hz and 16 Hz entries are 0.55 and 0.70 units from the
/// section formulas (the standard's rounding, not ours): 0.75 units.
const TABLE_DIGITS: f64 = 0.75;

#[test]
fn wk_matches_the_whole_iso_2631_table() {
    let lib = regenopt::weighting::wk_filter();
    let library = |f: f64| {
        1000.0
            * lib
                .frequency_response(2.0 * std::f64::consts::PI * f)
                .norm()
    };
    let reference = |f: f64| 1000.0 * support::wk(f);
    for (name, digits) in [
        ("library wk_filter", worst_table_digits(library)),
        ("reference section formulas", worst_table_digits(reference)),
    ] {
        println!(
            "{name}: worst {:.2} units of the table's last digit (at {} Hz)",
            digits.0, digits.1
        );
        assert!(
            digits.0 <= TABLE_DIGITS,
            "{name}: |Wk({} Hz)| is {:.2} units of the last digit off ISO 2631-1 Table 3",
            digits.1,
            digits.0
        );
    }
    // DESIGN.md's check values are entries of the same table.
    for (f, v) in [(1.0, 482.0), (5.0, 1039.0), (6.3, 1054.0), (16.0, 768.0)] {
        assert!(ISO_2631_WK_TABLE.contains(&(f, v)), "{f} Hz");
    }
    // The DESIGN.md step convention (DC gain (f5/f6)²) is the one that
    // matches; the unit-DC-gain variant would be a factor up to (f6/f5)² off.
    let unit_dc = |f: f64| 1000.0 * support::wk_with(f, StepConvention::UnitDc).norm();
    assert!(worst_table_digits(unit_dc).0 > 100.0);
}

#[test]
fn library_wk_filter_matches_section_formulas() {
    let lib = regenopt::weighting::wk_filter();
    for i in 0..=60 {
        let f = 0.01 * 10f64.powf(i as f64 / 15.0); // 0.01 … 1e4 Hz
        let h_lib = lib.frequency_response(2.0 * std::f64::consts::PI * f);
        let h_ref = support::wk_with(f, StepConvention::Design);
        assert!(
            (h_lib - h_ref).norm() <= 1e-10 * h_ref.norm(),
            "Wk at {f} Hz: library {h_lib} reference {h_ref}"
        );
    }
}

#[test]
fn reference_tails_are_negligible_and_range_independent() {
    // The same integrals over a narrower range (with tail corrections) and
    // over 1e-6 … 1e6 Hz without any tail term.
    let mut cases = rational_cases();
    cases.extend(fitted_cases());
    cases.extend(fitted_variation_cases());
    println!("\nreference: tails and range dependence (max over the 7 moments)");
    for c in &cases {
        let (car, road) = (c.car(), c.road());
        let full = support::spectral(&car, &road, 1e-11);
        let narrow = support::spectral_range(&car, &road, 1e-11, 1e-9, 1e11, true);
        let plain = support::spectral_range(&car, &road, 1e-11, 1e-6, 1e6, false);
        let scale = |s: &support::Spectral, m: usize| {
            if m == 6 {
                (s.moments[4] * s.moments[5]).sqrt()
            } else {
                s.moments[m]
            }
        };
        let d = |a: &support::Spectral, b: &support::Spectral| {
            (0..7)
                .map(|m| (a.moments[m] - b.moments[m]).abs() / scale(b, m))
                .fold(0.0, f64::max)
        };
        let tails = (0..7)
            .map(|m| full.tails[m].abs() / scale(&full, m))
            .fold(0.0, f64::max);
        println!(
            "{:<34} tails {:.1e}  narrow-vs-full {:.1e}  1e-6..1e6 untailed {:.1e}  panels {}",
            c.name,
            tails,
            d(&narrow, &full),
            d(&plain, &full),
            full.panels
        );
        assert!(tails < 1e-5, "{}: tail correction {tails:e}", c.name);
        assert!(d(&narrow, &full) < 1e-9, "{}: range dependence", c.name);
        // Tighter tolerance changes nothing.
        let tight = support::spectral(&car, &road, 1e-13);
        assert!(d(&tight, &full) < 1e-10, "{}: tolerance dependence", c.name);
    }
}

#[test]
fn rational_roads_match_quadrature() {
    let failures = compare("w = 2 (rational)", &rational_cases(), RATIONAL_TOL);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fitted_roads_match_quadrature() {
    let failures = compare("w != 2 (fitted filter)", &fitted_cases(), FITTED_TOL);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fitted_roads_with_actuator_variations_match_quadrature() {
    let failures = compare(
        "w != 2 with skyhook/coil/damping variations",
        &fitted_variation_cases(),
        FITTED_TOL,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn deficit_case(name: &'static str, level: Level, w: f64) -> Case {
    // Strong skyhook with coil loss: the bus supplies the actuator.
    case(name, level, w, 30.0, 0.0).with(|_, a| {
        a.skyhook_gain = 8000.0;
        a.coil_resistance = 2.0;
        a.motor_constant = 60.0;
        a.load_resistance = 3.0;
    })
}

fn check_deficit(c: &Case, tol: f64) {
    let r = support::random_reference(&c.car(), &c.road());
    println!(
        "{}: reference power_mean {:.6e} W (force_rms {:.3e} N)",
        c.name,
        r.get("power_mean"),
        r.get("force_rms")
    );
    assert!(r.get("power_mean") < 0.0, "{}: not a deficit case", c.name);
    let o = c.design().evaluate();
    let o = o.outputs().expect("stable");
    assert!(
        o.power_mean() < 0.0,
        "{}: library power_mean {}",
        c.name,
        o.power_mean()
    );
    let failures = compare("self-powered balance", std::slice::from_ref(c), tol);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn self_powered_balance_deficit_matches_quadrature() {
    check_deficit(
        &deficit_case("deficit w=2 sky 8000 rc 2", Level::Gq(CLASS_C), 2.0),
        RATIONAL_TOL,
    );
}

#[test]
fn self_powered_balance_deficit_on_fitted_road_matches_quadrature() {
    check_deficit(
        &deficit_case("deficit N=2.1 sky 8000 rc 2", Level::Csp(4.8e-7), 2.1),
        FITTED_TOL,
    );
}

#[test]
fn library_exact_road_psd_matches_reference() {
    // The library's own exact spectrum (used nowhere in the covariance route,
    // but it states the convention) against the reference's.
    for c in fitted_cases().iter().chain(rational_cases().iter()) {
        let lib = c.design().road().random_road().expect("random road");
        let r = c.road();
        for i in 0..=40 {
            let f = 1e-4 * 10f64.powf(i as f64 / 5.0);
            let w = 2.0 * std::f64::consts::PI * f;
            let reference = w * w * r.displacement_psd(f);
            assert!(
                rel(lib.velocity_psd(f), reference) < 1e-12,
                "{} at {f} Hz: {} vs {reference}",
                c.name,
                lib.velocity_psd(f)
            );
        }
    }
}

#[test]
fn refined_fit_converges_to_reference() {
    // With a finer and wider fit (4 sections per decade over 1e-6 … 1e6
    // cycles/m) the library approaches the exact-PSD reference by two orders
    // of magnitude more than the default fit: the reference and the library
    // agree on everything except the fit's ripple and band, so the
    // default-fit errors in the tables above are the fit's.
    // (The skyhook cases of `fitted_variation_cases` are left out: with
    // w > 2 their low-frequency travel/force converges only like the square
    // root of the lower band edge, see the report.)
    let fine = FilterFit {
        band: [1e-6, 1e6],
        sections_per_decade: 4.0,
    };
    let mut cases: Vec<Case> = fitted_cases();
    cases.iter_mut().for_each(|c| c.fit = fine);
    let failures = compare(
        "w != 2, refined fit [1e-6, 1e6] c/m, 4/decade",
        &cases,
        1e-5,
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
