#!/usr/bin/env python3
"""Issue 17's sweeps: mazes of 4 x 4 to 10 x 10 cells, forests of 100 to 3000 poles over 2 to
20 m (at the dense forest's density, 16.7 poles per square metre), and string fields of 50 to
1000 strings, each planned by one or more clutterfly binaries in the same run. Prints a Markdown
table per binary and field: status, regions, pieces, branch-and-bound nodes, root bound / lower
bound (of the assignment), proven gap, and the wall time of each stage (median of --repeat runs).

Fields are seeded (Python's random, version-stable), so every run plans the same files.

usage: sweeps.py OUT_DIR BINARY [BINARY ...] [--repeat 1] [--only forest|strings|maze]
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def write_forest(path, poles, length, seed):
    rng = random.Random(seed)
    width = poles / (16.7 * (length - 1.0))
    width = max(width, 1.0)
    lines = []
    for i in range(poles):
        x = rng.uniform(0.5, length - 0.5)
        y = rng.uniform(0.0, width)
        r = rng.uniform(0.01, 0.025)
        lines.append(f"  - {{name: pole_{i}, type: cylinder, from: [{x:.4f}, {y:.4f}, -0.05], "
                     f"to: [{x:.4f}, {y:.4f}, 1.05], radius: {r:.4f}}}")
    with open(path, "w") as f:
        f.write(f"description: forest of {poles} poles over {length} x {width:.2f} m\n"
                "vehicle_radius: 0.04\n"
                f"bounds: {{min: [0, 0, 0], max: [{length}, {width:.4f}, 1.0]}}\n"
                f"start: [0.2, {width / 2:.4f}, 0.5]\n"
                f"goal: [{length - 0.2}, {width / 2:.4f}, 0.5]\n"
                "obstacles:\n" + "\n".join(lines) + "\n")


def write_strings(path, strings, length, seed):
    rng = random.Random(seed)
    width = height = 1.5
    lines = []
    i = 0
    while len(lines) < strings:
        x = rng.uniform(0.4, length - 0.4)
        a = [x + rng.uniform(-0.3, 0.3), rng.uniform(0, width), rng.uniform(0, height)]
        b = [x + rng.uniform(-0.3, 0.3), rng.uniform(0, width), rng.uniform(0, height)]
        i += 1
        if math.dist(a, b) < 0.4:
            continue
        lines.append(f"  - {{name: string_{len(lines)}, type: cylinder, "
                     f"from: [{a[0]:.4f}, {a[1]:.4f}, {a[2]:.4f}], "
                     f"to: [{b[0]:.4f}, {b[1]:.4f}, {b[2]:.4f}], radius: 0.00125}}")
    with open(path, "w") as f:
        f.write(f"description: {strings} strings over {length} x {width} x {height} m\n"
                "vehicle_radius: 0.04\n"
                f"bounds: {{min: [0, 0, 0], max: [{length}, {width}, {height}]}}\n"
                f"start: [0.15, {width / 2}, {height / 2}]\n"
                f"goal: [{length - 0.15}, {width / 2}, {height / 2}]\n"
                "obstacles:\n" + "\n".join(lines) + "\n")


def fields(out, only):
    os.makedirs(out, exist_ok=True)
    made = []
    if only in (None, "maze"):
        for n in (4, 6, 8, 10):
            path = os.path.join(out, f"maze_{n}x{n}.yaml")
            subprocess.run([sys.executable, os.path.join(HERE, "maze.py"), path, str(n)], check=True)
            made.append(("maze", f"{n} x {n} cells", path))
    if only in (None, "forest"):
        for poles, length in ((100, 2.0), (300, 5.0), (1000, 10.0), (3000, 20.0)):
            path = os.path.join(out, f"forest_{poles}.yaml")
            write_forest(path, poles, length, 17 + poles)
            made.append(("forest", f"{poles} poles, {length:g} m", path))
    if only in (None, "strings"):
        for strings, length in ((50, 2.0), (200, 4.0), (1000, 10.0)):
            path = os.path.join(out, f"strings_{strings}.yaml")
            write_strings(path, strings, length, 29 + strings)
            made.append(("strings", f"{strings} strings, {length:g} m", path))
    return made


def plan(binary, path, out_json):
    p = subprocess.run([binary, "plan", path, "--json", "--quiet", "-o", out_json],
                       capture_output=True, text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    try:
        j = json.loads(p.stdout)
    except json.JSONDecodeError:
        return {"status": f"exit {p.returncode}", "planner": {}, "timing_s": {}}
    j["exit"] = p.returncode
    return j


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("binaries", nargs="+")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--only", choices=["forest", "strings", "maze"])
    a = ap.parse_args()
    print("| field | binary | status | regions | pieces | nodes | root bound / lower bound | gap | "
          "regions s | assignment s | polish s | certificate s | total s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for kind, label, path in fields(a.out, a.only):
        for b, binary in enumerate(a.binaries):
            runs = [plan(binary, path, os.path.join(a.out, f"out_{b}.json")) for _ in range(a.repeat)]
            j = runs[0]
            pl = j.get("planner", {}) or {}
            def med(key):
                vals = [r.get("planner", {}).get(key) for r in runs]
                vals = [v for v in vals if isinstance(v, (int, float))]
                return f"{statistics.median(vals):.3f}" if vals else "-"
            root = pl.get("assignment_root_bound", pl.get("root_bound"))
            lower = pl.get("assignment_lower_bound", pl.get("lower_bound"))
            ratio = f"{root / lower:.3f}" if isinstance(root, (int, float)) and lower else "-"
            gap = pl.get("assignment_gap", pl.get("gap"))
            print(f"| {label} | {os.path.basename(binary)} | {j.get('status')} | {j.get('regions', '-')} | "
                  f"{j.get('pieces', '-')} | {pl.get('assignment_nodes', pl.get('nodes', '-'))} | {ratio} | "
                  f"{'-' if gap is None else f'{100 * gap:.2g} %'} | {med('time_regions_s')} | "
                  f"{med('time_assignment_s')} | {med('time_polish_s')} | {med('time_certificate_s')} | "
                  f"{med('time_total_s')} |", flush=True)


if __name__ == "__main__":
    main()
