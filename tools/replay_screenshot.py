#!/usr/bin/python3
"""A screenshot of a replay page (`amfce view`) in Debian's headless chromium.

Usage: tools/replay_screenshot.py PAGE.html OUT.png [--at T] [--camera follow|saw|orbit|chase]
                                  [--layout one|side] [--size WxH]
The page opens at time T (s) with the camera and layout given, as a user would see it.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("page")
    ap.add_argument("out")
    ap.add_argument("--at", type=float, default=0.0, help="time shown, s")
    ap.add_argument("--camera", default="follow", choices=["follow", "saw", "orbit", "chase"])
    ap.add_argument("--layout", default="one", choices=["one", "side"])
    ap.add_argument("--size", default="1400x860", help="window size in pixels, WxH")
    a = ap.parse_args()
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        sys.exit("replay_screenshot: no chromium on this machine (scripts/deps.sh installs Debian's chromium)")
    if not os.path.isfile(a.page):
        sys.exit("replay_screenshot: page = %s: no such file (write it with amfce view DIR)" % a.page)
    w, _, h = a.size.partition("x")
    if not (w.isdigit() and h.isdigit()):
        sys.exit("replay_screenshot: --size = %s: must be WIDTHxHEIGHT in pixels" % a.size)
    url = "file://%s#t=%g&camera=%s&layout=%s" % (os.path.abspath(a.page), a.at, a.camera, a.layout)
    with tempfile.TemporaryDirectory(prefix="amfce-shot-") as tmp:
        shot = os.path.join(tmp, "shot.png")
        subprocess.run([browser, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                        "--hide-scrollbars", "--window-size=%s,%s" % (w, h), "--virtual-time-budget=8000",
                        "--user-data-dir=" + os.path.join(tmp, "profile"), "--screenshot=" + shot, url],
                       capture_output=True, timeout=300)
        if not os.path.isfile(shot):
            sys.exit("replay_screenshot: chromium wrote no screenshot of %s" % a.page)
        shutil.move(shot, a.out)
    print("wrote %s" % a.out)


if __name__ == "__main__":
    main()
