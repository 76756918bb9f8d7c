#!/usr/bin/env python3
"""The study's tables (issue 35) from what the runs committed: each run's results.txt and log.

    scripts/study.sh report            # calls this: a Markdown table on stdout and in
                                       # runs/study/report.md (atomically)

One row per setting (a run's label less its `_seed<k>`): the seeds' mean of the periodic
corrected D_ax (the capped confined fit for capped runs), the surface-layer speed and the bed
angle over the measured part, each with its standard error from the seeds (sd / sqrt(n):
independent seeds, not batch means of one run), and the cost in CPU seconds per simulated
second from the runs' logs. A run without results.txt yet (still running) is listed with its
progress only.

Below it, each short-cell setting against the reference (AB3 at dt = 2.5e-6 s,
`dt_L030_dt2.5e-6`): the relative error of the D_ax mean with its standard error (both rows'
seeds, delta method), whether it is resolved at 2 SE or the bound at 2 SE, and the cost; a
table "cheapest setting whose D_ax error is bounded below X %"; and the chart
`docs/figures/speed_vs_error_short_cell.svg` (error against cost, log-log, with error bars and the 1, 3
and 5 % lines), written atomically.
"""
import math
import os
import re
import statistics
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "study")

D_CORR = re.compile(r"D_ax corrected \(0–[0-9.]+ s\) = ([0-9.eE+-]+) m²/s")
D_CAPPED = re.compile(r"D_ax \(confined-diffusion fit[^)]*\) = ([0-9.eE+-]+) m²/s")
SURFACE = re.compile(r"surface layer \(top 10 %\) speed mean ([0-9.eE+-]+)")
LOG_LINE = re.compile(
    r"t = ([0-9.]+) / ([0-9.]+) s, bed angle ([0-9.-]+) deg(?: \(centroid; free surface ([0-9.-]+|n/a)(?: deg)?\))?, "
    r"([0-9.]+) s wall and ([0-9.]+) s CPU so far"
)
WARM = re.compile(r"--warm ([0-9.]+)")


def mean_se(values):
    if not values:
        return None
    m = statistics.fmean(values)
    se = statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else float("nan")
    return m, se


def read_log(path):
    """Per-run facts from its log: simulated time reached, CPU s per simulated s (over each
    segment, from its own first line on), and the bed angles sampled after the warm-up."""
    reached, cpu, sim, warm = 0.0, 0.0, 0.0, None
    angles, surfaces = [], []
    prev = None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#"):
                prev = None  # a new segment: its CPU clock starts again
                w = WARM.search(line)
                if w:
                    warm = float(w.group(1))
                continue
            m = LOG_LINE.search(line)
            if not m:
                continue
            t, c = float(m.group(1)), float(m.group(6))
            reached = t  # the latest line: a segment that started afresh counts from 0
            if prev is not None and t > prev[0]:
                cpu += c - prev[1]
                sim += t - prev[0]
            prev = (t, c)
            if warm is not None and t > warm:
                angles.append(float(m.group(3)))
                if m.group(4) not in (None, "n/a"):
                    surfaces.append(float(m.group(4)))
    return {
        "reached": reached,
        "cost": cpu / sim if sim > 0 else None,
        "angle": statistics.fmean(angles) if angles else None,
        "surface_angle": statistics.fmean(surfaces) if surfaces else None,
    }


def runs():
    """(group, label, setting, seed, results text or None, log facts) of every run."""
    out = []
    if not os.path.isdir(ROOT):
        return out
    for group in sorted(os.listdir(ROOT)):
        gdir = os.path.join(ROOT, group)
        if not os.path.isdir(gdir):
            continue
        for label in sorted(os.listdir(gdir)):
            m = re.match(r"(.*)_seed(\d+)$", label)
            if not m:
                continue
            results = os.path.join(gdir, label, "results.txt")
            text = open(results, encoding="utf-8").read() if os.path.exists(results) else None
            log = os.path.join(ROOT, label + ".log")
            facts = read_log(log) if os.path.exists(log) else {"reached": 0.0, "cost": None, "angle": None,
                                                                 "surface_angle": None}
            out.append((group, label, m.group(1), int(m.group(2)), text, facts))
    return out


