// `amfce sweep`: a Monte Carlo campaign at every point of a parameter grid, and their table.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include "amfce/core/text.hpp"
#include "amfce/io/campaign_io.hpp"
#include "amfce/io/results.hpp"
#include "commands.hpp"

namespace amfce {

namespace fs = std::filesystem;

namespace {

struct Axis {
  std::string key;
  std::vector<std::string> values;
};

/// Wilson score interval of s successes in n trials at 95 %.
void wilson(long s, long n, double& lo, double& hi) {
  if (n <= 0) {
    lo = 0.0;
    hi = 1.0;
    return;
  }
  const double z = 1.959963984540054, p = static_cast<double>(s) / static_cast<double>(n), nn = static_cast<double>(n);
  const double d = 1.0 + z * z / nn, c = (p + z * z / (2.0 * nn)) / d;
  const double h = z * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn)) / d;
  lo = std::max(0.0, c - h);
  hi = std::min(1.0, c + h);
}

std::string num(double x) { return jsonNumber(x, 6) == "null" ? std::string() : jsonNumber(x, 6); }

}  // namespace

int cmdSweep(SetupRequest& req, MonteCarloOptions& opt, const std::vector<std::string>& grid) {
  req.default_scenario = "cut";
  if (grid.empty()) return printErrors({"error: --grid: key 'grid' is missing: give at least one --grid KEY=V1,V2,..."});
  std::vector<Axis> axes;
  long points = 1;
  for (const std::string& g : grid) {
    const std::size_t eq = g.find('=');
    Axis a;
    if (eq != std::string::npos) {
      a.key = trim(g.substr(0, eq));
      std::size_t at = eq + 1;
      while (at <= g.size()) {
        std::size_t c = g.find(',', at);
        if (c == std::string::npos) c = g.size();
        const std::string v = trim(g.substr(at, c - at));
        if (!v.empty()) a.values.push_back(v);
        at = c + 1;
      }
    }
    if (eq == std::string::npos || a.key.empty() || a.values.empty())
      return printErrors({"error: --grid: key 'grid' = " + g + ": must be KEY=V1,V2,... (a parameter key of --set and its values)"});
    for (const Axis& b : axes)
      if (b.key == a.key) return printErrors({"error: --grid: key '" + a.key + "' is given twice: one --grid per key"});
    points *= static_cast<long>(a.values.size());
    if (points > 10000) return printErrors({"error: --grid: the grid has more than 10000 points: must have at most 10000"});
    axes.push_back(a);
  }
  if (opt.out_given && opt.out.empty()) return printErrors({"error: --out: key 'out' = \"\": must name a directory"});
  // Every point's setup resolves before anything flies (no partial output on bad input).
  std::vector<std::vector<std::string>> point_sets(static_cast<std::size_t>(points));
  for (long p = 0; p < points; ++p) {
    long rest = p;
    for (std::size_t k = axes.size(); k-- > 0;) {
      const long n = static_cast<long>(axes[k].values.size());
      point_sets[static_cast<std::size_t>(p)].insert(point_sets[static_cast<std::size_t>(p)].begin(),
                                                     axes[k].key + "=" + axes[k].values[static_cast<std::size_t>(rest % n)]);
      rest /= n;
    }
    SetupRequest r = req;
    for (const std::string& s : point_sets[static_cast<std::size_t>(p)]) r.sets.push_back(s);
    Setup s;
    if (auto errors = resolveSetup(r, s); !errors.empty()) {
      for (std::string& e : errors) e = e.find("--set") != std::string::npos ? e : e + " (grid point " + std::to_string(p) + ")";
      return printErrors(errors);
    }
  }
  Setup s0;
  if (auto errors = resolveSetup(req, s0); !errors.empty()) return printErrors(errors);
  const std::string dir = opt.out.empty() ? "results/sweep_" + s0.scenario.name + "_" + opt.controller : opt.out;
  {
    std::error_code ec;
    if (!opt.resume && !opt.force && fs::is_directory(dir, ec) && !fs::is_empty(dir, ec))
      return printErrors({"error: --out: output directory '" + dir + "' is not empty (use --force to overwrite, --resume to continue)"});
    fs::create_directories(dir, ec);
    if (ec) return printWriteError("cannot create " + dir + ": " + ec.message(), true);
  }

  // One campaign per point, each published as its own set (a stopped sweep resumes point by point).
  std::string csv = "point";
  for (const Axis& a : axes) csv += "," + csvText(a.key);
  csv += ",runs,succeeded,success_rate,success_ci95_low,success_ci95_high,cut_roll_pitch_dev_p50_deg,"
         "cut_roll_pitch_dev_p95_deg,recovery_time_p50_s,recovery_time_p95_s,dir\n";
  std::string md = "| point |";
  for (const Axis& a : axes) md += " " + a.key + " |";
  md += " runs | success (95 % CI) | roll/pitch dev p50 / p95 (deg) | recovery p50 / p95 (s) |\n|---|";
  for (std::size_t k = 0; k < axes.size(); ++k) md += "---|";
  md += "---|---|---|---|\n";
  for (long p = 0; p < points; ++p) {
    const std::string name = "point_" + std::to_string(p);
    SetupRequest r = req;
    for (const std::string& s : point_sets[static_cast<std::size_t>(p)]) r.sets.push_back(s);
    MonteCarloOptions o = opt;
    o.out = (fs::path(dir) / name).string();
    o.out_given = true;
    o.quiet = true;
    o.resume = !opt.force;  // a point already flown is not flown again (--force: all flown anew)
    o.force = opt.force;
    if (!opt.quiet) std::fprintf(stderr, "sweep: point %ld of %ld: %s\n", p + 1, points, o.out.c_str());
    const int rc = cmdMonteCarlo(r, o);
    if (rc != 0) return rc;
    CampaignDir c;
    if (std::string e = readCampaignDir(o.out, "sweep", true, c); !e.empty()) return printErrors({e});
    const MonteCarloSummary S = summarize(c.rows, static_cast<long>(c.rows.size()), c.info.mission_cuts, false);
    double lo = 0.0, hi = 1.0;
    wilson(S.succeeded, S.finished, lo, hi);
    csv += std::to_string(p);
    for (std::size_t k = 0; k < axes.size(); ++k) {
      csv += ',';  // (appended in two steps: GCC 12 warns falsely on "," + text here)
      csv += csvText(point_sets[static_cast<std::size_t>(p)][k].substr(axes[k].key.size() + 1));
    }
    csv += ',';
    csv += std::to_string(S.finished) + "," + std::to_string(S.succeeded) + "," + num(S.success_rate) + "," + num(lo) +
           "," + num(hi) + "," + (S.cutting_roll_pitch_dev_deg.n ? num(S.cutting_roll_pitch_dev_deg.p50) : "") + "," +
           (S.cutting_roll_pitch_dev_deg.n ? num(S.cutting_roll_pitch_dev_deg.p95) : "") + "," +
           (S.recovery_time_s.n ? num(S.recovery_time_s.p50) : "") + "," + (S.recovery_time_s.n ? num(S.recovery_time_s.p95) : "") +
           "," + csvText(name) + "\n";
    char buf[256];
    std::snprintf(buf, sizeof buf, " %ld | %.1f %% (%.1f-%.1f) | %.3g / %.3g | %.3g / %.3g |\n", S.finished,
                  100.0 * S.success_rate, 100.0 * lo, 100.0 * hi, S.cutting_roll_pitch_dev_deg.p50,
                  S.cutting_roll_pitch_dev_deg.p95, S.recovery_time_s.p50, S.recovery_time_s.p95);
    md += "| " + std::to_string(p) + " |";
    for (std::size_t k = 0; k < axes.size(); ++k) {
      md += ' ';
      md += point_sets[static_cast<std::size_t>(p)][k].substr(axes[k].key.size() + 1);
      md += " |";
    }
    md += buf;
  }
  if (std::string e = writeFileAtomic((fs::path(dir) / "sweep.csv").string(), csv); !e.empty()) return printWriteError(e, true);
  if (std::string e = writeFileAtomic((fs::path(dir) / "sweep.md").string(), md); !e.empty()) return printWriteError(e, true);
  if (!opt.quiet) std::printf("%s", md.c_str());
  if (!opt.quiet) std::printf("sweep: %ld points of %lld runs, table in %s/sweep.csv and sweep.md\n", points, opt.runs, dir.c_str());
  return 0;
}

}  // namespace amfce
