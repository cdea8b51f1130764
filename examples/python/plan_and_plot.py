#!/usr/bin/env python3
"""Plans a built-in course (or a YAML/URDF file) and draws the top view with matplotlib.

    python3 examples/python/plan_and_plot.py [COURSE_OR_FILE] [--out plan.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # no display needed: write a PNG
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from hull2d import hull_2d  # noqa: E402

import clutterfly  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("environment", nargs="?", default="strings")
    parser.add_argument("--out", default="plan.png")
    args = parser.parse_args()

    r = clutterfly.plan(args.environment, raise_on_failure=True)
    env, traj = r.environment, r.trajectory
    print(r)

    t = np.linspace(0.0, traj.duration, 400)
    p = traj(t)
    speed = np.linalg.norm(traj(t, derivative=1), axis=1)

    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    for obstacle in env.obstacles:
        for ax, (i, j) in ((top, (0, 1)), (side, (0, 2))):
            outline = hull_2d(obstacle.vertices[:, [i, j]])
            ax.fill(outline[:, 0], outline[:, 1], color="0.6")
    for ax, (i, j), name in ((top, (0, 1), "y"), (side, (0, 2), "z")):
        line = ax.scatter(p[:, i], p[:, j], c=speed, s=4, cmap="viridis")
        ax.plot(*env.start[[i, j]], "go")
        ax.plot(*env.goal[[i, j]], "ro")
        b = env.bounds
        ax.set_xlim(b[i], b[i + 3])
        ax.set_ylim(b[j], b[j + 3])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel(f"{name} (m)")
    fig.colorbar(line, ax=side, label="speed (m/s)")
    fig.suptitle(f"{env.name}: {r.status}, {traj.num_pieces} pieces, {traj.duration:.2f} s, "
                 f"{len(r.regions)} regions")
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
