//! A fixed-work loop over one of `regenopt bench`'s cases, for counting
//! instructions per design point under callgrind (docs/performance.md, "The
//! quarter car through the model layer"); not a criterion benchmark, and
//! `cargo bench` runs it once with a small N.
//!
//! `scripts/instructions.sh` runs it at two sizes and prints the difference
//! per point, so start-up cancels. Usage: `point_loop N CASE` (CASE 0–3:
//! white, white + Wk, w = 2.1, w = 2.1 + Wk; 4–5: the multi-wheel cases of
//! `wheel_cases`, full-7dof and half-4dof).
use regenopt::bench::{cases, wheel_cases};
use regenopt::design::Setters;
use regenopt::response::{Evaluation, Evaluator};
use std::hint::black_box;

fn main() {
    // As `regenopt run` and `bench` do: no threads inside a design point.
    faer::set_global_parallelism(faer::Par::Seq);
    // `cargo bench` passes `--bench`; positional arguments are ours.
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(1000);
    let only = args.get(1).copied();
    for (k, case) in cases().into_iter().chain(wheel_cases()).enumerate() {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let mut ev = Evaluator::with_options(case.options);
        let mut sink = 0.0;
        // As a grid over R runs it: the checked in-place setter, then the
        // evaluation.
        let setters = Setters::new(["actuator.load_resistance"]);
        let mut d = case.design;
        for i in 0..n {
            setters
                .set(&mut d, |_| 5.0 + (i % 1000) as f64 * 0.05)
                .expect("a physical resistance");
            if let Evaluation::Stable(o) = d.evaluate_with(&mut ev) {
                sink += o.a_rms();
            }
        }
        println!("{}: {n} points, Σ a_rms = {}", case.name, black_box(sink));
    }
}
