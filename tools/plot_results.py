#!/usr/bin/python3
"""Plot one amfce results directory (log.csv, metrics.json, config.yaml) as PNG figures.

    python3 tools/plot_results.py RESULTS_DIR [--out DIR] [--compare DIR2 ...]

Figures (written into RESULTS_DIR, or --out):
  trajectory.png      3-D path and top view against the reference, branch/tree drawn
                      (paper Figures 8 and 12); --compare runs overlaid
  position.png        x, y, altitude against the reference and their tracking errors
  attitude_error.png  phi - phi_ref, theta - theta_ref, psi - psi_ref in deg
                      (paper Figures 9 and 13); --compare runs overlaid
  attitude.png        pitch, roll, yaw against their references, the paper's order
                      (paper Figures 10 and 14)
  disturbance.png     observer estimate dhat against the true lumped disturbance d, 6 channels
  rotor_speeds.png    main rotors w1..w4 and ducts w5, w6 against their limits; allocation
                      saturation
  cutting.png         saw speed, cutting force F_cut, contact force |Fc|, cut progress
  thrust.png          main-rotor lift Ft and duct thrust Fh (demand, and achieved from the
                      rotor speeds)

Every time plot shades the mission phases. The earth frame is North-East-Down; heights are
plotted as altitude -z so that up is up. Needs only numpy and matplotlib.
"""

import argparse
import json
import math
import os
import sys
import warnings

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: E402
    from matplotlib.patches import Circle, Patch  # noqa: E402
    from mpl_toolkits.mplot3d import Axes3D  # noqa: E402,F401  (registers the 3-D projection)
except ImportError as e:  # one line and exit 2, not a traceback (docs: tools/README.md)
    print("plot_results: this Python (%s) lacks %s; run it with /usr/bin/python3 (Debian: apt-get install "
          "python3-numpy python3-matplotlib)" % (sys.executable, e.name or str(e)), file=sys.stderr)
    sys.exit(2)

PROG = "plot_results"
DEG = 180.0 / math.pi

# phase code -> (name, shading colour); free_flight (1) and done (6) are not shaded
PHASES = {
    0: ("takeoff", "#bdbdbd"),
    2: ("approach", "#9ecae1"),
    3: ("cutting", "#fc9272"),
    4: ("recovery", "#a1d99b"),
    5: ("landing", "#c5b0e6"),
}
PHASE_ALPHA = 0.45

RUN_STYLES = [  # primary run first, then --compare runs
    dict(color="tab:blue", ls="-"),
    dict(color="tab:red", ls="--"),
    dict(color="tab:green", ls="-."),
    dict(color="tab:purple", ls=":"),
    dict(color="tab:brown", ls="--"),
]


class InputError(Exception):
    pass


# --------------------------------------------------------------------------- config.yaml
def _strip_comment(line):
    """Drop a '#' comment that is not inside quotes."""
    quote = None
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#" and (i == 0 or line[i - 1] in " \t"):
            return line[:i]
    return line


def _scalar(s):
    s = s.strip()
    if len(s) >= 2 and s[0] == s[-1] and s[0] in "\"'":
        return s[1:-1]
    if s.startswith("[") and s.endswith("]"):
        inner = s[1:-1].strip()
        return [_scalar(v) for v in inner.split(",")] if inner else []
    low = s.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    if low in ("", "~", "null"):
        return None
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


def read_config(path):
    """Tiny reader for the simple YAML amfce writes: 'key: value  # comment', nested by
    indentation, '[a, b, c]' vectors. Returns nested dicts ({} if the file is missing)."""
    root = {}
    if not os.path.isfile(path):
        return root
    stack = [(-1, root)]  # (indent, dict)
    with open(path) as f:
        for raw in f:
            line = _strip_comment(raw.rstrip("\n")).rstrip()
            if not line.strip() or line.strip() == "---":
                continue
            indent = len(line) - len(line.lstrip(" "))
            key, sep, value = line.strip().partition(":")
            if not sep:
                continue
            while stack and indent <= stack[-1][0]:
                stack.pop()
            parent = stack[-1][1] if stack else root
            key = key.strip().strip("\"'")
            if value.strip() == "":
                child = {}
                parent[key] = child
                stack.append((indent, child))
            else:
                parent[key] = _scalar(value)
    return root


