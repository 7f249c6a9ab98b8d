// Campaigns beyond one process: `amfce merge` of shards, `amfce run --from-campaign` of one run.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>

#include "amfce/io/campaign_io.hpp"
#include "amfce/io/log_schema.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "commands.hpp"

namespace amfce {

namespace fs = std::filesystem;

namespace {

bool readFile(const fs::path& p, std::string& text) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return false;
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return static_cast<bool>(f) || f.eof();
}

/// The first line in which two texts differ, as "line N: 'A' vs 'B'".
std::string firstDifferentLine(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  for (long line = 1;; ++line) {
    const std::size_t ei = a.find('\n', i), ej = b.find('\n', j);
    const std::string la = i >= a.size() ? "<end>" : a.substr(i, ei == std::string::npos ? std::string::npos : ei - i);
    const std::string lb = j >= b.size() ? "<end>" : b.substr(j, ej == std::string::npos ? std::string::npos : ej - j);
    if (la != lb) return "line " + std::to_string(line) + ": '" + trim(la) + "' vs '" + trim(lb) + "'";
    if (ei == std::string::npos || ej == std::string::npos) return "";
    i = ei + 1;
    j = ej + 1;
  }
}

std::string shardName(const CampaignInfo& c) { return std::to_string(c.shard) + "/" + std::to_string(c.shards); }

}  // namespace

std::string hostName() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

std::string readCampaignDir(const std::string& dir, const std::string& option, bool need_records, CampaignDir& out) {
  const fs::path d(dir);
  const std::string head = "error: " + option + ": ";
  std::string text;
  if (!readFile(d / "campaign.yaml", text))
    return head + "'" + dir + "' is not a campaign directory (no readable campaign.yaml)";
  out.dir = dir;
  if (std::string e = parseCampaignYaml(text, out.info); !e.empty()) return head + (d / "campaign.yaml").string() + ": " + e;
  if (!readFile(d / "config.yaml", out.config_text)) return head + "'" + dir + "': no readable config.yaml";
  if (!readFile(d / "ranges.yaml", out.ranges_text)) return head + "'" + dir + "': no readable ranges.yaml";
  if (digest64(withoutVersionLine(out.config_text)) != out.info.config_digest)
    return head + (d / "config.yaml").string() + ": does not match campaign.yaml's config_digest (edited?)";
  if (digest64(out.ranges_text) != out.info.ranges_digest)
    return head + (d / "ranges.yaml").string() + ": does not match campaign.yaml's ranges_digest (edited?)";
  out.rows.clear();
  if (!need_records) return "";
  if (!readFile(d / "runs.records", text)) return head + "'" + dir + "': no readable runs.records";
  RunRecords rec = parseRunRecords(text);
  if (rec.dropped_lines > 0)
    return head + (d / "runs.records").string() + ": line " + std::to_string(rec.rows.size() + 1) +
           " is not a run record (damaged file)";
  out.rows = std::move(rec.rows);
  return "";
}

