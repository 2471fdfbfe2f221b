#!/usr/bin/env python3
"""`regenopt pareto` on a 10^6-row points.csv, whole process, against
moocore's in-memory `is_nondominated` on the same points, in the same run.

Runs a bundled 10^6-point quarter-car study (or takes --csv FILE), loads
the objective columns with numpy (not timed), then, interleaved, times
moocore.is_nondominated on them (in memory, one thread) and the whole
`regenopt pareto FILE --min ... --max ... --out ...` process (read, parse,
front, pareto.csv and .svg written), best of --repeat each, checks that
both find the same non-dominated objective vectors, and prints the ratio.
With the bundled study it also runs the study with `--format parquet` and
times `regenopt pareto` on that `points.parquet` in the same rounds (its
front must be the CSV one's, byte for byte).

    pip install moocore numpy
    cargo build --release
    python3 scripts/pareto_csv_vs_moocore.py [--csv points.csv] [--repeat 5]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import moocore
import numpy as np

STUDY = """name = "pareto-input"

[vehicle]
model = "quarter"
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
coil_resistance = 2.0
load_resistance = 35.0

[road]
kind = "iso8608"
class = "C"
speed = 30.0

[grid]
"actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 100 }
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 100, scale = "log" }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 100 }
"""

OBJECTIVES = [("a_w_rms", "min"), ("tire_load_ratio", "min"), ("power_mean", "max")]


def objective_matrix(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    cols = [header.index(c) for c, _ in OBJECTIVES]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    sign = np.array([1.0 if s == "min" else -1.0 for _, s in OBJECTIVES])
    return data * sign


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv", help="a points.csv with the objective columns (default: run the bundled study)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--bin", default=None, help="regenopt binary (default target/release/regenopt)")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = args.bin or os.path.join(root, "target", "release", "regenopt")
    if not os.path.exists(exe):
        sys.exit(f"{exe}: build it first (cargo build --release)")
    with tempfile.TemporaryDirectory() as tmp:
        csv = args.csv
        parquet = None
        if csv is None:
            study = os.path.join(tmp, "study.toml")
            with open(study, "w") as f:
                f.write(STUDY)
            for fmt in ["csv", "parquet"]:
                subprocess.run([exe, "run", study, "--out", os.path.join(tmp, fmt), "--quiet",
                                "--format", fmt], check=True, capture_output=True)
            csv = os.path.join(tmp, "csv", "points.csv")
            parquet = os.path.join(tmp, "parquet", "points.parquet")
        points = np.ascontiguousarray(objective_matrix(csv))
        out = os.path.join(tmp, "front.csv")
        out_parquet = os.path.join(tmp, "front-parquet.csv")

        def pareto(data, out):
            cmd = [exe, "pareto", data, "--out", out]
            for c, s in OBJECTIVES:
                cmd += [f"--{s}", c]
            return cmd

        best_moo = best_reg = best_par = float("inf")
        for _ in range(args.repeat):
            t = time.perf_counter()
            mask = moocore.is_nondominated(points)
            best_moo = min(best_moo, time.perf_counter() - t)
            t = time.perf_counter()
            subprocess.run(pareto(csv, out), check=True, capture_output=True)
            best_reg = min(best_reg, time.perf_counter() - t)
            if parquet:
                t = time.perf_counter()
                subprocess.run(pareto(parquet, out_parquet), check=True, capture_output=True)
                best_par = min(best_par, time.perf_counter() - t)
        ours = objective_matrix(out)
        theirs = points[mask]
        key = lambda a: a[np.lexsort(a.T[::-1])]
        if ours.shape != theirs.shape or not np.array_equal(key(ours), key(theirs)):
            sys.exit(f"the fronts differ: regenopt {len(ours)} rows, moocore {len(theirs)}")
        size = os.path.getsize(csv) / 1e6
        print(f"moocore {moocore.__version__}, numpy {np.__version__}; {len(points)} rows "
              f"({size:.0f} MB), objectives {', '.join(f'{s} {c}' for c, s in OBJECTIVES)}; best of {args.repeat}")
        print("| input | front | moocore is_nondominated, in memory, s | regenopt pareto, whole process, s | ratio |")
        print("|---|---:|---:|---:|---:|")
        print(f"| points.csv | {len(ours)} | {best_moo:.3f} | {best_reg:.3f} | {best_reg / best_moo:.2f} |")
        if parquet:
            with open(out, "rb") as a, open(out_parquet, "rb") as b:
                if a.read() != b.read():
                    sys.exit("the front from points.parquet differs from the front from points.csv")
            size = os.path.getsize(parquet) / 1e6
            print(f"| points.parquet ({size:.0f} MB) | {len(ours)} | {best_moo:.3f} | {best_par:.3f} | {best_par / best_moo:.2f} |")


if __name__ == "__main__":
    main()
