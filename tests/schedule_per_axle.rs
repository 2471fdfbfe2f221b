//! Per-axle resistance schedules (`variable = "actuator.front.load_resistance"`,
//! `also = "actuator.rear.load_resistance"`) against an independent
//! reference: in the decoupling limit of the full car (I_θ = M a b,
//! I_φ = M t²/4, equal tracks, no anti-roll bars, identical tracks, no
//! delay) every corner is a quarter car with its share of the body mass,
//! so maximising the total power subject to the worst corner's tire load
//! separates by axle: each axle's scheduled R must be the quarter-car
//! schedule's R of its corner, band by band.
mod full_car;

use full_car::{corner_quarter_text, iso_c, paper, study_text, Car};
use regenopt::schedule::{compute_schedule, BandOutcome, Schedule};
use regenopt::study::Study;

/// The decoupled car (as the full7dof decoupling test builds it), with
/// different actuators, coil resistances and passive damping per axle.
fn decoupled() -> Car {
    let mut car = paper();
    car.tr = car.tf;
    car.ip = car.m * car.a * car.b;
    car.ir = car.m * car.tf * car.tf / 4.0;
    car.ct = 120.0;
    car.cpf = 250.0;
    car.cpr = 80.0;
    car.front = [209.6, 1.5, 25.0, 0.0];
    car.rear = [150.0, 0.5, 60.0, 0.0];
    car
}

const ROAD_KEYS: &str = "tracks = \"identical\"\nwheelbase_delay = false";

/// The `[schedule]` section both schedules share (no smoothing or rate
/// limit: the refined R is each band's own optimum).
fn schedule_section(variables: &str, tire_load: f64) -> String {
    format!(
        "\n[schedule]\nbands = [[0.5, 1.5], [1.5, 4.0], [4.0, 8.0], [8.0, 15.0]]\n{variables}\nbounds = [1.0, 500.0]\nmaximize = \"power_mean\"\nconstraints = [\"tire_load_ratio <= {tire_load:?}\"]\n"
    )
}

/// The quarter car of one axle's corner: its share of the body mass.
fn corner_study(car: &Car, rear: bool, tire_load: f64) -> String {
    corner_quarter_text(car, rear, &iso_c(30.0, "")) + &schedule_section("", tire_load)
}

fn schedule(text: &str) -> Schedule {
    let study = Study::from_toml(text, "s.toml").unwrap_or_else(|e| panic!("{e}"));
    compute_schedule(&study).unwrap_or_else(|e| panic!("{e}"))
}

/// The refined R of every band of a one-group schedule (None: infeasible)
/// and, for a per-axle one, the other axle's.
fn refined(s: &Schedule) -> Vec<Option<(f64, f64)>> {
    s.groups[0]
        .rows
        .iter()
        .map(|r| r.refined.as_ref().map(|x| (x.load_resistance, x.other)))
        .collect()
}

/// What `binding` says is true of the pair as written: every constraint a
/// band lists (for either axle) is active there (normalised slack within
/// 1e-6), every constraint active to 1e-9 is listed, and none is violated
/// beyond the shared-slack tolerance.
fn assert_binding_is_true(s: &Schedule) {
    let spec = &s.spec;
    for (g, group) in s.groups.iter().enumerate() {
        let (si, ri) = (g / spec.roads.len(), g % spec.roads.len());
        for (b, row) in group.rows.iter().enumerate() {
            let Some(r) = &row.refined else { continue };
            let problem = spec.band_problem(si, ri, b).unwrap();
            let base = problem.baseline_outputs();
            let look = |name: &str| -> Option<f64> {
                if name == spec.variable.path {
                    return Some(r.load_resistance);
                }
                if name == spec.second_path() {
                    return Some(r.other);
                }
                match name.strip_prefix("baseline.") {
                    Some(c) => base?.get(c),
                    None => r.outputs.get(name),
                }
            };
            for c in &spec.constraints {
                let (l, rhs) = (c.lhs.eval(&look), c.rhs.eval(&look));
                let slack = c.relation.slack(l, rhs) / (l.abs() + rhs.abs());
                let listed = r.binding.iter().any(|t| t.starts_with(&c.text));
                // The other axle's slice tolerates 1e-9 of the largest
                // |lhs| + |rhs| its scan saw (SHARED_SLACK_TOLERANCE), a few
                // times that of the value here.
                assert!(
                    slack >= -1e-8,
                    "band {b}: `{}` violated ({slack:e})",
                    c.text
                );
                if listed {
                    assert!(
                        slack <= 1e-6,
                        "band {b}: `{}` listed, slack {slack:e}",
                        c.text
                    );
                }
                if slack.abs() <= 1e-9 {
                    assert!(
                        listed,
                        "band {b}: `{}` active but not listed: {:?}",
                        c.text, r.binding
                    );
                }
            }
        }
    }
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * want.abs(),
        "{what}: {got} against {want} (relative {:.2e})",
        (got - want).abs() / want.abs()
    );
}

