#!/usr/bin/env python3
"""Mean speed / vmax of `plan --max-speed V` (uniform timing) against `plan --max-speed V
--time-allocation` on the given environments at V = 1, 2, 3 m/s; path length from the
trajectory file, sampled at 200 points per piece.

With SPLIT=1 in the environment, a third column: `--time-allocation --time-allocation-split`.

usage: [SPLIT=1] /usr/bin/python3 scripts/regression/mean_speed.py CLUTTERFLY ENV [ENV ...]"""
import json, subprocess, sys, os, math
from math import comb
B = sys.argv[1]; envs = sys.argv[2:]
env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
def path_length(tj):
    L = 0.0
    for p in tj["trajectory"]["pieces"]:
        P = p["control_points"]; d = len(P) - 1
        prev = None
        for k in range(201):
            s = k / 200
            x = [sum(comb(d, i) * s**i * (1 - s)**(d - i) * P[i][c] for i in range(d + 1)) for c in range(3)]
            if prev: L += math.dist(x, prev)
            prev = x
    return L
configs = [[], ["--time-allocation"]]
if os.environ.get("SPLIT") == "1": configs.append(["--time-allocation", "--time-allocation-split"])
names = ["uniform", "allocation", "allocation + split"][:len(configs)]
print("| field | vmax | " + " | ".join(f"{n}: duration s | mean/vmax" for n in names) + " | path m |")
print("|---|---|" + "---|---|" * len(configs) + "---|")
for e in envs:
    for v in (1, 2, 3):
        row = []
        for extra in configs:
            out = f"/tmp/ms_{len(extra)}.json"
            p = subprocess.run([B, "plan", e, "--max-speed", str(v), "--quiet", "-o", out] + extra, capture_output=True, text=True, env=env)
            if p.returncode != 0:
                row.append(None); continue
            tj = json.load(open(out)); T = tj["trajectory"]["total_duration_s"]; L = path_length(tj)
            row.append((T, L / T / v, L))
        def f(r): return ("-", "-") if r is None else (f"{r[0]:.2f}", f"{r[1]:.2f}")
        L = next((r[2] for r in row if r), float("nan"))
        print(f"| {os.path.basename(e)} | {v} | " + " | ".join(f"{f(r)[0]} | {f(r)[1]}" for r in row) + f" | {L:.1f} |", flush=True)
