#!/usr/bin/python3
"""Plot a campaign: a Monte Carlo directory (runs.csv, summary.json; montecarlo or merge), a
sweep (sweep.csv) or a comparison (compare.csv) as PNG figures.

    /usr/bin/python3 tools/plot_campaign.py DIR [--out DIR2]

Monte Carlo (runs.csv):
  campaign_metrics.png      histograms of the cut's roll/pitch deviation, recovery time, peak
                            rotor speed, free-flight position error and the contact and release
                            detection delays, each with its p50, p95 and goal
  campaign_outcomes.png     how the runs ended: succeeded, completed but not cut through, failed
                            or crashed, by reason
  campaign_sensitivity.png  the cut's roll/pitch deviation against six sampled quantities
                            (failures marked)
Sweep (sweep.csv of amfce sweep):
  sweep_METRIC.png          per metric (success rate with its 95 % interval, p50 and p95 of the
                            cut's roll/pitch deviation and of the recovery time): a heatmap over
                            the first two grid keys (a panel per value of any further key), or a
                            line with error bars for a one-key grid
Comparison (compare.csv):
  compare_metrics.png       each controller's free-flight and cutting errors, saturation and the
                            cut's attitude deviation side by side

Values a run does not have (no cut through, no release) are left out of a histogram and its
count says how many are in it. Needs only numpy and matplotlib (Debian's /usr/bin/python3).
"""

import argparse
import csv
import collections
import json
import math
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
SWEEP_METRICS = [  # sweep.csv column, label, (low, high) interval columns
    ("success_rate", "success rate", ("success_ci95_low", "success_ci95_high")),
    ("cut_roll_pitch_dev_p50_deg", "cut roll/pitch deviation p50 (deg)", None),
    ("cut_roll_pitch_dev_p95_deg", "cut roll/pitch deviation p95 (deg)", None),
    ("recovery_time_p50_s", "recovery time p50 (s)", None),
    ("recovery_time_p95_s", "recovery time p95 (s)", None),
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


def fnum(text):
    """A float, nan for what is not one."""
    x = number(text)
    return math.nan if x is None else x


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


def plot_sweep(rows, out, title):
    if not rows:
        die("sweep.csv has no points")
    keys = list(rows[0].keys())
    axes_keys = keys[1:keys.index("runs")]
    if not axes_keys:
        die("sweep.csv names no grid key")
    written = []
    for col, label, ci in SWEEP_METRICS:
        name = "sweep_%s.png" % col
        if len(axes_keys) == 1:
            k = axes_keys[0]
            xs = [r[k] for r in rows]
            ys = [fnum(r[col]) for r in rows]
            fig, ax = plt.subplots(figsize=(7, 4.5))
            if ci:
                lo = [y - fnum(r[ci[0]]) for y, r in zip(ys, rows)]
                hi = [fnum(r[ci[1]]) - y for y, r in zip(ys, rows)]
                ax.errorbar(range(len(xs)), ys, yerr=[lo, hi], fmt="o-", capsize=4)
            else:
                ax.plot(range(len(xs)), ys, "o-")
            ax.set_xticks(range(len(xs)))
            ax.set_xticklabels(xs)
            ax.set_xlabel(k)
            ax.set_ylabel(label)
        else:
            kx, ky = axes_keys[0], axes_keys[1]
            rest = axes_keys[2:]
            groups = collections.OrderedDict()
            for r in rows:
                groups.setdefault(tuple(r[k] for k in rest), []).append(r)
            fig, axs = plt.subplots(1, len(groups), figsize=(5.5 * len(groups) + 1, 4.8), squeeze=False)
            for ax, (g, grows) in zip(axs[0], groups.items()):
                xv = list(collections.OrderedDict.fromkeys(r[kx] for r in grows))
                yv = list(collections.OrderedDict.fromkeys(r[ky] for r in grows))
                z = np.full((len(xv), len(yv)), np.nan)
                for r in grows:
                    z[xv.index(r[kx]), yv.index(r[ky])] = fnum(r[col])
                im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
                for i in range(len(xv)):
                    for j in range(len(yv)):
                        r = next(r for r in grows if r[kx] == xv[i] and r[ky] == yv[j])
                        t = "%.3g" % z[i, j] if math.isfinite(z[i, j]) else "-"
                        if ci and math.isfinite(z[i, j]):
                            t += "\n[%.2f, %.2f]" % (fnum(r[ci[0]]), fnum(r[ci[1]]))
                        ax.text(j, i, t, ha="center", va="center", fontsize=7, color="w")
                ax.set_xticks(range(len(yv)))
                ax.set_xticklabels(yv)
                ax.set_yticks(range(len(xv)))
                ax.set_yticklabels(xv)
                ax.set_xlabel(ky)
                ax.set_ylabel(kx)
                if rest:
                    ax.set_title(", ".join("%s = %s" % kv for kv in zip(rest, g)), fontsize=9)
                fig.colorbar(im, ax=ax, label=label)
        fig.suptitle("%s: %s" % (title, label))
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
        written.append(name)
    return written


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
    sweep = os.path.join(a.dir, "sweep.csv")
    written = []
    if os.path.isfile(sweep):
        rows = read_rows(sweep)
        if any(c not in rows[0] for c in ("point", "runs", "success_rate")):
            die("%s: not an amfce sweep.csv (columns point, runs, success_rate)" % sweep)
        written = plot_sweep(rows, out, "sweep of %d points" % len(rows))
    elif os.path.isfile(runs):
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
        die("DIR = %s: holds neither runs.csv (amfce montecarlo), sweep.csv (amfce sweep) nor compare.csv "
            "(amfce compare); for one run's log.csv use tools/plot_results.py" % a.dir)
    print("%s: wrote %s in %s" % (PROG, ", ".join(written), out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
