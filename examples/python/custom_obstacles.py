#!/usr/bin/env python3
"""Grows IRIS regions around obstacles given as numpy arrays, then plans through them.

    python3 examples/python/custom_obstacles.py
"""

import numpy as np

import clutterfly

# Two walls with a gap, a tetrahedron and a leaning pole, in metres.
boxes = np.array([
    # centre x, y, z      size x, y, z
    [0.6, 0.25, 0.5, 0.05, 0.5, 1.0],
    [0.6, 0.85, 0.5, 0.05, 0.3, 1.0],
])
cylinders = np.array([
    # from x, y, z       to x, y, z        radius
    [1.0, 0.3, 0.0, 1.1, 0.6, 1.0, 0.02],
])
tetrahedron = np.array([[0.25, 0.6, 0.0], [0.4, 0.6, 0.0], [0.3, 0.8, 0.0], [0.3, 0.7, 0.4]])

env = clutterfly.environment_from_arrays(
    hulls=[tetrahedron], boxes=boxes, cylinders=cylinders,
    bounds=[0, 0, 0, 1.4, 1.0, 1.0], radius=0.05, start=[0.1, 0.5, 0.5], goal=[1.3, 0.5, 0.5],
    name="custom")
env.validate()
print(env)

# Regions from the start, the goal and one extra seed in the gap between the walls.
regions = clutterfly.grow_regions(env, seeds=[[0.6, 0.6, 0.5]], max_regions=20)
print(regions)
for i, region in enumerate(regions):
    print(f"  {i:2d} {region.seed_kind:8s} faces {region.num_faces:2d}  ellipsoid "
          f"{1e3 * region.ellipsoid.volume:7.2f} dm^3  neighbours {regions.neighbors(i)}")

# Those regions reused by the planner (as `clutterfly plan --regions`).
r = clutterfly.plan(env, regions=regions, raise_on_failure=True)
print(r)
print("pieces in regions", r.piece_regions)
