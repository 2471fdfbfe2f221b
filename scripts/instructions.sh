#!/usr/bin/env bash
# Instructions per design point, by callgrind: benches/point_loop at 2 000
# and 12 000 points, the difference over 10 000 (start-up cancels); the
# multi-wheel cases 4-6 (full-7dof highway, half-4dof, full-7dof on identical
# tracks) at 20 and 120 points,
# the difference over 100. Needs valgrind (apt install valgrind).
# Usage: scripts/instructions.sh [CASE...] (default: the quarter car, 0-3)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bench point_loop --quiet
bin=$(ls -t target/release/deps/point_loop-* | grep -v '\.d$' | head -1)
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 |
    awk '/Collected/ { gsub(",", "", $4); print $4 }'
}
names=("white" "white + Wk" "w = 2.1" "w = 2.1 + Wk" "full-7dof highway + Wk" "half-4dof Padé-6 + Wk" "full-7dof identical, no delay + Wk")
for c in "${@:-0 1 2 3}"; do
  for k in $c; do
    if [ "$k" -ge 4 ]; then small=20; large=120; else small=2000; large=12000; fi
    a=$(count "$small" "$k"); b=$(count "$large" "$k")
    echo "${names[$k]}: $(( (b - a) / (large - small) )) instructions per point"
  done
done
