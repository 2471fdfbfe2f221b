//! Throughput measurements behind `regenopt bench` and the criterion benches:
//! the benchmark cases are defined once, here.

mod wheels;

pub use wheels::{export_system, wheel_cases, wheel_point_rates, wheel_sweep_rates};

use crate::actuator::Actuator;
use crate::columnar::GroupEncoder;
use crate::covariance::lyapunov::{LyapunovMethod, LyapunovPath, LyapunovSolver};
use crate::design::{Design, RoadLevel, RoadSpec, Setters};
use crate::engine::sweep;
use crate::model::quarter::QuarterCar;
use crate::output::{format_rows, points_header, GridTexts};
use crate::points_file::PointsFormat;
use crate::response::{EvalOptions, Evaluation, Evaluator};
use crate::road::FilterFit;
use crate::study::{linspace, GridAxis, Study};
use faer::Mat;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// A design-point benchmark case.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    pub name: &'static str,
    pub design: Design,
    pub options: EvalOptions,
}

/// The paper's quarter car with the paper's actuator on a class C road.
/// (`waviness` must lie in (1, 3).)
pub fn paper_design(waviness: f64) -> Design {
    let road = RoadSpec::Random {
        level: RoadLevel::GqN0(256e-6),
        waviness,
        speed: 30.0,
        cutoff: 0.0,
        fit: FilterFit::default(),
    };
    Design::new(QuarterCar::paper(), Actuator::default(), road)
        .expect("the paper's design is valid")
}

/// For the fixed-work bench loops (`benches/point_loop.rs`,
/// `benches/sweep_rate.rs`): sets faer to one thread, as `regenopt run` and
/// `bench` do (no threads inside a design point), and returns the command
/// line's integer arguments (`cargo bench` passes `--bench`, which is not
/// one).
pub fn loop_arguments() -> Vec<usize> {
    faer::set_global_parallelism(faer::Par::Seq);
    std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect()
}

/// White road and fitted w = 2.1 road, each with and without Wk.
pub fn cases() -> [Case; 4] {
    let no_wk = EvalOptions {
        weighted_acceleration: false,
    };
    let wk = EvalOptions::default();
    [
        Case {
            name: "white road",
            design: paper_design(2.0),
            options: no_wk,
        },
        Case {
            name: "white road + Wk",
            design: paper_design(2.0),
            options: wk,
        },
        Case {
            name: "w = 2.1 road",
            design: paper_design(2.1),
            options: no_wk,
        },
        Case {
            name: "w = 2.1 road + Wk",
            design: paper_design(2.1),
            options: wk,
        },
    ]
}

/// Runs `f` repeatedly for about `budget` and returns calls per second.
pub fn rate(budget: Duration, mut f: impl FnMut(usize)) -> f64 {
    // Warm up, then time batches until the budget is spent.
    f(0);
    let mut calls = 0usize;
    let start = Instant::now();
    while start.elapsed() < budget {
        for _ in 0..64 {
            f(calls);
            calls += 1;
        }
    }
    calls as f64 / start.elapsed().as_secs_f64()
}

/// Design points per second on one thread: the fast kernel (varying the
/// load resistance so nothing is cached but the road) and the general
/// faer route as the baseline. For the multi-wheel cases ([`wheel_cases`])
/// both are the dense route: with the evaluator's kept road realisations,
/// and with a fresh evaluator per point.
pub fn single_point_rates(case: &Case, budget: Duration) -> (f64, f64) {
    let mut ev = Evaluator::with_options(case.options);
    // Through the checked in-place setter, as a grid over R sets it.
    let setters = Setters::new(["actuator.load_resistance"]);
    let resistance = |i: usize| 5.0 + (i % 1000) as f64 * 0.2;
    let mut d = case.design;
    let fast = rate(budget, |i| {
        setters
            .set(&mut d, |_| resistance(i))
            .expect("a positive resistance");
        black_box(d.evaluate_with(&mut ev));
    });
    let mut d = case.design;
    let general = rate(budget, |i| {
        setters
            .set(&mut d, |_| resistance(i))
            .expect("a positive resistance");
        black_box(general_evaluation(&d));
    });
    (fast, general)
}

/// The general route (it always computes Wk: the rate is its worst case).
fn general_evaluation(d: &Design) -> Evaluation {
    d.evaluate_reference()
}

/// A study over motor constant × load resistance × skyhook gain around
/// `case`, with about `points` grid points.
pub fn grid_study(case: &Case, points: usize) -> Study {
    let side = ((points as f64) / 10.0).sqrt().ceil() as usize;
    Study {
        name: format!("bench {}", case.name),
        description: None,
        base: case.design,
        axes: vec![
            GridAxis {
                key: "actuator.motor_constant".into(),
                values: linspace(100.0, 300.0, side, false),
            },
            GridAxis {
                key: "actuator.load_resistance".into(),
                values: linspace(5.0, 200.0, side, true),
            },
            GridAxis {
                key: "actuator.skyhook_gain".into(),
                values: linspace(0.0, 3000.0, 10, false),
            },
        ],
        options: case.options,
        sections: Default::default(),
        source: String::new(),
        file: String::new(),
    }
}

