// `amfce montecarlo`: many runs of one scenario with sampled truth, wind, gust and noise.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <iostream>
#include <limits>
#include <thread>

#include "amfce/io/campaign_io.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "commands.hpp"

namespace amfce {

namespace cmd_detail {

bool readTextFile(const std::filesystem::path& p, std::string& text) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) return false;
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}

std::string parseSeed(const std::string& t, std::uint64_t& seed) {
  unsigned long long v = 0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size())
    return "error: --seed: key 'seed' = " + t + ": must be a whole number in [0, " +
           std::to_string(std::numeric_limits<std::uint64_t>::max()) + "]";
  seed = static_cast<std::uint64_t>(v);
  return "";
}

std::string checkOneController(const std::string& name, const std::string& command) {
  std::string names;
  bool known = false;
  for (const auto& n : controllerNames()) {
    names += (names.empty() ? "" : ", ") + n;
    known = known || n == name;
  }
  if (known) return "";
  const std::string head = "error: --controller: key 'controller' = " + name + ": ";
  if (name.find(',') != std::string::npos)
    return head + command + " flies one controller (compare and faults take a comma-separated list)";
  return head + "must be one of: " + names;
}

std::string parseControllerList(const std::vector<std::string>& given_opts, const std::string& option, const Config& cfg,
                                std::vector<std::string>& names) {
  const std::string key = option.substr(2);
  names.clear();
  std::string given;
  for (const std::string& e : given_opts) {
    given += (given.empty() ? "" : ",") + e;
    std::size_t a = 0;
    while (a <= e.size()) {
      std::size_t b = e.find(',', a);
      if (b == std::string::npos) b = e.size();
      std::string n = e.substr(a, b - a);
      const auto l = n.find_first_not_of(" \t"), r = n.find_last_not_of(" \t");
      n = l == std::string::npos ? "" : n.substr(l, r - l + 1);
      if (!n.empty()) names.push_back(n);
      a = b + 1;
    }
  }
  const std::string head = "error: " + option + ": key '" + key + "' = ";
  if (!given_opts.empty() && names.empty()) return head + "\"" + given + "\": must name at least one controller";
  if (names.empty()) names = controllerNames();
  for (std::size_t i = 0; i < names.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (names[i] == names[j]) return head + given + ": '" + names[i] + "' is named twice";
  for (const std::string& n : names) {
    if (!makeController(n, cfg)) {
      std::string known;
      for (const auto& k : controllerNames()) known += (known.empty() ? "" : ", ") + k;
      return head + n + ": must be one of: " + known;
    }
  }
  return "";
}

}  // namespace cmd_detail

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free number");

extern "C" void onStopSignal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

