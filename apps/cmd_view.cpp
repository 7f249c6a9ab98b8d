// `amfce view DIR`: the interactive replay of a run directory (or of the run directories in it)
// as one self-contained HTML page, DIR/replay.html.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include <yaml-cpp/yaml.h>

#include "commands.hpp"

#include "amfce/core/text.hpp"
#include "amfce/io/results.hpp"

#if AMFCE_WITH_MUJOCO
#include "amfce/viz/replay.hpp"
#endif

namespace amfce {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxRuns = 16;  // a page of more is too large to load (and to compare by eye)

using cmd_detail::readTextFile;

/// One flight's files: its log, its metrics (optional) and the parameter tree it flew.
struct RunFiles {
  std::string name;
  fs::path log, metrics, params;
};

/// A run's directory: log.csv, metrics.json, config.yaml.
RunFiles runDir(const fs::path& d, const std::string& name) {
  return {name, d / "log.csv", d / "metrics.json", d / "config.yaml"};
}

/// The flights to show: DIR's own log.csv; else a compare's logs (`amfce compare --logs`:
/// log_NAME.csv in compare.csv's order, the truth they flew in truth.yaml); else the directories
/// in DIR (and one level further, as runs/K) that hold a log.csv, sorted by their path.
std::vector<RunFiles> findRuns(const fs::path& dir) {
  std::error_code ec;
  const std::string own = fs::absolute(dir).lexically_normal().filename().string();
  if (fs::is_regular_file(dir / "log.csv", ec)) return {runDir(dir, own.empty() ? "run" : own)};
  std::vector<RunFiles> out;
  std::string compare;
  if (fs::is_regular_file(dir / "compare.csv", ec) && readTextFile(dir / "compare.csv", compare)) {
    bool header = true;
    for (std::size_t pos = 0; pos < compare.size();) {
      std::size_t e = compare.find('\n', pos);
      if (e == std::string::npos) e = compare.size();
      const std::string line = compare.substr(pos, e - pos);
      pos = e + 1;
      if (header || line.empty()) {
        header = false;
        continue;
      }
      const std::string name = line.substr(0, line.find(','));
      if (fs::is_regular_file(dir / ("log_" + name + ".csv"), ec))
        out.push_back({name, dir / ("log_" + name + ".csv"), dir / ("metrics_" + name + ".json"), dir / "truth.yaml"});
    }
    if (!out.empty()) return out;
  }
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_directory(ec)) continue;
    if (fs::is_regular_file(e.path() / "log.csv", ec)) {
      out.push_back(runDir(e.path(), fs::relative(e.path(), dir).string()));
      continue;
    }
    for (const auto& f : fs::directory_iterator(e.path(), ec))
      if (f.is_directory(ec) && fs::is_regular_file(f.path() / "log.csv", ec))
        out.push_back(runDir(f.path(), fs::relative(f.path(), dir).string()));
  }
  std::sort(out.begin(), out.end(), [](const RunFiles& a, const RunFiles& b) { return a.name < b.name; });
  return out;
}

}  // namespace

int cmdView(const ViewOptions& opt) {
#if !AMFCE_WITH_MUJOCO
  (void)opt;
  std::cerr << "error: view: this build has no MuJoCo (AMFCE_WITH_MUJOCO=OFF): the replay's geometry is its model\n";
  return 3;
#else
  std::vector<std::string> errors;
  const fs::path dir(opt.dir);
  std::error_code ec;
  if (opt.dir.empty() || !fs::is_directory(dir, ec)) {
    return printErrors({"error: view: DIR = \"" + opt.dir + "\": must be a directory (a run's --out, or a directory of runs)"});
  }
  const fs::path out = opt.out.empty() ? dir / "replay.html" : fs::path(opt.out);
  if (out.extension() != ".html")
    errors.push_back("error: --out: key 'out' = " + out.string() + ": must name a .html file");
  else if (fs::is_directory(out, ec))
    errors.push_back("error: --out: key 'out' = " + out.string() + ": is a directory");
  else if (!fs::is_directory(out.parent_path().empty() ? fs::path(".") : out.parent_path(), ec))
    errors.push_back("error: --out: key 'out' = " + out.string() + ": directory " + out.parent_path().string() +
                     " does not exist");
  if (!(opt.max_rate >= 1.0 && opt.max_rate <= 10000.0))
    errors.push_back("error: --max-rate: key 'max_rate' = " + formatNumber(opt.max_rate) + ": must be in [1, 10000] Hz");
  if (!errors.empty()) return printErrors(errors);

  const std::vector<RunFiles> found = findRuns(dir);
  if (found.empty())
    return printErrors({"error: view: DIR = " + dir.string() +
                        ": holds no log.csv, nor does a directory in it (write one with amfce run --out DIR, or "
                        "amfce compare --logs)"});
  if (found.size() > kMaxRuns)
    return printErrors({"error: view: DIR = " + dir.string() + ": holds " + std::to_string(found.size()) +
                        " runs with a log.csv: at most " + std::to_string(kMaxRuns) + " fit one page"});

  std::vector<viz::ReplayRun> runs;
  for (const RunFiles& f : found) {
    viz::ReplayRun r;
    r.name = f.name;
    r.source = f.log.string();
    if (!readTextFile(f.log, r.log_csv)) return printErrors({"error: view: " + r.source + ": cannot be read"});
    // The vehicle and branch flown: the run's config.yaml (what `amfce run --config` repeats), or
    // a compare's truth.yaml.
    if (!fs::is_regular_file(f.params, ec))
      return printErrors({"error: view: " + f.params.string() +
                          ": is missing: the replay draws the vehicle and branch of the run's parameters"});
    SetupRequest req;
    req.config_files = {f.params.string()};
    Setup s;
    if (auto e = resolveSetup(req, s); !e.empty()) return printErrors(e);
    r.params = s.config.truth();
    if (fs::is_regular_file(f.metrics, ec)) {
      if (!readTextFile(f.metrics, r.metrics_json)) return printErrors({"error: view: " + f.metrics.string() + ": cannot be read"});
      try {
        const YAML::Node n = YAML::Load(r.metrics_json);
        if (!n.IsMap()) throw YAML::Exception(YAML::Mark::null_mark(), "not an object");
      } catch (const YAML::Exception&) {
        return printErrors({"error: view: " + f.metrics.string() + ": is not a JSON object (amfce's metrics.json)"});
      }
    }
    runs.push_back(std::move(r));
  }

  viz::ReplayOptions ro;
  ro.max_rate = opt.max_rate;
  ro.title = dir.string();
  ro.made_by = "Written by " + versionLine();
  std::string error;
  const std::string html = viz::buildReplayHtml(runs, ro, error);
  if (!error.empty()) return printErrors({error});
  if (const std::string e = writeFileAtomic(out.string(), html); !e.empty()) return printWriteError(e, true);
  if (!opt.quiet)
    std::printf("replay of %zu run%s in %s (%.1f MB): open it in a browser\n", runs.size(), runs.size() == 1 ? "" : "s",
                out.string().c_str(), static_cast<double>(html.size()) / 1e6);
  return 0;
#endif
}

}  // namespace amfce
