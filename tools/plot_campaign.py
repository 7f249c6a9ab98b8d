#!/usr/bin/python3
"""Plot an amfce campaign (runs.csv of montecarlo or merge) or a sweep (sweep.csv) as PNG figures.

    python3 tools/plot_campaign.py DIR [--out DIR2]

A campaign directory (runs.csv) gives
  campaign_metrics.png   a histogram of each metric over the runs it is defined for: the cut's
                         roll/pitch deviation, the recovery time, the cut's duration, the
                         free-flight position rms, the peak rotor speed while cutting, the
                         saturated share of the control steps
  campaign_outcomes.png  how the runs ended (completed, crashed, diverged, failed; cut through;
                         success) and the most frequent failure reasons
A sweep directory (sweep.csv) gives, per metric (success rate with its 95 % interval, p50 and
p95 of the cut's roll/pitch deviation and of the recovery time), sweep_METRIC.png: a heatmap over
the first two grid keys (one panel per value of any further keys), or a line with error bars
for a one-key grid.

Written into DIR, or --out. Needs only matplotlib (and numpy). Bad input: one line, exit 2.
"""

import argparse
import collections
import csv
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

METRICS = [  # runs.csv column, label, unit, which runs it is defined for
    ("cut_roll_pitch_dev_deg", "cut roll/pitch deviation", "deg", "contact"),
    ("recovery_time_s", "recovery time", "s", "through"),
    ("cut_duration_s", "cut duration", "s", "through"),
    ("ff_pos_rms_m", "free-flight position rms", "m", "all"),
    ("cut_rotor_speed_ratio", "peak rotor speed / limit while cutting", "-", "contact"),
    ("saturation_fraction", "saturated share of control steps", "-", "all"),
]

SWEEP_METRICS = [  # sweep.csv column, label, (low, high) interval columns
    ("success_rate", "success rate", ("success_ci95_low", "success_ci95_high")),
    ("cut_roll_pitch_dev_p50_deg", "cut roll/pitch deviation p50 (deg)", None),
    ("cut_roll_pitch_dev_p95_deg", "cut roll/pitch deviation p95 (deg)", None),
    ("recovery_time_p50_s", "recovery time p50 (s)", None),
    ("recovery_time_p95_s", "recovery time p95 (s)", None),
]


class Bad(Exception):
    pass


def read_csv(path, need):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise Bad("cannot read %s: %s" % (path, e.strerror or e))
    if rows and any(c not in rows[0] for c in need):
        missing = [c for c in need if c not in rows[0]]
        raise Bad("%s: column '%s' is missing (not an amfce file of this version)" % (path, missing[0]))
    return rows


def num(t):
    try:
        return float(t)
    except (TypeError, ValueError):
        return math.nan


