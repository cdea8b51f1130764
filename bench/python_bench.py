#!/usr/bin/env python3
"""Python binding benchmarks (bench/results/python.md):

1. call overhead of clutterfly.plan() against the same C++ call in the same run: the wall time
   of the Python call against PipelineResult::total_seconds, which the library measures around
   PlanThroughEnvironment() inside that very call (the rest: argument conversion, environment
   loading and validation, record building, result conversion);
2. vectorized evaluation of 10^6 times against a Python loop of scalar calls.

    PYTHONPATH=build/python python3 bench/python_bench.py [--repeat 20] [--course forest]
With --smoke it runs tiny sizes once (the test suite's check that it still runs).
"""

import argparse
import platform
import statistics
import time

import numpy as np

import clutterfly


def median_time(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--course", default="forest")
    parser.add_argument("--times", type=int, default=10**6)
    parser.add_argument("--smoke", action="store_true")
    args = parser.parse_args()
    if args.smoke:
        args.repeat, args.times = 1, 1000

    env = clutterfly.load_environment(args.course)
    walls, inner = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = clutterfly.plan(args.course, threads=1)
        walls.append(time.perf_counter() - t0)
        inner.append(r.total_seconds)
    wall, cpp = statistics.median(walls), statistics.median(inner)
    ratios = [w / c for w, c in zip(walls, inner)]
    print(f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"plan('{args.course}', threads=1), {args.repeat} runs (median):")
    print(f"  Python call      {1e3 * wall:8.2f} ms")
    print(f"  C++ pipeline     {1e3 * cpp:8.2f} ms   (PipelineResult.total_seconds, same calls)")
    print(f"  overhead         {1e3 * (wall - cpp):8.2f} ms   ratio {statistics.median(ratios):.3f}")
    # The same with an Environment object: no file parsing in the Python share.
    walls_env, inner_env = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = clutterfly.plan(env, threads=1)
        walls_env.append(time.perf_counter() - t0)
        inner_env.append(r.total_seconds)
    print(f"  with an Environment object: overhead "
          f"{1e3 * (statistics.median(walls_env) - statistics.median(inner_env)):.2f} ms, ratio "
          f"{statistics.median([w / c for w, c in zip(walls_env, inner_env)]):.3f}")

    traj = r.trajectory
    times = np.linspace(0.0, traj.duration, args.times)
    vec = median_time(lambda: traj(times), max(1, min(args.repeat, 5)))
    t0 = time.perf_counter()
    loop = [traj(float(t)) for t in times]
    py_loop = time.perf_counter() - t0
    assert np.array_equal(np.array(loop), traj(times))
    print(f"evaluate {args.times} times of a {traj.num_pieces}-piece degree-{traj.degree} trajectory:")
    print(f"  vectorized traj(times)   {1e3 * vec:9.2f} ms   ({1e9 * vec / args.times:.0f} ns per time)")
    print(f"  Python loop traj(t)      {1e3 * py_loop:9.2f} ms   ({1e9 * py_loop / args.times:.0f} ns per time)")
    print(f"  speed-up                 {py_loop / vec:9.1f} x")


if __name__ == "__main__":
    main()
