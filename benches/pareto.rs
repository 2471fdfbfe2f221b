//! First Pareto front of 10⁶ random 3-objective points (issue 4's two
//! cases: uniform in the unit cube, and near the simplex x+y+z = 1, where
//! ~80 % of the points are on the front), single thread.
//!
//! `cargo bench --bench pareto` runs the criterion benches. With
//! `REGENOPT_PARETO_POINTS=FILE` set, the binary instead times the front of
//! the points in FILE (little-endian f64, row-major, 3 per point, or
//! `REGENOPT_PARETO_DIM` per point), prints `rust_seconds=... front=...`
//! (best of `REGENOPT_PARETO_REPEAT`, default 5), and writes the mask (one
//! byte per point) to `REGENOPT_PARETO_MASK` if set.
//! `scripts/pareto_vs_moocore.py` uses this to time moocore's
//! `is_nondominated` and this crate on the same points in the same run.

use criterion::{BenchmarkId, Criterion};
use regenopt::pareto::{bench_points, nondominated_mask, BenchCase};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn fronts(c: &mut Criterion) {
    let mut group = c.benchmark_group("pareto_front_1e6_3d");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    for (name, case) in [
        ("uniform cube", BenchCase::Cube),
        ("near simplex", BenchCase::Simplex),
    ] {
        let points = bench_points(1_000_000, case, 1);
        let front = nondominated_mask(&points, 3).iter().filter(|m| **m).count();
        group.bench_with_input(
            BenchmarkId::new(name, format!("front {front}")),
            &points,
            |b, p| b.iter(|| black_box(nondominated_mask(black_box(p), 3))),
        );
    }
    group.finish();
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn time_file(path: &str) {
    let dim = env_usize("REGENOPT_PARETO_DIM", 3);
    let repeat = env_usize("REGENOPT_PARETO_REPEAT", 5).max(1);
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(bytes.len() % (8 * dim), 0, "{path}: not n x {dim} f64");
    let points: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let mut best = f64::INFINITY;
    let mut mask = Vec::new();
    for _ in 0..repeat {
        let t = Instant::now();
        mask = black_box(nondominated_mask(black_box(&points), dim));
        best = best.min(t.elapsed().as_secs_f64());
    }
    let front = mask.iter().filter(|m| **m).count();
    if let Ok(out) = std::env::var("REGENOPT_PARETO_MASK") {
        let bytes: Vec<u8> = mask.iter().map(|&m| m as u8).collect();
        std::fs::write(&out, bytes).unwrap_or_else(|e| panic!("{out}: {e}"));
    }
    println!(
        "rust_seconds={best:.6} front={front} n={}",
        points.len() / dim
    );
}

fn main() {
    if let Ok(path) = std::env::var("REGENOPT_PARETO_POINTS") {
        time_file(&path);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    fronts(&mut c);
    c.final_summary();
}
