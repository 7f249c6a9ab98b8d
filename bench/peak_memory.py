#!/usr/bin/python3
"""Peak resident memory of `amfce run` against the mission's length (docs/performance.md):
hover holds of HOLD seconds at the default log rate (100 Hz), each in a fresh process.

    /usr/bin/python3 bench/peak_memory.py [--binary build/amfce] [--holds 1000 99990]

A 99 990 s hold flies 1e8 control steps and writes a 3.1 GB log.csv (about 90 s); the output
directories are removed afterwards.
"""

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(os.path.dirname(__file__), "..", "build", "amfce"))
    ap.add_argument("--holds", type=float, nargs="+", default=[1000.0, 99990.0])
    a = ap.parse_args()
    binary = os.path.abspath(a.binary)
    with tempfile.TemporaryDirectory() as d:
        for hold in a.holds:
            scenario = os.path.join(d, "hold.yaml")
            with open(scenario, "w") as f:
                f.write("mission:\n  - {type: takeoff, altitude: 1.0, duration: 1.0}\n"
                        f"  - {{type: hold, duration: {hold}}}\n  - {{type: land, duration: 1.0}}\n")
            out = os.path.join(d, "out")
            t0 = time.time()
            # a fresh Python child per mission, so that RUSAGE_CHILDREN is that run's own peak
            code = ("import resource, subprocess, sys\n"
                    "rc = subprocess.run(sys.argv[1:]).returncode\n"
                    "print(rc, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n")
            res = subprocess.run([sys.executable, "-c", code, binary, "run", scenario, "--out", out, "--force", "--quiet"],
                                 capture_output=True, text=True, check=True)
            rc, peak_kb = (int(x) for x in res.stdout.split())
            size = os.path.getsize(os.path.join(out, "log.csv"))
            print(f"hold {hold:9.0f} s: exit {rc}, peak {peak_kb / 1024:6.1f} MiB, log.csv {size / 1e6:8.1f} MB, "
                  f"wall {time.time() - t0:6.1f} s", flush=True)
            shutil.rmtree(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
