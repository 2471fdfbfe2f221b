//! Benchmark of `LyapunovSolver::solve` on fixed seeded random stable
//! systems (`regenopt::bench::random_stable`, as `regenopt bench` uses), one
//! reused solver per size: the default method (sign iteration with its
//! certificate, falling back to Bartels–Stewart) and Bartels–Stewart alone,
//! the baseline.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use regenopt::bench::random_stable;
use regenopt::covariance::lyapunov::{LyapunovMethod, LyapunovSolver};

fn bench_solve(c: &mut Criterion) {
    for (group_name, method) in [
        ("lyapunov_solve", LyapunovMethod::Auto),
        (
            "lyapunov_solve_bartels_stewart",
            LyapunovMethod::BartelsStewart,
        ),
    ] {
        let mut group = c.benchmark_group(group_name);
        for &n in &[4usize, 5, 8, 13, 14, 30, 60] {
            // The same systems `regenopt bench` times.
            let (a, q) = random_stable(n, n as u64);
            let mut solver = LyapunovSolver::with_method(n, method);
            let mut x = Mat::<f64>::zeros(n, n);
            solver
                .solve(a.as_ref(), q.as_ref(), x.as_mut())
                .expect("benchmark system must be stable");
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bencher, _| {
                bencher.iter(|| {
                    solver
                        .solve(black_box(a.as_ref()), black_box(q.as_ref()), x.as_mut())
                        .unwrap();
                    black_box(x[(0, 0)])
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_solve);
criterion_main!(benches);
