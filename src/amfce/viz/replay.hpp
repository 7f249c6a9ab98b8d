// The interactive replay (`amfce view`): one self-contained HTML page holding the libraries,
// the scene's geometry and the logs of one or more runs. The page's template and its
// libraries are bundled into the program at build time (src/amfce/viz/replay/, docs/replay.md);
// this unit only fills in the data. No file access here: the caller reads and writes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "amfce/model/params.hpp"

namespace amfce::viz {

/// One flight to show.
struct ReplayRun {
  std::string name;          // the label in the page (e.g. the run directory's name)
  std::string source;        // the log's path as the user named it, for error messages
  PlantParams params;        // the vehicle and branch flown (the geometry is their MJCF)
  std::string log_csv;       // log.csv text
  std::string metrics_json;  // metrics.json text, or empty
};

struct ReplayOptions {
  double max_rate = 100.0;  // Hz, rows kept per second of flight (every n-th row of a denser log)
  std::string title;        // the page's title (the directory shown)
  std::string made_by;      // the version line of the program that wrote the page
};

/// The page, or empty with `error` set to one line naming the file, the line or column and the
/// rule (a log without the columns the page needs, a field that is not a number, ...).
std::string buildReplayHtml(const std::vector<ReplayRun>& runs, const ReplayOptions& opt, std::string& error);

/// The bundled template (libraries and page script inlined, the data's place marked).
std::string_view replayTemplate();

/// The log columns the page needs (a log written by this program has all of them).
const std::vector<std::string>& replayRequiredColumns();

}  // namespace amfce::viz
