#!/usr/bin/env python3
"""regenopt's multi-wheel design points against scipy's, in the same run.

Runs `regenopt bench --wheels --export DIR` (the structured route's rates on
one thread and on every thread, each case's design point written to DIR),
then, for every case, times scipy on one core doing the complete design
point: build the augmented system from the vehicle's A and B, its road
realisation and the Wk filter, eliminate the warp invariant, solve the
Lyapunov equation (`scipy.linalg.solve_continuous_lyapunov`), and compute
every output column (RMS signals, tire-load ratios, Wk RMS, mean and RMS
power, L10 life, lift-off probability). scipy's outputs are checked
against regenopt's (relative 1e-6) before its rate is reported.

Usage: python3 scripts/multiwheel_vs_scipy.py [--quick] [--regenopt PATH]
Pin BLAS to one thread for a one-core rate (the script sets
OPENBLAS_NUM_THREADS=1 etc. before importing numpy).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import numpy as np  # noqa: E402
from scipy.linalg import solve_continuous_lyapunov  # noqa: E402
from scipy.special import erf, erfc  # noqa: E402

# Targets of the issue, points/s on the machine's threads.
TARGETS = {0: 50_000, 2: 100_000}


def load(path):
    """Matrices and columns of one exported design point."""
    mats, columns, name = {}, [], ""
    with open(path) as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        head = lines[i].split()
        if head[0] == "case":
            name = lines[i][5:]
            i += 1
        elif head[0] == "column":
            columns.append((head[1], float(head[2]), " ".join(head[3:])))
            i += 1
        else:
            rows, cols = int(head[1]), int(head[2])
            data = [[float(v) for v in lines[i + 1 + r].split()] for r in range(rows)]
            mats[head[0]] = np.array(data, dtype=float).reshape(rows, cols)
            i += 1 + rows
    return name, mats, columns


def gaussian_cubic_mean(mean, sigma):
    if sigma == 0.0:
        return abs(mean) ** 3
    m = mean / sigma
    tail = np.sqrt(2 / np.pi) * (2 + m * m) * np.exp(-0.5 * m * m)
    body = m * (m * m + 3) * erf(m / np.sqrt(2))
    return sigma ** 3 * (tail + body)


def design_point(mats, columns):
    """Every output column of the design point, as regenopt defines them."""
    a, b = mats["A"], mats["B"]
    n, m = b.shape
    ar, gr, cu, du = mats["Ar"], mats["Gr"], mats["Cu"], mats["Du"]
    nr = ar.shape[0]
    signals = mats["signals"]
    wk = "Aw" in mats
    nw = mats["Aw"].shape[0] if wk else 0
    big = n + nr + nw
    # Build: x' = A x + B (Cu r + Du w), r' = Ar r + Gr w, x_w' = Aw x_w + bw a.
    aa = np.zeros((big, big))
    aa[:n, :n] = a
    aa[:n, n:n + nr] = b @ cu
    aa[n:n + nr, n:n + nr] = ar
    g = np.zeros((big, gr.shape[1]))
    g[:n] = b @ du
    g[n:n + nr] = gr
    if wk:
        aa[n + nr:, n + nr:] = mats["Aw"]
        aa[n + nr:, :n] = mats["bw"] @ signals[:1, :n]
    # The warp invariant h·x = 0 (full car): eliminate the front-left tire
    # deflection, x = T x_r.
    t = np.eye(big)
    if "warp_g" in mats:
        h = np.zeros(big)
        h[:n] = mats["warp_g"][0]
        h[n:n + nr] = mats["warp_W"][0]
        k = 4
        keep = [i for i in range(big) if i != k]
        t = np.zeros((big, big - 1))
        for j, i in enumerate(keep):
            t[i, j] = 1.0
            t[k, j] = -h[i] / h[k]
        aa = (aa @ t)[keep]
        g = g[keep]
    p = t @ solve_continuous_lyapunov(aa, -g @ g.T) @ t.T
    pv = p[:n, :n]
    sig = signals[:, :n]
    var = np.einsum("ij,jk,ik->i", sig, pv, sig)
    rms = np.sqrt(np.maximum(var, 0.0))
    forms = []
    k = 0
    while f"power{k}" in mats:
        q = mats[f"power{k}"][:n, :n]
        qp = q @ pv
        tr = np.trace(qp)
        forms.append((tr, tr * tr + 2 * np.sum(qp * qp.T)))
        k += 1
    a_w = np.sqrt(mats["cw"] @ p[n + nr:, n + nr:] @ mats["cw"].T)[0, 0] if wk else np.nan
    scales, act = mats["scales"][0], mats["actuators"]
    values = [np.nan] * len(columns)
    # Aggregates (Max, Min over other columns) after the columns they read.
    order = sorted(range(len(columns)), key=lambda i: columns[i][2].startswith(("Max", "Min")))
    for i in order:
        rule = columns[i][2]
        kind, args = re.match(r"(\w+)(?:\((.*)\))?", rule).groups()
        nums = [int(v) for v in re.findall(r"\d+", args or "")]
        if kind == "Rms":
            v = rms[nums[0]]
        elif kind == "RmsScaled":
            v = rms[nums[0]] * scales[nums[1]]
        elif kind == "WeightedRms":
            v = a_w
        elif kind == "PowerMean":
            v = forms[nums[0]][0]
        elif kind == "PowerRms":
            v = np.sqrt(max(forms[nums[0]][1], 0.0))
        elif kind == "LifeHours":
            c, lead, preload = act[nums[0]]
            s = nums[0]
            force, stroke = rms[s_force[s]], rms[s_stroke[s]]
            cubic = gaussian_cubic_mean(preload, force)
            travel = c ** 3 / cubic * lead * 1e6
            v = travel / (np.sqrt(2 / np.pi) * stroke * 3600.0)
        elif kind == "Liftoff":
            ratio = rms[nums[0]] * scales[nums[1]]
            v = 0.5 * erfc(1 / (ratio * np.sqrt(2))) if ratio > 0 else 0.0
        elif kind == "Max":
            v = max(values[j] for j in nums)
        elif kind == "Min":
            v = min(values[j] for j in nums)
        else:
            raise ValueError(rule)
        values[i] = v
    return values


# Force and stroke-velocity signals of actuator c (corners::build: per
# corner five signals after the body's, the fifth the force, the fourth
# the stroke velocity); set per case in main().
s_force, s_stroke = {}, {}


def scipy_rate(mats, columns, budget):
    design_point(mats, columns)
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < budget:
        design_point(mats, columns)
        calls += 1
    return calls / (time.perf_counter() - start)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--regenopt", default="target/release/regenopt")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [args.regenopt, "bench", "--wheels", "--export", tmp]
        if args.quick:
            cmd.append("--quick")
        bench = subprocess.run(cmd, capture_output=True, text=True, check=True)
        print(bench.stdout)
        rates = [line.split("\t") for line in open(os.path.join(tmp, "rates.txt")).read().splitlines()]
        print("| multi-wheel design point | states (dense) | regenopt, %s threads, points/s | scipy, 1 core, points/s | ratio | target |" % rates[0][2])
        print("|---|---:|---:|---:|---:|---:|")
        failed = False
        for k, name, threads, pool, single in rates:
            k = int(k)
            _, mats, columns = load(os.path.join(tmp, f"{k}.txt"))
            nb = mats["signals"].shape[0] - 5 * mats["actuators"].shape[0]
            for c in range(mats["actuators"].shape[0]):
                s_force[c] = nb + 5 * c + 4
                s_stroke[c] = nb + 5 * c + 3
            got = design_point(mats, columns)
            scale = {col: abs(want) for col, want, _ in columns}
            for (col, want, _), v in zip(columns, got):
                if np.isnan(want) and np.isnan(v):
                    continue
                # On identical tracks roll is not excited: regenopt's is
                # exactly 0, scipy's its round-off.
                floor = 1e-4 * scale.get("pitch_acc_rms", 0.0) if col == "roll_acc_rms" else 0.0
                if abs(v - want) > max(1e-6 * max(abs(want), 1e-300), floor):
                    sys.exit(f"{name}: scipy's {col} = {v!r}, regenopt's {want!r}")
            rate = scipy_rate(mats, columns, 1.0 if args.quick else 3.0)
            states = mats["A"].shape[0] + mats["Ar"].shape[0] + (mats["Aw"].shape[0] if "Aw" in mats else 0)
            states -= 1 if "warp_g" in mats else 0
            target = TARGETS.get(k)
            ratio = float(pool) / rate
            mark = "" if target is None else (f"{target} ({'met' if float(pool) >= target else 'not met'})")
            failed |= target is not None and float(pool) < target
            print(f"| {name} | {states} | {float(pool):.0f} | {rate:.0f} | {ratio:.0f}x | {mark} |")
        return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
