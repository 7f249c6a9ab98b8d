// `amfce faults`: the fault survival table (sim/fault_table.hpp) for every controller.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "amfce/core/text.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/sim/fault_table.hpp"
#include "commands.hpp"

namespace amfce {
namespace {

std::string mdText(std::string x) {
  for (char& c : x)
    if (c == '|') c = '/';
  return x;
}

/// "cut", "broken", "no" or "-" (the mission does not cut).
std::string cutText(const FaultRow& r, bool cuts) {
  if (!cuts) return "-";
  if (!r.metrics.cut.completed) return "no";
  return r.broken ? "broken" : "cut";
}

std::string faultsCsv(const std::vector<FaultRow>& rows, bool cuts) {
  std::string s =
      "fault,severity,trigger,controller,status,success,branch,fault_start_s,worst_att_err_deg,worst_pos_err_m,"
      "run_att_max_deg,run_pos_max_m,cut_roll_pitch_dev_deg,cut_pos_dev_m,cut_duration_s,sim_time_s,reason\n";
  for (const FaultRow& r : rows) {
    const RunMetrics& m = r.metrics;
    s += csvText(r.fault.fault) + "," + csvText(r.fault.severity) + "," + csvText(r.fault.trigger) + "," +
         r.controller + "," + runStatusName(m.status) + "," + (r.success ? "1" : "0") + "," + cutText(r, cuts) + "," +
         fixed(r.fault_start_s, 3) + "," + fixed(r.worst_att_deg, 3) + "," + fixed(r.worst_pos_m, 4) + "," +
         fixed(m.overall.att_max_deg, 3) + "," + fixed(m.overall.pos_max_m, 4) + "," +
         fixed(m.cut.max_roll_pitch_dev_deg, 3) + "," + fixed(m.cut.max_pos_dev_m, 4) + "," +
         fixed(m.cut.duration_s, 3) + "," + fixed(m.sim_time_s, 3) + "," + csvText(m.reason) + "\n";
  }
  return s;
}

std::string outcome(const FaultRow& r) {
  std::string s = runStatusName(r.metrics.status);
  if (r.metrics.status != RunStatus::Completed && !r.metrics.reason.empty()) s += " (" + r.metrics.reason + ")";
  return s;
}

std::string faultsMarkdown(const std::string& scenario, const std::string& preset, const std::vector<FaultRow>& rows,
                           const std::vector<std::string>& controllers, bool cuts) {
  std::string s = "# Fault survival: " + scenario + "\n\n";
  s += "Preset `" + preset + "`. One fault per run on top of the scenario's own truth" +
       std::string(cuts ? "; branch: cut = cut through, broken = broke off (branch_break), no = still standing" : "") +
       ". Worst errors from the fault's start (the healthy run: from the same time) to the end of the "
       "run, take-off and landing left out, at every control step: attitude (norm of the roll, pitch "
       "and yaw errors) in deg, position in m.\n\n";
  s += "| fault | severity | trigger | controller | status | branch | worst att (deg) | worst pos (m) |\n";
  s += "|---|---|---|---|---|---|---:|---:|\n";
  for (const FaultRow& r : rows)
    s += "| " + mdText(r.fault.fault) + " | " + mdText(r.fault.severity) + " | " + mdText(r.fault.trigger) + " | " +
         r.controller + " | " + mdText(outcome(r)) + " | " + cutText(r, cuts) + " | " +
         fixed(r.worst_att_deg, 2) + " | " + fixed(r.worst_pos_m, 3) + " |\n";
  // The same rows as a matrix: one line per fault and severity, one column per controller.
  s += "\n## By controller\n\n";
  s += "Each cell: survived (`ok`) or the status, then worst attitude error (deg) / worst position "
       "error (m) from the fault's start" + std::string(cuts ? "; `broken`: the branch broke off, `uncut`: not cut" : "") +
       ".\n\n| fault | severity | trigger |";
  for (const std::string& c : controllers) s += " " + c + " |";
  s += "\n|---|---|---|";
  for (std::size_t k = 0; k < controllers.size(); ++k) s += "---|";
  s += "\n";
  for (std::size_t i = 0; i < rows.size(); i += controllers.size()) {
    const FaultCase& fc = rows[i].fault;
    s += "| " + mdText(fc.fault) + " | " + mdText(fc.severity) + " | " + mdText(fc.trigger) + " |";
    for (std::size_t k = 0; k < controllers.size() && i + k < rows.size(); ++k) {
      const FaultRow& r = rows[i + k];
      std::string cell = r.success ? "ok" : runStatusName(r.metrics.status);
      if (cuts && r.broken) cell += ", broken";
      if (cuts && !r.metrics.cut.completed) cell += ", uncut";
      s += " " + cell + " " + fixed(r.worst_att_deg, 2) + " / " + fixed(r.worst_pos_m, 3) + " |";
    }
    s += "\n";
  }
  s += "\n## Survived (" + std::string(cuts ? "completed and branch off" : "completed") + ") per controller\n\n";
  s += "| controller | survived | of |\n|---|---:|---:|\n";
  for (const std::string& c : controllers) {
    int ok = 0, n = 0;
    for (const FaultRow& r : rows)
      if (r.controller == c && r.fault.fault != "none") {
        ++n;
        ok += r.success ? 1 : 0;
      }
    s += "| " + c + " | " + std::to_string(ok) + " | " + std::to_string(n) + " |\n";
  }
  return s;
}

void printTable(const std::string& scenario, const std::vector<FaultRow>& rows, bool cuts, const std::string& dir) {
  std::printf("faults %s (one fault per run)\n", scenario.c_str());
  std::printf("  %-22s %-44s %-16s %-10s %-9s %-6s %8s %8s\n", "fault", "severity", "trigger", "controller", "status",
              "branch", "att deg", "pos m");
  for (const FaultRow& r : rows) {
    const RunMetrics& m = r.metrics;
    std::printf("  %-22s %-44s %-16s %-10s %-9s %-6s %8.2f %8.3f\n", r.fault.fault.c_str(), r.fault.severity.c_str(),
                r.fault.trigger.c_str(), r.controller.c_str(), runStatusName(m.status), cutText(r, cuts).c_str(),
                r.worst_att_deg, r.worst_pos_m);
  }
  std::printf("  results in %s/\n", dir.c_str());
}

}  // namespace

int cmdFaults(SetupRequest& req, FaultsOptions& opt) {
  namespace fs = std::filesystem;
  req.default_scenario = "cut";
  if (opt.out_given && opt.out.empty())
    return printErrors({"error: --out: key 'out' = \"\": must name a directory (omit --out for results/faults_SCENARIO)"});
  if (opt.threads_given && (opt.threads < 1 || opt.threads > 256))
    return printErrors({"error: --threads: key 'threads' = " + std::to_string(opt.threads) + ": must be in [1, 256]"});
  if (const std::string e = checkEngineName(opt.engine); !e.empty()) return printErrors({e});
  Setup s;
  if (auto errors = resolveSetup(req, s); !errors.empty()) return printErrors(errors);
  std::vector<std::string> names;
  if (const std::string e = cmd_detail::parseControllerList(opt.controllers, "--controller", s.config, names);
      !e.empty())
    return printErrors({e});
  const std::string dir = opt.out.empty() ? "results/faults_" + s.scenario.name : opt.out;
  const std::string created = firstMissingDir(dir);
  OutputLock out_lock;  // held until the results are written: a second writer is refused
  if (const std::string e = prepareOutputDir(dir, opt.force, &out_lock); !e.empty()) return printErrors({"error: --out: " + e});
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  const bool cuts = missionCuts(s.config, s.scenario.mission);
  const double t_start = 0.5 * expectedMissionDuration(s.config, s.scenario.mission);
  const std::vector<FaultCase> cases = faultCatalogue(cuts, t_start);
  const int threads = opt.threads_given ? static_cast<int>(opt.threads)
                                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ProgressLine line("faults " + s.scenario.name, "flights", opt.quiet);
  const std::vector<FaultRow> rows = runFaultTable(s.config, s.scenario, cases, names, makeController, threads,
                                                     engineFactory(opt.engine),
                                                     [&line](long done, long total) { line.update(done, total); });
  line.finish();

  const std::string title = s.scenario.name + (opt.engine == "native" ? "" : ", engine " + opt.engine);
  const std::vector<std::pair<std::string, std::string>> files{
      {"faults.csv", faultsCsv(rows, cuts)},
      {"faults.md", faultsMarkdown(title, req.preset, rows, names, cuts) + "\nMade by " + versionLine() + ".\n"},
      {"config.yaml", "# " + versionLine() + "\n" + dumpYaml(s.config)}};
  // All files or none.
  bool io_error = false;
  if (const std::string e = writeResultSet(dir, files, created, &io_error, &out_lock); !e.empty()) return printWriteError(e, io_error);
  if (!opt.quiet) printTable(s.scenario.name, rows, cuts, dir);
  return 0;
}

}  // namespace amfce
