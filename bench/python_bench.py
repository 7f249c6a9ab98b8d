#!/usr/bin/python3
"""The Python module's speed (docs/performance.md, "From Python"):

1. a whole `cut` mission from Python (amfce.run) against the same run of the CLI
   (`amfce run cut`), each the median of REPEATS; both as a whole call and as the simulation's own
   wall time (metrics.json's wall_time_s, the same loop);
2. stepping `hover` with a trivial Python controller (returns a constant wrench): control steps
   per second and the cost per call of the Python controller against a held command.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py [--repeats N] [--binary build/amfce]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import amfce


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--binary", default=os.path.join(os.path.dirname(__file__), "..", "build", "amfce"))
    ap.add_argument("--steps", type=int, default=200000, help="control steps of the stepping benchmark")
    a = ap.parse_args()

    print(amfce.version())
    # 1. whole mission, logging on (as the CLI writes its log)
    amfce.run("cut")  # warm up (page faults of the log buffer, imports)
    py_med, py_min, r = median_time(lambda: amfce.run("cut"), a.repeats)
    py_sim = statistics.median(amfce.run("cut").metrics["wall_time_s"] for _ in range(a.repeats))
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "r")

        def cli():
            subprocess.run([a.binary, "run", "cut", "--out", out, "--force", "--quiet"], check=True)
            with open(os.path.join(out, "metrics.json")) as f:
                return json.load(f)

        cli()
        cli_med, cli_min, _ = median_time(cli, a.repeats)
        cli_sim = statistics.median(cli()["wall_time_s"] for _ in range(a.repeats))
    print(f"whole cut mission, log on ({r.metrics['control_steps']} control steps), median of {a.repeats}:")
    print(f"  Python amfce.run:        {py_med * 1e3:7.1f} ms (min {py_min * 1e3:.1f}); simulation loop {py_sim * 1e3:.1f} ms")
    print(f"  CLI amfce run (process): {cli_med * 1e3:7.1f} ms (min {cli_min * 1e3:.1f}); simulation loop {cli_sim * 1e3:.1f} ms")
    print(f"  Python / CLI: whole {py_med / cli_med:.3f}, simulation loop {py_sim / cli_sim:.3f}")

    # 2. stepping with a trivial Python controller
    params = amfce.load_params("hover")
    tree = params.to_dict()
    lift = tree["vehicle"]["mass"] * tree["environment"]["gravity"]

    class Trivial:
        def update(self, state, ref):
            return (lift, 0.0, 0.0, 0.0, 0.0)

    def stepped(controller):
        sim = amfce.Simulation(controller=controller, params=params)
        sim.step(1)
        t0 = time.perf_counter()
        n = 0
        while n < a.steps:
            if sim.step(1000):
                sim.reset()
            n += 1000
        return time.perf_counter() - t0

    t_py = statistics.median(stepped(Trivial()) for _ in range(3))
    t_held = statistics.median(stepped("command") for _ in range(3))
    per_py = t_py / a.steps
    per_held = t_held / a.steps
    print(f"stepping hover with a trivial Python controller, {a.steps} control steps (median of 3):")
    print(f"  {1.0 / per_py:10.0f} steps/s ({per_py * 1e6:.2f} us per step)")
    print(f"  held command (no Python call): {1.0 / per_held:10.0f} steps/s ({per_held * 1e6:.2f} us per step)")
    print(f"  cost of the Python controller call: {(per_py - per_held) * 1e6:.2f} us per step")

    def one_by_one():
        sim = amfce.Simulation(controller="command", params=params)
        t0 = time.perf_counter()
        for _ in range(a.steps // 10):
            sim.step()
        return (time.perf_counter() - t0) / (a.steps // 10)

    per_call = statistics.median(one_by_one() for _ in range(3))
    print(f"  Simulation.step() called from Python once per control step: {per_call * 1e6:.2f} us per call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
