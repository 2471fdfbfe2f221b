//! What allocates on the hot path (README "Validation", `no_alloc.rs`):
//!
//! - a warm evaluator allocates nothing per point: random roads (white and
//!   fitted, with and without Wk), unstable points, harmonic roads, and a
//!   grid that sweeps the road while its roads stay in the per-thread cache
//!   of 16 (cache hits);
//! - a cache miss builds that road's environment (allocates; a grid that
//!   cycles through more than 16 roads misses on every point), and an
//!   invalid point allocates its reason text, nothing else;
//! - the sweep engine allocates per sweep, not per chunk; the CSV writer
//!   allocates one buffer per 512 rows of a chunk plus four.
//!
//! Allocations are counted per thread with a global allocator wrapper, so
//! the test harness's own threads do not count; for the engine, the threads
//! of a dedicated rayon pool are counted together.

use regenopt::bench::{cases, paper_design};
use regenopt::design::{Design, RoadSpec};
use regenopt::engine::{sweep, PointResult};
use regenopt::response::{EvalOptions, Evaluation, Evaluator};
use regenopt::road::HarmonicRoad;
use regenopt::Study;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    /// Set on the threads of [`counted_pool`].
    static IN_POOL: Cell<bool> = const { Cell::new(false) };
}

/// Allocations made by the threads of [`counted_pool`] pools.
static POOL_ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        if IN_POOL.try_with(Cell::get).unwrap_or(false) {
            POOL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of this thread during `f`.
fn counted<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = allocations();
    let out = f();
    (out, allocations() - before)
}

#[test]
fn warm_evaluator_does_not_allocate() {
    for case in cases() {
        let mut ev = Evaluator::with_options(case.options);
        let mut d = case.design;
        assert!(
            d.evaluate_with(&mut ev).outputs().is_some(),
            "{}",
            case.name
        );
        let ((), n) = counted(|| {
            for i in 0..1000 {
                d = d
                    .with("actuator.load_resistance", 5.0 + i as f64 * 0.2)
                    .unwrap();
                d = d
                    .with("actuator.skyhook_gain", (i % 7) as f64 * 300.0)
                    .unwrap();
                assert!(d.evaluate_with(&mut ev).outputs().is_some());
            }
        });
        assert_eq!(n, 0, "{}: {n} allocations in 1000 points", case.name);
        // Unstable points (no damping at all) cost nothing either.
        d = d.with("actuator.damping_multiplier", 0.0).unwrap();
        d = d.with("actuator.skyhook_gain", 0.0).unwrap();
        let (e, n) = counted(|| d.evaluate_with(&mut ev));
        assert_eq!((e, n), (Evaluation::Unstable, 0), "{}", case.name);
        // The counter does see allocations: the general route makes many.
        d = d.with("actuator.damping_multiplier", 1.0).unwrap();
        let (e, n) = counted(|| d.evaluate_reference());
        assert!(e.outputs().is_some() && n > 0);
    }
}

/// A random-road design at `speed` on the paper's class C road of `waviness`.
fn at_speed(waviness: f64, speed: f64) -> Design {
    let mut d = paper_design(waviness);
    d = d.with("road.speed", speed).unwrap();
    d
}

