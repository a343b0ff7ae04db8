#!/usr/bin/env python3
"""Means over seeds (± 95 % CI across seeds, Student t) of time_to_quality.py's ttq.csv.

  python3 tools/ttq_summarise.py runs/ttq/ttq.csv > docs/results/scaling/ttq.md
Also writes ttq-summary.csv next to ttq.csv (one row per actors × ratio, for plot_xy.py)."""
import csv, os, statistics, sys

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}


def mean_ci(xs):
    if not xs:
        return None, None
    m = statistics.mean(xs)
    if len(xs) < 2:
        return m, None
    return m, T975.get(len(xs) - 1, 2.0) * statistics.stdev(xs) / len(xs) ** 0.5


def fmt(m, ci, digits=0):
    if m is None:
        return "–"
    return f"{m:.{digits}f}" + (f" ± {ci:.{digits}f}" if ci is not None else "")


rows = list(csv.DictReader(open(sys.argv[1])))
points = {}
for r in rows:
    points.setdefault((r["ratio"], int(r["actors"])), []).append(r)
order = {"1": 0, "1/2": 1, "1/4": 2}
out = []
print("| update ratio (N, U) | actors | seeds reached | wall s to quality | episodes | env steps (k) | steps/s to quality |")
print("|---|---|---|---|---|---|---|")
for (ratio, actors), rs in sorted(points.items(), key=lambda kv: (order[kv[0][0]], kv[0][1])):
    ok = [r for r in rs if r["reached"] == "1"]
    wall = mean_ci([float(r["wall_s"]) for r in ok])
    eps = mean_ci([float(r["episodes"]) for r in ok])
    steps = mean_ci([float(r["env_steps"]) / 1000 for r in ok])
    rate = mean_ci([float(r["env_steps"]) / float(r["wall_s"]) for r in ok])
    n, u = rs[0]["N"], rs[0]["U"]
    print(f"| {ratio} (N = {n}, U = {u}) | {actors} | {len(ok)} of {len(rs)} | {fmt(*wall)} | "
          f"{fmt(*eps)} | {fmt(*steps, 1)} | {fmt(*rate)} |")
    out.append({"ratio": ratio, "actors": actors, "wall_mean": wall[0], "wall_ci": wall[1] or 0,
                "episodes_mean": eps[0], "rate_mean": rate[0]})
with open(os.path.join(os.path.dirname(sys.argv[1]), "ttq-summary.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(out[0]))
    w.writeheader()
    w.writerows(out)