/// The per-axle schedule of the decoupled car is the two corners'
/// quarter-car schedules, band by band, at tire-load limits that bind in
/// some bands (the optimum on a constraint) and not in others (an interior
/// optimum); at 0.1 the front's optimum sits on the limit the rear's slice
/// shares, to the last bit (the case `SHARED_SLACK_TOLERANCE` is for). Each
/// axle's R to 1e-5 (measured: 1e-7, the 1-D optimiser's tolerance on a
/// flat optimum), the corner outputs at the refined R to 1e-6.
#[test]
fn per_axle_schedule_of_the_decoupled_car_is_two_quarter_car_schedules() {
    let car = decoupled();
    for tire_load in [0.1, 0.15] {
        let per_axle = format!(
            "{}{}",
            study_text(&car, &iso_c(30.0, ROAD_KEYS)),
            schedule_section(
                "variable = \"actuator.front.load_resistance\"\nalso = \"actuator.rear.load_resistance\"",
                tire_load
            )
        );
        let full = schedule(&per_axle);
        assert_binding_is_true(&full);
        let front = schedule(&corner_study(&car, false, tire_load));
        let rear = schedule(&corner_study(&car, true, tire_load));
        let (got, f, r) = (refined(&full), refined(&front), refined(&rear));
        let (mut binding, mut feasible) = (0, 0);
        for (b, ((g, f), r)) in got.iter().zip(&f).zip(&r).enumerate() {
            let (Some((rf, rr)), Some((qf, _)), Some((qr, _))) = (g, f, r) else {
                // The car meets the limit only where both axles do.
                let both = f.is_some() && r.is_some();
                assert!(
                    g.is_none() && !both,
                    "{tire_load}, band {b}: {g:?} {f:?} {r:?}"
                );
                continue;
            };
            let what = |x: &str| format!("limit {tire_load}, band {b}: {x}");
            close(&what("front R"), *rf, *qf, 1e-5);
            close(&what("rear R"), *rr, *qr, 1e-5);
            let outputs = &full.groups[0].rows[b].refined.as_ref().unwrap().outputs;
            for (corner, q) in [("fl", &front), ("rr", &rear)] {
                let q = &q.groups[0].rows[b].refined.as_ref().unwrap().outputs;
                for col in ["power_mean", "tire_load_ratio", "travel_rms"] {
                    let got = outputs.get(&format!("{col}_{corner}")).unwrap();
                    close(
                        &what(&format!("{col}_{corner}")),
                        got,
                        q.get(col).unwrap(),
                        1e-6,
                    );
                }
            }
            let bound = |s: &Schedule| {
                !s.groups[0].rows[b]
                    .refined
                    .as_ref()
                    .unwrap()
                    .binding
                    .is_empty()
            };
            binding += bound(&front) as usize + bound(&rear) as usize;
            feasible += 1;
        }
        // Both kinds of optimum occur (else the limit should be moved).
        assert!(feasible >= 3, "{tire_load}: {feasible} feasible bands");
        assert!(
            binding > 0 && binding < 2 * feasible,
            "{tire_load}: {binding} binding optima"
        );
    }
}

