//! The multi-wheel benchmark cases (`half-4dof`, `full-7dof`): their
//! rates by the structured route against the dense route, on one thread
//! and on the pool, and the export of a case's design point for
//! `scripts/multiwheel_vs_scipy.py` (scipy's rate for the same point).

use super::{grid_study, paper_design, rate, sweep_rate, Case};
use crate::design::Setters;
use crate::model::half4dof::HalfCar4;
use crate::model::Vehicle;
use crate::response::{Evaluation, Evaluator};
use crate::study::Study;
use crate::weighting::wk_filter;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// The bundled full-car study (`studies/full-car-highway.toml`).
const HIGHWAY: &str = include_str!("../../studies/full-car-highway.toml");

/// The multi-wheel cases, all with Wk: the bundled full-car study's base
/// design (full-7dof, class C at 30 m/s, independent tracks, equal front
/// and rear tracks, the wheelbase delay by its order-6 Padé block); the
/// paper's half car (half-4dof) on the paper's w = 2 road at 30 m/s
/// (order-6 Padé delay); and the full car on identical tracks without the
/// delay.
pub fn wheel_cases() -> [Case; 3] {
    let study = Study::from_toml(HIGHWAY, "full-car-highway.toml")
        .expect("the bundled full-car study loads");
    let plain = HIGHWAY.replace(
        "tracks = \"independent\"\nwheelbase_delay = true",
        "tracks = \"identical\"\nwheelbase_delay = false",
    );
    let identical = Study::from_toml(&plain, "full-car-identical.toml")
        .expect("the identical-track variant loads");
    let half = paper_design(2.0)
        .with_vehicle(Vehicle::Half4Dof(HalfCar4::paper()))
        .expect("the paper's half car is valid");
    [
        Case {
            name: "full-7dof highway (independent tracks, Padé-6 delay) + Wk",
            design: study.base,
            options: study.options,
        },
        Case {
            name: "half-4dof, w = 2 road, Padé-6 delay + Wk",
            design: half,
            options: crate::response::EvalOptions::default(),
        },
        Case {
            name: "full-7dof, identical tracks, no delay + Wk",
            design: identical.base,
            options: identical.options,
        },
    ]
}

/// Points per second of one thread on `case`, varying the load
/// resistance: the structured route and the dense route (the baseline),
/// each with its road realisation kept, as a sweep keeps it.
pub fn wheel_point_rates(case: &Case, budget: Duration) -> (f64, f64) {
    let setters = Setters::new(["actuator.load_resistance"]);
    let resistance = |i: usize| 5.0 + (i % 1000) as f64 * 0.2;
    let run = |mut ev: Evaluator| {
        let mut d = case.design;
        rate(budget, |i| {
            setters
                .set(&mut d, |_| resistance(i))
                .expect("a positive resistance");
            black_box(d.evaluate_with(&mut ev));
        })
    };
    let structured = run(Evaluator::with_options(case.options));
    let dense = run(Evaluator::dense_reference(case.options));
    (structured, dense)
}

/// Sweep points per second of `case` over about `points` grid points
/// (motor constant × load resistance × skyhook gain), best of `repeat`:
/// on one thread (`one`) and on the current pool, interleaved.
pub fn wheel_sweep_rates(
    case: &Case,
    points: usize,
    repeat: usize,
    one: &rayon::ThreadPool,
) -> (f64, f64) {
    let study = grid_study(case, points);
    let (mut single, mut pool) = (0.0f64, 0.0f64);
    for _ in 0..repeat.max(1) {
        single = single.max(one.install(|| sweep_rate(&study, None)));
        pool = pool.max(sweep_rate(&study, None));
    }
    (single, pool)
}

/// Appends matrix `name` (rows × cols, row-major values) to `out`.
fn matrix(out: &mut String, name: &str, rows: usize, cols: usize, v: impl Fn(usize, usize) -> f64) {
    let _ = writeln!(out, "{name} {rows} {cols}");
    for i in 0..rows {
        let line: Vec<String> = (0..cols).map(|j| format!("{:e}", v(i, j))).collect();
        let _ = writeln!(out, "{}", line.join(" "));
    }
}

/// Writes `case`'s design point for `scripts/multiwheel_vs_scipy.py`: the
/// vehicle's state space (A, B, signals, power forms, scales, actuators),
/// its road realisation, the Wk filter, the warp invariant, the output
/// columns with their rules, and regenopt's outputs for the check. Plain
/// text: per matrix a line `name rows cols`, then its rows.
pub fn export_system(case: &Case, path: &Path) -> std::io::Result<()> {
    let d = &case.design;
    let sys = d.vehicle().state_space(d.actuator());
    let wheels = d.vehicle().wheels().expect("a multi-wheel case");
    let road = d.road().random_road().expect("a random road");
    let r = crate::model::wheels::realise(&wheels, &road);
    let (n, m, e) = (sys.order(), sys.inputs, sys.extended());
    let mut out = String::new();
    let _ = writeln!(out, "case {}", case.name);
    matrix(&mut out, "A", n, n, |i, j| sys.a(i, j));
    matrix(&mut out, "B", n, m, |i, j| sys.b(i, j));
    matrix(&mut out, "signals", sys.signal_count(), e, |i, j| {
        sys.signal(i)[j]
    });
    for k in 0..sys.power_count() {
        matrix(&mut out, &format!("power{k}"), e, e, |i, j| {
            sys.power(k)[i * e + j]
        });
    }
    matrix(&mut out, "scales", 1, sys.scales.len(), |_, j| {
        sys.scales[j]
    });
    matrix(&mut out, "actuators", sys.actuators.len(), 3, |i, j| {
        let a = &sys.actuators[i];
        [a.dynamic_load_rating, a.lead, a.preload][j]
    });
    let nr = r.a.nrows();
    matrix(&mut out, "Ar", nr, nr, |i, j| r.a[(i, j)]);
    matrix(&mut out, "Gr", nr, r.g.ncols(), |i, j| r.g[(i, j)]);
    matrix(&mut out, "Cu", m, nr, |i, j| r.cu[(i, j)]);
    matrix(&mut out, "Du", m, r.du.ncols(), |i, j| r.du[(i, j)]);
    let warp = crate::model::wheels::vehicle_warp(&wheels, n);
    if let (Some(g), Some(row)) = (warp, &r.warp) {
        // The warp invariant g·x + W·r = 0.
        matrix(&mut out, "warp_g", 1, n, |_, j| g[j]);
        matrix(&mut out, "warp_W", 1, nr, |_, j| row[j]);
    }
    if case.options.weighted_acceleration {
        let wk = wk_filter();
        let nw = wk.order();
        matrix(&mut out, "Aw", nw, nw, |i, j| wk.a[(i, j)]);
        matrix(&mut out, "bw", nw, 1, |i, _| wk.b[i]);
        matrix(&mut out, "cw", 1, nw, |_, j| wk.c[j]);
    }
    let Evaluation::Stable(o) = d.evaluate() else {
        return Err(std::io::Error::other(
            "the case's design point is not stable",
        ));
    };
    for (c, v) in o.columns().iter().zip(o.values()) {
        let _ = writeln!(out, "column {} {:e} {:?}", c.name, v, c.rule);
    }
    std::fs::write(path, out)
}
