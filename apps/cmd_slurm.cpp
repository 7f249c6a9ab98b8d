// `amfce montecarlo --slurm` and `amfce sweep --slurm`: shards as a Slurm job array and a dependent merge job;
// `amfce campaign status`: which of its shards finished, run, failed.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include "amfce/io/campaign_io.hpp"
#include "amfce/io/results.hpp"
#include "commands.hpp"

namespace amfce {

namespace fs = std::filesystem;

namespace {

/// `s` as one word of a POSIX shell.
std::string shellWord(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string absolute(const std::string& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return ec ? p : a.lexically_normal().string();
}

/// This program's own path (the array tasks run the same build).
std::string selfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("amfce") : p.string();
}

/// The directory of PATH holding an executable `name`, or empty.
std::string findOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::string all = path;
  std::size_t a = 0;
  while (a <= all.size()) {
    std::size_t b = all.find(':', a);
    if (b == std::string::npos) b = all.size();
    const fs::path p = fs::path(all.substr(a, b - a).empty() ? "." : all.substr(a, b - a)) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
    a = b + 1;
  }
  return "";
}

/// Runs a shell command line; its exit code and its output (stdout and stderr).
int runCapture(const std::string& cmd, std::string& out) {
  out.clear();
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (f == nullptr) return -1;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  const int st = ::pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// sbatch --parsable prints "JOBID" or "JOBID;CLUSTER".
std::string jobId(const std::string& out) {
  std::string id;
  for (const char c : out) {
    if (c < '0' || c > '9') break;
    id += c;
  }
  return id;
}

std::string firstLine(const std::string& t) {
  const std::string l = t.substr(0, t.find('\n'));
  return trim(l);
}

using cmd_detail::readTextFile;

/// True when another process holds the flock of `lock` (a shard being written).
bool lockHeld(const fs::path& lock) {
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // (releases ours if we took it)
  return held;
}

}  // namespace

int submitSlurmCampaign(const SetupRequest& req, const MonteCarloOptions& opt, const Setup& s, const SlurmSweep* sweep) {
  const long shards = static_cast<long>(opt.shards);
  const long long threads = opt.threads_given ? opt.threads : 1;  // a task asks for its CPUs
  const std::string what = sweep != nullptr ? "sweep" : "montecarlo";
  const std::string dir =
      opt.out.empty() ? "results/" + what + "_" + s.scenario.name + "_" + opt.controller + "_slurm" : opt.out;
  const std::string cdir = absolute(dir);

  // The task's command: this build, every setting of this command made absolute, its shard.
  std::string cmd = shellWord(selfPath()) + " " + what + " ";
  std::error_code ec;
  const std::string scen = s.scenario_source.empty() ? s.scenario.name : s.scenario_source;
  cmd += shellWord(fs::is_regular_file(scen, ec) ? absolute(scen) : scen);
  if (sweep != nullptr)
    for (const std::string& g : sweep->grid) cmd += " --grid " + shellWord(g);
  cmd += " --runs " + std::to_string(opt.runs) + " --seed " + shellWord(opt.seed_text) + " --threads " + std::to_string(threads);
  cmd += " --controller " + shellWord(opt.controller) + " --engine " + shellWord(opt.engine) + " --preset " + shellWord(req.preset);
  for (const std::string& f : req.config_files) cmd += " --config " + shellWord(absolute(f));
  for (const std::string& v : req.sets) cmd += " --set " + shellWord(v);
  if (!req.sensing.empty()) cmd += " --sensing " + shellWord(req.sensing);
  if (req.allow_unsafe_gains) cmd += " --allow-unsafe-gains";
  for (const std::string& f : opt.range_files) cmd += " --ranges " + shellWord(absolute(f));
  for (const std::string& v : opt.range_sets) cmd += " --range " + shellWord(v);
  cmd += " --quiet --resume";

  const std::string head = "#!/bin/bash\n# " + versionLine() + ": " +
                           (sweep != nullptr ? "sweep of " + std::to_string(sweep->points) + " grid points, " : "Monte Carlo campaign ") +
                           s.scenario.name + "/" + opt.controller + ", seed " + opt.seed_text + ", " +
                           std::to_string(opt.runs) + " runs" + (sweep != nullptr ? " per point" : "") + " in " +
                           std::to_string(shards) + " shards.\n";
  std::string extra;
  for (const std::string& a : opt.slurm_args) extra += "#SBATCH " + a + "\n";
  std::string array = head +
                      "# One array task per shard into shard_I/ (log logs/shard_I.log). A task resumes what its shard\n"
                      "# already recorded: resubmit a failed one with  sbatch --array=I THIS_FILE\n"
                      "#SBATCH --job-name=amfce-" + s.scenario.name + "\n"
                      "#SBATCH --array=0-" + std::to_string(shards - 1) + "\n"
                      "#SBATCH --ntasks=1\n"
                      "#SBATCH --cpus-per-task=" + std::to_string(threads) + "\n"
                      "#SBATCH --output=" + cdir + "/logs/shard_%a.log\n"
                      "#SBATCH --open-mode=append\n" + extra +
                      "set -eu\n"
                      "i=${SLURM_ARRAY_TASK_ID:?run this script with sbatch (an array task)}\n"
                      "echo \"shard $i/" + std::to_string(shards) + " on $(hostname), job ${SLURM_JOB_ID:-?}, $(date -u +%FT%TZ)\"\n"
                      "exec " + cmd + " --shard \"$i/" + std::to_string(shards) + "\" --out " + shellWord(cdir) + "/shard_\"$i\"\n";
  std::string dirs;
  for (long i = 0; i < shards; ++i) {
    dirs += ' ';
    dirs += shellWord(cdir + "/shard_" + std::to_string(i));
  }
  std::string merge = head +
                      "# The merge of the shards into merged/ (log logs/merge.log); submitted afterok the array.\n"
                      "#SBATCH --job-name=amfce-" + s.scenario.name + "-merge\n"
                      "#SBATCH --ntasks=1\n"
                      "#SBATCH --cpus-per-task=1\n"
                      "#SBATCH --output=" + cdir + "/logs/merge.log\n"
                      "#SBATCH --open-mode=append\n" + extra +
                      "set -eu\n"
                      "exec " + shellWord(selfPath()) + " merge --force " + shellWord(cdir + "/merged") + dirs + "\n";
  std::string meta = "# amfce campaign as a Slurm job array (amfce campaign status reads it)\nruns: " +
                     std::to_string(opt.runs) + "\nshards: " + std::to_string(shards) + "\n";
  if (sweep != nullptr) meta += "kind: sweep\npoints: " + std::to_string(sweep->points) + "\n";

  const std::string created = firstMissingDir(dir);
  OutputLock lock;
  if (const std::string e = prepareOutputDir(dir, opt.force, &lock); !e.empty()) return printErrors({"error: --out: " + e});
  bool io_error = false;
  if (const std::string e = writeResultSet(dir, {{"campaign.sbatch", array}, {"merge.sbatch", merge}, {"array.yaml", meta}},
                                           created, &io_error, &lock);
      !e.empty())
    return printWriteError(e, io_error);
  lock.release();
  fs::create_directories(fs::path(dir) / "logs", ec);
  if (ec) return printWriteError("cannot create " + (fs::path(dir) / "logs").string() + ": " + ec.message(), true);
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec, ec);

