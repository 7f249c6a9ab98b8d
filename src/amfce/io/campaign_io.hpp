// The Monte Carlo campaign's files: runs.csv (one line per run) and summary.json.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/sim/montecarlo.hpp"

namespace amfce {

/// runs.csv: a header and one line per row (numbers in shortest round-trip form, so equal text
/// means equal values).
std::string runsCsv(const std::vector<RunRow>& rows);
/// One run's line of runs.csv (without its line break).
std::string runsCsvRow(const RunRow& row);

/// A campaign's durable record of one run: one line of text, "CHECKSUM COUNTS... CSVROW\n":
/// the FNV-1a 64 checksum (16 hex digits) of the rest of the line, the counts runs.csv does not
/// carry (phase samples, contact counts, flags; the summary needs them) and the run's runs.csv
/// line. runs.records of a campaign directory and runs.partial of a campaign in progress hold
/// one such line per run.
std::string runRecordLine(const RunRow& row);
/// Parses a record line (without its line break) into `row`: empty on success, else why it is
/// not a record (checksum, fields, or its row not reading back to the same runs.csv text).
std::string parseRunRecord(const std::string& line, RunRow& row);

/// The records of a file's text: the leading complete lines that are records, in file order.
/// A line torn by a kill (without its line break, or failing its checksum) ends them: its
/// rows stop there, `valid_bytes` is the length they take (a file appended to again is first cut
/// back to it) and `dropped_lines` counts the lines after them (at most 1 in a file that was
/// only appended to, one write per line).
struct RunRecords {
  std::vector<RunRow> rows;
  std::size_t valid_bytes = 0;
  long dropped_lines = 0;
};
RunRecords parseRunRecords(const std::string& text);

/// What makes two campaign directories parts of one campaign (campaign.yaml), and which part.
struct CampaignInfo {
  // Identity: equal in every shard of a campaign.
  std::string scenario;         // its name
  std::string scenario_source;  // as given (a built-in name or the scenario file's path)
  std::string controller, preset, engine;
  std::uint64_t seed = 0;
  long runs = 0;                // runs of the whole campaign
  long shards = 1;
  bool mission_cuts = false;
  Provenance made_by;           // the build that flew the runs
  std::string config_digest, ranges_digest;  // of config.yaml (after its version line), ranges.yaml
  // This part.
  long shard = 0;               // 0 .. shards-1
  // Informational (never compared).
  int threads = 1;
  double wall_time_s = 0.0;
  std::string host;
  long merged_shards = 0;       // a merged campaign: how many shards it was merged from
};
std::string campaignYaml(const CampaignInfo& c);
/// Parses campaign.yaml's text; empty on success, else the one-line reason (naming the key).
std::string parseCampaignYaml(const std::string& text, CampaignInfo& c);
/// The first identity field in which `a` and `b` differ, as "KEY A_VALUE vs B_VALUE"; empty when
/// they are parts of one campaign.
std::string campaignDifference(const CampaignInfo& a, const CampaignInfo& b);
/// What makes directories shards of one sweep (sweep.yaml), and which shard. Each grid point's
/// campaign (DIR/point_J) carries its own campaign.yaml besides.
struct SweepInfo {
  // Identity: equal in every shard of a sweep.
  std::vector<std::string> grid;  // one "KEY=V1,V2,..." per axis, as the sweep read them
  long points = 0;                // the grid's points (the product of its axes)
  long runs = 0;                  // runs per point
  long shards = 1;
  // This part.
  long shard = 0;
  // Informational (never compared).
  long merged_shards = 0;         // a merged sweep: how many shards it was merged from
};
std::string sweepYaml(const SweepInfo& s);
/// Parses sweep.yaml's text; empty on success, else the one-line reason (naming the key).
std::string parseSweepYaml(const std::string& text, SweepInfo& s);
/// The first identity field in which `a` and `b` differ, as "KEY A_VALUE vs B_VALUE"; empty when
/// they are shards of one sweep.
std::string sweepDifference(const SweepInfo& a, const SweepInfo& b);

/// FNV-1a 64 of `text` as 16 hex digits.
std::string digest64(const std::string& text);
/// `text` without its first line when that is a comment (the version line of config.yaml).
std::string withoutVersionLine(const std::string& text);

/// runs.partial of a campaign in progress: one record line appended per finished run with one
/// write() (O_APPEND), so that a kill -9 at any instant loses at most the runs in flight; synced
/// to the disk (fdatasync) at most once a second and on close, so that a lost node or a power
/// cut loses at most the last second's runs.
class RecordAppender {
 public:
  RecordAppender() = default;
  ~RecordAppender();
  RecordAppender(const RecordAppender&) = delete;
  RecordAppender& operator=(const RecordAppender&) = delete;
  /// Opens (creates) `path` for appending, first cutting it back to `keep_bytes` (what
  /// parseRunRecords found valid: a torn last line goes). Empty on success, else the OS error.
  std::string open(const std::string& path, std::size_t keep_bytes);
  /// Appends one line and syncs it; empty on success, else the OS error.
  std::string append(const std::string& line);
  void close();

 private:
  int fd_ = -1;
  std::string path_;
  std::chrono::steady_clock::time_point last_sync_{};
};

/// summary.json of a result, with the ranges used and the preset named.
std::string summaryJson(const MonteCarloResult& r, const MonteCarloRanges& ranges, const std::string& preset,
                        const Provenance& made_by = {});

/// The sampling ranges from range files (YAML, in order) and then `KEY=VALUE` overrides
/// (`--ranges`, `--range` of montecarlo and compare); the one-line errors, empty on success.
std::vector<std::string> resolveRanges(const std::vector<std::string>& files, const std::vector<std::string>& sets,
                                       MonteCarloRanges& ranges);

}  // namespace amfce