def plot_campaign(rows, out, title):
    n = len(rows)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, (col, label, unit, which) in zip(axes.flat, METRICS):
        vals = []
        for r in rows:
            contact = num(r["t_contact_s"]) >= 0.0
            through = r["cut_through"] == "1"
            if which == "contact" and not contact:
                continue
            if which == "through" and not through:
                continue
            v = num(r[col])
            if math.isfinite(v):
                vals.append(v)
        if vals:
            ax.hist(vals, bins=min(40, max(5, int(math.sqrt(len(vals))) * 2)), color="tab:blue", alpha=0.8)
            p50, p95 = np.percentile(vals, [50, 95])
            ax.axvline(p50, color="k", ls="-", lw=1, label="p50 %.3g" % p50)
            ax.axvline(p95, color="tab:red", ls="--", lw=1, label="p95 %.3g" % p95)
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no run defines it", ha="center", va="center", transform=ax.transAxes)
        ax.set_title("%s (n = %d of %d)" % (label, len(vals), n), fontsize=9)
        ax.set_xlabel(unit)
        ax.set_ylabel("runs")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_metrics.png"), dpi=110)
    plt.close(fig)

    status = collections.Counter(r["status"] for r in rows)
    names = ["completed", "crashed", "diverged", "failed"]
    counts = [status.get(s, 0) for s in names]
    through = sum(1 for r in rows if r["cut_through"] == "1")
    success = sum(1 for r in rows if r["success"] == "1")
    reasons = collections.Counter(r["reason"] for r in rows if r["success"] != "1" and r["reason"])
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 4.5), gridspec_kw=dict(width_ratios=[1, 1.4]))
    labels = names + ["cut through", "success"]
    values = counts + [through, success]
    a.bar(labels, values, color=["tab:green", "tab:red", "tab:purple", "tab:orange", "tab:blue", "k"])
    for i, v in enumerate(values):
        a.text(i, v, str(v), ha="center", va="bottom", fontsize=8)
    a.set_ylabel("runs (of %d)" % n)
    a.set_title("how the runs ended")
    a.tick_params(axis="x", labelrotation=30)
    top = reasons.most_common(8)
    if top:
        b.barh([t[:60] for t, _ in top][::-1], [c for _, c in top][::-1], color="tab:red")
        b.set_xlabel("runs")
    else:
        b.text(0.5, 0.5, "no failed run", ha="center", va="center", transform=b.transAxes)
        b.set_yticks([])
    b.set_title("failure reasons (most frequent)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_outcomes.png"), dpi=110)
    plt.close(fig)
    return ["campaign_metrics.png", "campaign_outcomes.png"]


def plot_sweep(rows, out, title):
    if not rows:
        raise Bad("sweep.csv has no points")
    keys = list(rows[0].keys())
    axes_keys = keys[1:keys.index("runs")]
    if not axes_keys:
        raise Bad("sweep.csv names no grid key")
    written = []
    for col, label, ci in SWEEP_METRICS:
        name = "sweep_%s.png" % col
        if len(axes_keys) == 1:
            k = axes_keys[0]
            xs = [r[k] for r in rows]
            ys = [num(r[col]) for r in rows]
            fig, ax = plt.subplots(figsize=(7, 4.5))
            if ci:
                lo = [y - num(r[ci[0]]) for y, r in zip(ys, rows)]
                hi = [num(r[ci[1]]) - y for y, r in zip(ys, rows)]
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
                    z[xv.index(r[kx]), yv.index(r[ky])] = num(r[col])
                im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
                for i in range(len(xv)):
                    for j in range(len(yv)):
                        r = next(r for r in grows if r[kx] == xv[i] and r[ky] == yv[j])
                        t = "%.3g" % z[i, j] if math.isfinite(z[i, j]) else "-"
                        if ci and math.isfinite(z[i, j]):
                            t += "\n[%.2f, %.2f]" % (num(r[ci[0]]), num(r[ci[1]]))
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
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    out = args.out or args.dir
    try:
        if not os.path.isdir(args.dir):
            raise Bad("'%s' is not a directory" % args.dir)
        sweep = os.path.join(args.dir, "sweep.csv")
        runs = os.path.join(args.dir, "runs.csv")
        if os.path.isfile(sweep):
            rows = read_csv(sweep, ["point", "runs", "success_rate"])
            kind = "sweep"
        elif os.path.isfile(runs):
            rows = read_csv(runs, ["index", "status", "success", "cut_through", "reason"] + [m[0] for m in METRICS])
            if not rows:
                raise Bad("%s has no runs" % runs)
            kind = "campaign"
        else:
            raise Bad("'%s' holds neither runs.csv (a campaign) nor sweep.csv (a sweep)" % args.dir)
        os.makedirs(out, exist_ok=True)
        title = os.path.basename(os.path.normpath(args.dir))
        written = plot_sweep(rows, out, title) if kind == "sweep" else plot_campaign(rows, out, title)
    except Bad as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 2
    for w in written:
        print(os.path.join(out, w))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
