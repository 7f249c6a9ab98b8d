// `amfce sweep`: a Monte Carlo campaign at every point of a parameter grid, and their table; its
// shards (--shard, --slurm) and their merge.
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

/// The grid of a sweep: its axes, every point's KEY=V settings (the product, last key fastest)
/// and each axis as sweep.yaml names it ("KEY=V1,V2,...").
struct Grid {
  std::vector<Axis> axes;
  std::vector<std::vector<std::string>> sets;
  std::vector<std::string> text;
  long points() const { return static_cast<long>(sets.size()); }
};

/// The --grid options into `g`; the one-line error, empty on success.
std::string parseGrid(const std::vector<std::string>& grid, Grid& g) {
  g = Grid{};
  if (grid.empty()) return "error: --grid: key 'grid' is missing: give at least one --grid KEY=V1,V2,...";
  long points = 1;
  for (const std::string& e : grid) {
    const std::size_t eq = e.find('=');
    Axis a;
    if (eq != std::string::npos) {
      a.key = trim(e.substr(0, eq));
      std::size_t at = eq + 1;
      while (at <= e.size()) {
        std::size_t c = e.find(',', at);
        if (c == std::string::npos) c = e.size();
        const std::string v = trim(e.substr(at, c - at));
        if (!v.empty()) a.values.push_back(v);
        at = c + 1;
      }
    }
    if (eq == std::string::npos || a.key.empty() || a.values.empty())
      return "error: --grid: key 'grid' = " + e + ": must be KEY=V1,V2,... (a parameter key of --set and its values)";
    for (const Axis& b : g.axes)
      if (b.key == a.key) return "error: --grid: key '" + a.key + "' is given twice: one --grid per key";
    points *= static_cast<long>(a.values.size());
    if (points > 10000) return "error: --grid: the grid has more than 10000 points: must have at most 10000";
    std::string t = a.key + "=";
    for (std::size_t k = 0; k < a.values.size(); ++k) t += (k ? "," : "") + a.values[k];
    g.text.push_back(t);
    g.axes.push_back(a);
  }
  g.sets.resize(static_cast<std::size_t>(points));
  for (long p = 0; p < points; ++p) {
    long rest = p;
    auto& set = g.sets[static_cast<std::size_t>(p)];
    for (std::size_t k = g.axes.size(); k-- > 0;) {
      const long n = static_cast<long>(g.axes[k].values.size());
      set.insert(set.begin(), g.axes[k].key + "=" + g.axes[k].values[static_cast<std::size_t>(rest % n)]);
      rest /= n;
    }
  }
  return "";
}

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

std::string pointName(long p) { return "point_" + std::to_string(p); }

/// sweep.csv and sweep.md of the points' summaries.
void sweepTables(const Grid& g, const std::vector<MonteCarloSummary>& summaries, std::string& csv, std::string& md) {
  csv = "point";
  for (const Axis& a : g.axes) csv += "," + csvText(a.key);
  csv += ",runs,succeeded,success_rate,success_ci95_low,success_ci95_high,cut_roll_pitch_dev_p50_deg,"
         "cut_roll_pitch_dev_p95_deg,recovery_time_p50_s,recovery_time_p95_s,dir\n";
  md = "| point |";
  for (const Axis& a : g.axes) md += " " + a.key + " |";
  md += " runs | success (95 % CI) | roll/pitch dev p50 / p95 (deg) | recovery p50 / p95 (s) |\n|---|";
  for (std::size_t k = 0; k < g.axes.size(); ++k) md += "---|";
  md += "---|---|---|---|\n";
  for (long p = 0; p < g.points(); ++p) {
    const MonteCarloSummary& S = summaries[static_cast<std::size_t>(p)];
    const auto& set = g.sets[static_cast<std::size_t>(p)];
    double lo = 0.0, hi = 1.0;
    wilson(S.succeeded, S.finished, lo, hi);
    csv += std::to_string(p);
    for (std::size_t k = 0; k < g.axes.size(); ++k) {
      csv += ',';  // (appended in two steps: GCC 12 warns falsely on "," + text here)
      csv += csvText(set[k].substr(g.axes[k].key.size() + 1));
    }
    csv += ',';
    csv += std::to_string(S.finished) + "," + std::to_string(S.succeeded) + "," + num(S.success_rate) + "," + num(lo) +
           "," + num(hi) + "," + (S.cutting_roll_pitch_dev_deg.n ? num(S.cutting_roll_pitch_dev_deg.p50) : "") + "," +
           (S.cutting_roll_pitch_dev_deg.n ? num(S.cutting_roll_pitch_dev_deg.p95) : "") + "," +
           (S.recovery_time_s.n ? num(S.recovery_time_s.p50) : "") + "," + (S.recovery_time_s.n ? num(S.recovery_time_s.p95) : "") +
           "," + csvText(pointName(p)) + "\n";
    char buf[256];
    std::snprintf(buf, sizeof buf, " %ld | %.1f %% (%.1f-%.1f) | %.3g / %.3g | %.3g / %.3g |\n", S.finished,
                  100.0 * S.success_rate, 100.0 * lo, 100.0 * hi, S.cutting_roll_pitch_dev_deg.p50,
                  S.cutting_roll_pitch_dev_deg.p95, S.recovery_time_s.p50, S.recovery_time_s.p95);
    md += "| " + std::to_string(p) + " |";
    for (std::size_t k = 0; k < g.axes.size(); ++k) {
      md += ' ';
      md += set[k].substr(g.axes[k].key.size() + 1);
      md += " |";
    }
    md += buf;
  }
}