def cfg_get(cfg, dotted, default=None):
    node = cfg
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def cfg_float(cfg, dotted, default):
    v = cfg_get(cfg, dotted, default)
    try:
        return float(v)
    except (TypeError, ValueError):
        return default


def cfg_vec(cfg, dotted, default):
    v = cfg_get(cfg, dotted, default)
    try:
        return [float(x) for x in v]
    except (TypeError, ValueError):
        return list(default)


# --------------------------------------------------------------------------- a results dir
class Run:
    def __init__(self, directory):
        self.dir = directory
        log = os.path.join(directory, "log.csv")
        if not os.path.isfile(log):
            raise InputError("no log.csv in %s" % directory)
        with open(log) as f:
            header = f.readline().strip()
        cols = [c.strip() for c in header.split(",")]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # an empty file is reported below
                data = np.loadtxt(log, delimiter=",", skiprows=1, ndmin=2)
        except ValueError as e:
            raise InputError("%s: unreadable (%s)" % (log, e))
        if data.size == 0 or data.shape[0] < 2:
            raise InputError("%s has no data rows" % log)
        if data.shape[1] != len(cols):
            raise InputError("%s: %d header columns but %d values a row"
                             % (log, len(cols), data.shape[1]))
        self.c = {name: data[:, i] for i, name in enumerate(cols)}
        if "t" not in self.c:
            raise InputError("%s has no column t" % log)
        self.t = self.c["t"]
        self.metrics = {}
        mpath = os.path.join(directory, "metrics.json")
        if os.path.isfile(mpath):
            try:
                with open(mpath) as f:
                    self.metrics = json.load(f)
            except (OSError, ValueError):
                self.metrics = {}
        self.cfg = read_config(os.path.join(directory, "config.yaml"))

    def has(self, *names):
        return all(n in self.c for n in names)

    def col(self, name):
        return self.c.get(name, np.zeros_like(self.t))

    @property
    def label(self):
        m = self.metrics
        if m:
            return "%s / %s / %s" % (m.get("scenario", "?"), m.get("controller", "?"),
                                     m.get("preset", "?"))
        return os.path.basename(os.path.normpath(self.dir))

    @property
    def title_suffix(self):
        s = self.label
        status = self.metrics.get("status")
        if status and status != "completed":
            s += "  [%s%s]" % (status, (": " + self.metrics["reason"])
                               if self.metrics.get("reason") else "")
        return s


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def euler_to_R(phi, theta, psi):
    """Body (FRD) -> earth (NED) rotation for ZYX Euler angles, arrays of shape (n, 3, 3)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    R = np.empty(phi.shape + (3, 3))
    R[..., 0, 0] = ct * cp
    R[..., 0, 1] = sf * st * cp - cf * sp
    R[..., 0, 2] = cf * st * cp + sf * sp
    R[..., 1, 0] = ct * sp
    R[..., 1, 1] = sf * st * sp + cf * cp
    R[..., 1, 2] = cf * st * sp - sf * cp
    R[..., 2, 0] = -st
    R[..., 2, 1] = sf * ct
    R[..., 2, 2] = cf * ct
    return R


# --------------------------------------------------------------------------- plot helpers
def phase_segments(run):
    """[(code, t_start, t_end)] of the contiguous phase runs."""
    if "phase" not in run.c:
        return []
    ph = np.rint(run.c["phase"]).astype(int)
    t = run.t
    segs = []
    start = 0
    for i in range(1, len(ph) + 1):
        if i == len(ph) or ph[i] != ph[start]:
            t_end = t[i] if i < len(ph) else t[-1]
            segs.append((ph[start], t[start], t_end))
            start = i
    return segs


def shade_phases(ax, run):
    """Shade the phases; returns the codes that appear."""
    used = []
    for code, t0, t1 in phase_segments(run):
        if code in PHASES:
            ax.axvspan(t0, t1, color=PHASES[code][1], alpha=PHASE_ALPHA, lw=0, zorder=0)
            if code not in used:
                used.append(code)
    return used


def phase_handles(codes):
    return [Patch(facecolor=PHASES[c][1], alpha=PHASE_ALPHA, label=PHASES[c][0])
            for c in sorted(codes)]


def new_time_figure(nrows, ncols=1, height_per_row=2.3, width=11.0):
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, 1.2 + height_per_row * nrows),
                             sharex=True, squeeze=False)
    return fig, axes


def finish_time_figure(fig, axes, run, title, path, note=None):
    codes = []
    for ax in axes.flat:
        for c in shade_phases(ax, run):
            if c not in codes:
                codes.append(c)
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(run.t[0], run.t[-1])
    for ax in axes[-1, :]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("%s\n%s" % (title, run.title_suffix), fontsize=12)
    bottom = 0.0
    if codes:
        fig.legend(handles=phase_handles(codes), loc="lower center", ncol=len(codes),
                   fontsize=9, frameon=False,
                   title="mission phase (unshaded: free flight)", title_fontsize=9)
        bottom = 0.02 + 0.45 / fig.get_figheight()
    if note:
        fig.text(0.01, 0.005, note, fontsize=8, color="0.3", ha="left", va="bottom")
        bottom = max(bottom, 0.03)
    fig.tight_layout(rect=[0, bottom, 1, 1])
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def airborne_mask(run):
    """Samples clear of the ground: CoM more than 5 cm above its resting height on the gear
    (vehicle.gear_half_extent z). Ground contact (spool-up on the gear, touchdown) puts
    reaction forces into the lumped disturbance that are orders of magnitude larger than
    anything in flight."""
    gear = cfg_vec(run.cfg, "vehicle.gear_half_extent", [0.0, 0.0, 0.35])
    h = gear[2] if len(gear) == 3 else 0.35
    return -run.col("z") > h + 0.05


def robust_ylim(ax, series, unit):
    """series: [(t, values, airborne_mask)]. When the on-ground samples stretch the y-range
    far beyond the airborne one, limit the axis to the airborne range and say in the axes
    what was cut off (value and time)."""
    air = [v[m & np.isfinite(v)] for _, v, m in series]
    air = np.concatenate(air) if air else np.array([])
    full = np.concatenate([v[np.isfinite(v)] for _, v, _ in series])
    if air.size < 10 or full.size == 0:
        return
    alo, ahi = air.min(), air.max()
    span = max(ahi - alo, 1e-12, 1e-6 * max(abs(alo), abs(ahi)))
    flo, fhi = full.min(), full.max()
    if (fhi - flo) <= 1.5 * span:
        return
    lo, hi = alo - 0.12 * span, ahi + 0.12 * span
    ax.set_ylim(lo, hi)
    notes = []
    vmin = min((np.nanmin(v), t[np.nanargmin(v)]) for t, v, _ in series)
    vmax = max((np.nanmax(v), t[np.nanargmax(v)]) for t, v, _ in series)
    if vmin[0] < lo:
        notes.append("min %.3g %s at %.2f s" % (vmin[0], unit, vmin[1]))
    if vmax[0] > hi:
        notes.append("max %.3g %s at %.2f s" % (vmax[0], unit, vmax[1]))
    if notes:
        ax.text(0.995, 0.04, "axis fitted to airborne samples; on ground: " + ", ".join(notes),
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7.5, color="0.2",
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.85, pad=2))


def note_if_zero(ax, arrays, text):
    if all(np.allclose(a, 0.0) for a in arrays):
        ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
                fontsize=9, color="0.35",
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
        ax.set_ylim(-1, 1)


def save_note(cmp_runs):
    if cmp_runs:
        return "phases shaded from the first run"
    return None


# --------------------------------------------------------------------------- figures
def fig_trajectory(run, cmp_runs, out):
    cfg = run.cfg
    runs = [run] + cmp_runs
    fig = plt.figure(figsize=(14.5, 7.4))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    tops = [ax2]  # top-view axes (the main one and a zoom, if any)

    def top(fn, *a, **kw):
        for ax in tops:
            getattr(ax, fn)(*a, **kw)

    x, y, z = run.col("x"), run.col("y"), run.col("z")
    present = bool(cfg_get(cfg, "branch.present", False))
    base = cfg_vec(cfg, "branch.base", [])
    diam = cfg_float(cfg, "branch.diameter", 0.05)
    height = cfg_float(cfg, "branch.height", 3.0)
    tip = cfg_vec(cfg, "saw.tip_position", [])
    p_tip = None
    if present and len(tip) == 3 and run.has("phi", "theta", "psi"):
        R = euler_to_R(run.c["phi"], run.c["theta"], run.c["psi"])
        p_tip = np.stack([x, y, z], axis=1) + R @ np.array(tip)

    # zoom on the branch when it is too thin to see in the whole view
    if present and len(base) == 3:
        span = max(np.ptp(x), np.ptp(y), 1e-3)
        if diam < 0.03 * span:
            tops.append(ax2.inset_axes([0.60, 0.04, 0.37, 0.37]))

    # the reference under the flown paths: broad and light, so both stay visible
    if run.has("x_ref", "y_ref", "z_ref"):
        xr, yr, zr = run.c["x_ref"], run.c["y_ref"], run.c["z_ref"]
        ax3.plot(yr, xr, -zr, color="0.55", lw=4.5, alpha=0.45, label="reference (CoM)")
        top("plot", yr, xr, color="0.55", lw=4.5, alpha=0.45, label="reference (CoM)")
    for k, r in enumerate(runs):
        st = RUN_STYLES[k % len(RUN_STYLES)]
        lab = "CoM, " + r.label
        ax3.plot(r.col("y"), r.col("x"), -r.col("z"), color=st["color"], ls=st["ls"], lw=1.3,
                 label=lab)
        top("plot", r.col("y"), r.col("x"), color=st["color"], ls=st["ls"], lw=1.3, label=lab)
    if p_tip is not None:
        ax3.plot(p_tip[:, 1], p_tip[:, 0], -p_tip[:, 2], color="tab:orange", lw=0.9,
                 label="saw tip (%s)" % run.label)
        top("plot", p_tip[:, 1], p_tip[:, 0], color="tab:orange", lw=0.9,
            label="saw tip (%s)" % run.label)
    ax3.scatter([y[0]], [x[0]], [-z[0]], color="tab:green", marker="o", s=30, label="start")
    ax3.scatter([y[-1]], [x[-1]], [-z[-1]], color="tab:red", marker="s", s=30, label="end")
    ax2.plot([y[0]], [x[0]], "o", color="tab:green", ms=6, label="start")
    ax2.plot([y[-1]], [x[-1]], "s", color="tab:red", ms=6, label="end")

    # branch / tree: vertical cylinder, z in [-height, 0] in NED (base z = 0 is the ground)
    if present and len(base) == 3:
        lab = "branch / tree (d = %.3g m)" % diam
        th = np.linspace(0, 2 * np.pi, 40)
        cx, cy = base[0] + 0.5 * diam * np.cos(th), base[1] + 0.5 * diam * np.sin(th)
        for h in (-base[2], -base[2] + height):
            ax3.plot(cy, cx, np.full_like(th, h), color="saddlebrown", lw=1.0)
        ax3.plot([base[1], base[1]], [base[0], base[0]], [-base[2], -base[2] + height],
                 color="saddlebrown", lw=4, solid_capstyle="butt", label=lab)
        for ax in tops:
            ax.add_patch(Circle((base[1], base[0]), 0.5 * diam, facecolor="saddlebrown",
                                edgecolor="saddlebrown", alpha=0.55, zorder=3))
        ax2.plot([base[1]], [base[0]], marker="x", color="saddlebrown", ms=8, mew=2, ls="none",
                 label=lab, zorder=4)
        if len(tops) > 1:
            zax = tops[1]
            half = max(4.0 * diam, 0.1)
            zax.set_xlim(base[1] - half, base[1] + half)
            zax.set_ylim(base[0] - 1.2 * half, base[0] + 0.8 * half)
            zax.set_aspect("equal", adjustable="box")
            zax.grid(True, lw=0.4, alpha=0.6)
            zax.tick_params(labelsize=7)
            zax.set_title("zoom at the branch (m)", fontsize=8)
            ax2.indicate_inset_zoom(zax, edgecolor="0.4")

    ax3.set_xlabel("east y (m)")
    ax3.set_ylabel("north x (m)")
    ax3.set_zlabel("altitude -z (m)")
    ax3.set_title("3-D trajectory")
    # the same scale on both horizontal axes, so that a circle looks like one
    half = 0.5 * max(np.ptp(ax3.get_xlim3d()), np.ptp(ax3.get_ylim3d()))
    cxm, cym = np.mean(ax3.get_xlim3d()), np.mean(ax3.get_ylim3d())
    ax3.set_xlim3d(cxm - half, cxm + half)
    ax3.set_ylim3d(cym - half, cym + half)
    zlo, zhi = ax3.get_zlim3d()
    ax3.set_zlim3d(min(0.0, zlo), zhi)
    try:
        ax3.set_box_aspect((1, 1, 0.7))
    except AttributeError:
        pass
    ax3.view_init(elev=24, azim=-60)

    ax2.set_xlabel("east y (m)")
    ax2.set_ylabel("north x (m)")
    ax2.set_title("top view (north up)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, lw=0.4, alpha=0.6)

    handles, labels = ax2.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=8.5,
               frameon=False)
    title = "Trajectory against the reference (cf. paper Fig. 8 / Fig. 12)"
    if cmp_runs:
        title += ", compared with " + ", ".join(r.label for r in cmp_runs)
    fig.suptitle("%s\n%s" % (title, run.title_suffix), fontsize=12)
    nrows = (len(labels) + 3) // 4
    fig.tight_layout(rect=[0, 0.01 + 0.045 * nrows, 1, 0.97])
    path = os.path.join(out, "trajectory.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def fig_position(run, out):
    fig, axes = new_time_figure(3, 2, height_per_row=2.4, width=13.0)
    t = run.t
    chans = [("x", "north x (m)", 1.0), ("y", "east y (m)", 1.0), ("z", "altitude -z (m)", -1.0)]
    for i, (n, lab, s) in enumerate(chans):
        a, e = axes[i, 0], axes[i, 1]
        a.plot(t, s * run.col(n + "_ref"), color="k", ls="--", lw=1.2, label="reference")
        a.plot(t, s * run.col(n), color="tab:blue", lw=1.2, label="actual")
        a.set_ylabel(lab)
        err = s * (run.col(n) - run.col(n + "_ref")) * 1000.0
        e.plot(t, err, color="tab:blue", lw=1.0)
        e.axhline(0.0, color="k", lw=0.6)
        elab = {"x": "x - x_ref (mm)", "y": "y - y_ref (mm)", "z": "alt - alt_ref (mm)"}[n]
        e.set_ylabel(elab)
        robust_ylim(e, [(t, err, airborne_mask(run))], "mm")
        if i == 0:
            a.legend(loc="best", fontsize=8)
    axes[0, 0].set_title("position and reference")
    axes[0, 1].set_title("tracking error")
    return finish_time_figure(fig, axes, run, "Position tracking", os.path.join(out, "position.png"))


def fig_attitude_error(run, cmp_runs, out):
    fig, axes = new_time_figure(3, 1, height_per_row=2.5)
    chans = [("phi", "roll error φ-φ_ref (deg)"), ("theta", "pitch error θ-θ_ref (deg)"),
             ("psi", "yaw error ψ-ψ_ref (deg)")]
    runs = [run] + cmp_runs
    for i, (n, lab) in enumerate(chans):
        ax = axes[i, 0]
        series = []
        for k, r in enumerate(runs):
            st = RUN_STYLES[k % len(RUN_STYLES)]
            err = wrap(r.col(n) - r.col(n + "_ref")) * DEG
            ax.plot(r.t, err, color=st["color"], ls=st["ls"], lw=1.0, label=r.label)
            series.append((r.t, err, airborne_mask(r)))
        ax.axhline(0.0, color="k", lw=0.6)
        robust_ylim(ax, series, "deg")
        ax.set_ylabel(lab)
        if cmp_runs and i == 0:
            ax.legend(loc="best", fontsize=8)
    title = "Attitude error (cf. paper Fig. 9 / Fig. 13)"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "attitude_error.png"),
                              note=save_note(cmp_runs))


def fig_attitude(run, out):
    fig, axes = new_time_figure(3, 1, height_per_row=2.5)
    chans = [("theta", "(a) pitch θ"), ("phi", "(b) roll φ"), ("psi", "(c) yaw ψ")]
    for i, (n, lab) in enumerate(chans):
        ax = axes[i, 0]
        ref, val = run.col(n + "_ref"), run.col(n)
        if n == "psi":  # continuous yaw (no jumps at +-180 deg) for a lap around the tree
            unwrapped = np.unwrap(ref)
            if np.max(np.abs(unwrapped - ref)) > 1e-9:
                lab += ", unwrapped"
            ref = unwrapped
            val = ref + wrap(val - ref)
        ax.plot(run.t, ref * DEG, color="k", ls="--", lw=1.2, label="reference")
        ax.plot(run.t, val * DEG, color="tab:blue", lw=1.0, label="actual")
        ax.set_ylabel(lab + " (deg)")
        if i == 0:
            ax.legend(loc="best", fontsize=8)
    title = "Attitude angles against their references (cf. paper Fig. 10 / Fig. 14)"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "attitude.png"))


def fig_disturbance(run, out):
    fig, axes = new_time_figure(3, 2, height_per_row=2.5, width=14.0)
    left = [("phi", "roll φ (N m)"), ("theta", "pitch θ (N m)"), ("psi", "yaw ψ (N m)")]
    right = [("x", "x, north (N)"), ("y", "y, east (N)"), ("z", "z, down (N)")]
    for col, chans, unit in ((0, left, "N m"), (1, right, "N")):
        for i, (n, lab) in enumerate(chans):
            ax = axes[i, col]
            d, dh = run.col("d_" + n), run.col("dhat_" + n)
            air = airborne_mask(run)
            ax.plot(run.t, d, color="0.25", lw=1.3, label="true d")
            ax.plot(run.t, dh, color="tab:red", ls="--", lw=1.0, label="estimate d̂ (NDO)")
            ax.set_ylabel("d_%s: %s" % (n, lab))
            robust_ylim(ax, [(run.t, d, air), (run.t, dh, air)], unit)
            note_if_zero(ax, [d, dh], "identically 0 (observer off?)")
            if i == 0:
                ax.legend(loc="best", fontsize=8)
    axes[0, 0].set_title("rotational channels")
    axes[0, 1].set_title("translational channels (earth frame NED)")
    title = "Lumped disturbance: NDO estimate against the true value"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "disturbance.png"))


def fig_rotors(run, out):
    cfg = run.cfg
    fig, axes = new_time_figure(3, 1, height_per_row=2.7)
    t = run.t
    ax = axes[0, 0]
    for k in range(1, 5):
        ax.plot(t, run.col("w%d" % k), lw=0.9, label="w%d" % k)
    lo, hi = cfg_float(cfg, "rotors.speed_min", None), cfg_float(cfg, "rotors.speed_max", None)
    for v, lab in ((hi, "speed_max"), (lo, "speed_min")):
        if v is not None:
            ax.axhline(v, color="crimson", ls="--", lw=1.0)
            ax.text(t[0], v, " %s %.0f rad/s" % (lab, v), color="crimson", fontsize=8,
                    va="bottom" if lab == "speed_min" else "top")
    ax.set_ylabel("main rotors (rad/s)")
    ax.legend(loc="center right", ncol=4, fontsize=8)
    ax = axes[1, 0]
    for k in (5, 6):
        ax.plot(t, run.col("w%d" % k), lw=0.9, label="w%d" % k,
                color="tab:purple" if k == 5 else "tab:olive")
    lo, hi = cfg_float(cfg, "ducts.speed_min", None), cfg_float(cfg, "ducts.speed_max", None)
    for v, lab in ((hi, "speed_max"), (lo, "speed_min")):
        if v is not None:
            ax.axhline(v, color="crimson", ls="--", lw=1.0)
            ax.text(t[0], v, " %s %.0f rad/s" % (lab, v), color="crimson", fontsize=8,
                    va="bottom" if lab == "speed_min" else "top")
    ax.set_ylabel("front ducts (rad/s)")
    if np.allclose(run.col("w5"), 0.0) and np.allclose(run.col("w6"), 0.0):
        ax.text(0.5, 0.5, "ducts idle all run (they push only while cutting)",
                transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.35",
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
    ax.legend(loc="center right", ncol=2, fontsize=8)
    ax = axes[2, 0]
    ax.plot(t, run.col("saturation"), color="tab:red", lw=0.9)
    ax.set_ylabel("allocation saturation (-)")
    ax.set_ylim(-0.05, 1.05)
    ax.text(0.995, 0.95, "|demand - achieved| / |demand|, 0 = feasible",
            transform=ax.transAxes, ha="right", va="top", fontsize=8, color="0.3")
    title = "Rotor speeds against their limits"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "rotor_speeds.png"))


def fig_cutting(run, out):
    cfg = run.cfg
    fig, axes = new_time_figure(4, 1, height_per_row=2.1)
    t = run.t
    ax = axes[0, 0]
    ax.plot(t, run.col("saw_speed"), color="tab:blue", lw=1.0, label="saw speed")
    ref = cfg_float(cfg, "saw.speed_ref", None)
    if ref is not None and not np.allclose(run.col("saw_speed"), 0.0):
        ax.axhline(ref, color="k", ls="--", lw=0.8, label="speed_ref %.0f rad/s" % ref)
        ax.legend(loc="best", fontsize=8)
    ax.set_ylabel("saw speed (rad/s)")
    note_if_zero(ax, [run.col("saw_speed")], "saw off in this run")
    ax = axes[1, 0]
    ax.plot(t, run.col("F_cut"), color="tab:red", lw=1.0)
    ax.set_ylabel("cutting force F_cut (N)")
    note_if_zero(ax, [run.col("F_cut")], "no cutting in this run")
    ax = axes[2, 0]
    fc = np.sqrt(run.col("Fc_x") ** 2 + run.col("Fc_y") ** 2 + run.col("Fc_z") ** 2)
    ax.plot(t, fc, color="tab:green", lw=1.0, label="|Fc|")
    ax.set_ylabel("contact force |Fc| (N)")
    note_if_zero(ax, [fc], "no contact in this run")
    ax = axes[3, 0]
    ax.plot(t, 100.0 * run.col("cut_progress"), color="tab:brown", lw=1.2)
    ax.set_ylabel("cut progress (%)")
    ax.set_ylim(-5, 105)
    diam = cfg_float(cfg, "branch.diameter", None)
    if diam is not None and cfg_get(cfg, "branch.present", False):
        ax.text(0.005, 0.92, "branch d = %.0f mm (progress = cut area / cross-section)"
                % (diam * 1000), transform=ax.transAxes, fontsize=8, va="top", color="0.3")
    else:
        ax.text(0.5, 0.5, "no branch in this scenario", transform=ax.transAxes, ha="center",
                va="center", fontsize=9, color="0.35",
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
    title = "Saw and cutting"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "cutting.png"))


def fig_thrust(run, out):
    cfg = run.cfg
    fig, axes = new_time_figure(2, 1, height_per_row=3.0)
    t = run.t
    w = [run.col("w%d" % k) for k in range(1, 7)]
    ct = cfg_float(cfg, "rotors.thrust_coefficient", None)
    ch = cfg_float(cfg, "ducts.thrust_coefficient", None)
    rho = cfg_float(cfg, "environment.air_density_ratio", 1.0)
    ax = axes[0, 0]
    ax.plot(t, run.col("Ft"), color="tab:blue", lw=1.1, label="Ft demand")
    if ct is not None:
        ax.plot(t, rho * ct * sum(wk ** 2 for wk in w[:4]), color="tab:orange", ls="--", lw=0.9,
                label="C_T Σ w1..w4² (achieved)")
    m = cfg_float(cfg, "vehicle.mass", None)
    g = cfg_float(cfg, "environment.gravity", 9.81)
    if m is not None:
        mt = m * cfg_float(cfg, "uncertainty.mass_scale", 1.0)
        ax.axhline(mt * g, color="k", ls=":", lw=1.0, label="weight m g = %.1f N" % (mt * g))
    ax.set_ylabel("main-rotor lift Ft (N)")
    ax.legend(loc="lower right", fontsize=8)
    ax = axes[1, 0]
    ax.plot(t, run.col("Fh"), color="tab:purple", lw=1.1, label="Fh demand")
    if ch is not None:
        ax.plot(t, rho * ch * (w[4] ** 2 + w[5] ** 2), color="tab:orange", ls="--", lw=0.9,
                label="C_Th (w5² + w6²) (achieved)")
    ff = cfg_float(cfg, "controller.feed_force", None)
    if ff is not None and np.max(np.abs(run.col("Fh"))) > 0.0:
        ax.axhline(ff, color="k", ls=":", lw=1.0, label="controller.feed_force %.1f N" % ff)
    ax.set_ylabel("duct thrust Fh along +X_B (N)")
    note_if_zero(ax, [run.col("Fh")], "no duct thrust in this run (free flight only)")
    ax.legend(loc="upper left", fontsize=8)
    title = "Main-rotor lift Ft and front-duct thrust Fh"
    return finish_time_figure(fig, axes, run, title, os.path.join(out, "thrust.png"))


# --------------------------------------------------------------------------- main
def main(argv):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("results_dir", help="directory with log.csv, metrics.json, config.yaml")
    ap.add_argument("--out", help="where to write the PNGs (default: RESULTS_DIR)")
    ap.add_argument("--compare", nargs="+", default=[], metavar="DIR",
                    help="results dirs to overlay on the trajectory and attitude-error plots")
    args = ap.parse_args(argv)
    try:
        run = Run(args.results_dir)
        cmp_runs = [Run(d) for d in args.compare]
    except InputError as e:
        print("%s: %s" % (PROG, e), file=sys.stderr)
        return 2
    out = args.out or args.results_dir
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        print("%s: cannot create %s (%s)" % (PROG, out, e.strerror), file=sys.stderr)
        return 2
    plt.rcParams.update({"font.size": 9.5, "axes.titlesize": 10, "axes.labelsize": 9.5})
    written = [
        fig_trajectory(run, cmp_runs, out),
        fig_position(run, out),
        fig_attitude_error(run, cmp_runs, out),
        fig_attitude(run, out),
        fig_disturbance(run, out),
        fig_rotors(run, out),
        fig_cutting(run, out),
        fig_thrust(run, out),
    ]
    print("%s: wrote %s into %s" % (PROG, ", ".join(written), out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
