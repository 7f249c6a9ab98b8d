// amfce: command-line front end. Exit codes: 0 success, 1 mission crashed/diverged/failed,
// 2 bad input (one line naming the key, the value and the rule; nothing written).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

using namespace amfce;

namespace {

int printErrors(const std::vector<std::string>& errors) {
  for (const auto& e : errors) std::cerr << e << "\n";
  return 2;
}

void addSetupOptions(CLI::App* cmd, SetupRequest& req) {
  cmd->add_option("--preset", req.preset, "gain preset: default | paper");
  cmd->add_option("--config", req.config_files, "YAML file overriding parameters (repeatable)");
  cmd->add_option("--set", req.sets, "override one parameter: key.path=value (repeatable)");
  cmd->add_flag("--allow-unsafe-gains", req.allow_unsafe_gains, "run gains that violate the NFTSM conditions");
}

int cmdParams(SetupRequest& req) {
  Setup s;
  const auto errors = resolveSetup(req, s);
  if (!errors.empty()) return printErrors(errors);
  for (const auto& w : s.warnings) std::cerr << w << "\n";
  std::cout << "# amfce parameter tree, preset '" << req.preset << "' (units and sources in comments)\n";
  std::cout << dumpYaml(s.config);
  return 0;
}

int cmdList() {
  std::cout << "scenarios:\n";
  for (const auto& n : builtinScenarioNames()) {
    Scenario sc;
    builtinScenario(n, sc);
    std::cout << "  " << n << "  " << sc.description << "\n";
  }
  std::cout << "presets:\n  default  tuned gains (docs/control.md)\n  paper    Table 2 exactly as printed\n";
  std::cout << "controllers:\n  ndo_nftsm  NDO + NFTSM (the paper's, default)\n  nftsm      NFTSM without the observer\n";
  return 0;
}

struct RunOptions {
  std::string controller = "ndo_nftsm";
  std::string out;
  unsigned long seed = 0;
  double log_rate = 0.0;
  bool force = false;
  bool quiet = false;
};

int cmdRun(SetupRequest& req, RunOptions& opt) {
  if (req.scenario.empty()) req.scenario = "cut";
  if (opt.log_rate != 0.0) req.sets.insert(req.sets.begin(), "simulation.log_rate=" + std::to_string(opt.log_rate));
  Setup s;
  auto errors = resolveSetup(req, s);
  if (!errors.empty()) return printErrors(errors);
  auto controller = makeController(opt.controller, s.config);
  if (!controller) {
    std::string names;
    for (const auto& n : controllerNames()) names += (names.empty() ? "" : ", ") + n;
    return printErrors({"error: --controller: key 'controller' = " + opt.controller + ": must be one of: " + names});
  }
  const std::string dir = opt.out.empty() ? "results/" + s.scenario.name : opt.out;
  if (const std::string e = prepareOutputDir(dir, opt.force); !e.empty()) return printErrors({"error: --out: " + e});
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  Simulation sim(s.config, s.config.truth(), s.scenario.mission, *controller);
  CsvLog log;
  sim.setLogSink(&log);
  const RunMetrics m = sim.run();

  RunInfo info{s.scenario.name, opt.controller, req.preset, "native", opt.seed};
  namespace fs = std::filesystem;
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"config.yaml", dumpYaml(s.config)},
                                   {"log.csv", log.text()},
                                   {"metrics.json", metricsJson(info, m)}}) {
    if (const std::string e = writeFileAtomic((fs::path(dir) / name).string(), text); !e.empty()) {
      std::cerr << "error: " << e << "\n";
      return 2;
    }
  }
  if (!opt.quiet) {
    std::printf("%-10s %-10s %-8s %-10s sim %.1f s, wall %.3f s\n", s.scenario.name.c_str(), opt.controller.c_str(),
                req.preset.c_str(), runStatusName(m.status), m.sim_time_s, m.wall_time_s);
    if (!m.reason.empty()) std::printf("  reason: %s\n", m.reason.c_str());
    std::printf("  %-12s %10s %10s %11s %11s\n", "phase", "pos rms m", "pos max m", "att rms deg", "att max deg");
    auto line = [](const char* n, const PhaseMetrics& p) {
      std::printf("  %-12s %10.4f %10.4f %11.3f %11.3f\n", n, p.pos_rms_m, p.pos_max_m, p.att_rms_deg, p.att_max_deg);
    };
    line("overall", m.overall);
    line("free_flight", m.free_flight);
    line("cutting", m.cutting);
    line("recovery", m.recovery);
    if (m.cut.t_contact_s >= 0.0)
      std::printf("  cut: %s, contact %.2f s, release %.2f s (%.2f s), roll/pitch dev %.3f deg, yaw dev %.3f deg, "
                  "pos dev %.4f m, recovery %.2f s\n",
                  m.cut.completed ? "through" : "NOT through", m.cut.t_contact_s, m.cut.t_release_s, m.cut.duration_s,
                  m.cut.max_roll_pitch_dev_deg, m.cut.max_yaw_dev_deg, m.cut.max_pos_dev_m, m.recovery_time_s);
    std::printf("  saturation %.2f %%, results in %s/\n", 100.0 * m.saturation_fraction, dir.c_str());
  }
  return m.status == RunStatus::Completed ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"amfce: simulator and controllers of the aerial manipulator with front cutting effector"};
  app.require_subcommand(1);
  SetupRequest params_req, run_req;
  RunOptions run_opt;

  CLI::App* params = app.add_subcommand("params", "print the fully resolved parameter tree as YAML");
  addSetupOptions(params, params_req);
  params->add_option("--scenario", params_req.scenario, "include a scenario's parameter changes");

  app.add_subcommand("list", "name the scenarios, presets and controllers");

  CLI::App* run = app.add_subcommand("run", "fly a mission and write log.csv, metrics.json, config.yaml");
  run->add_option("scenario", run_req.scenario, "built-in scenario (hover, circle, cut) or a YAML file");
  addSetupOptions(run, run_req);
  run->add_option("--controller", run_opt.controller, "ndo_nftsm | nftsm");
  run->add_option("--seed", run_opt.seed, "random seed (recorded; noise sources use it)");
  run->add_option("--out", run_opt.out, "output directory (default results/SCENARIO)");
  run->add_option("--log-rate", run_opt.log_rate, "log rows per second (default 100)");
  run->add_flag("--force", run_opt.force, "overwrite a non-empty output directory");
  run->add_flag("--quiet", run_opt.quiet, "no summary table");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: command line: " << e.what() << "\n";
    return 2;
  }
  try {
    if (params->parsed()) return cmdParams(params_req);
    if (app.got_subcommand("list")) return cmdList();
    if (run->parsed()) return cmdRun(run_req, run_opt);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 2;
}
