#!/usr/bin/env python3
"""Compares two folders written by dump_outputs.sh (two builds on the same inputs).

Exit codes, trajectories (durations, control points, piece regions), regions (A, b, ellipsoids,
seeds), certificates and the planner's statuses and costs must agree: numbers to a relative or
absolute 1e-12, everything else exactly. Wall-clock times, the paths written and the program
version are ignored. Statistics keys renamed on purpose are matched through RENAMED (old name:
new name). Prints one line per difference and a summary; exits 1 if anything differs.

usage: compare_outputs.py BEFORE_DIR AFTER_DIR
"""
import json
import math
import os
import sys

TOL = 1e-12
# Keys whose values are wall-clock times or locations, not results.
IGNORED = {"timing_s", "written", "generator", "solve_seconds", "elapsed_seconds"}
# Planner statistics renamed by the redesign (old key in BEFORE: key in AFTER).
RENAMED = {
    "binaries": "assignment_binaries",
    "nodes": "assignment_nodes",
    "lower_bound": "assignment_lower_bound",
    "root_bound": "assignment_root_bound",
    "gap": "assignment_gap",
    "cost": "trajectory_cost",
}


def ignored(key):
    return key in IGNORED or key.startswith("time_")


def same_number(a, b):
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= TOL * max(1.0, abs(a), abs(b))


def compare(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k, va in a.items():
            if ignored(k):
                continue
            kb = k if k in b else RENAMED.get(k, k) if path.endswith("planner") else k
            if kb not in b:
                out.append(f"{path}.{k}: missing after")
                continue
            compare(va, b[kb], f"{path}.{k}", out)
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} entries before, {len(b)} after")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, f"{path}[{i}]", out)
        return
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if not same_number(a, b):
            out.append(f"{path}: {a!r} before, {b!r} after")
        return
    if a != b:
        out.append(f"{path}: {a!r} before, {b!r} after")


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        return None
    except json.JSONDecodeError as e:
        return {"<unparsable>": str(e)}


def main():
    before, after = sys.argv[1], sys.argv[2]
    names = sorted({f.split(".")[0] for f in os.listdir(before) if f.endswith(".plan.rc")})
    diffs = 0
    compared = 0
    for name in names:
        out = []
        for kind in ("plan", "regions"):
            ra = open(os.path.join(before, f"{name}.{kind}.rc")).read().strip()
            path_b = os.path.join(after, f"{name}.{kind}.rc")
            rb = open(path_b).read().strip() if os.path.exists(path_b) else "<missing>"
            if ra != rb:
                out.append(f"{kind} exit code: {ra} before, {rb} after")
        for suffix in ("traj.json", "regions.json", "plan.stdout", "regions.stdout"):
            a = load_json(os.path.join(before, f"{name}.{suffix}"))
            b = load_json(os.path.join(after, f"{name}.{suffix}"))
            if a is None and b is None:
                continue
            if (a is None) != (b is None):
                out.append(f"{suffix}: {'absent' if a is None else 'present'} before, "
                           f"{'absent' if b is None else 'present'} after")
                continue
            compare(a, b, suffix, out)
        compared += 1
        if out:
            diffs += 1
            print(f"{name}: {len(out)} differences")
            for line in out[:20]:
                print(f"  {line}")
    print(f"compare_outputs: {compared} environments, {compared - diffs} identical, {diffs} differ")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
