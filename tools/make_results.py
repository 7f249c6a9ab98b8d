#!/usr/bin/python3
"""Regenerates docs/results.md and docs/figures/ from scratch (`make results`).

Runs, with the binary in build/:
  - the two experiments of the paper (circle, cut: the vehicle's own sensors) and their idealised
    forms (circle_ideal, cut_ideal: true state, perfect contact sensor) with both presets,
  - the cut with the nominal vehicle (no saw payload), and the hover scenario (default preset),
  - the controller comparison on both cuts (`amfce compare cut`, `compare cut_ideal`),
  - Monte Carlo campaigns of both cuts and of the lap with the saw running (false contacts),
    the cut's campaign and comparison drawn by tools/plot_campaign.py,
  - the speed of both cuts (`amfce bench`),
then draws the figures with tools/plot_results.py and writes the tables.

Usage: /usr/bin/python3 tools/make_results.py [--runs N] [--threads T]
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AMFCE = os.path.join(ROOT, "build", "amfce")
WORK = os.path.join(ROOT, "results", "make_results")
DOCS = os.path.join(ROOT, "docs")
FIGS = os.path.join(DOCS, "figures")


def run(args, ok_codes=(0,)):
    print("+ amfce " + " ".join(args), flush=True)
    p = subprocess.run([AMFCE] + args, cwd=ROOT, capture_output=True, text=True)
    if p.returncode not in ok_codes:
        sys.stderr.write(p.stdout + p.stderr)
        sys.exit("make_results: 'amfce %s' exited %d" % (" ".join(args), p.returncode))
    return p


def plot(d, extra=()):
    subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "plot_results.py"), d] + list(extra),
                   cwd=ROOT, check=True, capture_output=True)


def metrics(d):
    with open(os.path.join(d, "metrics.json")) as f:
        return json.load(f)


def fmt(x, nd=3):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return ("%." + str(nd) + "f") % x
    return str(x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    if not os.path.exists(AMFCE):
        sys.exit("make_results: build/amfce is missing; run `make build` first")
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    os.makedirs(FIGS, exist_ok=True)

    runs = {}
    nominal = ["--set", "uncertainty.mass_scale=1", "--set", "uncertainty.inertia_scale=[1,1,1]",
               "--set", "uncertainty.com_shift=[0,0,0]"]
    for sc, preset, ctl, extra in [("hover", "default", "ndo_nftsm", []), ("hover", "paper", "ndo_nftsm", []),
                                   ("circle", "default", "ndo_nftsm", []),
                                   ("cut", "default", "ndo_nftsm", []), ("cut", "default", "pid", []),
                                   ("cut nominal vehicle", "default", "ndo_nftsm", nominal),
                                   ("circle", "paper", "ndo_nftsm", []), ("cut", "paper", "ndo_nftsm", []),
                                   ("circle_ideal", "default", "ndo_nftsm", []),
                                   ("cut_ideal", "default", "ndo_nftsm", []),
                                   ("cut_ideal nominal vehicle", "default", "ndo_nftsm", nominal),
                                   ("circle_ideal", "paper", "ndo_nftsm", []),
                                   ("cut_ideal", "paper", "ndo_nftsm", []), ("cut_ideal", "default", "nftsm", [])]:
        d = os.path.join(WORK, "%s_%s_%s" % (sc.replace(" ", "_"), preset, ctl))
        run(["run", sc.split(" ")[0], "--preset", preset, "--controller", ctl, "--out", d, "--quiet"] + extra,
            ok_codes=(0, 1))
        runs[(sc, preset, ctl)] = (d, metrics(d))

    # Figures of the two experiments (default preset), the cut against the PID baseline.
    for sc in ("circle", "cut"):
        d = runs[(sc, "default", "ndo_nftsm")][0]
        extra = ["--compare", runs[("cut", "default", "pid")][0]] if sc == "cut" else []
        plot(d, extra)
        for png in sorted(os.listdir(d)):
            if png.endswith(".png"):
                shutil.copy(os.path.join(d, png), os.path.join(FIGS, "%s_%s" % (sc, png)))

    # The README's picture of the replay page: the cut at 33.5 s, half way through the branch.
    cut_dir = runs[("cut", "default", "ndo_nftsm")][0]
    run(["view", cut_dir, "--quiet"])
    subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "replay_screenshot.py"),
                    os.path.join(cut_dir, "replay.html"), os.path.join(FIGS, "replay.png"), "--at", "33.5"],
                   cwd=ROOT, check=True, capture_output=True)

    cmp = {}
    for sc in ("cut", "cut_ideal"):
        cmp[sc] = os.path.join(WORK, "compare_" + sc)
        run(["compare", sc, "--out", cmp[sc], "--quiet"], ok_codes=(0, 1))
    mc = {}
    ideal_runs = max(1, a.runs // 5)
    for key, sc, n in [("cut", "cut", a.runs), ("circle_saw", "scenarios/circle_saw.yaml", a.runs),
                       ("cut_ideal", "cut_ideal", ideal_runs)]:
        mc_dir = os.path.join(WORK, "montecarlo_" + key)
        run(["montecarlo", sc, "--runs", str(n), "--threads", str(a.threads), "--out", mc_dir, "--quiet"])
        with open(os.path.join(mc_dir, "summary.json")) as f:
            mc[key] = (n, json.load(f))
    # The campaign figures of the real-world cut and of its comparison (tools/plot_campaign.py).
    for d, names, prefix in [(os.path.join(WORK, "montecarlo_cut"),
                              ("campaign_metrics.png", "campaign_outcomes.png", "campaign_sensitivity.png"), "cut_"),
                             (cmp["cut"], ("compare_metrics.png",), "cut_")]:
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "plot_campaign.py"), d], cwd=ROOT, check=True,
                       capture_output=True)
        for name in names:
            shutil.copy(os.path.join(d, name), os.path.join(FIGS, prefix + name))
    # `amfce run cut` as a user sees it (its printed summary).
    # (named relative to the repository, which is the command's working directory: the output names it)
    printed = run(["run", "cut", "--out", os.path.relpath(os.path.join(WORK, "run_cut_printed"), ROOT)]).stdout
    # Both engines, the kerf models and the baselines: single runs (seed 0).
    engines = {}
    for sc in ("hover", "circle_ideal", "cut_ideal", "cut"):
        for eng in ("native", "mujoco"):
            d = os.path.join(WORK, "engine_%s_%s" % (sc, eng))
            run(["run", sc, "--engine", eng, "--out", d, "--quiet"], ok_codes=(0, 1))
            engines[(sc, eng)] = metrics(d)
    kerfs = {}
    for kerf in ("universal_joint", "physical"):
        for eng in ("native", "mujoco"):
            for vehicle, extra in (("saw payload", []), ("nominal vehicle", nominal)):
                d = os.path.join(WORK, "kerf_%s_%s_%s" % (kerf, eng, vehicle.split(" ")[0]))
                run(["run", "cut_ideal", "--engine", eng, "--set", "contact.kerf_model=" + kerf, "--out", d,
                     "--quiet"] + extra, ok_codes=(0, 1))
                kerfs[(kerf, eng, vehicle)] = metrics(d)
    baselines = {}
    for sc, extra in (("circle_ideal", []), ("cut_ideal", []), ("cut_ideal nominal vehicle", nominal)):
        for ctl in ("ndo_nftsm", "nftsm", "pid", "smc"):
            d = os.path.join(WORK, "baseline_%s_%s" % (sc.replace(" ", "_"), ctl))
            run(["run", sc.split(" ")[0], "--controller", ctl, "--out", d, "--quiet"] + extra, ok_codes=(0, 1))
            baselines[(sc, ctl)] = metrics(d)
    # Fault survival: every controller on both cuts, the default one on the MuJoCo engine too.
    faults = {}
    for key, args in (("cut_ideal", ["faults", "cut_ideal"]), ("cut", ["faults", "cut"]),
                      ("cut, engine mujoco, ndo_nftsm", ["faults", "cut", "--engine", "mujoco", "--controller",
                                                         "ndo_nftsm"])):
        d = os.path.join(WORK, "faults_" + key.replace(", ", "_").replace(" ", "_"))
        run(args + ["--threads", str(a.threads), "--out", d, "--quiet"])
        table = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "fault_table.py"), d], cwd=ROOT,
                               check=True, capture_output=True, text=True).stdout
        faults[key] = (" ".join(["amfce"] + args), table)
    # The README's strip of the cut (the saw's close-up at contact and half way through).
    run(["render", "cut_ideal", "--width", "1280", "--height", "720", "--from", "48.5", "--no-video", "--out",
         os.path.join(WORK, "render_strip"), "--strip", os.path.join(FIGS, "cut_strip.png"), "--quiet"])
    # Both sensing profiles of the cut in one bench: their missions are flown in alternation, so
    # that the ratio pairs missions flown side by side (the machine's drift cancels).
    bench = {sc: run(["bench"] + sc.split(" ") + ["--repeats", "10"]).stdout
             for sc in ("cut --sensing ideal,rtk", "cut_ideal --engines native,mujoco")}

    L = []
    L.append("# Results\n")
    L.append("Generated by `make results` (tools/make_results.py) from scratch; every number below comes")
    L.append("from the runs it makes. Absolute wall-clock times depend on the machine.\n")
    L.append("## The two experiments and hover, both presets\n")
    L.append("| scenario | preset | controller | status | free-flight pos rms m | free-flight att max deg "
             "| cutting pos max m | cut roll/pitch dev deg | cut yaw dev deg | cut s | recovery s | saturation |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (sc, preset, ctl), (d, m) in runs.items():
        # metrics.json writes null for what did not happen (a phase, a contact, a recovery): "-".
        c = m["cut"]
        ph = m["phases"]
        ff, cu = ph["free_flight"] or {}, ph["cutting"] or {}
        L.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            sc, preset, ctl, m["status"] + (" (" + m["reason"] + ")" if m["reason"] else ""),
            fmt(ff.get("pos_rms_m"), 4), fmt(ff.get("att_max_deg")), fmt(cu.get("pos_max_m"), 4),
            fmt(c["max_roll_pitch_dev_deg"]), fmt(c["max_yaw_dev_deg"]), fmt(c["duration_s"], 2),
            fmt(m["recovery_time_s"], 2), fmt(m["saturation_fraction"])))
    L.append("")
    L.append("Figures of the cut (default preset; the PID baseline overlaid where it applies):\n")
    for name, cap in [("trajectory", "trajectory against the reference (paper Figure 12)"),
                      ("attitude_error", "attitude errors (paper Figure 13)"),
                      ("attitude", "pitch, roll, yaw (paper Figure 14)"),
                      ("disturbance", "observer estimate against the true lumped disturbance"),
                      ("rotor_speeds", "rotor speeds against their limits"),
                      ("cutting", "saw speed, cutting force, contact force, cut progress")]:
        L.append("![cut: %s](figures/cut_%s.png)\n" % (cap, name))
    L.append("Free-flight experiment (paper Figures 8-10):\n")
    for name in ("trajectory", "attitude_error", "attitude"):
        L.append("![circle: %s](figures/circle_%s.png)\n" % (name, name))
    for sc in ("cut", "cut_ideal"):
        L.append("## Controller comparison (`amfce compare %s`)\n" % sc)
        with open(os.path.join(cmp[sc], "compare.md")) as f:
            L.append(f.read())
        L.append("")
    # The Monte Carlo goals of the real-world cut, read from the summaries.
    n_cut, S = mc["cut"]
    n_circ, C = mc["circle_saw"]
    det = S.get("detection", {})
    L.append("## Monte Carlo: the cut with the vehicle's own sensors, against its goals\n")
    L.append("| measure | value | goal |")
    L.append("|---|---|---|")
    L.append("| success (completed and cut through), %d runs | %.1f %% | >= 99 %% |" % (n_cut, 100.0 * S["success_rate"]))
    L.append("| crashed | %d | 0 |" % S["status"]["crashed"])
    L.append("| cutting roll/pitch deviation p95 | %s deg | <= 2 deg |" % fmt(S["percentiles"]["cutting_roll_pitch_dev_deg"]["p95"]))
    L.append("| recovery time p95 | %s s | <= 2 s |" % fmt(S["percentiles"]["recovery_time_s"]["p95"], 2))
    L.append("| peak rotor speed while cutting / limit, p95 | %s | <= 0.9 |" % fmt(S["percentiles"]["cut_rotor_speed_ratio"]["p95"], 3))
    L.append("| contact detected within 50 ms | %s of %s runs | >= 99 %% |" % (det.get("contact_within_50ms"), det.get("runs_with_contact")))
    L.append("| release detected within 100 ms | %s of %s runs | >= 99 %% |" % (det.get("release_within_100ms"), det.get("runs_cut_through")))
    L.append("| false contacts: cut / %d laps with the saw on (`scenarios/circle_saw.yaml`) | %s / %s | 0 |" % (
        n_circ, det.get("false_contacts"), C.get("detection", {}).get("false_contacts")))
    L.append("")
    L.append("The recovery time runs from the true release until the position error stays within the band")
    L.append("max(2 cm, p99 of the same run's free-flight error), while the reference rests after the cut")
    L.append("(until the mission's next action: the reference moving again, or the saw switched).\n")
    L.append("The campaign drawn by `tools/plot_campaign.py` (histograms with p50, p95 and the goal; how the runs")
    L.append("ended; the cut's attitude deviation against six sampled quantities):\n")
    L.append("![Monte Carlo cut: metrics](figures/cut_campaign_metrics.png)\n")
    L.append("![Monte Carlo cut: outcomes](figures/cut_campaign_outcomes.png)\n")
    L.append("![Monte Carlo cut: sensitivity](figures/cut_campaign_sensitivity.png)\n")
    # The single runs and the comparison against their goals (seed 0).
    mp = runs[("cut", "default", "ndo_nftsm")][1]["cut"]
    mn = runs[("cut nominal vehicle", "default", "ndo_nftsm")][1]["cut"]
    with open(os.path.join(cmp["cut"], "compare.csv")) as f:
        crow = {r["controller"]: r for r in csv.DictReader(f)}
    nd, pd = crow["ndo_nftsm"], crow["pid"]
    L.append("## The real-world cut's single runs, against their goals (seed 0)\n")
    L.append("| measure | ndo_nftsm | goal |")
    L.append("|---|---|---|")
    L.append("| `amfce run cut` (saw payload): cut roll/pitch deviation | %s deg | <= 1 deg |" % fmt(mp["max_roll_pitch_dev_deg"]))
    L.append("| the same, nominal vehicle | %s deg | <= 1 deg |" % fmt(mn["max_roll_pitch_dev_deg"]))
    L.append("| `amfce run cut`: peak rotor speed while cutting / limit | %s | < 0.9 |" % fmt(mp["max_rotor_speed_ratio"], 3))
    L.append("| `amfce compare cut`: free-flight position rms, ndo_nftsm / pid | %.1f / %.1f mm | ndo_nftsm <= pid |" % (
        1e3 * float(nd["ff_pos_rms_m"]), 1e3 * float(pd["ff_pos_rms_m"])))
    L.append("| `amfce compare cut`: cut roll/pitch deviation, ndo_nftsm / pid | %s / %s deg | ndo_nftsm <= pid |" % (
        fmt(float(nd["cut_roll_pitch_dev_deg"])), fmt(float(pd["cut_roll_pitch_dev_deg"]))))
    L.append("| `amfce compare cut`: ndo_nftsm saturation | %.2f %% | < 5 %% |" % (100.0 * float(nd["saturation_fraction"])))
    L.append("")
    L.append("![compare cut](figures/cut_compare_metrics.png)\n")
    def status_text(m):
        return m["status"] + (" (" + m["reason"] + ")" if m["reason"] else "")

    def single_row(m):
        c, ph = m["cut"], m["phases"]
        ff = ph["free_flight"] or {}
        return [status_text(m), fmt(ff.get("pos_rms_m"), 4), fmt(c["max_roll_pitch_dev_deg"]), fmt(c["duration_s"], 2),
                fmt(m["recovery_time_s"], 2), fmt(c["t_contact_s"], 3), fmt(m["saturation_fraction"])]

    head = "| free-flight pos rms m | cut roll/pitch dev deg | cut s | recovery s | contact at s | saturation |"
    L.append("## `amfce run cut`, as printed\n")
    L.append("```")
    L.append(printed.strip())
    L.append("```\n")
    def single_table(title, intro, key_names, items):
        """A section of single runs: one row per (key..., metrics.json)."""
        L.append("## %s\n" % title)
        L.extend(intro)
        L.append("")
        L.append("| " + " | ".join(key_names) + " | status " + head)
        L.append("|" + "---|" * (len(key_names) + 1) + "---|" * 6)
        for keys, m in items:
            L.append("| %s | %s |" % (" | ".join(keys), " | ".join(single_row(m))))
        L.append("")

    single_table("Both engines", ["Seed 0, default preset, ndo_nftsm; `amfce run SCENARIO --engine native|mujoco` "
                                  "(docs/engines.md)."], ["scenario", "engine"], engines.items())
    single_table("Kerf models", ["`amfce run cut_ideal --set contact.kerf_model=universal_joint|physical --engine "
                                 "native|mujoco`, with the", "saw payload (the scenario's) and the nominal vehicle "
                                 "(docs/engines.md, docs/model.md)."], ["kerf model", "engine", "vehicle"], kerfs.items())
    single_table("Baselines", ["The idealised missions flown by every controller (`amfce run SCENARIO --controller "
                               "NAME`, seed 0;", "docs/baselines.md)."], ["scenario", "controller"], baselines.items())
    L.append("## Fault survival\n")
    L.append("Each fault of the catalogue at a few severities (docs/reliability.md); per controller: ok (survived,")
    L.append("the branch off) or the outcome, then the worst attitude error (deg) / position error (m) from the")
    L.append("fault's start (tools/fault_table.py of the command's faults.csv).\n")
    for key, (cmd, table) in faults.items():
        L.append("### `%s`\n" % cmd)
        L.append(table.strip())
        L.append("")
    for key, title in [("cut", "amfce montecarlo cut --runs %d"), ("circle_saw", "amfce montecarlo scenarios/circle_saw.yaml --runs %d"),
                       ("cut_ideal", "amfce montecarlo cut_ideal --runs %d")]:
        n, summ = mc[key]
        L.append("## Monte Carlo (`%s`)\n" % (title % n))
        L.append("```")
        L.append(json.dumps(summ, indent=2))
        L.append("```\n")
    import re
    m_ = re.search(r"sensing rtk / ideal \(engine native\) steps per second: ([0-9.]+) \(median of (\d+) "
                   r"side-by-side pairs, range ([0-9.]+) to ([0-9.]+)\)", bench["cut --sensing ideal,rtk"])
    if not m_:
        sys.exit("make_results: no rtk / ideal ratio in the bench's output")
    L.append("## Speed\n")
    L.append("The cut with rtk sensing (EKF, sensors, contact detector) runs at %s x the speed of the same" % m_.group(1))
    L.append("mission with `--sensing ideal` (goal >= 0.7): the median of %s ratios of missions flown side by side"
             % m_.group(2))
    L.append("(range %s to %s), logging off.\n" % (m_.group(3), m_.group(4)))
    for sc in ("cut --sensing ideal,rtk", "cut_ideal --engines native,mujoco"):
        L.append("### `amfce bench %s`\n" % sc)
        L.append("```")
        L.append(bench[sc].strip())
        L.append("```\n")
    with open(os.path.join(DOCS, "results.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("wrote docs/results.md and docs/figures/")


if __name__ == "__main__":
    main()
