#!/usr/bin/env bash
# The quarter car's time per design point against the kernel before the
# model-layer redesign (4deecda), in one run: both builds' point_loop (the
# same loop: set R in place, evaluate; ours in the sweep engine's blocks of
# 256), alternated ROUNDS times per case, each run the fastest of REPS
# passes. Prints every pair and the median new/old ratio per case.
# Usage: scripts/quarter_vs_baseline.sh [ROUNDS] [CASE...]  (default 6, 0-3)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-6}
shift || true
cases=${*:-0 1 2 3}
base=target/baseline-4deecda
if [ ! -d "$base" ]; then
  git worktree add --detach "$base" 4deecda >/dev/null
fi
# The old API: a Design's fields are public; a fresh copy per point.
cat >"$base/benches/point_loop.rs" <<'RS'
use regenopt::bench::cases;
use regenopt::response::{Evaluation, Evaluator};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (n, only) = (args.first().copied().unwrap_or(1000), args.get(1).copied());
    let reps: usize = std::env::var("REPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let mut fastest = f64::INFINITY;
    for _ in 0..reps {
        let start = Instant::now();
        for (k, case) in cases().into_iter().enumerate() {
            if only.is_some_and(|o| o != k) {
                continue;
            }
            let mut ev = Evaluator::with_options(case.options);
            let mut sink = 0.0;
            for i in 0..n {
                let mut d = case.design;
                d.actuator.load_resistance = 5.0 + (i % 1000) as f64 * 0.05;
                if let Evaluation::Stable(o) = d.evaluate_with(&mut ev) {
                    sink += o.a_rms;
                }
            }
            println!("{}: {n} points, Σ a_rms = {}", case.name, black_box(sink));
        }
        fastest = fastest.min(start.elapsed().as_secs_f64());
    }
    if reps > 1 {
        eprintln!("best {fastest:.4}");
    }
}
RS
grep -q 'name = "point_loop"' "$base/Cargo.toml" ||
  printf '\n[[bench]]\nname = "point_loop"\nharness = false\n' >>"$base/Cargo.toml"
(cd "$base" && cargo build --release --bench point_loop --quiet)
cargo build --release --bench point_loop --quiet
latest() { ls -t "$1"/target/release/deps/point_loop-* | grep -v '\.d$' | head -1; }
old=$(latest "$base")
new=$(latest .)
best() { REPS=6 "$1" "$2" "$3" 2>&1 >/dev/null | awk '/^best/ { print $2 }'; }
for c in $cases; do
  if [ "$c" -eq 0 ]; then n=300000; else n=150000; fi
  ratios=()
  for r in $(seq 1 "$rounds"); do
    a=$(best "$old" "$n" "$c")
    b=$(best "$new" "$n" "$c")
    ratios+=("$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.3f", b / a }')")
    echo "case $c round $r: old $a s, new $b s"
  done
  median=$(printf '%s\n' "${ratios[@]}" | sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }')
  echo "case $c: $n points, new/old median $median over $rounds rounds"
done
