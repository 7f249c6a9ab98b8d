#!/usr/bin/python3
"""The replay page (`amfce view`) in a real headless browser (Debian's chromium).

Flies the cut (`amfce run cut`) and a comparison (`amfce compare cut --logs`), writes their
pages, loads each in chromium with the page's self-test in the address
(#selftest=T1,T2,T3: the page moves its time slider to each time as a user would, reports where
it then draws the vehicle, reads its own canvas back and lists every console error), and checks:
no console error, a canvas that is not blank, every plot holding every log row, and the vehicle
drawn where log.csv says at the three times, position and attitude (read and interpolated
here, independently of the page). Also: the page references no file or address outside itself.

Usage: replay_browser_test.py AMFCE_BINARY
Exit 0 passed, 1 failed, 77 skipped (no chromium: the test says so; ctest shows it as skipped).
"""
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

SKIP = 77
TIMES = [5.0, 31.3, 40.0]  # s: hovering before the approach, in the cut, in the recovery


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def chromium():
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    return None


def load(browser, page, fragment, tmp):
    """The page's DOM after its scripts ran, and chromium's console lines (any level: the page
    writes nothing to the console when it works, so any line is a failure to look at)."""
    url = "file://" + os.path.abspath(page) + "#" + fragment
    cmd = [browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--window-size=1280,800", "--virtual-time-budget=6000", "--enable-logging=stderr", "--v=0",
           "--user-data-dir=" + os.path.join(tmp, "profile"), "--dump-dom", url]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    console = [l for l in r.stderr.splitlines() if ":CONSOLE" in l]
    m = re.search(r'<pre id="selftest"[^>]*>(.*?)</pre>', r.stdout, re.S)
    if not m or not m.group(1).strip():
        fail("%s: the page wrote no self-test result (chromium exit %d); console: %s" % (page, r.returncode, console))
    text = m.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", '"').replace("&amp;", "&")
    return json.loads(text), console


def log_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    return {name: [float(r[i]) for r in rows[1:]] for i, name in enumerate(head)}


def at(col, t, times, angle=False):
    """A column at t, linear between the log's rows (an angle along the shorter way, as the page
    interpolates it)."""
    if t <= times[0]:
        return col[0]
    for i in range(1, len(times)):
        if times[i] >= t:
            a = (t - times[i - 1]) / (times[i] - times[i - 1])
            d = col[i] - col[i - 1]
            if angle:
                d = math.atan2(math.sin(d), math.cos(d))
            return col[i - 1] + a * d
    return col[-1]