using cmd_detail::readTextFile;

}  // namespace

int cmdSweep(SetupRequest& req, MonteCarloOptions& opt, const std::vector<std::string>& grid) {
  req.default_scenario = "cut";
  Grid g;
  if (std::string e = parseGrid(grid, g); !e.empty()) return printErrors({e});
  // Every option and every point's setup is checked before anything is written or flown.
  long shard = 0, shards = 1;
  long long threads = 1;
  std::uint64_t seed = 0;
  MonteCarloRanges ranges;
  if (auto errors = cmd_detail::checkCampaignOptions(opt, "sweep", shard, shards, threads, seed, ranges); !errors.empty())
    return printErrors(errors);
  if (opt.out_given && opt.out.empty()) return printErrors({"error: --out: key 'out' = \"\": must name a directory"});
  if (opt.resume && opt.force)
    return printErrors({"error: --resume: key 'resume' is given with --force: --resume keeps the points flown, --force flies "
                        "them anew; give one"});
  for (long p = 0; p < g.points(); ++p) {
    SetupRequest r = req;
    for (const std::string& s : g.sets[static_cast<std::size_t>(p)]) r.sets.push_back(s);
    Setup s;
    if (auto errors = resolveSetup(r, s); !errors.empty()) {
      for (std::string& e : errors) e = e.find("--set") != std::string::npos ? e : e + " (grid point " + std::to_string(p) + ")";
      return printErrors(errors);
    }
  }
  Setup s0;
  if (auto errors = resolveSetup(req, s0); !errors.empty()) return printErrors(errors);
  if (opt.slurm) {
    const SlurmSweep sweep{g.text, g.points()};
    return submitSlurmCampaign(req, opt, s0, &sweep);
  }
  std::string dir = opt.out.empty() ? "results/sweep_" + s0.scenario.name + "_" + opt.controller : opt.out;
  if (opt.out.empty() && shards > 1) dir += "_shard" + std::to_string(shard) + "of" + std::to_string(shards);

  SweepInfo info;
  info.grid = g.text;
  info.points = g.points();
  info.runs = static_cast<long>(opt.runs);
  info.shards = shards;
  info.shard = shard;
  const fs::path yaml = fs::path(dir) / "sweep.yaml";
  {
    std::error_code ec;
    if (!opt.resume && !opt.force && fs::is_directory(dir, ec) && !fs::is_empty(dir, ec))
      return printErrors({"error: --out: output directory '" + dir + "' is not empty (use --force to overwrite, --resume to continue)"});
    std::string text;
    if (opt.resume && readTextFile(yaml, text)) {
      SweepInfo other;
      if (std::string e = parseSweepYaml(text, other); !e.empty()) return printErrors({"error: --resume: " + yaml.string() + ": " + e});
      std::string d = sweepDifference(other, info);
      if (d.empty() && other.shard != info.shard)
        d = "shard " + std::to_string(other.shard) + " vs " + std::to_string(info.shard);
      if (!d.empty())
        return printErrors({"error: --resume: " + yaml.string() + " is another sweep than this command's: " + d +
                            " (its value vs this command's)"});
    }
  }
  const std::string created = firstMissingDir(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return printWriteError("cannot create " + dir + ": " + ec.message(), true);
  OutputLock lock;  // held while the sweep flies: a second writer is refused, `campaign status` sees it running
  if (std::string e = lock.acquire(dir); !e.empty()) {
    if (!created.empty()) fs::remove(created, ec);  // only when empty
    return printErrors({"error: --out: " + e});
  }
  if (std::string e = writeFileAtomic(yaml.string(), sweepYaml(info)); !e.empty()) return printWriteError(e, true);

  // One campaign per point, each published as its own set (a stopped sweep resumes point by point).
  std::vector<MonteCarloSummary> summaries;
  for (long p = 0; p < g.points(); ++p) {
    SetupRequest r = req;
    for (const std::string& s : g.sets[static_cast<std::size_t>(p)]) r.sets.push_back(s);
    MonteCarloOptions o = opt;
    o.out = (fs::path(dir) / pointName(p)).string();
    o.out_given = true;
    o.quiet = true;
    o.resume = !opt.force;  // a point already flown is not flown again (--force: all flown anew)
    o.force = opt.force;
    if (!opt.quiet) std::fprintf(stderr, "sweep: point %ld of %ld: %s\n", p + 1, g.points(), o.out.c_str());
    const int rc = cmdMonteCarlo(r, o);
    if (rc != 0) return rc;
    if (shards > 1) continue;  // a shard's share of the point: the table is the merge's
    CampaignDir c;
    if (std::string e = readCampaignDir(o.out, "sweep", true, c); !e.empty()) return printErrors({e});
    summaries.push_back(summarize(c.rows, static_cast<long>(c.rows.size()), c.info.mission_cuts, false));
  }
  if (shards > 1) {
    if (!opt.quiet)
      std::printf("sweep: shard %ld/%ld of %ld points of %lld runs in %s/ (merge the %ld shards with amfce merge OUT DIR...)\n",
                  shard, shards, g.points(), opt.runs, dir.c_str(), shards);
    return 0;
  }
  std::string csv, md;
  sweepTables(g, summaries, csv, md);
  if (std::string e = writeFileAtomic((fs::path(dir) / "sweep.csv").string(), csv); !e.empty()) return printWriteError(e, true);
  if (std::string e = writeFileAtomic((fs::path(dir) / "sweep.md").string(), md); !e.empty()) return printWriteError(e, true);
  if (!opt.quiet) std::printf("%s", md.c_str());
  if (!opt.quiet) std::printf("sweep: %ld points of %lld runs, table in %s/sweep.csv and sweep.md\n", g.points(), opt.runs, dir.c_str());
  return 0;
}

int mergeSweep(MergeOptions& opt) {
  const std::string head = "error: merge: ";
  // Every directory a shard of one sweep, each shard once.
  std::vector<SweepInfo> infos(opt.dirs.size());
  for (std::size_t k = 0; k < opt.dirs.size(); ++k) {
    const fs::path yaml = fs::path(opt.dirs[k]) / "sweep.yaml";
    std::string text;
    if (!readTextFile(yaml, text))
      return printErrors({head + "'" + opt.dirs[k] + "' is not a sweep directory (no readable sweep.yaml), unlike '" +
                          opt.dirs[0] + "'"});
    if (std::string e = parseSweepYaml(text, infos[k]); !e.empty()) return printErrors({head + yaml.string() + ": " + e});
    if (const std::string d = sweepDifference(infos[0], infos[k]); !d.empty())
      return printErrors({head + "'" + opt.dirs[0] + "' and '" + opt.dirs[k] + "' are not shards of one sweep: " + d});
  }
  const SweepInfo& A = infos[0];
  std::vector<const std::string*> by_shard(static_cast<std::size_t>(A.shards), nullptr);
  for (std::size_t k = 0; k < opt.dirs.size(); ++k) {
    const std::string*& slot = by_shard[static_cast<std::size_t>(infos[k].shard)];
    if (slot != nullptr)
      return printErrors({head + "shard " + std::to_string(infos[k].shard) + "/" + std::to_string(A.shards) +
                          " of the sweep is given twice: '" + *slot + "' and '" + opt.dirs[k] + "'"});
    slot = &opt.dirs[k];
  }
  std::string missing;
  for (long i = 0; i < A.shards; ++i)
    if (by_shard[static_cast<std::size_t>(i)] == nullptr) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    return printErrors({head + "shard(s) " + missing + " of " + std::to_string(A.shards) +
                        " of the sweep are missing: the merge needs all " + std::to_string(A.shards) + " shards"});
  Grid g;
  if (std::string e = parseGrid(A.grid, g); !e.empty() || g.points() != A.points || g.text != A.grid)
    return printErrors({head + (fs::path(opt.dirs[0]) / "sweep.yaml").string() + ": key 'grid' does not give its " +
                        std::to_string(A.points) + " points"});
  // Every point's shards checked (the merge's first pass) before anything is written.
  std::vector<MergePlan> plans(static_cast<std::size_t>(g.points()));
  for (long p = 0; p < g.points(); ++p) {
    std::vector<std::string> dirs;
    for (const std::string* d : by_shard) dirs.push_back((fs::path(*d) / pointName(p)).string());
    if (std::string e = planMerge(dirs, plans[static_cast<std::size_t>(p)]); !e.empty()) return printErrors({e});
    const CampaignInfo& c = plans[static_cast<std::size_t>(p)].info;
    if (c.runs != A.runs || c.shards != A.shards)
      return printErrors({head + "'" + dirs[0] + "' is a campaign of " + std::to_string(c.runs) + " runs in " +
                          std::to_string(c.shards) + " shards, not the sweep's " + std::to_string(A.runs) + " in " +
                          std::to_string(A.shards)});
  }
  for (long p = 1; p < g.points(); ++p) {
    const CampaignInfo &a = plans[0].info, &b = plans[static_cast<std::size_t>(p)].info;
    if (a.seed != b.seed || a.controller != b.controller || a.scenario_source != b.scenario_source || a.engine != b.engine)
      return printErrors({head + "points 0 and " + std::to_string(p) + " of the sweep are not of one sweep: " +
                          campaignDifference(a, b)});
  }

  const std::string created = firstMissingDir(opt.out);
  OutputLock lock;
  if (const std::string e = prepareOutputDir(opt.out, opt.force, &lock); !e.empty()) return printErrors({head + "OUT: " + e});
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) return printWriteError("cannot create " + opt.out + ": " + ec.message(), true);
  // A failure from here (a record that does not read back, the disk) leaves nothing this merge made.
  auto undo = [&] {
    lock.release();
    if (!created.empty()) fs::remove_all(created, ec);
  };
  std::vector<MonteCarloSummary> summaries(static_cast<std::size_t>(g.points()));
  for (long p = 0; p < g.points(); ++p)
    if (const int rc = writeMerge(plans[static_cast<std::size_t>(p)], (fs::path(opt.out) / pointName(p)).string(), true,
                                  &summaries[static_cast<std::size_t>(p)]);
        rc != 0) {
      undo();
      return rc;
    }
  std::string csv, md;
  sweepTables(g, summaries, csv, md);
  SweepInfo merged = A;
  merged.shards = 1;
  merged.shard = 0;
  merged.merged_shards = A.shards;
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"sweep.yaml", sweepYaml(merged)}, {"sweep.csv", csv}, {"sweep.md", md}})
    if (std::string e = writeFileAtomic((fs::path(opt.out) / name).string(), text); !e.empty()) {
      undo();
      return printWriteError(e, true);
    }
  if (!opt.quiet)
    std::printf("merge: %ld shards of a sweep of %ld points of %ld runs, table in %s/sweep.csv and sweep.md\n", A.shards,
                A.points, A.runs, opt.out.c_str());
  return 0;
}

}  // namespace amfce