def fmt(ms, digits=3, scale=1.0):
    if ms is None:
        return "–"
    m, se = ms
    if math.isnan(se):
        return f"{m * scale:.{digits}g} (1 seed)"
    return f"{m * scale:.{digits}g} ± {se * scale:.2g}"


REFERENCE = ("dt", "dt_L030_dt2.5e-6")
# Human names of the short-cell settings.
NAMES = {
    "pilot_L030": "AB3, dt = 1e-5 s",
    "dt_L030_dt2e-5": "AB3, dt = 2e-5 s",
    "scheme_L030_verlet": "velocity Verlet, dt = 1e-5 s",
}


def write_atomic(path, text):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix="." + os.path.basename(path) + ".", suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def against_reference(rows):
    """(name, error, SE of the error, cost) of each short-cell setting against the reference."""
    ref = rows.get(REFERENCE)
    if not ref or len(ref["d"]) < 2:
        return []
    rm, rs = mean_se(ref["d"])
    out = []
    for (group, setting), r in sorted(rows.items()):
        if (group, setting) == REFERENCE or setting not in NAMES or len(r["d"]) < 2:
            continue
        m, se = mean_se(r["d"])
        ratio = m / rm
        err_se = ratio * math.sqrt((se / m) ** 2 + (rs / rm) ** 2)
        cost = statistics.fmean(r["cost"]) if r["cost"] else float("nan")
        out.append((NAMES[setting], ratio - 1.0, err_se, cost, len(r["d"])))
    return out