def r_wb(phi, theta, psi):
    """T R_EB, T = diag(1, -1, -1), R_EB = Rz(psi) Ry(theta) Rx(phi): the body's attitude in
    MuJoCo's world (x north, y west, z up)."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    R = [[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
         [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
         [-st, ct * sf, ct * cf]]
    return [R[0], [-x for x in R[1]], [-x for x in R[2]]]


def check_page(browser, page, logs, fragment, tmp, expect_plots):
    """logs: run name -> log columns."""
    with open(page, encoding="utf-8") as f:
        html = f.read()
    # Self-contained: no script, style sheet or image fetched from elsewhere.
    for pat in (r"<script[^>]*\bsrc\s*=", r"<link[^>]*\bhref\s*=", r"<img[^>]*\bsrc\s*=", r"sourceMappingURL="):
        if re.search(pat, html):
            fail("%s references an outside file (%s)" % (page, pat))
    result, console = load(browser, page, fragment, tmp)
    if console:
        fail("%s: console messages: %s" % (page, console[:5]))
    if result.get("errors"):
        fail("%s: errors in the page: %s" % (page, result["errors"][:5]))
    if not result.get("webgl"):
        fail("%s: no WebGL (swiftshader) in chromium" % page)
    c = result["canvas"]
    if c["non_background_fraction"] < 0.05 or c["colours"] < 20:
        fail("%s: the canvas looks blank: %s" % (page, c))
    if result["plots"] != expect_plots:
        fail("%s: %d plots, expected %d" % (page, result["plots"], expect_plots))
    n_rows = max(len(v["t"]) for v in logs.values())
    if any(n != n_rows for n in result["plot_rows"]):
        fail("%s: the plots hold %s rows, the log %d" % (page, result["plot_rows"], n_rows))
    samples = result["samples"]
    if len(samples) != len(TIMES):
        fail("%s: %d samples for %d times" % (page, len(samples), len(TIMES)))
    seen = []
    for s in samples:
        if abs(s["t"] - s["t_requested"]) > 0.011:
            fail("%s: the slider went to %.4f s for %.4f s" % (page, s["t"], s["t_requested"]))
        log = logs[s["run"]]
        t = s["t"]
        # The log is NED (E); the scene is MuJoCo's world: x north, y west, z up.
        want = [at(log["x"], t, log["t"]), -at(log["y"], t, log["t"]), -at(log["z"], t, log["t"])]
        err = max(abs(a - b) for a, b in zip(s["p_W"], want))
        if err > 2e-5:
            fail("%s: at t = %.3f s the vehicle is drawn at %s, the log says %s (%.2e m off)" % (page, t, s["p_W"], want, err))
        angles = [at(log[c], t, log["t"], angle=True) for c in ("phi", "theta", "psi")]
        R = r_wb(*angles)
        r_err = max(abs(R[i][j] - s["R_WB"][i][j]) for i in range(3) for j in range(3))
        if r_err > 1e-5:
            fail("%s: at t = %.3f s the vehicle is drawn turned by %s, the log's attitude %s gives %s"
                 % (page, t, s["R_WB"], angles, R))
        seen.append(want)
    moved = max(max(abs(a - b) for a, b in zip(seen[0], p)) for p in seen[1:])
    if moved < 0.5:
        fail("%s: the vehicle moved only %.3f m between the three times" % (page, moved))
    print("ok: %s: %d plots, canvas %.0f %% drawn, %d colours, vehicle within %.1e m of the log at %s s"
          % (os.path.basename(os.path.dirname(page)) or page, result["plots"], 100 * c["non_background_fraction"],
             c["colours"], 2e-5, ", ".join("%.2f" % s["t"] for s in samples)))


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    amfce = sys.argv[1]
    browser = chromium()
    if browser is None:
        print("SKIPPED: no chromium on this machine (scripts/deps.sh installs Debian's chromium)")
        return SKIP
    with tempfile.TemporaryDirectory(prefix="amfce-replay-") as tmp:
        run_dir = os.path.join(tmp, "cut")
        subprocess.run([amfce, "run", "cut", "--out", run_dir, "--quiet"], check=True)
        subprocess.run([amfce, "view", run_dir, "--quiet"], check=True)
        times = ",".join("%g" % t for t in TIMES)
        check_page(browser, os.path.join(run_dir, "replay.html"), {"cut": log_rows(os.path.join(run_dir, "log.csv"))},
                   "selftest=" + times, tmp, expect_plots=7)
        cmp_dir = os.path.join(tmp, "compare")
        subprocess.run([amfce, "compare", "cut", "--controllers", "ndo_nftsm,pid", "--logs", "--out", cmp_dir, "--quiet"],
                       check=True)
        subprocess.run([amfce, "view", cmp_dir, "--quiet"], check=True)
        logs = {n: log_rows(os.path.join(cmp_dir, "log_%s.csv" % n)) for n in ("ndo_nftsm", "pid")}
        # Side by side, the second run in focus: the samples are of pid's vehicle.
        check_page(browser, os.path.join(cmp_dir, "replay.html"), logs, "selftest=%s&layout=side&run=1" % times, tmp,
                   expect_plots=7)
    return 0


if __name__ == "__main__":
    sys.exit(main())