/// With smoothing the refined pair moves away from each band's joint
/// optimum, so what binds must be judged at the pair as written, not at
/// the joint optimum's slice: the shipped full-car study with a strong λ and
/// a tighter tire-load limit (where the front's joint-optimum slice ends on
/// the comfort limit, which the written pair does not reach).
#[test]
fn binding_describes_the_refined_pair() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/full-car-highway.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("max_step"))
        .map(|l| {
            if l.starts_with("smoothing") {
                "smoothing = 1.0"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        .replace(
            "\"tire_load_ratio <= 0.333\",",
            "\"tire_load_ratio <= 0.2\",",
        );
    assert!(text.contains("tire_load_ratio <= 0.2"));
    assert_binding_is_true(&schedule(&text));
}

/// A per-axle schedule writes both axles' columns; a quarter car refuses a
/// per-axle variable, and `also` must be the other axle's R or c_sky.
#[test]
fn per_axle_keys_are_checked_with_their_line() {
    let car = decoupled();
    let text = |variables: &str| {
        format!(
            "{}{}",
            study_text(&car, &iso_c(30.0, ROAD_KEYS)),
            schedule_section(variables, 0.3)
        )
    };
    let header = regenopt::schedule::csv_header(
        &regenopt::schedule::ScheduleSpec::from_study(
            &Study::from_toml(
                &text("variable = \"actuator.rear.load_resistance\"\nalso = \"actuator.front.load_resistance\""),
                "s.toml",
            )
            .unwrap(),
        )
        .unwrap(),
    );
    for col in [
        "actuator.rear.load_resistance",
        "c_e_rear",
        "actuator.front.load_resistance_band_opt",
        "actuator.front.load_resistance",
        "c_e_front",
        "actuator.front.load_resistance_feasible_hi",
    ] {
        assert!(header.iter().any(|h| h == col), "{col} missing: {header:?}");
    }
    let refused = |text: &str, key: &str, words: &str| {
        let study = Study::from_toml(text, "s.toml").unwrap();
        let e = regenopt::schedule::ScheduleSpec::from_study(&study).unwrap_err();
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert!(e.line.is_some(), "{e}");
        assert!(e.to_string().contains(words), "{e}");
    };
    refused(
        &text("variable = \"actuator.front.load_resistance\"\nalso = \"actuator.front.load_resistance\""),
        "schedule.also",
        "\"actuator.rear.load_resistance\"",
    );
    // One R for every corner cannot reach an axle that sets its own.
    refused(
        &text("also = \"actuator.rear.load_resistance\""),
        "actuator.rear.load_resistance",
        "or schedule `variable = \"actuator.rear.load_resistance\"`",
    );
    refused(
        &text("also = \"actuator.rear.load_resistance\"").replace("load_resistance = 60.0\n", ""),
        "schedule.also",
        "the only second decision variable",
    );
    // Every corner's c_sky cannot reach an axle that sets its own.
    refused(
        &text("variable = \"actuator.front.load_resistance\"\nalso = \"actuator.skyhook_gain\"\nalso_bounds = [0.0, 3000.0]"),
        "actuator.rear.skyhook_gain",
        "would not reach that axle",
    );
    // R_min = 0 searches from the axle's own coil resistance: the key named
    // is the one that sets it to 0.
    let mut shorted = car.clone();
    shorted.rear[1] = 0.0;
    let zero_min = format!(
        "{}{}",
        study_text(&shorted, &iso_c(30.0, ROAD_KEYS)),
        schedule_section(
            "variable = \"actuator.front.load_resistance\"\nalso = \"actuator.rear.load_resistance\"",
            0.3
        )
    )
    .replace("bounds = [1.0, 500.0]", "bounds = [0.0, 500.0]");
    refused(
        &zero_min,
        "schedule.bounds",
        "needs actuator.rear.coil_resistance > 0",
    );
    refused(
        &corner_study(&car, false, 0.3).replace(
            "[schedule]\n",
            "[schedule]\nvariable = \"actuator.front.load_resistance\"\n",
        ),
        "schedule.variable",
        "per-axle R needs half-4dof or full-7dof",
    );
}

/// An infeasible band stays infeasible in both axles' columns (a tire-load
/// limit no R meets), and the schedule still completes.
#[test]
fn an_impossible_limit_leaves_every_band_infeasible() {
    let car = decoupled();
    let text = format!(
        "{}{}",
        study_text(&car, &iso_c(30.0, ROAD_KEYS)),
        schedule_section(
            "variable = \"actuator.front.load_resistance\"\nalso = \"actuator.rear.load_resistance\"",
            1e-4
        )
    );
    let s = schedule(&text);
    assert_eq!(s.groups[0].qp_status, "no feasible band");
    for row in &s.groups[0].rows {
        assert!(matches!(row.outcome, BandOutcome::Infeasible(_)), "{row:?}");
        assert!(row.refined.is_none());
    }
}