#[test]
fn road_axis_costs_nothing_on_cache_hits_and_one_environment_per_miss() {
    for case in cases() {
        let waviness = match case.design.road() {
            RoadSpec::Random { waviness, .. } => *waviness,
            RoadSpec::Harmonic(_) => unreachable!(),
        };
        let mut ev = Evaluator::with_options(case.options);
        // 16 speeds fill the cache; cycling through them again only hits.
        let speeds: Vec<f64> = (0..16).map(|i| 5.0 + 3.0 * i as f64).collect();
        for &v in &speeds {
            assert!(at_speed(waviness, v)
                .evaluate_with(&mut ev)
                .outputs()
                .is_some());
        }
        let ((), hits) = counted(|| {
            for i in 0..800 {
                let mut d = at_speed(waviness, speeds[(i * 7) % 16]);
                d = d
                    .with("actuator.load_resistance", 5.0 + i as f64 * 0.25)
                    .unwrap();
                assert!(d.evaluate_with(&mut ev).outputs().is_some());
            }
        });
        assert_eq!(
            hits, 0,
            "{}: {hits} allocations in 800 cache hits",
            case.name
        );
        // A 17th road misses: its environment is built (and the oldest
        // evicted). That is the only allocation; the next point hits.
        let (e, miss) = counted(|| at_speed(waviness, 100.0).evaluate_with(&mut ev));
        assert!(e.outputs().is_some());
        // (A white road without Wk has an empty environment: nothing to build.)
        let nothing_to_build = waviness == 2.0 && !case.options.weighted_acceleration;
        assert!(miss > 0 || nothing_to_build, "{}", case.name);
        let (e, hit) = counted(|| at_speed(waviness, 100.0).evaluate_with(&mut ev));
        assert!(e.outputs().is_some());
        assert_eq!(hit, 0, "{}", case.name);
    }
}

#[test]
fn harmonic_points_do_not_allocate() {
    for weighted_acceleration in [true, false] {
        let mut ev = Evaluator::with_options(EvalOptions {
            weighted_acceleration,
        });
        let mut d = paper_design(2.0);
        d = d
            .with_road(RoadSpec::Harmonic(HarmonicRoad {
                amplitude: 0.01,
                frequency: 2.0,
                mode: Default::default(),
            }))
            .unwrap();
        assert!(d.evaluate_with(&mut ev).outputs().is_some());
        let ((), n) = counted(|| {
            for i in 0..1000 {
                d = d.with("road.frequency", 0.5 + i as f64 * 0.03).unwrap();
                d = d
                    .with("actuator.load_resistance", 5.0 + (i % 40) as f64 * 5.0)
                    .unwrap();
                assert!(d.evaluate_with(&mut ev).outputs().is_some());
            }
        });
        assert_eq!(n, 0, "Wk {weighted_acceleration}: {n} allocations");
        d = d.with("actuator.damping_multiplier", 0.0).unwrap();
        let (e, n) = counted(|| d.evaluate_with(&mut ev));
        assert_eq!((e, n), (Evaluation::Unstable, 0));
    }
}

#[test]
fn an_invalid_point_allocates_only_its_reason() {
    let mut ev = Evaluator::new();
    let d = paper_design(2.1);
    assert!(d.evaluate_with(&mut ev).outputs().is_some());
    for (path, value) in [
        ("vehicle.sprung_mass", -1.0),
        ("actuator.load_resistance", -2.0),
        ("road.speed", 0.0),
    ] {
        // An invalid design cannot be built: the setter refuses it.
        let (e, n) = counted(|| d.with(path, value));
        assert!(e.is_err(), "{path}");
        // The reason's String (formatted: at most one regrowth).
        assert!((1..=2).contains(&n), "{path}: {n} allocations");
    }
    let (e, n) = counted(|| d.evaluate_with(&mut ev));
    assert!(e.outputs().is_some());
    assert_eq!(n, 0, "and the evaluator stays warm");
}

/// A rayon pool whose threads' allocations are counted in
/// [`POOL_ALLOCATIONS`].
fn counted_pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| IN_POOL.with(|c| c.set(true)))
        .build()
        .unwrap()
}

/// A white-road study of `points` grid points (Wk on).
fn study_of(points: usize) -> Study {
    let text = format!(
        r#"name = "alloc"
[vehicle]
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0
[actuator]
motor_constant = 209.6
load_resistance = 35.0
[road]
kind = "iso8608"
class = "C"
speed = 30.0
[grid]
"actuator.skyhook_gain" = {{ start = 0.0, stop = 3000.0, count = 10 }}
"actuator.load_resistance" = {{ start = 5.0, stop = 200.0, count = {}, scale = "log" }}
"#,
        points / 10
    );
    Study::from_toml(&text, "alloc.toml").unwrap()
}

