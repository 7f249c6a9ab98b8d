#!/usr/bin/python3
"""Peak resident memory and wall time of `amfce merge` (docs/scale.md): a campaign of RUNS
short missions (take-off to 1 m in 1 s, hold 1 s, land in 1 s) flown as SHARDS shards one after
another on one thread each, then merged under `/usr/bin/time -v`; with --compare-with, merged
again by another build and the two outputs compared file by file; with --split, the merged
campaign's records are also cut into K shards (run k into shard k % K, as K shard processes would
have written them) and those merged, which measures a merge of more shards than it keeps open.

    /usr/bin/python3 bench/merge_memory.py [--binary build/amfce] [--runs 10000] [--shards 4]
                                           [--compare-with OTHER/amfce] [--split K]

A run's record is the same size whatever the mission (its runs.csv line and counts), so a short
mission measures the merge of any campaign of as many runs. The directories are removed afterwards.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    """Runs cmd under /usr/bin/time -v: (peak RSS in kB, wall time in s)."""
    res = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"failed ({res.returncode}): {' '.join(cmd)}\n{res.stderr}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", res.stderr).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)", res.stderr)
    h, m, s = int(wall.group(1) or 0), int(wall.group(2)), float(wall.group(3))
    return rss, 3600 * h + 60 * m + s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default=os.path.join(os.path.dirname(__file__), "..", "build", "amfce"))
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--compare-with", help="another build's amfce: merges the same shards, outputs compared")
    ap.add_argument("--split", type=int, default=0, help="also merge the campaign cut into this many shards")
    a = ap.parse_args()
    binary = os.path.abspath(a.binary)
    with tempfile.TemporaryDirectory() as d:
        scenario = os.path.join(d, "short.yaml")
        with open(scenario, "w") as f:
            f.write("mission:\n  - {type: takeoff, altitude: 1.0, duration: 1.0}\n"
                    "  - {type: hold, duration: 1.0}\n  - {type: land, duration: 1.0}\n")
        shards = []
        t0 = time.time()
        peak_fly = 0
        for i in range(a.shards):
            out = os.path.join(d, f"shard_{i}")
            rss, _ = timed([binary, "montecarlo", scenario, "--runs", str(a.runs), "--seed", "1", "--threads", "1",
                            "--shard", f"{i}/{a.shards}", "--quiet", "--out", out])
            peak_fly = max(peak_fly, rss)
            shards.append(out)
        print(f"flew {a.runs} runs as {a.shards} shards in {time.time() - t0:.1f} s "
              f"(peak RSS of a shard process {peak_fly / 1024:.1f} MiB)", flush=True)
        size = sum(os.path.getsize(os.path.join(s, "runs.records")) for s in shards)
        print(f"runs.records of the shards: {size} bytes ({size / a.runs:.0f} per run)")
        results = []
        for name, b in [("this build", binary)] + ([("other build", os.path.abspath(a.compare_with))] if a.compare_with else []):
            out = os.path.join(d, "merged_" + str(len(results)))
            rss, wall = timed([b, "merge", "--quiet", out] + shards)
            print(f"merge by {name} ({b}): peak RSS {rss} kB ({rss / 1024:.1f} MiB), wall {wall:.2f} s", flush=True)
            results.append(out)
        if a.split > 0:
            src = results[0]
            with open(os.path.join(src, "runs.records")) as f:
                rec = f.readlines()
            with open(os.path.join(src, "campaign.yaml")) as f:
                yaml = f.read()
            yaml = re.sub(r"\nshards: \d+\n", f"\nshards: {a.split}\n", yaml)
            yaml = re.sub(r"\nmerged_shards: \d+\n", "\nmerged_shards: 0\n", yaml)
            parts = []
            for i in range(a.split):
                p = os.path.join(d, "split", str(i))
                os.makedirs(p)
                for f in ["config.yaml", "ranges.yaml"]:
                    with open(os.path.join(src, f)) as x, open(os.path.join(p, f), "w") as y:
                        y.write(x.read())
                with open(os.path.join(p, "campaign.yaml"), "w") as y:
                    y.write(re.sub(r"\nshard: \d+\n", f"\nshard: {i}\n", yaml))
                with open(os.path.join(p, "runs.records"), "w") as y:
                    y.writelines(rec[i::a.split])
                parts.append(p)
            out = os.path.join(d, "merged_split")
            rss, wall = timed([binary, "merge", "--quiet", out] + parts)
            same = all(open(os.path.join(out, f), "rb").read() == open(os.path.join(src, f), "rb").read()
                       for f in ["runs.csv", "runs.records", "config.yaml", "ranges.yaml"])
            print(f"merge of the {a.split} shards cut from it: peak RSS {rss} kB ({rss / 1024:.1f} MiB), wall {wall:.2f} s; "
                  f"runs.csv, runs.records, config.yaml, ranges.yaml {'identical' if same else 'DIFFER'}", flush=True)
        if len(results) == 2:
            for f in ["runs.csv", "runs.records", "summary.json", "config.yaml", "ranges.yaml"]:
                same = open(os.path.join(results[0], f), "rb").read() == open(os.path.join(results[1], f), "rb").read()
                print(f"  {f}: {'identical' if same else 'DIFFERS'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
