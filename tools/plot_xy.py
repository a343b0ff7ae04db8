#!/usr/bin/env python3
"""Line plots of CSV columns as one SVG (standard library only).

usage: plot_xy.py OUT.svg --x COL --y COL [--ylabel T] [--xlabel T] [--hline Y=LABEL]...
                  LABEL@file.csv[:COL=VALUE] ...
Each LABEL@file draws column --y against --x; ':COL=VALUE' keeps only the rows whose COL is
VALUE (e.g. one seed of a multi-seed CSV). --hline draws a dashed reference line.
Used for docs/results/pendulum.svg and docs/results/archive/cloning/screens-seed3.svg.
"""
import csv
import sys

COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]


def parse(argv):
    out, opts, series, hlines = argv[1], {}, [], []
    i = 2
    while i < len(argv):
        a = argv[i]
        if a in ("--x", "--y", "--ylabel", "--xlabel", "--title"):
            opts[a[2:]] = argv[i + 1]
            i += 2
        elif a == "--hline":
            y, label = argv[i + 1].split("=", 1)
            hlines.append((float(y), label))
            i += 2
        else:
            label, spec = a.rsplit("@", 1)
            path, flt = (spec.split(":", 1) + [None])[:2]
            series.append((label, path, flt))
            i += 1
    return out, opts, series, hlines


def load(path, flt, x, y):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if flt:
        k, v = flt.split("=", 1)
        rows = [r for r in rows if r[k] == v]
    pts = []
    for r in rows:
        try:
            pts.append((float(r[x]), float(r[y])))
        except ValueError:
            pass  # "nan" cells (no successful episode) are left out
    return pts


def nice_ticks(lo, hi, n=6):
    span = hi - lo or 1.0
    raw = span / n
    mag = 10 ** len(str(int(raw))) / 10 if raw >= 1 else 10 ** -len(str(raw).split(".")[1].lstrip("0"))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=raw)
    start = (lo // step) * step
    ticks, t = [], start
    while t <= hi + 1e-9:
        if t >= lo - 1e-9:
            ticks.append(t)
        t += step
    return ticks


def main():
    out, o, series, hlines = parse(sys.argv)
    data = [(label, load(p, flt, o["x"], o["y"])) for label, p, flt in series]
    xs = [x for _, pts in data for x, _ in pts]
    ys = [y for _, pts in data for _, y in pts] + [y for y, _ in hlines]
    x0, x1 = min(xs), max(xs)
    y0, y1 = min(ys), max(ys)
    pad_y = 0.05 * (y1 - y0 or 1)
    y0, y1 = y0 - pad_y, y1 + pad_y
    W, H, L, R, T, B = 860, 400, 70, 290, 30, 50
    sx = lambda x: L + (W - L - R) * (x - x0) / ((x1 - x0) or 1)
    sy = lambda y: H - B - (H - T - B) * (y - y0) / ((y1 - y0) or 1)
    p = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
         f'<rect width="{W}" height="{H}" fill="white"/>']
    for t in nice_ticks(y0, y1):
        p.append(f'<line x1="{L}" y1="{sy(t):.1f}" x2="{W - R}" y2="{sy(t):.1f}" stroke="#e5e5e5"/>'
                 f'<text x="{L - 6}" y="{sy(t) + 4:.1f}" text-anchor="end">{t:g}</text>')
    for t in nice_ticks(x0, x1):
        p.append(f'<line x1="{sx(t):.1f}" y1="{H - B}" x2="{sx(t):.1f}" y2="{H - B + 4}" stroke="#333"/>'
                 f'<text x="{sx(t):.1f}" y="{H - B + 18}" text-anchor="middle">{t:g}</text>')
    p.append(f'<line x1="{L}" y1="{H - B}" x2="{W - R}" y2="{H - B}" stroke="#333"/>')
    p.append(f'<text x="{(L + W - R) / 2}" y="{H - 10}" text-anchor="middle">{o.get("xlabel", o["x"])}</text>')
    p.append(f'<text x="16" y="{(T + H - B) / 2}" transform="rotate(-90 16 {(T + H - B) / 2})" '
             f'text-anchor="middle">{o.get("ylabel", o["y"])}</text>')
    if "title" in o:
        p.append(f'<text x="{L}" y="18" font-weight="bold">{o["title"]}</text>')
    legend_y = T + 10
    for y, label in hlines:
        p.append(f'<line x1="{L}" y1="{sy(y):.1f}" x2="{W - R}" y2="{sy(y):.1f}" stroke="#555" stroke-dasharray="6,4"/>')
        p.append(f'<line x1="{W - R + 10}" y1="{legend_y - 4}" x2="{W - R + 34}" y2="{legend_y - 4}" stroke="#555" stroke-dasharray="6,4"/>'
                 f'<text x="{W - R + 40}" y="{legend_y}">{label}</text>')
        legend_y += 18
    for i, (label, pts) in enumerate(data):
        c = COLORS[i % len(COLORS)]
        pts.sort()
        path = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in pts)
        p.append(f'<polyline fill="none" stroke="{c}" stroke-width="2" points="{path}"/>')
        for x, y in pts:
            p.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5" fill="{c}"/>')
        p.append(f'<line x1="{W - R + 10}" y1="{legend_y - 4}" x2="{W - R + 34}" y2="{legend_y - 4}" stroke="{c}" stroke-width="2"/>'
                 f'<text x="{W - R + 40}" y="{legend_y}">{label}</text>')
        legend_y += 18
    p.append("</svg>")
    with open(out, "w") as f:
        f.write("\n".join(p) + "\n")


if __name__ == "__main__":
    main()
