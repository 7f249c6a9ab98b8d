#!/usr/bin/python3
"""Throughput of two campaign shards side by side against one shard alone.

Usage: bench/shard_throughput.py AMFCE [--runs N] [--rounds R] [--scenario S]

Each round flies, one after the other:
  * one shard alone:       montecarlo S --runs 2N --shard 0/2 --threads 1  (N runs)
  * two shards together:   the same with --shard 0/2 and --shard 1/2 started at once (2N runs)
The throughput ratio of a round is (2N / wall of the pair) / (N / wall alone). The rounds
alternate so that a drifting machine load touches both sides alike; the median ratio and the
range are printed with the load average before each round (an idle 2-core machine reads
below about 0.3). Figures quoted in docs/campaigns.md come from this script.
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def shard_cmd(amfce, scenario, runs, index, out):
    return [amfce, "montecarlo", scenario, "--runs", str(2 * runs), "--shard", f"{index}/2",
            "--threads", "1", "--quiet", "--out", out]


def timed(cmds):
    start = time.perf_counter()
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL) for c in cmds]
    codes = [p.wait() for p in procs]
    wall = time.perf_counter() - start
    if any(codes):
        sys.exit(f"shard_throughput: a shard exited with {codes}")
    return wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("amfce")
    ap.add_argument("--runs", type=int, default=200, help="runs per shard (default 200)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scenario", default="cut")
    a = ap.parse_args()
    if a.runs < 1 or a.rounds < 1:
        sys.exit("shard_throughput: --runs and --rounds must be >= 1")
    work = tempfile.mkdtemp(prefix="amfce_shards_")
    ratios = []
    try:
        print(f"{a.scenario}: {a.runs} runs per shard, {a.rounds} rounds, {os.cpu_count()} cores")
        print("round  load1  alone_s  pair_s  ratio")
        for r in range(a.rounds):
            load = os.getloadavg()[0]
            d = lambda name: os.path.join(work, f"{r}_{name}")
            alone = timed([shard_cmd(a.amfce, a.scenario, a.runs, 0, d("alone"))])
            pair = timed([shard_cmd(a.amfce, a.scenario, a.runs, i, d(f"pair{i}"))
                          for i in (0, 1)])
            ratio = (2 * a.runs / pair) / (a.runs / alone)
            ratios.append(ratio)
            print(f"{r:5d}  {load:5.2f}  {alone:7.2f}  {pair:6.2f}  {ratio:5.3f}")
        print(f"median ratio {statistics.median(ratios):.3f} "
              f"(range {min(ratios):.3f}-{max(ratios):.3f})")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
