#!/usr/bin/python3
"""Plot a campaign: a Monte Carlo directory (runs.csv, summary.json) or a comparison
(compare.csv) as PNG figures.

    /usr/bin/python3 tools/plot_campaign.py DIR [--out DIR2]

Monte Carlo (runs.csv):
  campaign_metrics.png      histograms of the cut's roll/pitch deviation, recovery time, peak
                            rotor speed, free-flight position error and the contact and release
                            detection delays, each with its p50, p95 and goal
  campaign_outcomes.png     how the runs ended: succeeded, completed but not cut through, failed
                            or crashed, by reason
  campaign_sensitivity.png  the cut's roll/pitch deviation against six sampled quantities
                            (failures marked)
Comparison (compare.csv):
  compare_metrics.png       each controller's free-flight and cutting errors, saturation and the
                            cut's attitude deviation side by side

Values a run does not have (no cut through, no release) are left out of a histogram and its
count says how many are in it. Needs only numpy and matplotlib (Debian's /usr/bin/python3).
"""

import argparse
import csv
import json
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: E402
except ImportError as e:  # one line and exit 2, not a traceback
    print("plot_campaign: this Python (%s) lacks %s; run it with /usr/bin/python3 (Debian: apt-get install "
          "python3-numpy python3-matplotlib)" % (sys.executable, e.name or str(e)), file=sys.stderr)
    sys.exit(2)

PROG = "plot_campaign"

# column, label, scale to the unit shown, goal in that unit (None: none), only for runs that cut through
HISTOGRAMS = [
    ("cut_roll_pitch_dev_deg", "cut roll/pitch deviation (deg)", 1.0, 2.0, False),
    ("recovery_time_s", "recovery time after the release (s)", 1.0, 2.0, True),
    ("cut_rotor_speed_ratio", "peak rotor speed while cutting / limit", 1.0, 0.9, False),
    ("ff_pos_rms_m", "free-flight position error rms (mm)", 1000.0, None, False),
    ("contact_delay_s", "contact detected after the truth (ms)", 1000.0, 50.0, False),
    ("release_delay_s", "release detected after the truth (ms)", 1000.0, 100.0, True),
]
SENSITIVITY = [
    ("gust_speed", "gust speed (m/s)"),
    ("wind_speed", "steady wind (m/s)"),
    ("branch_lateral", "branch offset across the approach (m)"),
    ("branch_along", "branch offset along the approach (m)"),
    ("mass_scale", "mass scale"),
    ("cutting_power_scale", "cutting power scale"),
]


def die(msg):
    print("%s: %s" % (PROG, msg), file=sys.stderr)
    sys.exit(2)


def number(text):
    """A float, or None for what a run does not have ("", nan, null)."""
    if text is None or text.strip() in ("", "nan", "-nan", "null", "-"):
        return None
    try:
        x = float(text)
    except ValueError:
        return None
    return x if np.isfinite(x) else None


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        die("%s holds no rows" % path)
    return rows


def column(rows, name, scale=1.0, only=None):
    vals = []
    for r in rows:
        if only is not None and not only(r):
            continue
        x = number(r.get(name))
        if x is not None:
            vals.append(scale * x)
    return np.array(vals)


def fig_metrics(rows, title, out):
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    through = lambda r: r.get("cut_through") == "1"  # noqa: E731
    for ax, (col, label, scale, goal, only_through) in zip(axes.flat, HISTOGRAMS):
        v = column(rows, col, scale, through if only_through else None)
        if col not in rows[0]:
            ax.text(0.5, 0.5, "no column %s" % col, ha="center", transform=ax.transAxes)
            ax.set_title(label, fontsize=10)
            continue
        if v.size == 0:
            ax.text(0.5, 0.5, "no run has a value", ha="center", transform=ax.transAxes)
        else:
            ax.hist(v, bins=min(40, max(5, int(np.sqrt(v.size)))), color="tab:blue", alpha=0.8)
            p50, p95 = np.percentile(v, 50), np.percentile(v, 95)
            ax.axvline(p50, color="k", ls=":", lw=1.2, label="p50 %.3g" % p50)
            ax.axvline(p95, color="k", ls="--", lw=1.2, label="p95 %.3g" % p95)
            if goal is not None:
                ax.axvline(goal, color="tab:red", lw=1.5, label="goal %.3g" % goal)
            ax.legend(fontsize=8)
        ax.set_title("%s, %d runs" % (label, v.size), fontsize=10)
        ax.set_ylabel("runs")
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def outcome(r):
    if r.get("success") == "1":
        return "succeeded"
    status = r.get("status", "?")
    reason = (r.get("reason") or "").strip()
    if status == "completed":
        return "completed, not cut through" + (": " + reason if reason else "")
    return status + (": " + reason if reason else "")


