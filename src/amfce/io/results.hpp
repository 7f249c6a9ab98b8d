// Writing a run's results: log.csv, metrics.json, config.yaml, each to a temporary name and
// renamed into place, so an interrupted run never leaves a complete-looking partial file.
#pragma once

#include <string>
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

struct RunInfo {
  std::string scenario, controller, preset, engine = "native";
  unsigned long seed = 0;
};

std::string metricsJson(const RunInfo& info, const RunMetrics& m);

/// Writes `text` to `path` atomically (temporary file in the same directory, then rename).
/// Returns an empty string on success, else the reason.
std::string writeFileAtomic(const std::string& path, const std::string& text);

/// Prepares an output directory: creates it; refuses a non-empty one unless `force`.
/// Returns an empty string on success, else a one-line reason.
std::string prepareOutputDir(const std::string& dir, bool force);

}  // namespace amfce
