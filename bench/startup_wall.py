"""Process start-up: wall and CPU time (user + sys, from wait4) of whole commands, interleaved
(one run of every command per round, rounds repeated), medians and quartiles. For comparing two
builds on a shared machine: give each command once per build, in the same call.

usage: /usr/bin/python3 bench/startup_wall.py RUNS [--env NAME=VALUE ...] [--field planner.time_total_s]
       -- CMD1 ... -- CMD2 ...
Each command's output goes to /dev/null; its environment is this one's with OPENBLAS_NUM_THREADS=1
(and the --env pairs). With --field, a command whose stdout is JSON (`plan ... --json`) also gives
that field (seconds, a dotted path), and the medians of the field and of wall minus the field
(the time outside the planner's clock: process start-up, loading, writing, exit) are printed.
A command that exits non-zero is reported once."""
import json
import os
import statistics
import subprocess
import sys
import time

args = sys.argv[1:]
runs = int(args.pop(0))
env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
field = None
while args and args[0] in ("--env", "--field"):
    if args[0] == "--env":
        name, value = args[1].split("=", 1)
        env[name] = value
    else:
        field = args[1].split(".")
    args = args[2:]
cmds = []
for a in args:
    if a == "--":
        cmds.append([])
    else:
        cmds[-1].append(a)
wall = [[] for _ in cmds]
cpu = [[] for _ in cmds]
inner = [[] for _ in cmds]
failed = set()
for r in range(runs):
    for i, c in enumerate(cmds):
        t0 = time.perf_counter()
        json_out = field is not None and "--json" in c
        p = subprocess.Popen(c, stdout=subprocess.PIPE if json_out else subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, env=env)
        out = p.stdout.read() if json_out else None
        _, status, ru = os.wait4(p.pid, 0)
        wall[i].append((time.perf_counter() - t0) * 1e3)
        if json_out:
            try:
                value = json.loads(out)
                for key in field:
                    value = value[key]
                inner[i].append(float(value) * 1e3)
            except (ValueError, KeyError, TypeError):
                pass
        cpu[i].append((ru.ru_utime + ru.ru_stime) * 1e3)
        if os.waitstatus_to_exitcode(status) != 0 and i not in failed:
            failed.add(i)
            print(f"exit {os.waitstatus_to_exitcode(status)}: {' '.join(c)}", file=sys.stderr)


def quartiles(v):
    s = sorted(v)
    return s[len(s) // 4], statistics.median(s), s[(3 * len(s)) // 4]


print(f"{runs} rounds; ms: wall q1 / median / q3, CPU (user+sys) q1 / median / q3")
for i, c in enumerate(cmds):
    w, u = quartiles(wall[i]), quartiles(cpu[i])
    print(f"wall {w[0]:7.1f} {w[1]:7.1f} {w[2]:7.1f}   cpu {u[0]:7.1f} {u[1]:7.1f} {u[2]:7.1f}   {' '.join(c)}")
    if len(inner[i]) == len(wall[i]):
        outside = [a - b for a, b in zip(wall[i], inner[i])]
        print(f"     {'.'.join(field)} median {statistics.median(inner[i]):7.1f}, wall outside it: "
              f"median {statistics.median(outside):7.1f} ({100 * statistics.median([o / a for o, a in zip(outside, wall[i])]):.0f} % of wall)")
