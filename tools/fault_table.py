#!/usr/bin/python3
"""The fault table of docs/reliability.md from an `amfce faults` output directory.

    tools/fault_table.py DIR

Reads DIR/faults.csv and prints one markdown row per fault with one column per controller:
"ok" (survived: completed, the branch off), "ok, broken" (the branch broke off), or the status
with the branch's state ("completed, uncut", "failed, cut", ...), then the worst attitude error
(deg) / position error (m) from the fault's start, and a line of survivors per controller (the
faults other than "none" that `amfce faults` counts as survived).
"""
import csv
import os
import sys


def label(r):
    ok = r["success"] == "1"
    s = "ok" if ok else r["status"]
    if r["branch"] == "broken":
        s += ", broken"
    elif not ok:
        s += ", uncut" if r["branch"] == "no" else ", " + r["branch"]
    return "%s %.2f / %.3f" % (s, float(r["worst_att_err_deg"]), float(r["worst_pos_err_m"]))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: tools/fault_table.py DIR (an `amfce faults` output directory)")
    path = os.path.join(sys.argv[1], "faults.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit("error: %s: %s" % (path, e.strerror))
    ctrls, cases, cell = [], [], {}
    for r in rows:
        if r["controller"] not in ctrls:
            ctrls.append(r["controller"])
        key = (r["fault"], r["severity"], r["trigger"])
        if key not in cases:
            cases.append(key)
        cell[key + (r["controller"],)] = r
    print("| fault | severity | trigger | " + " | ".join(ctrls) + " |")
    print("|---|---|---|" + "---|" * len(ctrls))
    for key in cases:
        print("| %s | %s | %s | " % key + " | ".join(label(cell[key + (c,)]) if key + (c,) in cell else "-" for c in ctrls) + " |")
    faults = [k for k in cases if k[0] != "none"]
    counts = ["%s %d" % (c, sum(1 for k in faults if cell.get(k + (c,), {}).get("success") == "1")) for c in ctrls]
    print("\nSurvived per controller (of %d): %s." % (len(faults), ", ".join(counts)))


if __name__ == "__main__":
    main()
