#!/usr/bin/env python3
"""First Pareto front of 10^6 random 3-objective points: regenopt vs moocore.

Generates the issue's two point sets with numpy (seeded), writes each to a
binary file, times moocore's `is_nondominated` (C, Kung's algorithm) on it
and the bench binary of `benches/pareto.rs` on the same file in the same
run (best of --repeat, single thread each), checks that both find exactly
the same non-dominated points, and prints the ratio.

    pip install moocore numpy
    python3 scripts/pareto_vs_moocore.py            # builds the bench if needed

The two cases: uniform in the unit cube; points on the simplex
x + y + z = 1 (moocore.generate_ndset "simplex") with each coordinate
perturbed by U(-5e-4, 5e-4), which leaves ~80 % of them on the front.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import moocore
import numpy as np

SIMPLEX_NOISE = 5e-4


def points(case, n, seed):
    rng = np.random.default_rng(seed)
    if case == "uniform cube":
        return rng.random((n, 3))
    s = moocore.generate_ndset(n, 3, "simplex", seed=seed)
    return s + rng.uniform(-SIMPLEX_NOISE, SIMPLEX_NOISE, size=(n, 3))


def bench_binary(root):
    out = subprocess.run(
        ["cargo", "bench", "--bench", "pareto", "--no-run", "--message-format=json"],
        cwd=root, check=True, capture_output=True, text=True,
    ).stdout
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == "pareto" \
                and "bench" in msg["target"]["kind"] and msg.get("executable"):
            return msg["executable"]
    sys.exit("cannot find the pareto bench binary")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = bench_binary(root)
    print(f"moocore {moocore.__version__}, numpy {np.__version__}; n = {args.n}, best of {args.repeat}")
    print("| case | front | moocore s | regenopt s | speed-up |")
    print("|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for case in ["uniform cube", "near simplex"]:
            p = np.ascontiguousarray(points(case, args.n, args.seed), dtype="<f8")
            path = os.path.join(tmp, "points.f64")
            mask_path = os.path.join(tmp, "mask.u8")
            p.tofile(path)
            best = float("inf")
            for _ in range(args.repeat):
                t = time.perf_counter()
                mask = moocore.is_nondominated(p)
                best = min(best, time.perf_counter() - t)
            env = dict(os.environ, REGENOPT_PARETO_POINTS=path, REGENOPT_PARETO_MASK=mask_path,
                       REGENOPT_PARETO_REPEAT=str(args.repeat), RAYON_NUM_THREADS="1")
            out = subprocess.run([exe], env=env, check=True, capture_output=True, text=True).stdout
            fields = dict(kv.split("=") for kv in out.split())
            ours = float(fields["rust_seconds"])
            our_mask = np.fromfile(mask_path, dtype=np.uint8).astype(bool)
            if not np.array_equal(our_mask, mask):
                sys.exit(f"{case}: the fronts differ ({our_mask.sum()} vs moocore {mask.sum()} points)")
            print(f"| {case} | {int(mask.sum())} | {best:.3f} | {ours:.3f} | {best / ours:.1f}x |")


if __name__ == "__main__":
    main()
