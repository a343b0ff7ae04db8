#!/usr/bin/env python3
"""Seed-level rows (eval-per-seed.csv, or a one-run eval.csv) from separate `cemrrl eval`
calls, combined as `cemrrl eval --runs A B C` would: per method and density, the mean of the
seeds' figures, +- the 95 % CI across seeds (Student t). For seeds evaluated at different
times, e.g. when a seed's run folder is gone but its per-seed rows are kept.

  combine_seeds.py OUT_DIR PER_SEED.csv [PER_SEED.csv ...]   writes OUT_DIR/eval.csv, eval.md
"""
import csv
import math
import os
import sys

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}
FIELDS = ["success_pct", "collision_pct", "timeout_pct", "nav_time_s", "afe_m"]


def mean_ci(xs):
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, float("nan")
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return m, T975.get(len(xs) - 1, 1.96) * sd / math.sqrt(len(xs))


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out, inputs = sys.argv[1], sys.argv[2:]
    groups, header = {}, None
    for path in inputs:
        with open(path) as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames
            for row in reader:
                if row["seeds"] not in ("0", ""):
                    sys.exit(f"{path}: row '{row['method']}' is already a mean over seeds")
                groups.setdefault((row["method"], int(row["humans"])), []).append(row)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "eval.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header)
        w.writeheader()
        md = ["<!-- combine_seeds.py " + " ".join(inputs) + " -->", "",
              "| method | peds | episodes | success % | collision % | timeout % | "
              "navigation time s | AFE m |", "|---|---|---|---|---|---|---|---|"]
        for (method, humans), rows in groups.items():
            out_row = {"method": method, "humans": humans, "episodes": rows[0]["episodes"],
                       "seeds": len(rows)}
            cells = []
            for field in FIELDS:
                m, ci = mean_ci([float(r[field]) for r in rows])
                out_row[field], out_row[field + "_ci95"] = f"{m:.6g}", f"{ci:.6g}"
                digits = 3 if field == "afe_m" else (2 if field == "nav_time_s" else 1)
                cells.append(f"{m:.{digits}f} ± {ci:.{digits}f}")
            w.writerow(out_row)
            md.append(f"| {method}, {len(rows)} seeds | {humans} | {rows[0]['episodes']} | " +
                      " | ".join(cells) + " |")
    md += ["", "A row is the mean of its seeds' figures, ± the 95 % CI across seeds (Student t)."]
    with open(os.path.join(out, "eval.md"), "w") as f:
        f.write("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
