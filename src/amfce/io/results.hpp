// Writing a run's results: log.csv, metrics.json, config.yaml, each to a temporary name and
// renamed into place, so an interrupted run never leaves a complete-looking partial file.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "amfce/sim/simulation.hpp"

namespace amfce {

/// Keeps the rows in memory (a 50 s mission at 100 Hz is ~5000 rows) until written.
class CsvLog final : public LogSink {
 public:
  CsvLog() { rows_.reserve(8192); }
  void row(const LogRow& r) override { rows_.push_back(r); }
  const std::vector<LogRow>& rows() const { return rows_; }
  std::string text() const;

 private:
  std::vector<LogRow> rows_;
};

/// Which build wrote a result: the project's version, the commit the build was configured from
/// (`git describe`) and the CMake build type.
struct Provenance {
  std::string version, commit, build_type;
};
/// {"version": ..., "commit": ..., "build_type": ...}
std::string provenanceJson(const Provenance& p);
/// This build of the library: its version, the commit it was configured from and its build type
/// (io/provenance.cpp, from the build's AMFCE_VERSION, AMFCE_COMMIT, AMFCE_BUILD_TYPE).
Provenance buildProvenance();
/// "amfce 0.1.0 (commit ..., Release build)": `amfce --version`, and the first line of every
/// config.yaml and summary a command writes.
std::string versionLine();

struct RunInfo {
  std::string scenario, controller, preset, engine = "native";
  unsigned long seed = 0;
  std::string sensing = "ideal";  // sensing.profile
  Provenance made_by = buildProvenance();
};

std::string metricsJson(const RunInfo& info, const RunMetrics& m);

/// Writes `text` to `path` atomically (temporary file in the same directory, then rename).
/// Returns an empty string on success, else the reason.
std::string writeFileAtomic(const std::string& path, const std::string& text);

/// The top-most directory on the way to `dir` that does not exist yet (what creating `dir`
/// adds, for removing again), or empty.
std::string firstMissingDir(const std::string& dir);

/// A result set: every (file name, text) written into `dir`, each atomically. On the first
/// failure the files already written and `created` (see firstMissingDir) are removed, so the
/// set is whole or absent. Returns an empty string on success, else the reason.
std::string writeResultSet(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files,
                           const std::string& created);

/// An exclusive lock (flock) on an output directory, held while the object lives: a second
/// amfce process writing into the same directory is refused instead of mixing its files in.
class OutputLock {
 public:
  OutputLock() = default;
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  /// Locks `dir` (an existing directory); an empty string on success, else a one-line reason.
  std::string acquire(const std::string& dir);

 private:
  int fd_ = -1;
};

/// Prepares an output directory: creates it, locks it into `lock` (when given) and refuses a
/// non-empty one unless `force`. Returns an empty string on success, else a one-line reason.
std::string prepareOutputDir(const std::string& dir, bool force, OutputLock* lock = nullptr);

}  // namespace amfce