/// Points per second of a sweep over `study` on the current rayon pool;
/// with `rows`, rows are also formatted in that format in memory (what
/// `run` writes, without the file).
pub fn sweep_rate(study: &Study, rows: Option<PointsFormat>) -> f64 {
    let start = Instant::now();
    let mut bytes = 0usize;
    let grid = GridTexts::new(study);
    let mut parquet =
        (rows == Some(PointsFormat::Parquet)).then(|| GroupEncoder::new(&points_header(study)));
    let summary = sweep(
        study,
        0..study.point_count(),
        crate::run::CHUNK_POINTS,
        |chunk| {
            match rows {
                None => {}
                Some(PointsFormat::Csv) => bytes += format_rows(study, &grid, chunk).len(),
                Some(PointsFormat::Parquet) => {
                    let encoder = parquet.as_mut().expect("made for Parquet rows");
                    for group in encoder.push_rows(study, chunk).map_err(|_| ())? {
                        bytes += group.data().len();
                    }
                }
            }
            Ok::<(), ()>(())
        },
    )
    .expect("in-memory formatting does not fail");
    if let Some(Ok(Some(group))) = parquet.as_mut().map(|p| p.rest(false)) {
        bytes += group.data().len();
    }
    black_box(bytes);
    summary.points as f64 / start.elapsed().as_secs_f64()
}

/// Sweep throughput of one case at two grid sizes, so that a fixed cost of
/// the parallel path shows as scaling that grows with the size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepScaling {
    /// Grid points of the small and the large sweep.
    pub points: (usize, usize),
    /// Points/s on one thread and on the current pool: small sweep.
    pub small: (f64, f64),
    /// The same for the large sweep.
    pub large: (f64, f64),
    /// Points/s of the large sweep on the current pool with CSV rows.
    pub large_csv: f64,
    /// The same with Parquet row groups.
    pub large_parquet: f64,
}

impl SweepScaling {
    /// Scaling (pool over one thread) of the small and the large sweep.
    pub fn scaling(&self) -> (f64, f64) {
        (self.small.1 / self.small.0, self.large.1 / self.large.0)
    }
}

/// [`SweepScaling`] of `case` at about `points / 5` and `points` grid
/// points, best of `repeat`: every measurement once per round, interleaved,
/// so that a burst of load from elsewhere on a noisy machine hits all of
/// them alike. `one` is a one-thread pool; the rest run on the current pool.
pub fn sweep_scaling(
    case: &Case,
    points: usize,
    repeat: usize,
    one: &rayon::ThreadPool,
) -> SweepScaling {
    let small = grid_study(case, (points / 5).max(1));
    let large = grid_study(case, points);
    let mut best = SweepScaling {
        points: (small.point_count(), large.point_count()),
        small: (0.0, 0.0),
        large: (0.0, 0.0),
        large_csv: 0.0,
        large_parquet: 0.0,
    };
    let max = |a: &mut f64, b: f64| *a = a.max(b);
    for _ in 0..repeat.max(1) {
        max(&mut best.small.0, one.install(|| sweep_rate(&small, None)));
        max(&mut best.small.1, sweep_rate(&small, None));
        max(&mut best.large.0, one.install(|| sweep_rate(&large, None)));
        max(&mut best.large.1, sweep_rate(&large, None));
        max(
            &mut best.large_csv,
            sweep_rate(&large, Some(PointsFormat::Csv)),
        );
        let parquet = sweep_rate(&large, Some(PointsFormat::Parquet));
        max(&mut best.large_parquet, parquet);
    }
    best
}

/// A seeded random Hurwitz matrix of order n and `Q = B Bᵀ`.
pub fn random_stable(n: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut a = Mat::from_fn(n, n, |_, _| next());
    let shift = (0..n)
        .map(|i| {
            a[(i, i)]
                + (0..n)
                    .filter(|&j| j != i)
                    .map(|j| a[(i, j)].abs())
                    .sum::<f64>()
        })
        .fold(f64::MIN, f64::max);
    for i in 0..n {
        a[(i, i)] -= shift + 0.1;
    }
    let b = Mat::from_fn(n, 2, |_, _| next());
    let q = &b * b.transpose();
    (a, q)
}

/// General Lyapunov solves per second at order n with `method` (one reused
/// solver), and the path its solves took.
pub fn lyapunov_rate(
    n: usize,
    method: LyapunovMethod,
    budget: Duration,
) -> (f64, Option<LyapunovPath>) {
    let (a, q) = random_stable(n, n as u64);
    let mut solver = LyapunovSolver::with_method(n, method);
    let mut x = Mat::zeros(n, n);
    let r = rate(budget, |_| {
        solver
            .solve(a.as_ref(), q.as_ref(), x.as_mut())
            .expect("stable");
        black_box(&x);
    });
    (r, solver.last_path())
}
