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

class OutputLock;

/// Publishes a result set: every (file name, text) into `dir`, all of them or none.
///
/// The files are written and fsynced into a fresh sibling directory (`.NAME.new.XXXXXX` beside
/// `dir`), which then takes `dir`'s place in one rename: over a missing or empty `dir`, or, when
/// `dir` holds an earlier set (`--force`), exchanged with it (renameat2 RENAME_EXCHANGE), so that a
/// reader, a crash or `kill -9` at any instant finds either the complete earlier set or the complete
/// new one. Entries of the earlier directory that the new set does not replace (a user's notes,
/// another command's files) are carried over: files by hard link before the exchange, directories
/// by rename after it. Nothing the program did not write is removed. Staging directories left by a
/// killed writer are cleared by the next writer of `dir` (it holds the lock; see OutputLock).
///
/// On failure nothing of the new set is left, `dir` is as it was, and of `created` (see
/// firstMissingDir) only the directories still empty are removed. Returns an empty string on
/// success, else the reason with the OS error; `*io_error` (when given) tells an I/O failure (disk
/// full, permissions, a removed directory) from an entry in the way of the set.
std::string writeResultSet(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files,
                           const std::string& created, bool* io_error = nullptr, OutputLock* lock = nullptr);

/// A result set whose files may be written while the run flies (log.csv, streamed): begin()
/// makes the staging directory (the same as writeResultSet's), files are written into it under
/// path(name), and publish() adds the rest and puts the set into place as writeResultSet does.
/// Destroyed without publish(), it removes its staging directory (and, of `created`, what is
/// still empty).
class StagedResultSet {
 public:
  StagedResultSet() = default;
  ~StagedResultSet() { abort(); }
  StagedResultSet(const StagedResultSet&) = delete;
  StagedResultSet& operator=(const StagedResultSet&) = delete;
  /// `names`: every file the set will hold (checked against entries in the way). The caller holds
  /// the directory's OutputLock (`lock`: released by a failure before the directories it made go).
  /// Empty string on success, else the reason (and `*io_error`).
  std::string begin(const std::string& dir, const std::string& created, const std::vector<std::string>& names,
                    bool* io_error = nullptr, OutputLock* lock = nullptr);
  /// Where to write the set's file `name` before publish().
  std::string path(const std::string& name) const;
  /// Writes `files` (the names not yet written) and publishes the set.
  std::string publish(const std::vector<std::pair<std::string, std::string>>& files, bool* io_error = nullptr);
  /// Removes the staging directory (nothing published).
  void abort();

 private:
  std::string dir_, created_, staging_;
  std::vector<std::string> names_;
  OutputLock* lock_ = nullptr;
};

/// log.csv streamed to a file as the rows come, in one buffer of about 1 MiB (memory independent
/// of the mission's length): the same text as CsvLog::text(). A write error is kept and reported
/// by close(); the rows after it are dropped.
class CsvFileLog final : public LogSink {
 public:
  CsvFileLog() = default;
  ~CsvFileLog();
  CsvFileLog(const CsvFileLog&) = delete;
  CsvFileLog& operator=(const CsvFileLog&) = delete;
  /// Creates `path` and writes the header; empty string on success, else the OS error.
  std::string open(const std::string& path);
  void row(const LogRow& r) override;
  /// Writes what is buffered, fsyncs and closes; empty string on success, else the first error.
  std::string close();
  long rows() const { return rows_; }

 private:
  void flush();
  int fd_ = -1;
  int error_ = 0;  // errno of the first failed write
  long rows_ = 0;
  std::string path_;
  std::string buf_;
};

/// Removes the directories of the chain from `created` down to `dir` that are empty (what
/// creating `dir` added), never a file.
void removeCreatedIfEmpty(const std::string& dir, const std::string& created);

/// An exclusive lock (flock) on an output directory, held while the object lives: a second
/// amfce process writing into the same directory is refused instead of mixing its files in. The
/// lock is on `.NAME.lock` beside the directory (the directory itself is replaced when a set is
/// published), created when the lock is taken and removed when it is released.
class OutputLock {
 public:
  OutputLock() = default;
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  /// Locks `dir` (whose parent exists); an empty string on success, else a one-line reason.
  std::string acquire(const std::string& dir);
  /// Unlocks (and removes the lock file); nothing if not held.
  void release();

 private:
  int fd_ = -1;
  std::string path_;  // the lock file
};

/// Prepares an output directory: creates it, locks it into `lock` (when given) and refuses a
/// non-empty one unless `force`. Returns an empty string on success, else a one-line reason.
std::string prepareOutputDir(const std::string& dir, bool force, OutputLock* lock = nullptr);

}  // namespace amfce