  const std::string sbatch = findOnPath("sbatch");
  const std::string array_path = shellWord(cdir + "/campaign.sbatch"), merge_path = shellWord(cdir + "/merge.sbatch");
  if (sbatch.empty()) {
    std::printf("wrote %s/campaign.sbatch (%ld array tasks) and merge.sbatch; sbatch is not on PATH, submit them with\n"
                "  jid=$(sbatch --parsable %s) && sbatch --dependency=afterok:$jid %s\n",
                dir.c_str(), shards, array_path.c_str(), merge_path.c_str());
    return 0;
  }
  std::string out;
  if (runCapture(shellWord(sbatch) + " --parsable " + array_path, out) != 0 || jobId(out).empty()) {
    std::cerr << "error: --slurm: sbatch " << cdir << "/campaign.sbatch failed: " << firstLine(out) << "\n";
    return 1;
  }
  const std::string array_id = jobId(out);
  if (runCapture(shellWord(sbatch) + " --parsable --dependency=afterok:" + array_id + " " + merge_path, out) != 0 ||
      jobId(out).empty()) {
    std::cerr << "error: --slurm: sbatch " << cdir << "/merge.sbatch failed: " << firstLine(out) << " (array job "
              << array_id << " is submitted)\n";
    return 1;
  }
  const std::string merge_id = jobId(out);
  (void)writeFileAtomic((fs::path(dir) / "jobs.txt").string(), "array " + array_id + "\nmerge " + merge_id + "\n");
  std::printf("submitted array job %s (%ld tasks, shards into %s/shard_I) and merge job %s (afterok:%s, into %s/merged)\n",
              array_id.c_str(), shards, dir.c_str(), merge_id.c_str(), array_id.c_str(), dir.c_str());
  std::printf("  amfce campaign status %s\n", dir.c_str());
  return 0;
}

