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
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if os.path.isdir(ROOT):
        fd, tmp = tempfile.mkstemp(dir=ROOT, prefix=".report.md.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, os.path.join(ROOT, "report.md"))


if __name__ == "__main__":
    main()
