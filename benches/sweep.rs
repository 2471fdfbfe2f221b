//! Criterion benches of one design point (white road and fitted w = 2.1
//! road, with and without Wk): the structured kernel `regenopt run` uses and
//! the general dense route (`Design::evaluate_reference`) as the baseline
//! measured in the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use regenopt::bench::cases;
use regenopt::response::Evaluator;
use std::hint::black_box;

fn design_point(c: &mut Criterion) {
    let mut group = c.benchmark_group("design_point");
    for case in cases() {
        let mut ev = Evaluator::with_options(case.options);
        let mut i = 0usize;
        group.bench_function(format!("kernel/{}", case.name), |b| {
            b.iter(|| {
                let mut d = case.design;
                i += 1;
                d = d
                    .with("actuator.load_resistance", 5.0 + (i % 1000) as f64 * 0.2)
                    .unwrap();
                black_box(d.evaluate_with(&mut ev))
            })
        });
        group.bench_function(format!("general/{}", case.name), |b| {
            b.iter(|| black_box(case.design.evaluate_reference()))
        });
    }
    group.finish();
}

criterion_group!(benches, design_point);
criterion_main!(benches);