int cmdMerge(MergeOptions& opt) {
  const std::string head = "error: merge: ";
  if (opt.out.empty()) return printErrors({head + "key 'OUT' = \"\": must name the output directory"});
  if (opt.dirs.empty()) return printErrors({head + "key 'DIR' is missing: give the shards' directories after OUT"});
  std::vector<CampaignDir> shards(opt.dirs.size());
  for (std::size_t k = 0; k < opt.dirs.size(); ++k)
    if (std::string e = readCampaignDir(opt.dirs[k], "merge", true, shards[k]); !e.empty()) return printErrors({e});
  const CampaignDir& first = shards[0];
  const CampaignInfo& A = first.info;
  for (std::size_t k = 1; k < shards.size(); ++k) {
    const CampaignInfo& B = shards[k].info;
    std::string d = campaignDifference(A, B);
    if (!d.empty()) {
      if (d.rfind("config.yaml", 0) == 0) d += " (" + firstDifferentLine(withoutVersionLine(first.config_text), withoutVersionLine(shards[k].config_text)) + ")";
      if (d.rfind("ranges.yaml", 0) == 0) d += " (" + firstDifferentLine(first.ranges_text, shards[k].ranges_text) + ")";
      return printErrors({head + "'" + first.dir + "' and '" + shards[k].dir + "' are not shards of one campaign: " + d});
    }
  }
  // Every shard exactly once, each complete with exactly its own runs.
  std::vector<const CampaignDir*> by_shard(static_cast<std::size_t>(A.shards), nullptr);
  for (const CampaignDir& c : shards) {
    const CampaignDir*& slot = by_shard[static_cast<std::size_t>(c.info.shard)];
    if (slot != nullptr)
      return printErrors({head + "shard " + shardName(c.info) + " is given twice: '" + slot->dir + "' and '" + c.dir + "'"});
    slot = &c;
  }
  std::string missing;
  for (long i = 0; i < A.shards; ++i)
    if (by_shard[static_cast<std::size_t>(i)] == nullptr) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    return printErrors({head + "shard(s) " + missing + " of " + std::to_string(A.shards) + " are missing: the merge needs all " +
                        std::to_string(A.shards) + " shards of the campaign"});
  std::vector<RunRow> rows;
  rows.reserve(static_cast<std::size_t>(A.runs));
  int threads = 1;
  double wall = 0.0;
  for (const CampaignDir* c : by_shard) {
    const std::vector<long> want = shardIndices(A.runs, c->info.shard, A.shards);
    std::vector<long> got;
    for (const RunRow& r : c->rows) got.push_back(r.index);
    std::sort(got.begin(), got.end());
    if (got != want) {
      std::string why;
      for (long k : got)
        if (!std::binary_search(want.begin(), want.end(), k)) {
          why = "run " + std::to_string(k) + " is not a run of this shard";
          break;
        }
      for (std::size_t j = 1; why.empty() && j < got.size(); ++j)
        if (got[j] == got[j - 1]) why = "run " + std::to_string(got[j]) + " is recorded twice";
      if (why.empty())
        why = "incomplete, " + std::to_string(got.size()) + " of " + std::to_string(want.size()) +
              " runs (continue it with montecarlo --resume)";
      return printErrors({head + "'" + c->dir + "' (shard " + shardName(c->info) + "): " + why});
    }
    for (const RunRow& r : c->rows) rows.push_back(r);
    threads = std::max(threads, c->info.threads);
    wall += c->info.wall_time_s;
  }
  std::sort(rows.begin(), rows.end(), [](const RunRow& a, const RunRow& b) { return a.index < b.index; });

  MonteCarloRanges ranges;
  const fs::path ranges_file = fs::path(first.dir) / "ranges.yaml";
  if (auto errors = resolveRanges({ranges_file.string()}, {}, ranges); !errors.empty()) return printErrors(errors);
  MonteCarloResult r;
  r.scenario = A.scenario;
  r.controller = A.controller;
  r.seed = A.seed;
  r.threads = threads;
  r.wall_time_s = wall;  // the shards' wall times added: what the campaign cost in process time
  r.summary = summarize(rows, A.runs, A.mission_cuts, false);
  r.rows = std::move(rows);
  CampaignInfo merged = A;
  merged.shard = 0;
  merged.shards = 1;
  merged.threads = threads;
  merged.wall_time_s = wall;
  merged.host = hostName();
  merged.merged_shards = A.shards;
  std::string records;
  for (const RunRow& row : r.rows) records += runRecordLine(row);

  const std::string created = firstMissingDir(opt.out);
  OutputLock out_lock;
  if (const std::string e = prepareOutputDir(opt.out, opt.force, &out_lock); !e.empty()) return printErrors({"error: merge: OUT: " + e});
  const std::vector<std::pair<std::string, std::string>> files{
      {"runs.csv", runsCsv(r.rows)},
      {"summary.json", summaryJson(r, ranges, A.preset, A.made_by)},
      {"config.yaml", first.config_text},
      {"ranges.yaml", first.ranges_text},
      {"campaign.yaml", campaignYaml(merged)},
      {"runs.records", records}};
  bool io_error = false;
  if (const std::string e = writeResultSet(opt.out, files, created, &io_error, &out_lock); !e.empty())
    return printWriteError(e, io_error);
  if (!opt.quiet)
    std::printf("merge: %zu shards of %s/%s seed %llu, %ld runs, %ld succeeded (%.1f %%), results in %s/\n", shards.size(),
                A.scenario.c_str(), A.controller.c_str(), static_cast<unsigned long long>(A.seed), A.runs,
                r.summary.succeeded, 100.0 * r.summary.success_rate, opt.out.c_str());
  return 0;
}

