"""Interleaved A/B timing of two clutterfly binaries by CPU time (user + sys of each `plan`
process, from wait4), for a shared machine whose wall clock is dominated by other load. Prints
per environment the median CPU time of A and B and the ratio B/A, and the median
time_assignment_s (wall) and the node counts seen. usage: /usr/bin/python3 bench/ab_cpu.py RUNS BIN_A
BIN_B ENV... [-- extra plan flags]"""
import json, os, statistics, subprocess, sys, tempfile
args = sys.argv[1:]
extra = []
if "--" in args:
    i = args.index("--"); extra = args[i + 1:]; args = args[:i]
runs = int(args[0]); bins = args[1:3]; envs = args[3:]
env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
tot = {b: [] for b in bins}
with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "o.json")
    for e in envs:
        cpu = {b: [] for b in bins}; wall = {b: [] for b in bins}; nodes = {b: set() for b in bins}
        for r in range(runs):
            for b in bins:
                p = subprocess.Popen([b, "plan", e, "--json", "--quiet", "-o", out] + extra,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
                data = p.stdout.read()
                _, status, ru = os.wait4(p.pid, 0)
                cpu[b].append(ru.ru_utime + ru.ru_stime)
                try:
                    j = json.loads(data)["planner"]
                    wall[b].append(j["time_assignment_s"]); nodes[b].add(j.get("assignment_nodes"))
                except Exception:
                    wall[b].append(float("nan"))
        ca, cb = (statistics.median(cpu[b]) for b in bins)
        wa, wb = (statistics.median(wall[b]) for b in bins)
        for b in bins: tot[b].append(statistics.median(cpu[b]))
        print(f"{os.path.basename(e)}: cpu {ca:.3f} -> {cb:.3f} s ({cb / ca:.2f}); "
              f"assignment wall {wa:.3f} -> {wb:.3f} ({wb / wa:.2f}); nodes {sorted(nodes[bins[0]])} / {sorted(nodes[bins[1]])}", flush=True)
a, b = (sum(tot[x]) for x in bins)
print(f"sum cpu {a:.3f} -> {b:.3f} ({b / a:.2f})")
