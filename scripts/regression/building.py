#!/usr/bin/python3
"""Writes a voxelized building floor as a point cloud (PCD, binary), for the map benchmarks
(bench/results/maps.md) and the large-map tests: 40 m x 20 m x 3 m, a floor and a ceiling slab,
outer walls, a corridor along x (y in [9, 11]) with a cross corridor (x in [19, 21]), eight
rooms on each side with 1 m x 2.1 m doors onto the corridor, and seeded furniture in every room
(tables with four legs, chairs, shelves along a wall, cabinets). Every solid is rasterized at the
voxel size VOXEL; the cloud has one point per occupied voxel (at a seeded random place inside it,
so that reading it at --voxel VOXEL gives back exactly these voxels).

The route of the benchmark runs from the first south room (x in [0, 5]) to the last north room
(x in [35, 40]): START = 2.5,4.5,1.5 and GOAL = 37.5,15.5,1.5 are kept free of furniture.

With YAW_DEG != 0 or NOISE_M > 0 the cloud looks like a scan instead: only the surface voxels
of the solids (those with a free neighbour) are sampled, 8 points each (so that no voxel of the
rotated grid inside a wall is missed), the building is turned by YAW_DEG about its centre
(20, 10) (its walls then cross the voxel grid at an angle, as a scan's do) and every point gets
Gaussian noise of NOISE_M; START and GOAL are turned with it (printed).

usage: /usr/bin/python3 scripts/regression/building.py OUT.pcd [VOXEL_M=0.1] [SEED=1] [YAW_DEG=0] [NOISE_M=0]
Prints the number of occupied voxels (or points) and the route. Needs numpy."""
import sys

import numpy as np