int cmdRunFromCampaign(FromCampaignOptions& opt) {
  if (!opt.conflicting.empty())
    return printErrors({"error: --from-campaign: key '" + opt.conflicting[0] +
                        "' is given: the campaign fixes it (its campaign.yaml and config.yaml); leave it out"});
  if (!opt.index_given)
    return printErrors({"error: --index: key 'index' is missing: --from-campaign needs the run index K to fly"});
  CampaignDir c;
  if (std::string e = readCampaignDir(opt.dir, "--from-campaign", false, c); !e.empty()) return printErrors({e});
  if (opt.index < 0 || opt.index >= c.info.runs)
    return printErrors({"error: --index: key 'index' = " + std::to_string(opt.index) + ": must be a run of the campaign, in [0, " +
                        std::to_string(c.info.runs - 1) + "]"});
  if (opt.out_given && opt.out.empty())
    return printErrors({"error: --out: key 'out' = \"\": must name a directory (omit --out for results/SCENARIO_runK)"});
  SetupRequest req;
  req.scenario = c.info.scenario_source.empty() ? c.info.scenario : c.info.scenario_source;
  req.preset = c.info.preset;
  req.preset_given = true;
  req.config_files = {(fs::path(opt.dir) / "config.yaml").string()};
  Setup s;
  if (auto errors = resolveSetup(req, s); !errors.empty()) return printErrors(errors);
  if (digest64(dumpYaml(s.config)) != c.info.config_digest)
    return printErrors({"error: --from-campaign: the parameters resolved from '" + opt.dir +
                        "/config.yaml' and scenario '" + req.scenario + "' are not the campaign's (the scenario file changed?)"});
  MonteCarloRanges ranges;
  if (auto errors = resolveRanges({(fs::path(opt.dir) / "ranges.yaml").string()}, {}, ranges); !errors.empty())
    return printErrors(errors);
  if (const std::string e = checkEngineName(c.info.engine); !e.empty()) return printErrors({e});
  if (const std::string e = cmd_detail::checkOneController(c.info.controller, "run"); !e.empty()) return printErrors({e});
  const Provenance here = buildProvenance();
  if (here.commit != c.info.made_by.commit || here.build_type != c.info.made_by.build_type)
    std::cerr << "warning: the campaign was flown by commit " << c.info.made_by.commit << " (" << c.info.made_by.build_type
              << "), this is " << here.commit << " (" << here.build_type << "): the row may differ\n";
  // The campaign's row of this run, when this directory holds it.
  std::string recorded;
  {
    std::string text;
    if (readFile(fs::path(opt.dir) / "runs.records", text))
      for (const RunRow& r : parseRunRecords(text).rows)
        if (r.index == opt.index) recorded = runsCsvRow(r);
  }
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  const std::string dir =
      opt.out.empty() ? "results/" + c.info.scenario + "_run" + std::to_string(opt.index) : opt.out;
  const std::string created = firstMissingDir(dir);
  OutputLock out_lock;
  if (const std::string e = prepareOutputDir(dir, opt.force, &out_lock); !e.empty()) return printErrors({"error: --out: " + e});
  StagedResultSet set;
  bool io_error = false;
  if (const std::string e = set.begin(dir, created, {"config.yaml", "log.csv", "log.schema.json", "metrics.json", "row.csv"},
                                      &io_error, &out_lock);
      !e.empty())
    return printWriteError(e, io_error);
  CsvFileLog log;
  if (const std::string e = log.open(set.path("log.csv")); !e.empty()) return printWriteError(e, true);
  const RunRow row = flyCampaignRun(s.config, s.scenario, c.info.controller, makeController, ranges, c.info.seed,
                                    static_cast<long>(opt.index), engineFactory(c.info.engine), &log);
  if (const std::string e = log.close(); !e.empty()) return printWriteError(e, true);
  const std::string line = runsCsvRow(row);
  const std::string header = runsCsv({});
  RunInfo info{c.info.scenario, c.info.controller, c.info.preset, c.info.engine, static_cast<unsigned long>(c.info.seed),
               s.config.plant.sensing.profile, here};
  const std::string how = "# " + versionLine() + "; run " + std::to_string(opt.index) + " of the campaign in " + opt.dir +
                          ": `amfce run --from-campaign DIR --index " + std::to_string(opt.index) +
                          "` repeats it (the true plant, wind, gust and noise are the run's draw, see row.csv)\n";
  if (const std::string e = set.publish({{"config.yaml", how + dumpYaml(s.config)},
                                         {"log.schema.json", logSchemaJson()},
                                         {"metrics.json", metricsJson(info, row.metrics)},
                                         {"row.csv", header + line + "\n"}},
                                        &io_error);
      !e.empty())
    return printWriteError(e, io_error);
  const bool same = recorded.empty() || recorded == line;
  if (!opt.quiet) {
    std::printf("run %lld of %s: %s %s, sim %.1f s, %s%s, results in %s/\n", opt.index, opt.dir.c_str(),
                c.info.scenario.c_str(), c.info.controller.c_str(), row.metrics.sim_time_s, runStatusName(row.metrics.status),
                row.success ? " (success)" : "", dir.c_str());
    if (recorded.empty())
      std::printf("  (this directory holds no row %lld: not in shard %s)\n", opt.index, shardName(c.info).c_str());
    else if (same)
      std::printf("  row.csv reproduces row %lld of the campaign's runs.csv exactly\n", opt.index);
  }
  if (!same) {
    std::cerr << "error: run " << opt.index << " does not reproduce the campaign's row: " << firstDifferentLine(recorded, line)
              << "\n";
    return 1;
  }
  return row.metrics.status == RunStatus::Completed ? 0 : 1;
}

}  // namespace amfce
