#!/usr/bin/env python3
"""Learning curves from `cemrrl train` metrics.csv files, as CSV summaries and one SVG.

usage: plot_curves.py OUT_PREFIX LABEL=path/to/metrics.csv [LABEL=...]
Writes OUT_PREFIX.csv (per 100-episode window: success / collision / timeout rate, mean
episode length, mean summed extrinsic return, mean r_int, beta) and OUT_PREFIX.svg (success
rate over a 500-episode moving window). Standard library only.
"""
import csv
import sys
from collections import deque

COLORS = ["#2ca02c", "#1f77b4", "#ff7f0e", "#d62728", "#9467bd"]


def load(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def windows(rows, size=100):
    for start in range(0, len(rows), size):
        chunk = rows[start:start + size]
        n = len(chunk)
        rate = lambda o: sum(r["outcome"] == o for r in chunk) / n
        mean = lambda k: sum(float(r[k]) for r in chunk) / n
        yield {"episode": start + n, "success": rate("success"), "collision": rate("collision"),
               "timeout": rate("timeout"), "steps": mean("steps"),
               "ext_return": mean("ext_return_sum"), "mean_r_int": mean("mean_r_int"),
               "beta": float(chunk[-1]["beta"])}


def moving_success(rows, size=500):
    q, hits, out = deque(), 0, []
    for i, r in enumerate(rows):
        s = r["outcome"] == "success"
        q.append(s)
        hits += s
        if len(q) > size:
            hits -= q.popleft()
        if i % 20 == 0:
            out.append((i + 1, hits / len(q)))
    return out


def svg(curves, path, width=720, height=360, pad=50):
    max_ep = max(c[-1][0] for _, c in curves) or 1
    sx = lambda e: pad + (width - 2 * pad) * e / max_ep
    sy = lambda v: height - pad - (height - 2 * pad) * v
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'font-family="sans-serif" font-size="12">',
             f'<rect width="{width}" height="{height}" fill="white"/>']
    for k in range(0, 11, 2):
        y = sy(k / 10)
        parts.append(f'<line x1="{pad}" y1="{y:.1f}" x2="{width - pad}" y2="{y:.1f}" '
                     f'stroke="#ddd"/><text x="{pad - 8}" y="{y + 4:.1f}" '
                     f'text-anchor="end">{k * 10}%</text>')
    for k in range(6):
        e = max_ep * k / 5
        parts.append(f'<text x="{sx(e):.1f}" y="{height - pad + 18}" '
                     f'text-anchor="middle">{int(e)}</text>')
    parts.append(f'<text x="{width / 2}" y="{height - 8}" text-anchor="middle">training '
                 f'episode</text><text x="14" y="{height / 2}" transform="rotate(-90 14 '
                 f'{height / 2})" text-anchor="middle">success rate (500-episode window)</text>')
    for i, (label, c) in enumerate(curves):
        color = COLORS[i % len(COLORS)]
        pts = " ".join(f"{sx(e):.1f},{sy(v):.1f}" for e, v in c)
        parts.append(f'<polyline fill="none" stroke="{color}" stroke-width="1.5" points="{pts}"/>')
        parts.append(f'<text x="{width - pad - 190}" y="{pad + 15 * i}" fill="{color}">{label}</text>')
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


def main():
    prefix, specs = sys.argv[1], sys.argv[2:]
    curves = []
    with open(prefix + ".csv", "w", newline="") as f:
        w = None
        for spec in specs:
            label, path = spec.split("=", 1)
            rows = load(path)
            for row in windows(rows):
                row = {"run": label, **row}
                if w is None:
                    w = csv.DictWriter(f, fieldnames=list(row))
                    w.writeheader()
                w.writerow(row)
            curves.append((label, moving_success(rows)))
    svg(curves, prefix + ".svg")


if __name__ == "__main__":
    main()
