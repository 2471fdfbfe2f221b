#!/usr/bin/env bash
# Whole-process `regenopt run` of two builds, alternated: the 10⁶-point
# study of scripts/pareto_csv_vs_moocore.py (white road + Wk) and the same
# without Wk, each as CSV and as Parquet; prints the sweep's seconds (as
# `run` reports them) and the whole process's (docs/performance.md, "A
# whole `run`"). The file, the overview and the warnings are all included.
# Usage: scripts/whole_run_ab.sh BIN_A BIN_B [ROUNDS (default 3)]
set -euo pipefail
a=$(realpath "$1"); b=$(realpath "$2"); rounds=${3:-3}
cd "$(dirname "$0")"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 - "$tmp" <<'PY'
import sys
src = open("pareto_csv_vs_moocore.py").read()
study = src.split('STUDY = """')[1].split('"""')[0]
open(f"{sys.argv[1]}/wk.toml", "w").write(study)
white = study.replace("[grid]", "[outputs]\nweighted_acceleration = false\n\n[grid]")
open(f"{sys.argv[1]}/white.toml", "w").write(white)
PY
echo "round study format build sweep_s whole_s"
for round in $(seq "$rounds"); do
  for study in wk white; do
    for format in csv parquet; do
      for build in A B; do
        exe=$a; [ "$build" = B ] && exe=$b
        rm -rf "$tmp/out"
        start=$(date +%s.%N)
        line=$("$exe" run "$tmp/$study.toml" --out "$tmp/out" --format "$format" --quiet 2>&1 | grep "points evaluated")
        end=$(date +%s.%N)
        sweep=$(echo "$line" | sed -E 's/.* in ([0-9.]+) s.*/\1/')
        echo "$round $study $format $build $sweep $(awk "BEGIN { printf \"%.3f\", $end - $start }")"
      done
    done
  done
done
