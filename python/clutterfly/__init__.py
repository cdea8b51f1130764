"""clutterfly: certified quadrotor trajectories through obstacle fields.

The Python face of the C++ library (docs/python.md): environments, IRIS regions, the planner with
the command line's defaults, trajectories evaluated on numpy arrays, the Crazyflie exports, the
flatness map, the closed-loop simulation and the HTML report.

    import clutterfly
    r = clutterfly.plan("strings")
    r.trajectory.to_csv("t.csv")
"""

import numpy as _np

from ._clutterfly import (  # noqa: F401  (re-exported)
    AssignmentStatistics,
    Certificate,
    CertificateError,
    Ellipsoid,
    Environment,
    InfeasibleError,
    NumericalError,
    Obstacle,
    PlanningError,
    PlanResult,
    PlanStatistics,
    PolishStatistics,
    Region,
    RegionSet,
    TimeLimitError,
    Trajectory,
    box,
    courses,
    cylinder,
    flat_states,
    grow_regions,
    load_environment,
    load_regions,
    max_speed,
    plan,
    random_forest,
    random_strings,
    report_assets,
    simulate,
    sphere,
    write_report,
)

__all__ = [name for name in dir() if not name.startswith("_")] + ["environment_from_arrays"]


def environment_from_arrays(hulls=(), boxes=None, cylinders=None, *, bounds=None, radius=None,
                            start=None, goal=None, via=None, seeds=None, name="python"):
    """An Environment from numpy arrays.

    hulls: a sequence of N_i x 3 arrays, each the points whose convex hull is one obstacle.
    boxes: K x 6 [cx, cy, cz, sx, sy, sz] (centre and edge lengths) or K x 9 (and roll, pitch,
        yaw in radians).
    cylinders: K x 7 [x0, y0, z0, x1, y1, z1, radius] (axis end points and radius).
    All in metres; the remaining arguments as Environment(). Obstacles are named hull_<i>,
    box_<i> and cylinder_<i>. Raises ValueError with the library's message on degenerate or
    non-finite input.
    """
    obstacles = [Obstacle(h, f"hull_{i}") for i, h in enumerate(hulls)]
    if boxes is not None:
        b = _np.atleast_2d(_np.asarray(boxes, dtype=float))
        if b.size and b.shape[1] not in (6, 9):
            raise ValueError(f"boxes: expected K x 6 or K x 9, got shape {b.shape}")
        for i, row in enumerate(b if b.size else []):
            obstacles.append(box(row[0:3], row[3:6], row[6:9] if len(row) == 9 else None, f"box_{i}"))
    if cylinders is not None:
        c = _np.atleast_2d(_np.asarray(cylinders, dtype=float))
        if c.size and c.shape[1] != 7:
            raise ValueError(f"cylinders: expected K x 7, got shape {c.shape}")
        for i, row in enumerate(c if c.size else []):
            obstacles.append(cylinder(row[0:3], row[3:6], row[6], name=f"cylinder_{i}"))
    return Environment(obstacles, bounds=bounds, radius=radius, start=start, goal=goal, via=via,
                       seeds=seeds, name=name)