namespace {

/// The runs of one campaign directory `sd` (of `parent`): published in its runs.records, recorded
/// in its .NAME.partial/runs.partial, and whether that partial directory is there.
struct CampaignCount {
  long published = 0, recorded = 0;
  bool partial = false;
};
CampaignCount countCampaign(const fs::path& parent, const std::string& name) {
  CampaignCount c;
  std::string text;
  if (readTextFile(parent / name / "runs.records", text)) c.published = static_cast<long>(parseRunRecords(text).rows.size());
  const fs::path partial = parent / ("." + name + ".partial");
  if (readTextFile(partial / "runs.partial", text)) c.recorded = static_cast<long>(parseRunRecords(text).rows.size());
  std::error_code ec;
  c.partial = fs::exists(partial, ec);
  return c;
}

}  // namespace

int cmdCampaignStatus(const std::string& dir) {
  const fs::path d(dir);
  std::string meta;
  if (!readTextFile(d / "array.yaml", meta))
    return printErrors({"error: campaign status: '" + dir + "' is not a --slurm campaign directory (no readable array.yaml)"});
  long runs = 0, shards = 0, points = 0;
  for (const std::string& key : {std::string("runs: "), std::string("shards: "), std::string("points: ")}) {
    const std::size_t at = meta.find("\n" + key);
    const long v = at == std::string::npos ? 0 : std::atol(meta.c_str() + at + 1 + key.size());
    (key == "runs: " ? runs : key == "shards: " ? shards : points) = v;
  }
  const bool is_sweep = meta.find("\nkind: sweep\n") != std::string::npos;
  if (runs < 1 || shards < 1 || shards > runs || (is_sweep && points < 1))
    return printErrors({"error: campaign status: " + (d / "array.yaml").string() +
                        ": runs, shards (and a sweep's points) must be whole numbers, 1 <= shards <= runs"});
  long finished = 0, running = 0, failed = 0, pending = 0;
  std::printf("%-8s %-10s %9s  %s\n", "shard", "state", "runs", "note");
  for (long i = 0; i < shards; ++i) {
    const std::string name = "shard_" + std::to_string(i);
    const fs::path lock = d / ("." + name + ".lock");
    const long per_point = static_cast<long>(shardIndices(runs, i, shards).size());
    // A campaign's shard is one campaign directory; a sweep's shard holds one per grid point,
    // every one of them complete when the shard is.
    long want = per_point, published = 0, have = 0;
    bool has_partial = false, complete = true;
    if (!is_sweep) {
      const CampaignCount c = countCampaign(d, name);
      published = c.published;
      have = std::max(c.published, c.recorded);
      has_partial = c.partial;
      complete = c.published == per_point;
    } else {
      want = per_point * points;
      for (long j = 0; j < points; ++j) {
        const CampaignCount c = countCampaign(d / name, "point_" + std::to_string(j));
        published += c.published;
        have += std::max(c.published, c.recorded);
        has_partial = has_partial || c.partial;
        complete = complete && c.published == per_point;
      }
    }
    std::string state, note;
    if (lockHeld(lock)) {
      state = "running";
      ++running;
    } else if (complete && !has_partial) {
      state = "finished";
      ++finished;
    } else if (has_partial || published > 0) {
      state = "failed";
      note = "stopped before the end: resubmit with  sbatch --array=" + std::to_string(i) + " " + (d / "campaign.sbatch").string();
      ++failed;
    } else {
      std::string log;
      readTextFile(d / "logs" / (name + ".log"), log);
      if (log.find("error") != std::string::npos) {
        state = "failed";
        const std::size_t at = log.find("error");
        note = firstLine(log.substr(at));
        ++failed;
      } else {
        state = "pending";
        ++pending;
      }
    }
    std::printf("%-8s %-10s %4ld/%-4ld  %s\n", name.c_str(), state.c_str(), have, want, note.c_str());
  }
  std::error_code ec;
  const bool merged = fs::exists(d / "merged" / (is_sweep ? "sweep.csv" : "campaign.yaml"), ec);
  std::printf("%ld shards%s: %ld finished, %ld running, %ld failed, %ld pending; %s\n", shards,
              is_sweep ? (" of a sweep of " + std::to_string(points) + " points").c_str() : "", finished, running, failed,
              pending, merged ? ("merged into " + (d / "merged").string()).c_str() : "not merged");
  return finished == shards ? 0 : 1;
}

}  // namespace amfce
