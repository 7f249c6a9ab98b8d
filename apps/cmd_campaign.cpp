// Campaigns beyond one process: `amfce merge` of shards, `amfce run --from-campaign` of one run.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <string_view>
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

using cmd_detail::readTextFile;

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
  if (!readTextFile(d / "campaign.yaml", text))
    return head + "'" + dir + "' is not a campaign directory (no readable campaign.yaml)";
  out.dir = dir;
  if (std::string e = parseCampaignYaml(text, out.info); !e.empty()) return head + (d / "campaign.yaml").string() + ": " + e;
  if (!readTextFile(d / "config.yaml", out.config_text)) return head + "'" + dir + "': no readable config.yaml";
  if (!readTextFile(d / "ranges.yaml", out.ranges_text)) return head + "'" + dir + "': no readable ranges.yaml";
  if (digest64(withoutVersionLine(out.config_text)) != out.info.config_digest)
    return head + (d / "config.yaml").string() + ": does not match campaign.yaml's config_digest (edited?)";
  if (digest64(out.ranges_text) != out.info.ranges_digest)
    return head + (d / "ranges.yaml").string() + ": does not match campaign.yaml's ranges_digest (edited?)";
  out.rows.clear();
  if (!need_records) return "";
  if (!readTextFile(d / "runs.records", text)) return head + "'" + dir + "': no readable runs.records";
  RunRecords rec = parseRunRecords(text);
  if (rec.dropped_lines > 0)
    return head + (d / "runs.records").string() + ": line " + std::to_string(rec.rows.size() + 1) +
           " is not a run record (damaged file)";
  out.rows = std::move(rec.rows);
  return "";
}

namespace {

/// A file written in blocks of about 1 MiB and synced on close (the merge's streamed runs.csv and
/// runs.records: their memory does not grow with the runs).
class BlockWriter {
 public:
  ~BlockWriter() {
    if (fd_ >= 0) ::close(fd_);
  }
  std::string open(const std::string& path) {
    path_ = path;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) return "cannot create " + path + ": " + std::strerror(errno);
    buf_.reserve(kBlock + 8192);
    return "";
  }
  void put(const std::string& text) {
    buf_ += text;
    if (buf_.size() >= kBlock) flush();
  }
  std::string close() {
    flush();
    if (fd_ >= 0 && error_ == 0 && ::fsync(fd_) != 0) error_ = errno;
    if (fd_ >= 0 && ::close(fd_) != 0 && error_ == 0) error_ = errno;
    fd_ = -1;
    return error_ != 0 ? "cannot write " + path_ + ": " + std::strerror(error_) : "";
  }