/// Allocations of the pool's threads for a sweep of `study` in chunks of
/// `chunk` points, the sink doing `sink` with each chunk.
fn sweep_allocations(
    pool: &rayon::ThreadPool,
    study: &Study,
    chunk: usize,
    mut sink: impl FnMut(&[PointResult]) + Send,
) -> usize {
    pool.install(|| {
        let before = POOL_ALLOCATIONS.load(Ordering::SeqCst);
        sweep(study, 0..study.point_count(), chunk, |c| {
            sink(c);
            Ok::<(), ()>(())
        })
        .unwrap();
        POOL_ALLOCATIONS.load(Ordering::SeqCst) - before
    })
}

/// Allocations of warming one evaluator on `study` (its road environment
/// and work arrays): what a pool thread pays once per sweep.
fn warm_up_allocations(study: &Study) -> usize {
    let mut ev = Evaluator::with_options(study.options);
    counted(|| study.design(0).unwrap().evaluate_with(&mut ev)).1
}

#[test]
fn the_engine_allocates_per_sweep_and_the_csv_writer_per_512_rows() {
    let chunk = 4096;
    let (two, six) = (study_of(2 * chunk), study_of(6 * chunk));
    for threads in [1, 2] {
        let pool = counted_pool(threads);
        // A first sweep warms rayon's own structures.
        sweep_allocations(&pool, &two, chunk, |_| ());
        let engine_two = sweep_allocations(&pool, &two, chunk, |_| ());
        let engine_six = sweep_allocations(&pool, &six, chunk, |_| ());
        println!(
            "{threads} threads: engine {engine_two} allocations for 2 chunks, {engine_six} for 6"
        );
        // Per sweep: the workers, and each thread's evaluator when it first
        // gets work (with 2 threads, a thread may get none in one sweep).
        let slack = (threads - 1) * warm_up_allocations(&two);
        assert!(
            engine_six.abs_diff(engine_two) <= slack,
            "the engine allocates per chunk (2 chunks: {engine_two}, 6 chunks: {engine_six})"
        );
        let with_csv = |study: &Study| {
            let mut bytes = 0;
            let grid = regenopt::output::GridTexts::new(study);
            let n = sweep_allocations(&pool, study, chunk, |c| {
                bytes += regenopt::output::format_rows(study, &grid, c).len()
            });
            assert!(bytes > 0);
            n
        };
        let (csv_two, csv_six) = (with_csv(&two), with_csv(&six));
        let csv_per_chunk = ((csv_six - engine_six) as f64 - (csv_two - engine_two) as f64) / 4.0;
        println!(
            "{threads} threads: CSV writer {csv_per_chunk} allocations per chunk of {chunk} rows"
        );
        assert!(
            csv_per_chunk <= (chunk.div_ceil(512) + 4) as f64 + slack as f64 / 4.0,
            "the CSV writer allocates {csv_per_chunk} times per chunk of {chunk} rows"
        );
    }
}

/// The multi-wheel models' dense route, warm (the road's realisation, the
/// solver and the work arrays kept by the evaluator), allocates per point
/// only what the point returns: the outputs of a model with more columns
/// than [`regenopt::response::INLINE_COLUMNS`] live on the heap (their
/// vector, and the one `evaluate_columns` gathers them in).
#[test]
fn warm_multi_wheel_points_allocate_only_their_outputs() {
    for case in regenopt::bench::wheel_cases() {
        let mut ev = Evaluator::with_options(case.options);
        let mut d = case.design;
        assert!(
            d.evaluate_with(&mut ev).outputs().is_some(),
            "{}",
            case.name
        );
        let ((), n) = counted(|| {
            for i in 0..50 {
                d = d
                    .with("actuator.load_resistance", 5.0 + i as f64 * 2.0)
                    .unwrap();
                assert!(d.evaluate_with(&mut ev).outputs().is_some());
            }
        });
        assert!(n <= 2 * 50, "{}: {n} allocations in 50 points", case.name);
    }
}
