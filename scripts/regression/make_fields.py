#!/usr/bin/env python3
"""Writes N seeded random obstacle fields as environment YAML files (docs/environment_format.md).

The fields exercise what the planner meets: forests of vertical poles, fields of thin strings at
random orientations, and rooms of rotated boxes. The same seed always writes the same bytes
(Python's random.Random is a Mersenne Twister with a documented, version-stable sequence for
random() and uniform()). Used by dump_outputs.sh to compare two builds output for output.

usage: make_fields.py OUT_DIR [N] [SEED]
"""
import math
import os
import random
import sys


def fmt(v):
    return "[" + ", ".join(f"{x:.6f}" for x in v) + "]"


def forest(rng, name):
    n = rng.randint(5, 40)
    lx, ly, h = rng.uniform(1.0, 3.0), rng.uniform(0.8, 2.0), 1.0
    lines = []
    for i in range(n):
        x, y = rng.uniform(0.3, lx + 0.3), rng.uniform(0, ly)
        r = rng.uniform(0.01, 0.05)
        lines.append(f"  - {{name: pole_{i}, type: cylinder, from: {fmt([x, y, -0.05])}, "
                     f"to: {fmt([x, y, h + 0.05])}, radius: {r:.6f}}}")
    return lx + 0.6, ly, h, lines


def strings(rng, name):
    n = rng.randint(3, 25)
    lx, ly, h = rng.uniform(1.0, 2.0), 1.0, 1.0
    lines = []
    for i in range(n):
        x = rng.uniform(0.3, lx + 0.3)
        a = [x + rng.uniform(-0.2, 0.2), rng.uniform(0, ly), rng.uniform(0, h)]
        b = [x + rng.uniform(-0.2, 0.2), rng.uniform(0, ly), rng.uniform(0, h)]
        if math.dist(a, b) < 0.3:
            continue
        lines.append(f"  - {{name: string_{i}, type: cylinder, from: {fmt(a)}, to: {fmt(b)}, "
                     f"radius: 0.00125}}")
    return lx + 0.6, ly, h, lines


def boxes(rng, name):
    n = rng.randint(2, 12)
    lx, ly, h = rng.uniform(1.5, 3.0), rng.uniform(1.0, 2.0), 1.2
    lines = []
    for i in range(n):
        c = [rng.uniform(0.4, lx + 0.2), rng.uniform(0, ly), rng.uniform(0, h)]
        s = [rng.uniform(0.05, 0.4) for _ in range(3)]
        rpy = [rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3.1, 3.1)]
        lines.append(f"  - {{name: box_{i}, type: box, center: {fmt(c)}, size: {fmt(s)}, "
                     f"rpy: {fmt(rpy)}}}")
    return lx + 0.6, ly, h, lines


def main():
    out = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    os.makedirs(out, exist_ok=True)
    kinds = [forest, strings, boxes]
    for k in range(n):
        rng = random.Random(seed * 100003 + k)
        kind = kinds[k % len(kinds)]
        name = f"field_{k:03d}_{kind.__name__}"
        lx, ly, h, lines = kind(rng, name)
        radius = rng.uniform(0.03, 0.06)
        text = [f'description: "regression field {k} ({kind.__name__}, seed {seed})"',
                f"vehicle_radius: {radius:.6f}",
                f"bounds: {{min: [0, 0, 0], max: {fmt([lx, ly, h])}}}",
                f"start: {fmt([0.12, ly / 2, h / 2])}",
                f"goal: {fmt([lx - 0.12, ly / 2, h / 2])}",
                "obstacles:"] + lines
        with open(os.path.join(out, name + ".yaml"), "w") as f:
            f.write("\n".join(text) + "\n")


if __name__ == "__main__":
    main()