 private:
  static constexpr std::size_t kBlock = std::size_t{1} << 20;
  void flush() {
    const char* p = buf_.data();
    std::size_t n = buf_.size();
    while (error_ == 0 && n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) {
        error_ = errno;
        break;
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
    buf_.clear();
  }
  int fd_ = -1, error_ = 0;
  std::string path_, buf_;
};

/// One shard's runs.records read one line at a time. At most kKeptOpen readers keep their file
/// open (a merge of thousands of shards stays within the descriptor limit); the others open it,
/// seek to where they were, read a line and close it again.
class RecordReader {
 public:
  static constexpr std::size_t kKeptOpen = 256;
  RecordReader(std::string path, bool keep_open) : path_(std::move(path)), keep_open_(keep_open) {}
  /// The next line (without its line break) into `line`; false at the end or on a read error.
  bool next(std::string& line) {
    if (!f_.is_open()) {
      f_.open(path_, std::ios::binary);
      if (!f_) return false;
      if (pos_ > 0) f_.seekg(pos_);
    }
    const bool ok = static_cast<bool>(std::getline(f_, line));
    if (ok) ++line_no_;
    if (ok && f_.eof()) torn_ = true;  // a last line without its line break
    if (!keep_open_) {
      pos_ = ok && !f_.eof() ? static_cast<std::streamoff>(f_.tellg()) : pos_;
      f_.close();
    }
    return ok && !torn_;
  }
  long line() const { return line_no_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  bool keep_open_;
  std::ifstream f_;
  std::streamoff pos_ = 0;
  long line_no_ = 0;
  bool torn_ = false;
};

/// A record line's run index, checking its checksum and form only (the merge's first pass; the
/// second reads the whole record): false when it is not a record.
bool recordIndex(const std::string& line, long& index) {
  if (line.size() < 18 || line[16] != ' ') return false;
  const std::string_view rest(line.data() + 17, line.size() - 17);
  if (digest64(std::string(rest)) != line.substr(0, 16)) return false;
  std::size_t at = 0;
  for (int k = 0; k < 8; ++k) {
    at = rest.find(' ', at);
    if (at == std::string_view::npos) return false;
    ++at;
  }
  const char* b = rest.data() + at;
  const char* e = rest.data() + rest.size();
  const auto r = std::from_chars(b, e, index);
  return r.ec == std::errc() && r.ptr != b && r.ptr < e && *r.ptr == ',';
}

}  // namespace

std::string planMerge(const std::vector<std::string>& dirs, MergePlan& plan) {
  const std::string head = "error: merge: ";
  plan = MergePlan{};
  if (dirs.empty()) return head + "key 'DIR' is missing: give the shards' directories after OUT";
  // Each directory read and compared with the first; only the first keeps its config.yaml and
  // ranges.yaml texts (a merge of thousands of shards holds one copy).
  std::vector<CampaignDir> shards(dirs.size());
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    if (std::string e = readCampaignDir(dirs[k], "merge", false, shards[k]); !e.empty()) return e;
    if (k == 0) continue;
    std::string d = campaignDifference(shards[0].info, shards[k].info);
    if (!d.empty()) {
      if (d.rfind("config.yaml", 0) == 0) d += " (" + firstDifferentLine(withoutVersionLine(shards[0].config_text), withoutVersionLine(shards[k].config_text)) + ")";
      if (d.rfind("ranges.yaml", 0) == 0) d += " (" + firstDifferentLine(shards[0].ranges_text, shards[k].ranges_text) + ")";
      return head + "'" + shards[0].dir + "' and '" + shards[k].dir + "' are not shards of one campaign: " + d;
    }
    std::string().swap(shards[k].config_text);
    std::string().swap(shards[k].ranges_text);
  }
  const CampaignDir& first = shards[0];
  const CampaignInfo& A = first.info;
  // Every shard exactly once, each complete with exactly its own runs.
  std::vector<const CampaignDir*> by_shard(static_cast<std::size_t>(A.shards), nullptr);
  for (const CampaignDir& c : shards) {
    const CampaignDir*& slot = by_shard[static_cast<std::size_t>(c.info.shard)];
    if (slot != nullptr) return head + "shard " + shardName(c.info) + " is given twice: '" + slot->dir + "' and '" + c.dir + "'";
    slot = &c;
  }
  std::string missing;
  for (long i = 0; i < A.shards; ++i)
    if (by_shard[static_cast<std::size_t>(i)] == nullptr) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    return head + "shard(s) " + missing + " of " + std::to_string(A.shards) + " are missing: the merge needs all " +
           std::to_string(A.shards) + " shards of the campaign";
  // Each shard's records, one line at a time: their checksums and run indices (the runs k with
  // k % N == I, each once, ascending, as every writer of runs.records leaves them).
  int threads = 1;
  double wall = 0.0;
  for (const CampaignDir* c : by_shard) {
    const long want = static_cast<long>(shardIndices(A.runs, c->info.shard, A.shards).size());
    const fs::path file = fs::path(c->dir) / "runs.records";
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) return head + "'" + c->dir + "': no readable runs.records";
    RecordReader in(file.string(), true);
    std::string line;
    long got = 0, prev = -1, foreign = -1, twice = -1, unordered = -1;
    while (in.next(line)) {
      long k = -1;
      if (!recordIndex(line, k))
        return head + file.string() + ": line " + std::to_string(in.line()) + " is not a run record (damaged file)";
      ++got;
      if ((k < 0 || k >= A.runs || k % A.shards != c->info.shard) && foreign < 0) foreign = k;
      if (k == prev && twice < 0) twice = k;
      if (k < prev && unordered < 0) unordered = k;
      prev = std::max(prev, k);
    }
    if (in.line() > got)  // the last line was read but is torn (no line break)
      return head + file.string() + ": line " + std::to_string(in.line()) + " is not a run record (damaged file)";
    std::string why;
    if (foreign >= 0) why = "run " + std::to_string(foreign) + " is not a run of this shard";
    else if (twice >= 0) why = "run " + std::to_string(twice) + " is recorded twice";
    else if (unordered >= 0) why = "run " + std::to_string(unordered) + " is recorded out of run-index order";
    else if (got != want)
      why = "incomplete, " + std::to_string(got) + " of " + std::to_string(want) + " runs (continue it with montecarlo --resume)";
    if (!why.empty()) return head + "'" + c->dir + "' (shard " + shardName(c->info) + "): " + why;
    threads = std::max(threads, c->info.threads);
    wall += c->info.wall_time_s;
  }
  plan.info = A;
  plan.threads = threads;
  plan.wall_time_s = wall;
  plan.shards.reserve(by_shard.size());
  for (const CampaignDir* c : by_shard) plan.shards.push_back(*c);
  if (plan.shards[0].config_text.empty()) {  // the texts of the first directory given, wherever its shard is
    plan.shards[0].config_text = first.config_text;
    plan.shards[0].ranges_text = first.ranges_text;
  }
  return "";
}

