#!/usr/bin/env python3
"""Plans 100 seeded random forests in a loop and tallies the outcomes.

    python3 examples/python/batch_random_fields.py [--count 100] [--poles 12]
"""

import argparse
import collections
import time

import clutterfly


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--poles", type=int, default=12)
    args = parser.parse_args()

    outcomes = collections.Counter()
    durations = []
    t0 = time.perf_counter()
    for seed in range(args.count):
        env = clutterfly.random_forest(args.poles, region=[0, 0, 0, 1, 1, 1], radius=0.05, seed=seed)
        try:
            r = clutterfly.plan(env, time_limit=5.0, threads=1)
        except ValueError as e:  # e.g. a random pole on the start
            outcomes["bad input"] += 1
            print(f"seed {seed}: {e}")
            continue
        outcomes[r.status] += 1
        if r.certified:
            durations.append(r.trajectory.duration)
    seconds = time.perf_counter() - t0
    print(f"{args.count} fields of {args.poles} poles in {seconds:.1f} s: {dict(outcomes)}")
    if durations:
        print(f"certified durations at 1 m/s: {min(durations):.2f} to {max(durations):.2f} s")


if __name__ == "__main__":
    main()