out = sys.argv[1]
h = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
rng = np.random.default_rng(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
yaw = np.radians(float(sys.argv[4])) if len(sys.argv) > 4 else 0.0
noise = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0
LX, LY, LZ = 40.0, 20.0, 3.0
nx, ny, nz = (int(round(v / h)) for v in (LX, LY, LZ))
solid = np.zeros((nx, ny, nz), dtype=bool)
free_keep = []  # boxes that must stay free (doors, start, goal)


def box(lo, hi, value=True):
    """Marks every voxel whose centre lies in [lo, hi]."""
    a = [max(0, int(np.ceil(lo[k] / h - 0.5))) for k in range(3)]
    b = [min(n, int(np.floor(hi[k] / h - 0.5)) + 1) for k, n in enumerate((nx, ny, nz))]
    if all(a[k] < b[k] for k in range(3)):
        solid[a[0]:b[0], a[1]:b[1], a[2]:b[2]] = value


T = 0.2        # wall thickness
SLAB = 0.1     # floor and ceiling
DOOR_W, DOOR_H = 1.0, 2.1
box((0, 0, 0), (LX, LY, SLAB))
box((0, 0, LZ - SLAB), (LX, LY, LZ))
for lo, hi in (((0, 0, 0), (LX, T, LZ)), ((0, LY - T, 0), (LX, LY, LZ)),
               ((0, 0, 0), (T, LY, LZ)), ((LX - T, 0, 0), (LX, LY, LZ))):
    box(lo, hi)
# Corridor walls (y = 9 and y = 11) and the walls between rooms (every 5 m), both sides.
for y0 in (9.0 - T, 11.0):
    box((0, y0, 0), (LX, y0 + T, LZ))
for side in ((0.0, 9.0), (11.0, LY)):
    for i in range(1, 8):
        x = 5.0 * i
        box((x - T / 2, side[0], 0), (x + T / 2, side[1], LZ))
# The cross corridor: x in [19, 21] from wall to wall (the room walls at x = 20 are replaced).
box((19.0, T, SLAB), (21.0, LY - T, LZ - SLAB), False)
box((19.0 - T, T, 0), (19.0, 9.0, LZ))
box((21.0, T, 0), (21.0 + T, 9.0, LZ))
box((19.0 - T, 11.0, 0), (19.0, LY - T, LZ))
box((21.0, 11.0, 0), (21.0 + T, LY - T, LZ))
# Doors: one per room onto the corridor, 1 m wide, from the floor to 2.1 m.
for i in range(8):
    x = 5.0 * i + (1.2 if i != 4 else 3.0)
    for y0 in (9.0 - T, 11.0):
        free_keep.append(((x, y0 - 0.3, SLAB), (x + DOOR_W, y0 + T + 0.3, SLAB + DOOR_H)))
# Furniture, room by room (the cross corridor's strip excluded).
for i in range(8):
    for (y0, y1) in ((T, 9.0 - T), (11.0, LY - T)):
        x0, x1 = 5.0 * i + T, 5.0 * (i + 1) - T
        if i == 4:
            x0 = 21.0 + T
        if i == 3:
            x1 = 19.0 - T
        # a table: top at 0.72..0.75 m, four legs
        cx, cy = rng.uniform(x0 + 1.0, x1 - 1.0), rng.uniform(y0 + 1.5, y1 - 1.5)
        w, d = rng.uniform(1.2, 1.8), rng.uniform(0.7, 0.9)
        box((cx - w / 2, cy - d / 2, 0.72), (cx + w / 2, cy + d / 2, 0.76))
        for sx in (-1, 1):
            for sy in (-1, 1):
                lx, ly = cx + sx * (w / 2 - 0.05), cy + sy * (d / 2 - 0.05)
                box((lx - 0.04, ly - 0.04, SLAB), (lx + 0.04, ly + 0.04, 0.72))
        # chairs: seat boxes with a back
        for _ in range(int(rng.integers(2, 5))):
            px, py = rng.uniform(x0 + 0.3, x1 - 0.3), rng.uniform(y0 + 0.3, y1 - 0.3)
            box((px - 0.22, py - 0.22, SLAB), (px + 0.22, py + 0.22, 0.45))
            box((px - 0.22, py + 0.18, 0.45), (px + 0.22, py + 0.22, 0.95))
        # a shelf along the wall away from the corridor: 0.4 m deep, 2 m high, 4 boards
        far = y0 if y0 < 9 else y1 - 0.4
        sx0 = rng.uniform(x0, x1 - 2.0)
        for z in (0.1, 0.6, 1.1, 1.6, 2.0):
            box((sx0, far, z), (sx0 + 1.6, far + 0.4, z + 0.03))
        box((sx0, far, SLAB), (sx0 + 0.03, far + 0.4, 2.03))
        box((sx0 + 1.57, far, SLAB), (sx0 + 1.6, far + 0.4, 2.03))
        # a cabinet in a corner
        box((x1 - 0.6, far, SLAB), (x1, far + 0.5, 1.2))
START, GOAL = (2.5, 4.5, 1.5), (37.5, 15.5, 1.5)
for p in (START, GOAL):
    free_keep.append(((p[0] - 0.6, p[1] - 0.6, SLAB), (p[0] + 0.6, p[1] + 0.6, LZ - SLAB)))
for lo, hi in free_keep:
    box(lo, hi, False)

if yaw == 0.0 and noise == 0.0:
    idx = np.argwhere(solid)
    points = ((idx + rng.uniform(0.05, 0.95, size=idx.shape)) * h).astype(np.float32)
    route = (START, GOAL)
else:
    inner = solid.copy()
    inner[1:-1, 1:-1, 1:-1] = (solid[1:-1, 1:-1, 1:-1] & solid[:-2, 1:-1, 1:-1] & solid[2:, 1:-1, 1:-1]
                               & solid[1:-1, :-2, 1:-1] & solid[1:-1, 2:, 1:-1]
                               & solid[1:-1, 1:-1, :-2] & solid[1:-1, 1:-1, 2:])
    idx = np.argwhere(solid & ~inner).astype(np.float64)
    offsets = np.array([[a, b, c] for a in (0.25, 0.75) for b in (0.25, 0.75) for c in (0.25, 0.75)])
    local = ((idx[:, None, :] + offsets[None, :, :]).reshape(-1, 3)) * h
    local += rng.normal(0.0, noise, size=local.shape) if noise > 0 else 0.0
    c, s_ = np.cos(yaw), np.sin(yaw)
    turn = lambda p: np.stack([20 + c * (p[..., 0] - 20) - s_ * (p[..., 1] - 10),
                               10 + s_ * (p[..., 0] - 20) + c * (p[..., 1] - 10), p[..., 2]], axis=-1)
    points = turn(local).astype(np.float32)
    route = tuple(tuple(float(v) for v in turn(np.array(p))) for p in (START, GOAL))
header = (
    "# .PCD v0.7 - a voxelized building floor (scripts/regression/building.py)\n"
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    f"WIDTH {len(points)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(points)}\nDATA binary\n")
with open(out, "wb") as f:
    f.write(header.encode())
    f.write(points.astype("<f4").tobytes())
print(f"{out}: {len(points)} points of {int(solid.sum())} occupied voxels of {h} m in {nx} x {ny} x {nz}; "
      "route --start {:.3f},{:.3f},{:.3f} --goal {:.3f},{:.3f},{:.3f}".format(*route[0], *route[1]))
