#!/usr/bin/env python3
"""Issue 17's sweeps: mazes of 4 x 4 to 10 x 10 cells, forests of 100 to 3000 poles over 2 to
20 m (at the dense forest's density, 16.7 poles per square metre), and string fields of 50 to
1000 strings, each planned by one or more clutterfly binaries in the same run. Prints a Markdown
table per binary and field: status, regions, pieces, branch-and-bound nodes, root bound / lower
bound (of the assignment), proven gap, and the wall time of each stage (median of --repeat runs,
the binaries interleaved run by run so that they see the same machine load). Each field also gets
the number of obstacles near the route (their axis within --near metres, default 0.5, of the
straight start-goal segment), and after the table, for each kind of field and binary, the
exponent k of a least-squares fit of regions s ~ c n^k over those counts (log-log).

Fields are seeded (Python's random, version-stable), so every run plans the same files.

usage: sweeps.py OUT_DIR BINARY [BINARY ...] [--repeat 1] [--only forest|strings|maze]
                 [--near 0.5] [--skip-above N]   (fields with more than N obstacles are left out)
"""
import argparse
import json
import math
import os
import random
import re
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


def _point_segment(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    den = sum(x * x for x in ab)
    t = 0.0 if den == 0 else max(0.0, min(1.0, sum((p[i] - a[i]) * ab[i] for i in range(3)) / den))
    return math.dist(p, [a[i] + t * ab[i] for i in range(3)])


def _segment_segment(a, b, c, d):
    """Distance between segments [a, b] and [c, d]: the distance from a point of [a, b] to [c, d]
    is convex along [a, b], so a ternary search (bounded: 100 steps) finds its minimum."""
    lo, hi = 0.0, 1.0
    f = lambda t: _point_segment([a[i] + t * (b[i] - a[i]) for i in range(3)], c, d)
    for _ in range(100):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        if f(m1) <= f(m2):
            hi = m2
        else:
            lo = m1
    return f(0.5 * (lo + hi))


_VEC = r"\[\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*\]"


def near_route(path, near):
    """(obstacles, obstacles whose axis passes within `near` m of the start-goal segment) of a
    field written by this script or maze.py (cylinders by from/to; other obstacles by centre)."""
    text = open(path).read()
    vec = lambda key: [float(x) for x in re.search(key + r":\s*" + _VEC, text).groups()]
    start, goal = vec("start"), vec("goal")
    total = close = 0
    for line in text.splitlines():
        if not line.lstrip().startswith("- {"):
            continue
        total += 1
        ends = re.findall(r"(?:from|to):\s*" + _VEC, line)
        if len(ends) == 2:
            a, b = [[float(x) for x in e] for e in ends]
            dist = _segment_segment(a, b, start, goal)
        else:
            c = re.search(r"(?:center|position):\s*" + _VEC, line)
            if not c:
                continue
            dist = _point_segment([float(x) for x in c.groups()], start, goal)
        close += dist <= near
    return total, close


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("binaries", nargs="+")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--only", choices=["forest", "strings", "maze"])
    ap.add_argument("--near", type=float, default=0.5)
    ap.add_argument("--skip-above", type=int, default=0)
    a = ap.parse_args()
    print("| field | obstacles | near route | binary | status | regions | pieces | nodes | "
          "root bound / lower bound | gap | regions s | assignment s | polish s | certificate s | "
          "total s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    fits = {}
    for kind, label, path in fields(a.out, a.only):
        total, close = near_route(path, a.near)
        if a.skip_above and total > a.skip_above:
            print(f"| {label} | {total} | {close} | (left out: more than {a.skip_above} obstacles) |",
                  flush=True)
            continue
        runs = {b: [] for b in range(len(a.binaries))}
        for _ in range(a.repeat):
            for b, binary in enumerate(a.binaries):
                runs[b].append(plan(binary, path, os.path.join(a.out, f"out_{b}.json")))
        for b, binary in enumerate(a.binaries):
            j = runs[b][0]
            pl = j.get("planner", {}) or {}
            def med(key):
                vals = [r.get("planner", {}).get(key) for r in runs[b]]
                vals = [v for v in vals if isinstance(v, (int, float))]
                return statistics.median(vals) if vals else None
            fmt = lambda v: "-" if v is None else f"{v:.3f}"
            root = pl.get("assignment_root_bound", pl.get("root_bound"))
            lower = pl.get("assignment_lower_bound", pl.get("lower_bound"))
            ratio = f"{root / lower:.3f}" if isinstance(root, (int, float)) and lower else "-"
            gap = pl.get("assignment_gap", pl.get("gap"))
            t_regions = med("time_regions_s")
            if t_regions and close > 0:
                fits.setdefault((kind, b), []).append((close, t_regions))
            print(f"| {label} | {total} | {close} | {os.path.basename(binary)} | {j.get('status')} | "
                  f"{j.get('regions', '-')} | {j.get('pieces', '-')} | "
                  f"{pl.get('assignment_nodes', pl.get('nodes', '-'))} | {ratio} | "
                  f"{'-' if gap is None else f'{100 * gap:.2g} %'} | {fmt(t_regions)} | "
                  f"{fmt(med('time_assignment_s'))} | {fmt(med('time_polish_s'))} | "
                  f"{fmt(med('time_certificate_s'))} | {fmt(med('time_total_s'))} |", flush=True)
    print()
    for (kind, b), pts in sorted(fits.items()):
        if len(pts) < 2:
            continue
        xs = [math.log(n) for n, _ in pts]
        ys = [math.log(t) for _, t in pts]
        mx, my = statistics.fmean(xs), statistics.fmean(ys)
        k = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        print(f"{kind}, {os.path.basename(a.binaries[b])}: regions s ~ n^{k:.2f} over n = "
              f"{', '.join(str(n) for n, _ in pts)} obstacles near the route", flush=True)


if __name__ == "__main__":
    main()
