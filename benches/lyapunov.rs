//! Benchmark of `LyapunovSolver::solve` on fixed seeded random stable
//! systems, one reused solver per size.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use regenopt::covariance::lyapunov::LyapunovSolver;

/// Dense random `G − shift·I`, shifted by the Gershgorin bound so that it is
/// Hurwitz, and `Q = B Bᵀ` with a random `n × 2` input matrix `B`.
fn system(n: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut a = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0f64..1.0));
    let mut shift = 0.0f64;
    for i in 0..n {
        let radius: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
        shift = shift.max(a[(i, i)] + radius);
    }
    // Only part of the Gershgorin shift: still stable for these seeds (the
    // solver would error otherwise, which the bench asserts), but with a
    // realistic spread of eigenvalues and complex pairs.
    let shift = 0.5 * shift;
    for i in 0..n {
        a[(i, i)] -= shift;
    }
    let b = Mat::from_fn(n, 2, |_, _| rng.random_range(-1.0f64..1.0));
    let q = &b * b.transpose();
    (a, q)
}

fn bench_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("lyapunov_solve");
    for &n in &[4usize, 5, 8, 13, 14, 30, 60] {
        let (a, q) = system(n, 0xbe7c_0000 + n as u64);
        let mut solver = LyapunovSolver::new(n);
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

criterion_group!(benches, bench_solve);
criterion_main!(benches);
