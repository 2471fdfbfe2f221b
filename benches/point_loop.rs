//! A fixed-work loop over one of `regenopt bench`'s cases, for counting
//! instructions per design point under callgrind (docs/performance.md, "The
//! quarter car through the model layer") and for timing one build against
//! another in alternated runs; not a criterion benchmark, and `cargo bench`
//! runs it once with a small N.
//!
//! `scripts/instructions.sh` runs it at two sizes and prints the difference
//! per point, so start-up cancels. Usage: `point_loop N CASE` (CASE 0–3:
//! white, white + Wk, w = 2.1, w = 2.1 + Wk; 4–6: the multi-wheel cases of
//! `wheel_cases`). With `REPS=K` in the environment the loop runs K times
//! and the fastest pass's seconds go to stderr (`best 0.1917`).
use regenopt::bench::{cases, loop_arguments, wheel_cases, Case};
use regenopt::design::{Design, Setters};
use regenopt::response::{finish_all, Evaluation, Evaluator};
use std::hint::black_box;
use std::time::Instant;

/// Points per block, as the sweep engine hands them out.
const BLOCK: usize = 256;

fn main() {
    let args = loop_arguments();
    let n = args.first().copied().unwrap_or(1000);
    let only = args.get(1).copied();
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let mut fastest = f64::INFINITY;
    for _ in 0..reps {
        let start = Instant::now();
        for (k, case) in cases().into_iter().chain(wheel_cases()).enumerate() {
            if only.is_none_or(|o| o == k) {
                let sink = run(&case, n);
                println!("{}: {n} points, Σ a_rms = {}", case.name, black_box(sink));
            }
        }
        fastest = fastest.min(start.elapsed().as_secs_f64());
    }
    if reps > 1 {
        eprintln!("best {fastest:.4}");
    }
}

/// `n` points of `case` over R as the sweep engine runs a grid: blocks of
/// 256, each point by the checked in-place setter and the evaluation, two
/// at a time side by side (`Design::evaluate_pair_with`) where the design
/// `Design::takes_pairs` (with `SINGLE=1` in the environment one at a time
/// always), then the block's deferred lift-off columns. Returns Σ a_rms.
fn run(case: &Case, n: usize) -> f64 {
    let mut ev = Evaluator::with_options(case.options).deferring_liftoff();
    let setters = Setters::new(["actuator.load_resistance"]);
    // Per block as the engine decides it (every point here is of one kind).
    let paired = std::env::var_os("SINGLE").is_none() && case.design.takes_pairs(case.options);
    let [mut a, mut b] = [case.design; 2];
    let set = |d: &mut Design, i: usize| {
        setters
            .set(d, |_| 5.0 + (i % 1000) as f64 * 0.05)
            .expect("a physical resistance");
    };
    let mut block = Vec::with_capacity(BLOCK);
    let mut sink = 0.0;
    for first in (0..n).step_by(BLOCK) {
        block.clear();
        let end = (first + BLOCK).min(n);
        for i in (first..end).step_by(2) {
            set(&mut a, i);
            if i + 1 == end {
                block.push(a.evaluate_with(&mut ev));
                break;
            }
            set(&mut b, i + 1);
            if paired {
                block.extend(Design::evaluate_pair_with([&a, &b], &mut ev));
            } else {
                block.push(a.evaluate_with(&mut ev));
                block.push(b.evaluate_with(&mut ev));
            }
        }
        finish_all(&mut block);
        for e in &block {
            if let Evaluation::Stable(o) = e {
                sink += o.a_rms();
            }
        }
    }
    sink
}