/// SIGINT and SIGTERM alike set g_stop while alive: the runs in flight finish, the finished ones
/// are written (marked interrupted), and the exit code is 128 + the signal (130, 143). A second
/// signal of the same kind ends the process at once (SA_RESETHAND).
class StopSignalGuard {
 public:
  StopSignalGuard() {
    g_stop.store(false);
    g_signal.store(0);
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    int_ok_ = sigaction(SIGINT, &sa, &old_int_) == 0;
    term_ok_ = sigaction(SIGTERM, &sa, &old_term_) == 0;
  }
  ~StopSignalGuard() {
    if (int_ok_) sigaction(SIGINT, &old_int_, nullptr);
    if (term_ok_) sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignalGuard(const StopSignalGuard&) = delete;
  StopSignalGuard& operator=(const StopSignalGuard&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
  bool int_ok_ = false, term_ok_ = false;
};

}  // namespace

int printErrors(const std::vector<std::string>& errors) {
  // One line per problem, the first kShown of them: a file of 100 000 unknown keys printed
  // 100 000 lines.
  constexpr std::size_t kShown = 50;
  for (std::size_t i = 0; i < errors.size() && i < kShown; ++i) std::cerr << errors[i] << "\n";
  if (errors.size() > kShown)
    std::cerr << "error: " << errors.size() - kShown << " more problems not shown (" << errors.size()
              << " in all; the first " << kShown << " above)\n";
  return 2;
}

namespace {
double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

ProgressLine::ProgressLine(std::string label, std::string unit, bool quiet)
    : label_(std::move(label)), unit_(std::move(unit)), quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0),
      t0_(steadySeconds()) {}

void ProgressLine::update(long done, long total, const std::string& extra, double elapsed_s) {
  if (quiet_) return;
  if (!tty_) {
    const long decile = done * 10 / std::max(1L, total);
    if (decile == last_decile_) return;
    last_decile_ = decile;
  }
  const double elapsed = elapsed_s >= 0.0 ? elapsed_s : steadySeconds() - t0_;
  const double eta = done > 0 ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : 0.0;
  std::fprintf(stderr, "%s%s: %ld/%ld %s (%.1f %%)%s, %.1f s, ETA %.0f s%s", tty_ ? "\r" : "", label_.c_str(), done,
               total, unit_.c_str(), 100.0 * static_cast<double>(done) / static_cast<double>(std::max(1L, total)),
               extra.c_str(), elapsed, eta, tty_ ? "   " : "\n");
  std::fflush(stderr);
  open_ = tty_;
}

void ProgressLine::finish() {
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

int printWriteError(const std::string& reason, bool io_error) {
  std::cerr << "error: --out: " << reason << "\n";
  return io_error ? kExitWriteFailed : 2;
}

namespace {

void printPercentiles(const char* name, const Percentiles& p) {
  if (p.n == 0) {
    std::printf("  %-30s %6ld %10s %10s %10s %10s\n", name, p.n, "-", "-", "-", "-");
    return;
  }
  std::printf("  %-30s %6ld %10.4g %10.4g %10.4g %10.4g\n", name, p.n, p.p5, p.p50, p.p95, p.max);
}

}  // namespace

namespace {

/// --shard I/N: whole numbers, 0 <= I < N <= runs.
std::string parseShard(const std::string& t, long long runs, long& shard, long& shards) {
  const std::string err = "error: --shard: key 'shard' = " + t + ": must be I/N, whole numbers with 0 <= I < N <= runs (" +
                          std::to_string(runs) + ")";
  const std::size_t slash = t.find('/');
  if (slash == std::string::npos) return err;
  long i = -1, n = -1;
  const char* b = t.data();
  const auto r1 = std::from_chars(b, b + slash, i);
  const auto r2 = std::from_chars(b + slash + 1, b + t.size(), n);
  if (slash == 0 || r1.ec != std::errc() || r1.ptr != b + slash || slash + 1 == t.size() || r2.ec != std::errc() ||
      r2.ptr != b + t.size() || i < 0 || n < 1 || i >= n || n > runs)
    return err;
  shard = i;
  shards = n;
  return "";
}

std::string readText(const std::filesystem::path& p, bool& ok) {
  std::string text;
  ok = cmd_detail::readTextFile(p, text);
  return ok ? text : std::string();
}

/// The files of a campaign in progress (beside DIR, as .NAME.partial/): campaign.yaml and
/// runs.partial. Removed when the campaign completes.
void removePartial(const std::filesystem::path& partial) {
  std::error_code ec;
  std::filesystem::remove(partial / "runs.partial", ec);
  std::filesystem::remove(partial / "campaign.yaml", ec);
  std::filesystem::remove(partial, ec);  // only when empty: nothing else of anyone's goes
}

}  // namespace

std::vector<std::string> cmd_detail::checkCampaignOptions(const MonteCarloOptions& opt, const std::string& command,
                                                          long& shard, long& shards, long long& threads,
                                                          std::uint64_t& seed, MonteCarloRanges& ranges) {
  if (opt.runs < 1 || opt.runs > 1000000)
    return {"error: --runs: key 'runs' = " + std::to_string(opt.runs) + ": must be a whole number in [1, 1000000]"};
  shard = 0;
  shards = 1;
  if (!opt.shard.empty())
    if (const std::string e = parseShard(opt.shard, opt.runs, shard, shards); !e.empty()) return {e};
  threads = opt.threads;
  if (opt.threads_given) {
    if (threads < 1 || threads > 256)
      return {"error: --threads: key 'threads' = " + std::to_string(threads) + ": must be a whole number in [1, 256]"};
  } else {
    threads = std::clamp<long long>(std::thread::hardware_concurrency(), 1, 256);
  }
  if (const std::string e = cmd_detail::parseSeed(opt.seed_text, seed); !e.empty()) return {e};
  if (auto errors = resolveRanges(opt.range_files, opt.range_sets, ranges); !errors.empty()) return errors;
  if (const std::string e = checkEngineName(opt.engine); !e.empty()) return {e};
  if (const std::string e = cmd_detail::checkOneController(opt.controller, command); !e.empty()) return {e};
  if (opt.slurm) {
    if (!opt.shard.empty())
      return {"error: --shard: key 'shard' = " + opt.shard + ": --slurm makes the shards itself (give --shards N)"};
    if (opt.resume)
      return {"error: --resume: key 'resume' is given with --slurm: every array task resumes its shard itself (resubmit a "
              "failed one with sbatch --array=I DIR/campaign.sbatch)"};
    if (!opt.shards_given)
      return {"error: --shards: key 'shards' is missing: --slurm needs the number of shards (array tasks)"};
    if (opt.shards < 1 || opt.shards > std::min<long long>(opt.runs, 10000))
      return {"error: --shards: key 'shards' = " + std::to_string(opt.shards) +
              ": must be a whole number in [1, min(runs, 10000)] (runs " + std::to_string(opt.runs) + ")"};
    for (const std::string& a : opt.slurm_args)
      if (a.empty() || a[0] != '-' || a.find('\n') != std::string::npos)
        return {"error: --slurm-arg: key 'slurm_arg' = \"" + a + "\": must be one sbatch option, such as --time=1:00:00"};
  } else if (opt.shards_given || !opt.slurm_args.empty()) {
    return {std::string("error: ") + (opt.shards_given ? "--shards" : "--slurm-arg") + ": key '" +
            (opt.shards_given ? "shards" : "slurm_arg") + "' is given without --slurm (a shard of one process: --shard I/N)"};
  }
  return {};
}

int cmdMonteCarlo(SetupRequest& req, MonteCarloOptions& opt) {
  namespace fs = std::filesystem;
  req.default_scenario = "cut";
  long shard = 0, shards = 1;
  long long threads = 1;
  std::uint64_t seed = 0;
  MonteCarloRanges ranges;
  if (auto errors = cmd_detail::checkCampaignOptions(opt, "montecarlo", shard, shards, threads, seed, ranges); !errors.empty())
    return printErrors(errors);
  if (opt.out_given && opt.out.empty())
    return printErrors({"error: --out: key 'out' = \"\": must name a directory (omit --out for "
                        "results/montecarlo_SCENARIO_CONTROLLER)"});
  Setup s;
  if (auto errors = resolveSetup(req, s); !errors.empty()) return printErrors(errors);
  if (opt.slurm) return submitSlurmCampaign(req, opt, s);
  std::string dir = opt.out.empty() ? "results/montecarlo_" + s.scenario.name + "_" + opt.controller : opt.out;
  if (opt.out.empty() && shards > 1) dir += "_shard" + std::to_string(shard) + "of" + std::to_string(shards);

  // What makes this campaign itself: shards, resumed parts and merges are checked against it.
  const std::string config_text = "# " + versionLine() + "\n" + dumpYaml(s.config);
  const std::string ranges_text = dumpYaml(ranges);
  CampaignInfo info;
  info.scenario = s.scenario.name;
  info.scenario_source = s.scenario_source;
  info.controller = opt.controller;
  info.preset = req.preset;
  info.engine = opt.engine;
  info.seed = seed;
  info.runs = static_cast<long>(opt.runs);
  info.shards = shards;
  info.shard = shard;
  info.mission_cuts = missionCuts(s.config, s.scenario.mission);
  info.made_by = buildProvenance();
  info.config_digest = digest64(withoutVersionLine(config_text));
  info.ranges_digest = digest64(ranges_text);
  const std::vector<long> indices = shardIndices(info.runs, shard, shards);

  const std::string created = firstMissingDir(dir);
  OutputLock out_lock;  // held until the results are written: a second writer is refused
  if (const std::string e = prepareOutputDir(dir, opt.force || opt.resume, &out_lock); !e.empty())
    return printErrors({"error: --out: " + e});
  const fs::path dpath = fs::path(dir).lexically_normal();
  const fs::path leaf = dpath.has_filename() ? dpath : dpath.parent_path();
  const fs::path partial = (leaf.has_parent_path() ? leaf.parent_path() : fs::path(".")) /
                           ("." + leaf.filename().string() + ".partial");
  std::error_code ec;
  const bool have_partial = fs::exists(partial / "campaign.yaml", ec) || fs::exists(partial / "runs.partial", ec);

  // The runs already flown (--resume): the published set's and the partial file's.
  std::vector<RunRow> done_rows;
  std::size_t keep_bytes = 0;
  if (have_partial && !opt.resume && !opt.force) {
    bool ok = false;
    const long n = static_cast<long>(parseRunRecords(readText(partial / "runs.partial", ok)).rows.size());
    return printErrors({"error: --out: '" + dir + "' has an unfinished campaign (" + std::to_string(n) + " runs recorded in " +
                        partial.string() + "): add --resume to continue it, or --force to start over"});
  }
  if (have_partial && !opt.resume) removePartial(partial);
  if (opt.resume) {
    std::vector<char> have(static_cast<std::size_t>(info.runs), 0);
    auto take = [&](std::vector<RunRow>& rows, const std::string& from) -> std::string {
      for (RunRow& r : rows) {
        if (r.index < 0 || r.index >= info.runs || r.index % shards != shard)
          return "error: --resume: " + from + ": run " + std::to_string(r.index) + " is not a run of shard " +
                 std::to_string(shard) + "/" + std::to_string(shards);
        if (have[static_cast<std::size_t>(r.index)]) continue;
        have[static_cast<std::size_t>(r.index)] = 1;
        done_rows.push_back(std::move(r));
      }
      return "";
    };
    auto sameCampaign = [&](const fs::path& yaml) -> std::string {
      bool ok = false;
      const std::string text = readText(yaml, ok);
      CampaignInfo other;
      if (!ok) return "error: --resume: cannot read " + yaml.string();
      if (std::string e = parseCampaignYaml(text, other); !e.empty()) return "error: --resume: " + yaml.string() + ": " + e;
      const std::string d = campaignDifference(other, info);
      if (!d.empty())
        return "error: --resume: " + yaml.string() + " is another campaign than this command's: " + d + " (its value vs this command's)";
      if (other.shard != shard)
        return "error: --resume: " + yaml.string() + " is shard " + std::to_string(other.shard) + ", not " + std::to_string(shard);
      return "";
    };
    if (fs::is_directory(dpath, ec) && !fs::is_empty(dpath, ec)) {
      if (!fs::exists(dpath / "campaign.yaml", ec))
        return printErrors({"error: --resume: '" + dir + "' holds no campaign (no campaign.yaml); choose another --out"});
      if (std::string e = sameCampaign(dpath / "campaign.yaml"); !e.empty()) return printErrors({e});
      bool ok = false;
      RunRecords rec = parseRunRecords(readText(dpath / "runs.records", ok));
      if (!ok || rec.dropped_lines > 0)
        return printErrors({"error: --resume: " + (dpath / "runs.records").string() + ": missing or damaged"});
      if (std::string e = take(rec.rows, (dpath / "runs.records").string()); !e.empty()) return printErrors({e});
    }
    if (have_partial) {
      if (std::string e = sameCampaign(partial / "campaign.yaml"); !e.empty()) return printErrors({e});
      bool ok = false;
      RunRecords rec = parseRunRecords(readText(partial / "runs.partial", ok));
      keep_bytes = rec.valid_bytes;
      if (rec.dropped_lines > 0)
        std::cerr << "warning: " << (partial / "runs.partial").string() << ": " << rec.dropped_lines
                  << " torn line(s) at the end dropped (the runs in flight when it stopped); they are flown again\n";
      if (std::string e = take(rec.rows, (partial / "runs.partial").string()); !e.empty()) return printErrors({e});
    }
  }
  std::vector<long> missing;
  {
    std::vector<char> have(static_cast<std::size_t>(info.runs), 0);
    for (const RunRow& r : done_rows) have[static_cast<std::size_t>(r.index)] = 1;
    for (long k : indices)
      if (!have[static_cast<std::size_t>(k)]) missing.push_back(k);
  }
  if (opt.resume && missing.empty() && !have_partial && !done_rows.empty()) {
    std::fprintf(stderr, "montecarlo: '%s' is complete (%zu runs): nothing to resume\n", dir.c_str(), done_rows.size());
    return 0;
  }
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  // Every finished run is appended to runs.partial before it counts as done.
  if (!fs::is_directory(partial, ec) && !fs::create_directory(partial, ec))
    return printWriteError("cannot create " + partial.string() + ": " + ec.message(), true);
  if (!fs::exists(partial / "campaign.yaml", ec))
    if (std::string e = writeFileAtomic((partial / "campaign.yaml").string(), campaignYaml(info)); !e.empty())
      return printWriteError(e, true);
  RecordAppender appender;
  if (std::string e = appender.open((partial / "runs.partial").string(), keep_bytes); !e.empty()) return printWriteError(e, true);
  std::string record_error;
  auto record = [&](const RunRow& row) {
    if (!record_error.empty()) return;
    record_error = appender.append(runRecordLine(row));
    if (!record_error.empty()) g_stop.store(true);  // no run may finish unrecorded
  };

  const long already = static_cast<long>(done_rows.size());
  long already_ok = 0;
  for (const RunRow& row : done_rows) already_ok += row.success ? 1 : 0;
  if (opt.resume && (already > 0 || have_partial || !opt.quiet))  // (a sweep's points resume quietly when new)
    std::cerr << "resume: " << already << " of " << indices.size() << " runs recorded, flying the " << missing.size()
              << " missing\n";
  ProgressLine line(s.scenario.name + "/" + opt.controller, "runs", opt.quiet);
  auto progress = [&](const MonteCarloProgress& p) {
    line.update(already + p.done, static_cast<long>(indices.size()),
                ", " + std::to_string(already_ok + p.succeeded) + " succeeded", p.elapsed_s);
  };

  MonteCarloResult r;
  {
    StopSignalGuard guard;
    r = runMonteCarloIndices(s.config, s.scenario, opt.controller, makeController, ranges, info.runs, missing,
                             static_cast<int>(threads), seed, progress, &g_stop, engineFactory(opt.engine), record);
  }
  line.finish();
  appender.close();
  if (!record_error.empty()) return printWriteError(record_error, true);
  // The campaign's rows: those flown before and now, in run-index order.
  for (RunRow& row : r.rows) done_rows.push_back(std::move(row));
  std::sort(done_rows.begin(), done_rows.end(), [](const RunRow& a, const RunRow& b) { return a.index < b.index; });
  r.rows = std::move(done_rows);
  const long requested = static_cast<long>(indices.size());
  r.summary = summarize(r.rows, requested, info.mission_cuts, static_cast<long>(r.rows.size()) < requested);
  r.threads = static_cast<int>(std::min<long long>(threads, requested));  // as configured, however many were left
  if (r.summary.interrupted)
    std::cerr << "interrupted: " << r.summary.finished << " of " << r.summary.requested
              << " runs finished, written (--resume continues it)\n";

  CampaignInfo published = info;
  published.threads = r.threads;
  published.wall_time_s = r.wall_time_s;
  published.host = hostName();
  std::string records;
  for (const RunRow& row : r.rows) records += runRecordLine(row);
  const std::vector<std::pair<std::string, std::string>> files{
      {"runs.csv", runsCsv(r.rows)},
      {"summary.json", summaryJson(r, ranges, req.preset, buildProvenance())},
      {"config.yaml", config_text},
      {"ranges.yaml", ranges_text},
      {"campaign.yaml", campaignYaml(published)},
      {"runs.records", records}};
  // All files or none.
  bool io_error = false;
  if (const std::string e = writeResultSet(dir, files, created, &io_error, &out_lock); !e.empty()) return printWriteError(e, io_error);
  if (!r.summary.interrupted) removePartial(partial);  // complete: nothing left to resume

  if (!opt.quiet) {
    const MonteCarloSummary& S = r.summary;
    std::printf("montecarlo %s %s %s: %ld of %ld runs%s, seed %llu, %d threads, wall %.1f s\n", s.scenario.name.c_str(),
                opt.controller.c_str(), req.preset.c_str(), S.finished, S.requested,
                S.interrupted ? " (interrupted)" : "", static_cast<unsigned long long>(seed), r.threads, r.wall_time_s);
    std::printf("  success %ld/%ld (%.1f %%; %s): completed %ld, crashed %ld, diverged %ld, failed %ld; cut through %ld\n",
                S.succeeded, S.finished, 100.0 * S.success_rate,
                S.cuts ? "completed and cut through" : "completed", S.completed, S.crashed, S.diverged, S.failed,
                S.cut_through);
    std::printf("  %-30s %6s %10s %10s %10s %10s\n", "metric", "n", "p5", "p50", "p95", "max");
    printPercentiles("free-flight pos rms (m)", S.free_flight_pos_rms_m);
    printPercentiles("cutting roll/pitch dev (deg)", S.cutting_roll_pitch_dev_deg);
    printPercentiles("recovery time (s)", S.recovery_time_s);
    printPercentiles("cut duration (s)", S.cut_duration_s);
    if (S.cuts) printPercentiles("cut peak rotor speed / limit", S.cut_rotor_speed_ratio);
    std::printf("  results in %s/\n", dir.c_str());
  }
  return r.summary.interrupted ? 128 + (g_signal.load() != 0 ? g_signal.load() : SIGINT) : 0;
}

}  // namespace amfce
