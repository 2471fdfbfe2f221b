#!/usr/bin/env bash
# Instructions per quarter-car design point, by callgrind: benches/point_loop
# at 2 000 and 12 000 points, the difference over 10 000 (start-up cancels).
# Needs valgrind (apt install valgrind). Usage: scripts/instructions.sh [CASE...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bench point_loop --quiet
bin=$(ls -t target/release/deps/point_loop-* | grep -v '\.d$' | head -1)
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 |
    awk '/Collected/ { gsub(",", "", $4); print $4 }'
}
names=("white" "white + Wk" "w = 2.1" "w = 2.1 + Wk")
for c in "${@:-0 1 2 3}"; do
  for k in $c; do
    a=$(count 2000 "$k"); b=$(count 12000 "$k")
    echo "${names[$k]}: $(( (b - a) / 10000 )) instructions per point"
  done
done