def fig_outcomes(rows, title, out):
    counts = {}
    for r in rows:
        k = outcome(r)
        if len(k) > 70:
            k = k[:67] + "..."
        counts[k] = counts.get(k, 0) + 1
    items = sorted(counts.items(), key=lambda kv: (kv[0] != "succeeded", -kv[1]))
    fig, ax = plt.subplots(figsize=(11, 1.2 + 0.45 * len(items)))
    names = [k for k, _ in items][::-1]
    vals = [v for _, v in items][::-1]
    colours = ["tab:green" if n == "succeeded" else "tab:red" for n in names]
    ax.barh(names, vals, color=colours)
    for y, v in enumerate(vals):
        ax.text(v, y, " %d (%.1f %%)" % (v, 100.0 * v / len(rows)), va="center", fontsize=9)
    ax.set_xlabel("runs (of %d)" % len(rows))
    ax.set_xlim(0, max(vals) * 1.25)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_sensitivity(rows, title, out):
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharey=True)
    dev = [number(r.get("cut_roll_pitch_dev_deg")) for r in rows]
    ok = [r.get("success") == "1" for r in rows]
    for ax, (col, label) in zip(axes.flat, SENSITIVITY):
        xs = [number(r.get(col)) for r in rows]
        pts = [(x, d, s) for x, d, s in zip(xs, dev, ok) if x is not None and d is not None]
        if pts:
            good = np.array([(x, d) for x, d, s in pts if s])
            bad = np.array([(x, d) for x, d, s in pts if not s])
            if good.size:
                ax.scatter(good[:, 0], good[:, 1], s=6, color="tab:blue", alpha=0.5, label="succeeded")
            if bad.size:
                ax.scatter(bad[:, 0], bad[:, 1], s=18, color="tab:red", marker="x", label="failed")
            ax.legend(fontsize=8)
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("cut roll/pitch deviation (deg)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def fig_compare(rows, title, out):
    names = [r["controller"] for r in rows]
    panels = [("ff_pos_rms_m", "free-flight position rms (mm)", 1000.0),
              ("cut_pos_max_m", "cutting position max (mm)", 1000.0),
              ("cut_roll_pitch_dev_deg", "cut roll/pitch deviation (deg)", 1.0),
              ("saturation_fraction", "allocation saturated (% of steps)", 100.0)]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.8))
    for ax, (col, label, scale) in zip(axes, panels):
        vals = [number(r.get(col)) for r in rows]
        ys = [scale * v if v is not None else 0.0 for v in vals]
        colours = ["tab:green" if r.get("success") == "1" else "tab:red" for r in rows]
        ax.bar(names, ys, color=colours)
        for i, v in enumerate(vals):
            ax.text(i, ys[i], "-" if v is None else "%.3g" % (scale * v), ha="center", va="bottom", fontsize=8)
        ax.set_title(label, fontsize=10)
        ax.tick_params(axis="x", rotation=30)
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(title + " (green: succeeded, red: failed)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description="Plot an amfce Monte Carlo or compare directory.")
    ap.add_argument("dir")
    ap.add_argument("--out", help="directory for the figures (default: DIR)")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.dir):
        die("DIR = %s: not a directory" % a.dir)
    out = a.out or a.dir
    if not os.path.isdir(out):
        die("--out = %s: not a directory" % out)
    runs, cmp_csv = os.path.join(a.dir, "runs.csv"), os.path.join(a.dir, "compare.csv")
    written = []
    if os.path.isfile(runs):
        rows = read_rows(runs)
        title = "Monte Carlo, %d runs" % len(rows)
        summary = os.path.join(a.dir, "summary.json")
        if os.path.isfile(summary):
            with open(summary) as f:
                s = json.load(f)
            title = "Monte Carlo %s / %s, %d runs, seed %s" % (s.get("scenario"), s.get("controller"), len(rows),
                                                                s.get("seed"))
        for name, fn in (("campaign_metrics.png", fig_metrics), ("campaign_outcomes.png", fig_outcomes),
                         ("campaign_sensitivity.png", fig_sensitivity)):
            fn(rows, title, os.path.join(out, name))
            written.append(name)
    elif os.path.isfile(cmp_csv):
        rows = read_rows(cmp_csv)
        fig_compare(rows, "compare, %d controllers" % len(rows), os.path.join(out, "compare_metrics.png"))
        written.append("compare_metrics.png")
    else:
        die("DIR = %s: holds neither runs.csv (amfce montecarlo) nor compare.csv (amfce compare); "
            "for one run's log.csv use tools/plot_results.py" % a.dir)
    print("%s: wrote %s in %s" % (PROG, ", ".join(written), out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
