#!/usr/bin/python3
"""Planning time and outcome with --inflation faces against bevel (bench/results/inflation.md).

Runs `clutterfly plan FIELD --json --threads 1 --inflation M` REPEATS times per field and method,
alternating the methods so that load on a shared machine hits both alike, and prints a Markdown
table of medians: regions, pieces, duration of the plan (s), and the stage wall times the JSON
reports (planner.time_regions_s = inflation + IRIS, time_assignment_s, time_polish_s,
time_certificate_s, time_total_s).

usage: inflation_planning.py CLUTTERFLY_BINARY REPEATS FIELD...
(FIELD: a course name or a YAML file, e.g. from scripts/regression/make_fields.py)
"""
import json
import os
import statistics
import subprocess
import sys

METHODS = ["faces", "bevel"]
KEYS = ["time_regions_s", "time_assignment_s", "time_polish_s", "time_certificate_s", "time_total_s"]


def run(binary, field, method):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([binary, "plan", field, "--json", "--threads", "1", "--quiet", "--inflation", method],
                       capture_output=True, text=True, env=env, timeout=600)
    if p.returncode != 0 and not p.stdout.strip():
        return {"status": "exit %d: %s" % (p.returncode, p.stderr.strip()[:80])}
    d = json.loads(p.stdout)
    out = {"status": d.get("status"), "regions": d.get("regions"), "pieces": d.get("pieces"),
           "duration_s": d.get("duration_s")}
    for k in KEYS:
        out[k] = d.get("planner", {}).get(k)
    return out


def main():
    binary, repeats, fields = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    print("| field | inflation | status | regions | pieces | duration (s) | regions+IRIS (s) | "
          "assignment (s) | polish (s) | certificate (s) | total (s) | total bevel / faces |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for field in fields:
        runs = {m: [] for m in METHODS}
        for _ in range(repeats):
            for m in METHODS:
                runs[m].append(run(binary, field, m))
        med = {}
        for m in METHODS:
            r = runs[m]
            med[m] = {k: statistics.median([x[k] for x in r if x.get(k) is not None] or [float("nan")])
                      for k in KEYS + ["duration_s"]}
        name = os.path.basename(field)
        for m in METHODS:
            r0 = runs[m][0]
            ratio = med["bevel"]["time_total_s"] / med["faces"]["time_total_s"] if m == "bevel" else ""
            ratio = "%.2f" % ratio if ratio != "" else ""
            print("| %s | %s | %s | %s | %s | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f | %s |" % (
                name, m, r0["status"], r0.get("regions"), r0.get("pieces"), med[m]["duration_s"],
                med[m]["time_regions_s"], med[m]["time_assignment_s"], med[m]["time_polish_s"],
                med[m]["time_certificate_s"], med[m]["time_total_s"], ratio))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