int writeMerge(const MergePlan& plan, const std::string& out, bool force, MonteCarloSummary* summary) {
  const std::string head = "error: merge: ";
  const CampaignInfo& A = plan.info;
  const CampaignDir& first = plan.shards.front();
  MonteCarloRanges ranges;
  const fs::path ranges_file = fs::path(first.dir) / "ranges.yaml";
  if (auto errors = resolveRanges({ranges_file.string()}, {}, ranges); !errors.empty()) return printErrors(errors);
  const std::string created = firstMissingDir(out);
  OutputLock out_lock;
  if (const std::string e = prepareOutputDir(out, force, &out_lock); !e.empty()) return printErrors({head + "OUT: " + e});
  StagedResultSet set;
  bool io_error = false;
  if (const std::string e = set.begin(out, created,
                                      {"runs.csv", "summary.json", "config.yaml", "ranges.yaml", "campaign.yaml", "runs.records"},
                                      &io_error, &out_lock);
      !e.empty())
    return printWriteError(e, io_error);
  BlockWriter csv, records;
  if (std::string e = csv.open(set.path("runs.csv")); !e.empty()) return printWriteError(e, true);
  if (std::string e = records.open(set.path("runs.records")); !e.empty()) return printWriteError(e, true);
  csv.put(runsCsv({}));
  // Run k is the next record of shard k % N: the rows come in run-index order, one at a time.
  std::vector<RecordReader> in;
  in.reserve(plan.shards.size());
  for (std::size_t i = 0; i < plan.shards.size(); ++i)
    in.emplace_back((fs::path(plan.shards[i].dir) / "runs.records").string(), i < RecordReader::kKeptOpen);
  SummaryAccumulator acc(A.mission_cuts);
  std::string line, text;
  RunRow row;
  for (long k = 0; k < A.runs; ++k) {
    RecordReader& r = in[static_cast<std::size_t>(k % A.shards)];
    std::string why = !r.next(line) ? "ends before run " + std::to_string(k) + " (changed while merged?)" : "";
    if (why.empty()) why = parseRunRecord(line, row);
    if (why.empty() && row.index != k) why = "holds run " + std::to_string(row.index) + " where run " + std::to_string(k) + " belongs";
    if (!why.empty())
      return printErrors({head + r.path() + ": line " + std::to_string(r.line()) + " is not a run record: " + why});
    text = runsCsvRow(row);
    text += '\n';
    csv.put(text);
    records.put(runRecordLine(row));
    acc.add(row);
  }
  if (std::string e = csv.close(); !e.empty()) return printWriteError(e, true);
  if (std::string e = records.close(); !e.empty()) return printWriteError(e, true);

  MonteCarloResult r;
  r.scenario = A.scenario;
  r.controller = A.controller;
  r.seed = A.seed;
  r.threads = plan.threads;
  r.wall_time_s = plan.wall_time_s;  // the shards' wall times added: what the campaign cost in process time
  r.summary = acc.finish(A.runs, false);
  CampaignInfo merged = A;
  merged.shard = 0;
  merged.shards = 1;
  merged.threads = plan.threads;
  merged.wall_time_s = plan.wall_time_s;
  merged.host = hostName();
  merged.merged_shards = A.shards;
  if (const std::string e = set.publish({{"summary.json", summaryJson(r, ranges, A.preset, A.made_by)},
                                         {"config.yaml", first.config_text},
                                         {"ranges.yaml", first.ranges_text},
                                         {"campaign.yaml", campaignYaml(merged)}},
                                        &io_error);
      !e.empty())
    return printWriteError(e, io_error);
  if (summary != nullptr) *summary = r.summary;
  return 0;
}

int cmdMerge(MergeOptions& opt) {
  const std::string head = "error: merge: ";
  if (opt.out.empty()) return printErrors({head + "key 'OUT' = \"\": must name the output directory"});
  if (opt.dirs.empty()) return printErrors({head + "key 'DIR' is missing: give the shards' directories after OUT"});
  std::error_code ec;
  if (fs::exists(fs::path(opt.dirs[0]) / "sweep.yaml", ec)) return mergeSweep(opt);
  MergePlan plan;
  if (std::string e = planMerge(opt.dirs, plan); !e.empty()) return printErrors({e});
  MonteCarloSummary S;
  if (const int rc = writeMerge(plan, opt.out, opt.force, &S); rc != 0) return rc;
  if (!opt.quiet)
    std::printf("merge: %zu shards of %s/%s seed %llu, %ld runs, %ld succeeded (%.1f %%), results in %s/\n", plan.shards.size(),
                plan.info.scenario.c_str(), plan.info.controller.c_str(), static_cast<unsigned long long>(plan.info.seed),
                plan.info.runs, S.succeeded, 100.0 * S.success_rate, opt.out.c_str());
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
    if (readTextFile(fs::path(opt.dir) / "runs.records", text))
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