def svg_chart(points, ref_cost):
    """Error against cost, log-log: |error| with a bar of ±1 SE (floored at 0.3 %) and a tick at
    the 2 SE bound; the 1, 3 and 5 % lines; the reference's cost marked."""
    w, h, left, right, top, bottom = 640, 420, 70, 20, 30, 60
    x0, x1, y0, y1 = math.log10(5), math.log10(200), math.log10(0.003), math.log10(1.0)
    px = lambda c: left + (math.log10(c) - x0) / (x1 - x0) * (w - left - right)
    py = lambda e: top + (y1 - math.log10(max(e, 10 ** y0))) / (y1 - y0) * (h - top - bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="18" text-anchor="middle">D_ax error against the AB3 2.5e-6 s reference, short periodic cell (L = 0.03 m)</text>']
    for c in (5, 10, 20, 50, 100, 200):
        out.append(f'<line x1="{px(c):.1f}" y1="{top}" x2="{px(c):.1f}" y2="{h - bottom}" stroke="#ddd"/>')
        out.append(f'<text x="{px(c):.1f}" y="{h - bottom + 16}" text-anchor="middle">{c}</text>')
    for e, label in ((0.01, "1 %"), (0.03, "3 %"), (0.05, "5 %"), (0.1, "10 %"), (0.3, "30 %"), (1.0, "100 %")):
        dash = ' stroke-dasharray="6,4"' if e <= 0.05 else ""
        colour = "#c33" if e <= 0.05 else "#ddd"
        out.append(f'<line x1="{left}" y1="{py(e):.1f}" x2="{w - right}" y2="{py(e):.1f}" stroke="{colour}"{dash}/>')
        out.append(f'<text x="{left - 6}" y="{py(e) + 4:.1f}" text-anchor="end">{label}</text>')
    out.append(f'<text x="{w / 2}" y="{h - 18}" text-anchor="middle">cost, CPU s per simulated s (log; runs sharing 2 cores)</text>')
    out.append(f'<text x="16" y="{h / 2}" text-anchor="middle" transform="rotate(-90 16 {h / 2})">|relative error of D_ax| (log)</text>')
    if ref_cost:
        out.append(f'<line x1="{px(ref_cost):.1f}" y1="{top}" x2="{px(ref_cost):.1f}" y2="{h - bottom}" stroke="#888" stroke-dasharray="2,3"/>')
        out.append(f'<text x="{px(ref_cost) - 4:.1f}" y="{top + 14}" text-anchor="end" fill="#555">reference</text>')
    colours = ["#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"]
    for k, (name, err, se, cost, n) in enumerate(points):
        col = colours[k % len(colours)]
        x, e = px(cost), abs(err)
        lo, hi = max(e - se, 0.003), e + se
        out.append(f'<line x1="{x:.1f}" y1="{py(lo):.1f}" x2="{x:.1f}" y2="{py(hi):.1f}" stroke="{col}" stroke-width="2"/>')
        out.append(f'<line x1="{x - 6:.1f}" y1="{py(e + 2 * se):.1f}" x2="{x + 6:.1f}" y2="{py(e + 2 * se):.1f}" stroke="{col}" stroke-width="2"/>')
        out.append(f'<circle cx="{x:.1f}" cy="{py(e):.1f}" r="4" fill="{col}"/>')
        out.append(f'<text x="{x + 8:.1f}" y="{py(e) + 4:.1f}" fill="{col}">{name} ({err:+.1%}, {n} seeds)</text>')
    out.append(f'<text x="{left + 4}" y="{h - bottom - 6}" fill="#555">bar: ±1 SE of seeds; tick: bound at 2 SE</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def main():
    rows = {}
    for group, label, setting, seed, text, facts in runs():
        r = rows.setdefault((group, setting), {"seeds": [], "running": [], "d": [], "v": [], "angle": [],
                                               "surface": [], "cost": []})
        if facts["cost"] is not None:
            r["cost"].append(facts["cost"])
        if text is None:
            r["running"].append(f"seed {seed} at {facts['reached']:.0f} s")
            continue
        r["seeds"].append(seed)
        d = D_CORR.search(text) or D_CAPPED.search(text)
        if d:
            r["d"].append(float(d.group(1)))
        v = SURFACE.search(text)
        if v:
            r["v"].append(float(v.group(1)))
        if facts["angle"] is not None:
            r["angle"].append(facts["angle"])
        if facts["surface_angle"] is not None:
            r["surface"].append(facts["surface_angle"])
    lines = [
        "| group | setting | seeds done | D_ax (m²/s), mean ± SE of seeds | rel. SE | surface speed (m/s) "
        "| centroid angle (deg) | free-surface angle (deg) | CPU s / simulated s | running |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (group, setting), r in sorted(rows.items()):
        d = mean_se(r["d"])
        rel = f"{100 * d[1] / d[0]:.1f} %" if d and not math.isnan(d[1]) else "–"
        cost = f"{statistics.fmean(r['cost']):.1f}" if r["cost"] else "–"
        lines.append(
            f"| {group} | {setting} | {len(r['seeds'])} | {fmt(d, 4)} | {rel} | {fmt(mean_se(r['v']))} "
            f"| {fmt(mean_se(r['angle']))} | {fmt(mean_se(r['surface']))} | {cost} | {', '.join(r['running']) or '–'} |"
        )
    points = against_reference(rows)
    if points:
        lines += [
            "",
            "Against the reference (AB3, dt = 2.5e-6 s), D_ax, short periodic cell:",
            "",
            "| setting | seeds | error ± SE | verdict | CPU s / simulated s |",
            "|---|---|---|---|---|",
        ]
        for name, err, se, cost, n in points:
            verdict = (f"resolved ({abs(err) / se:.1f} SE)" if abs(err) > 2 * se
                       else f"not resolved ({abs(err) / se:.1f} SE); bounded below {100 * (abs(err) + 2 * se):.0f} %")
            lines.append(f"| {name} | {n} | {100 * err:+.1f} ± {100 * se:.1f} % | {verdict} | {cost:.1f} |")
        lines += ["", "| D_ax within | cheapest setting bounded there (2 SE) |", "|---|---|"]
        for x in (0.01, 0.03, 0.05, 0.10, 0.20):
            ok = [(cost, name) for name, err, se, cost, _ in points if abs(err) + 2 * se < x]
            best = min(ok)[1] + f" ({min(ok)[0]:.1f} CPU s / s)" if ok else "none of the rows so far"
            lines.append(f"| {100 * x:.0f} % | {best} |")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if os.path.isdir(ROOT):
        write_atomic(os.path.join(ROOT, "report.md"), text)
        if points:
            ref = rows[REFERENCE]
            ref_cost = statistics.fmean(ref["cost"]) if ref["cost"] else None
            figures = os.path.join(ROOT, "..", "..", "docs", "figures")
            write_atomic(os.path.join(figures, "speed_vs_error_short_cell.svg"), svg_chart(points, ref_cost))


if __name__ == "__main__":
    main()
