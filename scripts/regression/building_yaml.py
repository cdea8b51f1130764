#!/usr/bin/env python3
"""Writes a generated building floor as a clutterfly YAML environment of voxel boxes, the way an
occupancy map (OctoMap, a voxelized scan) gives it: every occupied voxel one box obstacle.

The floor is 40 m x 20 m x 3 m: outer walls, a corridor 2 m wide along x (y from 9 to 11), eight
rooms 5 m wide on each side with a door 1 m wide and 2.1 m high onto the corridor, and in every
room a table (top at 0.75 m on four legs) and a shelf, placed at random (seeded) away from the
door. Walls are 0.1 m thick. A voxel of edge VOXEL (cells aligned to the origin) is occupied when
its centre lies in a wall or a piece of furniture; 0.1 m gives about 1.2e5 voxels, 0.05 m about
9e5. The route: start in the south-west room, goal in the north-east room, 37.7 m apart as the crow
flies and 48 m along the corridor through the two doors.

usage: scripts/regression/building_yaml.py OUT.yaml [VOXEL_M=0.1] [SEED=1] [--boxes]
  --boxes: the solid pieces as boxes (a few hundred) instead of voxels, for comparison."""
import math
import random
import sys

args = [a for a in sys.argv[1:] if not a.startswith("--")]
as_boxes = "--boxes" in sys.argv
out = args[0]
voxel = float(args[1]) if len(args) > 1 else 0.1
random.seed(int(args[2]) if len(args) > 2 else 1)
LX, LY, LZ = 40.0, 20.0, 3.0
T = 0.1            # wall thickness
DOOR_W, DOOR_H = 1.0, 2.1
ROOM_W = 5.0
CORRIDOR = (9.0, 11.0)

solids = []  # (name, (x0, y0, z0), (x1, y1, z1))


def solid(name, lo, hi):
    solids.append((name, lo, hi))


# Outer walls.
solid("outer_s", (0, 0, 0), (LX, T, LZ))
solid("outer_n", (0, LY - T, 0), (LX, LY, LZ))
solid("outer_w", (0, 0, 0), (T, LY, LZ))
solid("outer_e", (LX - T, 0, 0), (LX, LY, LZ))
rooms = int(LX / ROOM_W)
for side, (y0, y1) in (("s", (CORRIDOR[0] - T, CORRIDOR[0])), ("n", (CORRIDOR[1], CORRIDOR[1] + T))):
    for r in range(rooms):
        x0 = r * ROOM_W
        dx0 = x0 + 0.5 * (ROOM_W - DOOR_W)
        dx1 = dx0 + DOOR_W
        # The corridor wall of room r, with its door (and the lintel above it).
        solid(f"corr_{side}{r}_a", (x0, y0, 0), (dx0, y1, LZ))
        solid(f"corr_{side}{r}_b", (dx1, y0, 0), (x0 + ROOM_W, y1, LZ))
        solid(f"corr_{side}{r}_lintel", (dx0, y0, DOOR_H), (dx1, y1, LZ))
        if r > 0:
            ya, yb = (T, CORRIDOR[0] - T) if side == "s" else (CORRIDOR[1] + T, LY - T)
            solid(f"div_{side}{r}", (x0 - T / 2, ya, 0), (x0 + T / 2, yb, LZ))
        # Furniture, in the half of the room away from the corridor (doors stay clear).
        ya, yb = (T + 0.3, CORRIDOR[0] - 2.5) if side == "s" else (CORRIDOR[1] + 2.5, LY - T - 0.3)
        tx = x0 + random.uniform(0.6, ROOM_W - 1.8)
        ty = random.uniform(ya, yb - 0.8)
        solid(f"table_{side}{r}_top", (tx, ty, 0.70), (tx + 1.2, ty + 0.8, 0.75))
        for k, (lx, ly) in enumerate(((0, 0), (1.15, 0), (0, 0.75), (1.15, 0.75))):
            solid(f"table_{side}{r}_leg{k}", (tx + lx, ty + ly, 0), (tx + lx + 0.05, ty + ly + 0.05, 0.70))
        sx = x0 + random.uniform(0.2, ROOM_W - 1.7)
        wall_y = (T, T + 0.4) if side == "s" else (LY - T - 0.4, LY - T)
        solid(f"shelf_{side}{r}", (sx, wall_y[0], 0), (sx + 1.5, wall_y[1], 2.0))

start = (2.5, 3.0, 1.2)
goal = (LX - 2.5, LY - 3.0, 1.2)
lines = []
if as_boxes:
    for name, lo, hi in solids:
        c = [(a + b) / 2 for a, b in zip(lo, hi)]
        s = [b - a for a, b in zip(lo, hi)]
        lines.append(f"  - {{name: {name}, type: box, center: [{c[0]:.4f}, {c[1]:.4f}, {c[2]:.4f}], "
                     f"size: [{s[0]:.4f}, {s[1]:.4f}, {s[2]:.4f}]}}")
else:
    cells = set()
    for _, lo, hi in solids:
        rng = [range(math.ceil(lo[a] / voxel - 0.5 - 1e-9), math.floor(hi[a] / voxel - 0.5 + 1e-9) + 1)
               for a in range(3)]
        for i in rng[0]:
            for j in rng[1]:
                for k in rng[2]:
                    cells.add((i, j, k))
    for n, (i, j, k) in enumerate(sorted(cells)):
        lines.append(f"  - {{name: v{n}, type: box, center: [{(i + 0.5) * voxel:.4f}, "
                     f"{(j + 0.5) * voxel:.4f}, {(k + 0.5) * voxel:.4f}], "
                     f"size: [{voxel:.4f}, {voxel:.4f}, {voxel:.4f}]}}")
with open(out, "w") as f:
    what = f"{len(solids)} boxes" if as_boxes else f"{len(lines)} voxels of {voxel} m"
    f.write(f"description: generated building floor {LX} x {LY} x {LZ} m, {what}\n"
            f"vehicle_radius: 0.05\n"
            f"bounds: {{min: [0, 0, 0], max: [{LX}, {LY}, {LZ}]}}\n"
            f"start: [{start[0]}, {start[1]}, {start[2]}]\n"
            f"goal: [{goal[0]}, {goal[1]}, {goal[2]}]\n"
            "obstacles:\n" + "\n".join(lines) + "\n")
print(f"building_yaml.py: {what} -> {out}")
