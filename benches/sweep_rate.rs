//! One sweep case of `regenopt bench` on a pool of a given size, for timing
//! one build against another in alternated runs (docs/performance.md, "The
//! small solves kept in registers"); not a criterion benchmark, and `cargo
//! bench` runs it once with a small grid.
//!
//! Usage: `sweep_rate CASE POINTS THREADS REPEAT` (CASE 0–3: white, white +
//! Wk, w = 2.1, w = 2.1 + Wk): the grid of `regenopt bench` with about
//! POINTS points, evaluated REPEAT times on THREADS threads without rows;
//! prints the best rate, points/s.
use regenopt::bench::{cases, grid_study, loop_arguments, sweep_rate};

fn main() {
    let args = loop_arguments();
    let arg = |k: usize, default: usize| args.get(k).copied().unwrap_or(default);
    let (case, points, threads, repeat) = (arg(0, 0), arg(1, 20_000), arg(2, 1), arg(3, 1));
    let Some(case) = cases().into_iter().nth(case) else {
        eprintln!("sweep_rate: CASE must be 0-3");
        std::process::exit(2);
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .expect("a thread pool");
    let study = grid_study(&case, points);
    let best = (0..repeat.max(1))
        .map(|_| pool.install(|| sweep_rate(&study, None)))
        .fold(0.0, f64::max);
    println!("{best:.0}");
}
