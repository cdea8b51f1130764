#!/usr/bin/env python3
"""How many obstacles the segmentation's Monte-Carlo samples reach, against those near the route:
an estimate of what a lazy inflation (an obstacle inflated only when a query first needs it) could
skip without changing any output.

Every sample's clearance bound (regions/iris.h, ObstacleSet::ClearanceBound: the minimum over the
obstacles of a per-obstacle term, over the whole bounds) needs the exact inflated polytope of at
least the obstacle that attains the minimum, so an exact lazy scheme inflates at least every
obstacle that is some sample's nearest. Model: each obstacle is its cylinder axis (from, to) with
radius rho + r (r = 0.05 m: the fields' vehicle radius 0.04 m plus the CLI's 1 cm tracking
margin); 4000 samples uniform over the bounds (numpy, seed 1: a different draw from the
segmentation's std::mt19937, the same distribution). "Near the route": sweeps.py's count (axis
within 0.5 m of the start-goal segment).

usage: /usr/bin/python3 bench/sample_reach.py OUT_DIR [FIELD.yaml ...]
       (writes sweeps.py's forest and string fields to OUT_DIR, then the table; extra YAML files
       of cylinders are added to it)
"""
import importlib.util
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "sweeps", os.path.join(HERE, "..", "scripts", "regression", "sweeps.py"))
sweeps = importlib.util.module_from_spec(spec)
spec.loader.exec_module(sweeps)
VEC = r"\[\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*\]"


def reach(path, r=0.05, samples=4000):
    text = open(path).read()
    rows = re.findall(r"from: " + VEC + r", to: " + VEC + r", radius: ([-0-9.eE+]+)", text)
    cyl = np.array([[float(x) for x in row] for row in rows])
    lo = np.array([float(x) for x in re.search(r"min: " + VEC, text).groups()])
    hi = np.array([float(x) for x in re.search(r"max: " + VEC, text).groups()])
    s = np.random.default_rng(1).uniform(lo, hi, size=(samples, 3))
    a, b, rho = cyl[:, 0:3], cyl[:, 3:6], cyl[:, 6]
    best = np.full(samples, np.inf)
    arg = np.zeros(samples, dtype=int)
    for j in range(len(cyl)):  # one pass per obstacle: bounded by the field
        ab = b[j] - a[j]
        t = np.clip(((s - a[j]) @ ab) / ab.dot(ab), 0.0, 1.0)
        d = np.linalg.norm(s - (a[j] + t[:, None] * ab), axis=1) - rho[j] - r
        closer = d < best
        best[closer] = d[closer]
        arg[closer] = j
    return len(cyl), len(set(arg.tolist())), sweeps.near_route(path, 0.5)[1]


def main():
    out = sys.argv[1]
    fields = [(desc, path) for kind in ("forest", "strings") for _, desc, path in sweeps.fields(out, kind)]
    fields += [(os.path.basename(p), p) for p in sys.argv[2:]]
    print("| field | obstacles | the nearest of some sample | near the route (0.5 m) |")
    print("|---|---|---|---|")
    for desc, path in fields:
        n, reached, near = reach(path)
        print(f"| {desc} | {n} | {reached} ({100 * reached / n:.0f} %) | {near} ({100 * near / n:.0f} %) |")


if __name__ == "__main__":
    main()
