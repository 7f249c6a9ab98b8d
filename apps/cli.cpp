// amfce: command-line front end (amfce/cli.hpp; the program's main is apps/main.cpp).
// Exit codes: 0 success, 1 mission crashed/diverged/failed, 2 bad input (one line naming the key,
// the value and the rule; nothing written), 3 `render` cannot run on this machine (one line naming
// the missing library or program), 4 the results could not be written (the OS error; the earlier
// set, if any, untouched), 130 / 143 a campaign interrupted by SIGINT / SIGTERM.
#include <CLI/CLI.hpp>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include "amfce/cli.hpp"
#include "bench_cmd.hpp"
#include "commands.hpp"

#include "amfce/io/param_io.hpp"
#include "amfce/io/log_schema.hpp"
#include "amfce/io/results.hpp"
#include "amfce/control/controller_registry.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/segment.hpp"
#ifdef AMFCE_WITH_MUJOCO
#include "amfce/mujoco/mujoco_engine.hpp"
#endif

using namespace amfce;

namespace {

void addSetupOptions(CLI::App* cmd, SetupRequest& req) {
  cmd->add_option("--preset", req.preset, "gain preset: default | paper")->each([&req](const std::string&) {
    req.preset_given = true;
  });
  cmd->add_option("--config", req.config_files, "YAML file overriding parameters (repeatable)");
  cmd->add_option("--set", req.sets, "override one parameter: key.path=value (repeatable)");
  cmd->add_option("--sensing", req.sensing,
                  "what the controller reads: ideal (the truth) | rtk (IMU, RTK-GNSS, heading, ESC, Kalman filter) | "
                  "mocap (IMU, motion capture, ESC, Kalman filter); docs/sensing.md");
  cmd->add_flag("--allow-unsafe-gains", req.allow_unsafe_gains, "run gains that violate the NFTSM conditions");
}

int cmdParams(SetupRequest& req) {
  Setup s;
  const auto errors = resolveSetup(req, s);
  if (!errors.empty()) return printErrors(errors);
  for (const auto& w : s.warnings) std::cerr << w << "\n";
  std::cout << "# amfce parameter tree, preset '" << s.preset << "' (units and sources in comments)\n";
  // Which scenario's parameter changes the tree holds ("": none); `amfce run --config` checks it.
  RunRecord rec;
  rec.scenario = s.scenario_source;
  rec.preset = s.preset;
  std::cout << runRecordYaml(rec);
  std::cout << dumpYaml(s.config);
  return 0;
}

int cmdExportMjcf(SetupRequest& req) {
#ifdef AMFCE_WITH_MUJOCO
  Setup s;
  const auto errors = resolveSetup(req, s);
  if (!errors.empty()) return printErrors(errors);
  for (const auto& w : s.warnings) std::cerr << w << "\n";
  const PlantParams truth = s.config.truth();
  // Compiled once before printing: what is printed is a model MuJoCo accepts.
  std::string error;
  auto engine = makeEngine("mujoco", truth, error);
  if (!engine) return printErrors({error});
  std::cout << static_cast<const mj::MujocoEngine&>(*engine).mjcf();
  return 0;
#else
  (void)req;
  return printErrors({"error: export-mjcf: this build has no MuJoCo (configure with -DAMFCE_WITH_MUJOCO=ON)"});
#endif
}

int cmdList() {
  std::cout << "scenarios:\n";
  for (const auto& n : builtinScenarioNames()) {
    Scenario sc;
    builtinScenario(n, sc);
    std::cout << "  " << n << "  " << sc.description << "\n";
  }
  std::cout << "presets:\n  default  tuned gains (docs/control.md)\n  paper    Table 2 exactly as printed\n";
  std::cout << "controllers:\n";
  for (const auto& n : controllerNames()) std::cout << "  " << n << "  " << findController(n)->description << "\n";
  // The scenario file's segment and fault types, each with its keys (docs/scenarios.md).
  auto keys = [](const auto& fields) {
    std::string k;
    for (const auto& f : fields) k += (k.empty() ? "" : ", ") + f.key;
    return k.empty() ? std::string() : " [" + k + "]";
  };
  std::cout << "segment types:\n";
  for (const auto& n : segmentKindNames()) {
    const SegmentKind& k = *findSegmentKind(n);
    std::cout << "  " << n << "  " << k.summary << keys(k.fields) << "\n";
  }
  std::cout << "fault types:\n";
  for (const auto& n : faultTypeNames()) {
    const FaultKind& k = *findFaultKind(n);
    std::cout << "  " << n << "  " << k.summary << keys(k.fields) << "\n";
  }
  return 0;
}

struct RunOptions {
  std::string controller = "ndo_nftsm";
  std::string engine = "native";
  bool controller_given = false, engine_given = false, seed_given = false;  // on the command line
  std::string out;
  bool out_given = false;  // --out was on the command line (an empty value is then an error)
  std::string seed_text = "0";
  std::uint64_t seed = 0;
  double log_rate = 0.0;
  bool log_rate_given = false;  // --log-rate was on the command line
  bool force = false;
  bool quiet = false;
};

}  // namespace


namespace {

int cmdRun(SetupRequest& req, RunOptions& opt) {
  req.default_scenario = "cut";
  std::vector<std::string> errors;
  if (opt.out_given && opt.out.empty())
    errors.push_back("error: --out: key 'out' = \"\": must name a directory (omit --out for results/SCENARIO)");
  // --log-rate (applied after the parameter tree, checked below under its own name).
  if (opt.log_rate_given && !(opt.log_rate >= 1.0 && opt.log_rate <= 10000.0))
    errors.push_back("error: --log-rate: key 'log_rate' = " + formatNumber(opt.log_rate) + ": must be in [1, 10000] Hz");
  Setup s;
  const auto setup_errors = resolveSetup(req, s);
  // A --config with a run section (a result set's config.yaml) gives the controller, engine and
  // seed the command line does not; its errors name the file and the run key.
  const RunRecord& rec = s.run;
  // "error: --seed: key 'seed' = ..." becomes "error: FILE: key 'run.seed' = ..." for a value from the file.
  auto fromFile = [&rec](std::string e, const std::string& key) {
    const std::size_t at = e.find("key '" + key + "'");
    return at == std::string::npos ? e : "error: " + rec.source + ": key 'run." + key + "'" + e.substr(at + 6 + key.size());
  };
  bool controller_from_file = false, engine_from_file = false, seed_from_file = false;
  if (rec.present) {
    if ((controller_from_file = !opt.controller_given && !rec.controller.empty())) opt.controller = rec.controller;
    if ((engine_from_file = !opt.engine_given && !rec.engine.empty())) opt.engine = rec.engine;
    if ((seed_from_file = !opt.seed_given && !rec.seed.empty())) opt.seed_text = rec.seed;
  }
  // --seed: a whole number in [0, 2^64 - 1]; CLI11 would wrap "-1" and saturate large values.
  if (std::string e = cmd_detail::parseSeed(opt.seed_text, opt.seed); !e.empty())
    errors.push_back(seed_from_file ? fromFile(e, "seed") : e);
  if (std::string e = cmd_detail::checkOneController(opt.controller, "run"); !e.empty())
    errors.push_back(controller_from_file ? fromFile(e, "controller") : e);
  if (const std::string e = checkEngineName(opt.engine); !e.empty())
    errors.push_back(engine_from_file ? fromFile(e, "engine") : e);
  errors.insert(errors.end(), setup_errors.begin(), setup_errors.end());  // after the flags' own
  if (errors.empty() && opt.log_rate_given) {
    // The same rule as simulation.log_rate's (Config::check): at most one row per control step.
    if (opt.log_rate > s.config.controller.rate_inner)
      errors.push_back("error: --log-rate: key 'log_rate' = " + formatNumber(opt.log_rate) + ": must be <= controller.rate_inner (" +
                       formatNumber(s.config.controller.rate_inner) + " Hz): the log writes at most one row per control step");
    s.config.simulation.log_rate = opt.log_rate;
  }
  if (!errors.empty()) return printErrors(errors);
  auto controller = makeController(opt.controller, s.config);
  if (!controller) return printErrors({"error: --controller: key 'controller' = " + opt.controller + ": cannot be made"});
  const std::string dir = opt.out.empty() ? "results/" + s.scenario.name : opt.out;
  namespace fs = std::filesystem;
  const std::string created = firstMissingDir(dir);  // removed again if the run cannot write its results
  OutputLock out_lock;  // held until the results are written: a second writer is refused
  if (const std::string e = prepareOutputDir(dir, opt.force, &out_lock); !e.empty()) return printErrors({"error: --out: " + e});
  auto cleanUp = [&] {  // the directories this run made, if still empty (the lock's file first)
    out_lock.release();
    removeCreatedIfEmpty(dir, created);
  };
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  RunMetrics m;
  try {
    const PlantParams truth = s.config.truth();
    std::string engine_error;
    auto engine = makeEngine(opt.engine, truth, engine_error);
    if (!engine) {
      cleanUp();
      return printErrors({engine_error});
    }
    Simulation sim(s.config, truth, s.scenario.mission, *controller, std::move(engine));
    sim.setSeed(opt.seed);  // the sensors' noise (sensing.profile rtk or mocap)
    // The set is staged beside the directory while the run flies: log.csv streams into it (memory
    // independent of the mission's length), the rest is written at the end, then all of it is
    // published in one rename (io/results.hpp).
    StagedResultSet set;
    bool io_error = false;
    // replay.html (amfce view) shows the earlier flight: named in the set, it is dropped, not kept.
    if (const std::string e = set.begin(dir, created, {"config.yaml", "log.csv", "log.schema.json", "metrics.json", "replay.html"},
                                         &io_error, &out_lock);
        !e.empty())
      return printWriteError(e, io_error);
    CsvFileLog log;
    if (const std::string e = log.open(set.path("log.csv")); !e.empty()) return printWriteError(e, true);
    sim.setLogSink(&log);
    sim.setFaults(s.scenario.faults);  // the scenario file's `faults:` (none: the run is unchanged)
    m = sim.run();
    if (const std::string e = log.close(); !e.empty()) return printWriteError(e, true);

    RunInfo info{s.scenario.name, opt.controller, s.preset, opt.engine, opt.seed, s.config.plant.sensing.profile,
                 buildProvenance()};
    // config.yaml: how the run was made, then the whole tree; `amfce run --config` of it repeats it.
    RunRecord made;
    made.scenario = s.scenario_source;
    made.preset = s.preset;
    made.controller = opt.controller;
    made.engine = opt.engine;
    made.seed = std::to_string(opt.seed);
    // No partial result set: all four files or none.
    if (const std::string e = set.publish(
            {{"config.yaml", "# " + versionLine() + "; how this run was made: `amfce run --config THIS_FILE` repeats it\n" +
                                 runRecordYaml(made) + dumpYaml(s.config)},
             {"log.schema.json", logSchemaJson()},
             {"metrics.json", metricsJson(info, m)}},
            &io_error);
        !e.empty())
      return printWriteError(e, io_error);
  } catch (...) {
    cleanUp();
    throw;
  }
  if (!opt.quiet) {
    std::printf("%-10s %-10s %-8s %-7s %-10s sim %.1f s, wall %.3f s\n", s.scenario.name.c_str(),
                opt.controller.c_str(), s.preset.c_str(), opt.engine.c_str(), runStatusName(m.status), m.sim_time_s,
                m.wall_time_s);
    if (!m.reason.empty()) std::printf("  reason: %s\n", m.reason.c_str());
    std::printf("  %-12s %10s %10s %11s %11s\n", "phase", "pos rms m", "pos max m", "att rms deg", "att max deg");
    auto line = [](const char* n, const PhaseMetrics& p) {
      std::printf("  %-12s %10.4f %10.4f %11.3f %11.3f\n", n, p.pos_rms_m, p.pos_max_m, p.att_rms_deg, p.att_max_deg);
    };
    // Phases that did not happen are left out (hover and circle have no cutting or recovery).
    line("overall", m.overall);
    if (m.free_flight.samples > 0) line("free_flight", m.free_flight);
    if (m.cutting.samples > 0) line("cutting", m.cutting);
    if (m.recovery.samples > 0) line("recovery", m.recovery);
    if (m.cut.t_contact_s >= 0.0) {
      char release[96], recovery[96];
      if (m.cut.completed)
        std::snprintf(release, sizeof release, "release %.2f s (%.2f s)", m.cut.t_release_s, m.cut.duration_s);
      else
        std::snprintf(release, sizeof release, "no release");
      if (m.recovered)
        std::snprintf(recovery, sizeof recovery, "recovery %.2f s (band %.1f cm)", m.recovery_time_s,
                      100.0 * m.recovery_band_m);
      else
        std::snprintf(recovery, sizeof recovery, "not recovered%s", m.cut.completed ? " (outside the band when the window closed)" : "");
      std::printf("  cut: %s, contact %.2f s, %s, roll/pitch dev %.3f deg, yaw dev %.3f deg, pos dev %.4f m, %s\n",
                  m.cut.completed ? "through" : "NOT through", m.cut.t_contact_s, release, m.cut.max_roll_pitch_dev_deg,
                  m.cut.max_yaw_dev_deg, m.cut.max_pos_dev_m, recovery);
    }
    const DetectionMetrics& d = m.detection;
    if (d.true_contacts > 0 || d.contacts > 0) {
      auto ms = [](double x) { return x >= 0.0 ? std::to_string(static_cast<int>(std::lround(1e3 * x))) + " ms" : std::string("none"); };
      std::printf("  detection: contact %s, release %s after the truth, %d false contacts, %d false releases\n",
                  ms(d.contact_delay_s).c_str(), ms(d.release_delay_s).c_str(), d.false_contacts, d.false_releases);
    }
    if (m.cut.t_contact_s >= 0.0)
      std::printf("  saturation %.2f %%, peak rotor speed while cutting %.1f %% of its limit, results in %s/\n",
                  100.0 * m.saturation_fraction, 100.0 * m.cut.max_rotor_speed_ratio, dir.c_str());
    else
      std::printf("  saturation %.2f %%, results in %s/\n", 100.0 * m.saturation_fraction, dir.c_str());
  }
  return m.status == RunStatus::Completed ? 0 : 1;
}

}  // namespace

int amfce::cliMain(int argc, char** argv) {
  CLI::App app{"amfce: simulator and controllers of the aerial manipulator with front cutting effector"};
  app.set_version_flag("--version", versionLine());
  app.require_subcommand(1);
  SetupRequest params_req, run_req;
  RunOptions run_opt;

  CLI::App* params = app.add_subcommand("params", "print the fully resolved parameter tree as YAML");
  addSetupOptions(params, params_req);
  params->add_option("--scenario", params_req.scenario, "include a scenario's parameter changes");

  app.add_subcommand("list", "name the scenarios, presets and controllers");

  std::string schema_format = "markdown";
  CLI::App* schema = app.add_subcommand("log-schema", "print the columns of log.csv: units, frames, meanings, enum values");
  schema->add_option("--format", schema_format, "markdown (docs/log.md) | json (log.schema.json, written beside every log)")
      ->check(CLI::IsMember({"markdown", "json"}));

  SetupRequest mjcf_req;
  CLI::App* mjcf = app.add_subcommand("export-mjcf", "print the MuJoCo model (MJCF) of the parameter tree");
  addSetupOptions(mjcf, mjcf_req);
  mjcf->add_option("--scenario", mjcf_req.scenario, "include a scenario's parameter changes (its true plant)");

  CLI::App* run =
      app.add_subcommand("run", "fly a mission and write log.csv (and log.schema.json), metrics.json, config.yaml");
  run->add_option("scenario", run_req.scenario, "built-in scenario (hover, circle, cut) or a YAML file");
  addSetupOptions(run, run_req);
  run->add_option("--controller,--controllers", run_opt.controller, "controller (amfce list); one")->each([&run_opt](const std::string&) {
    run_opt.controller_given = true;
  });
  run->add_option("--engine", run_opt.engine, "physics engine: native (default) | mujoco (docs/engines.md)")
      ->each([&run_opt](const std::string&) { run_opt.engine_given = true; });
  run->add_option("--seed", run_opt.seed_text, "random seed, a whole number >= 0 (recorded; noise sources use it)")
      ->each([&run_opt](const std::string&) { run_opt.seed_given = true; });
  CLI::Option* out_opt = run->add_option("--out", run_opt.out, "output directory (default results/SCENARIO)");
  run->add_option("--log-rate", run_opt.log_rate, "log rows per second, 1 .. the control rate (default 100)")
      ->each([&run_opt](const std::string&) { run_opt.log_rate_given = true; });
  run->add_flag("--force", run_opt.force, "overwrite a non-empty output directory");
  run->add_flag("--quiet", run_opt.quiet, "no summary table");
  FromCampaignOptions fc_opt;
  CLI::Option* fc_dir = run->add_option("--from-campaign", fc_opt.dir,
                                        "fly one run of a Monte Carlo campaign (its directory) with its draw; with --index");
  CLI::Option* fc_index = run->add_option("--index", fc_opt.index, "the run index K of --from-campaign");

  SetupRequest mc_req, cmp_req;
  MonteCarloOptions mc_opt;
  CompareOptions cmp_opt;
  CLI::App* mc = app.add_subcommand("montecarlo", "robustness campaign: sampled uncertainty, wind, noise");
  mc->add_option("scenario", mc_req.scenario, "built-in scenario or YAML file (default cut)");
  addSetupOptions(mc, mc_req);
  mc->add_option("--runs", mc_opt.runs, "number of runs (1..1000000)")->required();
  CLI::Option* mc_threads = mc->add_option("--threads", mc_opt.threads, "worker threads (default: all cores)");
  mc->add_option("--seed", mc_opt.seed_text, "campaign seed (default 0)");
  mc->add_option("--controller,--controllers", mc_opt.controller, "controller (amfce list); one per campaign");
  mc->add_option("--engine", mc_opt.engine, "physics engine: native (default) | mujoco");
  CLI::Option* mc_out = mc->add_option("--out", mc_opt.out, "output directory");
  mc->add_flag("--force", mc_opt.force, "overwrite a non-empty output directory");
  mc->add_flag("--quiet", mc_opt.quiet, "no progress line and no table");
  mc->add_option("--ranges", mc_opt.range_files, "YAML file overriding the sampling ranges (repeatable)");
  mc->add_option("--range", mc_opt.range_sets, "one sampling range: key=value (repeatable)");
  mc->add_option("--shard", mc_opt.shard, "I/N: fly only the runs k with k % N == I (0 <= I < N), merged with amfce merge");
  mc->add_flag("--resume", mc_opt.resume, "continue the campaign at --out: fly only the runs it lacks");
  mc->add_flag("--slurm", mc_opt.slurm, "write a Slurm job array (one task per shard) and a merge job into --out, submit them");
  CLI::Option* mc_shards = mc->add_option("--shards", mc_opt.shards, "number of shards (array tasks) of --slurm");
  mc->add_option("--slurm-arg", mc_opt.slurm_args, "an sbatch option for both jobs, e.g. --slurm-arg=--time=1:00:00 (repeatable)");

  std::string status_dir;
  CLI::App* campaign = app.add_subcommand("campaign", "a campaign's state");
  CLI::App* campaign_status = campaign->add_subcommand("status", "finished, running, failed shards of a --slurm campaign or sweep");
  campaign_status->add_option("dir", status_dir, "the campaign directory (--out of montecarlo --slurm or sweep --slurm)")->required();
  campaign->require_subcommand(1);

  SetupRequest sw_req;
  MonteCarloOptions sw_opt;
  std::vector<std::string> sw_grid;
  CLI::App* sw = app.add_subcommand("sweep", "a Monte Carlo campaign at every point of a parameter grid, and their table");
  sw->add_option("scenario", sw_req.scenario, "built-in scenario or YAML file (default cut)");
  addSetupOptions(sw, sw_req);
  sw->add_option("--grid", sw_grid, "KEY=V1,V2,...: a parameter key (as --set) and its values (repeatable: the product)");
  sw->add_option("--runs", sw_opt.runs, "runs per grid point (1..1000000)")->required();
  CLI::Option* sw_threads = sw->add_option("--threads", sw_opt.threads, "worker threads (default: all cores)");
  sw->add_option("--seed", sw_opt.seed_text, "campaign seed of every point (default 0): the same draws at each point");
  sw->add_option("--controller,--controllers", sw_opt.controller, "controller (amfce list); one per sweep");
  sw->add_option("--engine", sw_opt.engine, "physics engine: native (default) | mujoco");
  CLI::Option* sw_out = sw->add_option("--out", sw_opt.out, "output directory (default results/sweep_SCENARIO_CONTROLLER)");
  sw->add_flag("--force", sw_opt.force, "fly every point anew into a non-empty output directory");
  sw->add_flag("--resume", sw_opt.resume, "continue a stopped sweep (points already flown are kept)");
  sw->add_flag("--quiet", sw_opt.quiet, "no table");
  sw->add_option("--ranges", sw_opt.range_files, "YAML file overriding the sampling ranges (repeatable)");
  sw->add_option("--range", sw_opt.range_sets, "one sampling range: key=value (repeatable)");
  sw->add_option("--shard", sw_opt.shard, "I/N: fly only the runs k with k % N == I of every point, merged with amfce merge");
  sw->add_flag("--slurm", sw_opt.slurm, "write a Slurm job array (one task per shard of the sweep) and a merge job into --out, submit them");
  CLI::Option* sw_shards = sw->add_option("--shards", sw_opt.shards, "number of shards (array tasks) of --slurm");
  sw->add_option("--slurm-arg", sw_opt.slurm_args, "an sbatch option for both jobs, e.g. --slurm-arg=--time=1:00:00 (repeatable)");

  MergeOptions merge_opt;
  CLI::App* merge = app.add_subcommand("merge", "combine the shards of a campaign into the result one process gives");
  merge->add_option("out", merge_opt.out, "output directory")->required();
  merge->add_option("dirs", merge_opt.dirs, "the shards' directories (of one campaign, or of one sweep)")->required();
  merge->add_flag("--force", merge_opt.force, "overwrite a non-empty output directory");
  merge->add_flag("--quiet", merge_opt.quiet, "no summary line");

  CLI::App* cmp = app.add_subcommand("compare", "every controller on identical disturbances");
  cmp->add_option("scenario", cmp_req.scenario, "built-in scenario or YAML file (default cut)");
  addSetupOptions(cmp, cmp_req);
  cmp->add_option("--controller,--controllers", cmp_opt.controllers, "comma-separated controllers (default: all)")
      ->delimiter(',');
  cmp->add_option("--engine", cmp_opt.engine, "physics engine: native (default) | mujoco");
  cmp->add_option("--seed", cmp_opt.seed_text, "seed of the sampled truth, gust and noise (default 0)");
  CLI::Option* cmp_out = cmp->add_option("--out", cmp_opt.out, "output directory");
  cmp->add_flag("--force", cmp_opt.force, "overwrite a non-empty output directory");
  cmp->add_flag("--nominal", cmp_opt.nominal, "no sampled perturbation, wind or noise");
  cmp->add_flag("--quiet", cmp_opt.quiet, "no table");
  cmp->add_flag("--logs", cmp_opt.logs, "also each controller's log (log_NAME.csv, metrics_NAME.json) and truth.yaml, for amfce view");
  cmp->add_option("--ranges", cmp_opt.range_files, "YAML file overriding the sampling ranges (repeatable)");
  cmp->add_option("--range", cmp_opt.range_sets, "one sampling range: key=value (repeatable)");

  SetupRequest render_req;
  RenderOptions render_opt;
  CLI::App* render = app.add_subcommand("render", "fly a mission and render it offscreen: PNG frames and an MP4");
  render->add_option("scenario", render_req.scenario, "built-in scenario or YAML file (default cut)");
  addSetupOptions(render, render_req);
  CLI::Option* render_out = render->add_option("--out", render_opt.out, "output directory (required)");
  render->add_option("--engine", render_opt.engine, "physics engine: native (default) | mujoco");
  render->add_option("--controller,--controllers", render_opt.controller, "controller (amfce list); one");
  render->add_option("--fps", render_opt.fps, "frames per second of flight (default 30)");
  render->add_option("--width", render_opt.width, "frame width in pixels, even (default 960)");
  render->add_option("--height", render_opt.height, "frame height in pixels, even (default 540)");
  render->add_option("--from", render_opt.from, "first frame time, s (default 0)");
  CLI::Option* render_to = render->add_option("--to", render_opt.to, "last frame time, s; the flight stops there");
  render->add_flag("--no-video", render_opt.no_video, "PNG frames only (no ffmpeg needed)");
  render->add_option("--camera", render_opt.camera, "the frames' view: vehicle (default) | saw (close-up of blade and kerf)");
  render->add_option("--strip", render_opt.strip, "also write a PNG strip: approach, contact, cutting, release");
  render->add_flag("--force", render_opt.force, "overwrite a non-empty output directory");
  render->add_flag("--quiet", render_opt.quiet, "no summary");

  SetupRequest flt_req;
  FaultsOptions flt_opt;
  CLI::App* flt = app.add_subcommand("faults", "survival table: each fault at a few severities for each controller");
  flt->add_option("scenario", flt_req.scenario, "built-in scenario or YAML file (default cut)");
  addSetupOptions(flt, flt_req);
  flt->add_option("--controller,--controllers", flt_opt.controllers, "comma-separated controllers (default: all)")
      ->delimiter(',');
  flt->add_option("--engine", flt_opt.engine, "physics engine: native (default) | mujoco");
  CLI::Option* flt_threads = flt->add_option("--threads", flt_opt.threads, "worker threads (default: all cores)");
  CLI::Option* flt_out = flt->add_option("--out", flt_opt.out, "output directory (default results/faults_SCENARIO)");
  flt->add_flag("--force", flt_opt.force, "overwrite a non-empty output directory");
  flt->add_flag("--quiet", flt_opt.quiet, "no table");

  ViewOptions view_opt;
  CLI::App* view = app.add_subcommand("view", "write DIR/replay.html: the flight(s) in DIR in 3-D with plots, in a browser");
  view->add_option("dir", view_opt.dir, "a run's directory (amfce run --out), or a directory of run directories")->required();
  view->add_option("--out", view_opt.out, "the page to write (default DIR/replay.html)");
  view->add_option("--max-rate", view_opt.max_rate, "log rows per second of flight kept in the page (default 100)");
  view->add_flag("--quiet", view_opt.quiet, "no summary line");

  std::string bench_scenario = "cut";
  int bench_repeats = 20;
  bool bench_no_log = false;
  CLI::App* bench = app.add_subcommand("bench", "steps per second and real-time factor of the closed loop");
  bench->add_option("scenario", bench_scenario, "built-in scenario or YAML file (default cut)");
  bench->add_option("--repeats", bench_repeats, "missions per measurement (default 20)")->check(CLI::Range(1, 100000));
  bench->add_flag("--no-log", bench_no_log, "skip the logging-overhead measurement");
  std::vector<std::string> bench_engines{"native"};
  bench->add_option("--engines", bench_engines, "comma-separated engines to measure (default native)")->delimiter(',');
  std::vector<std::string> bench_sensing;
  bench->add_option("--sensing", bench_sensing, "comma-separated sensing profiles to measure (default: the scenario's)")
      ->delimiter(',');

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion&) {
    std::cout << app.version() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: command line: " << e.what() << "\n";
    return 2;
  }
  try {
    if (params->parsed()) return cmdParams(params_req);
    if (app.got_subcommand("list")) return cmdList();
    if (schema->parsed()) {
      std::cout << (schema_format == "json" ? logSchemaJson() : logSchemaMarkdown());
      return 0;
    }
    if (mjcf->parsed()) return cmdExportMjcf(mjcf_req);
    if (run->parsed() && (fc_dir->count() > 0 || fc_index->count() > 0)) {
      if (fc_dir->count() == 0)
        return printErrors({"error: --index: key 'index' needs --from-campaign DIR (the campaign whose run K to fly)"});
      fc_opt.index_given = fc_index->count() > 0;
      fc_opt.out = run_opt.out;
      fc_opt.out_given = out_opt->count() > 0;
      fc_opt.force = run_opt.force;
      fc_opt.quiet = run_opt.quiet;
      if (!run_req.scenario.empty()) fc_opt.conflicting.push_back("scenario");
      if (run_req.preset_given) fc_opt.conflicting.push_back("preset");
      if (!run_req.config_files.empty()) fc_opt.conflicting.push_back("config");
      if (!run_req.sets.empty()) fc_opt.conflicting.push_back("set");
      if (!run_req.sensing.empty()) fc_opt.conflicting.push_back("sensing");
      if (run_opt.controller_given) fc_opt.conflicting.push_back("controller");
      if (run_opt.engine_given) fc_opt.conflicting.push_back("engine");
      if (run_opt.seed_given) fc_opt.conflicting.push_back("seed");
      if (run_opt.log_rate_given) fc_opt.conflicting.push_back("log_rate");
      return cmdRunFromCampaign(fc_opt);
    }
    if (merge->parsed()) return cmdMerge(merge_opt);
    if (sw->parsed()) {
      sw_opt.threads_given = sw_threads->count() > 0;
      sw_opt.out_given = sw_out->count() > 0;
      sw_opt.shards_given = sw_shards->count() > 0;
      return cmdSweep(sw_req, sw_opt, sw_grid);
    }
    if (campaign_status->parsed()) return cmdCampaignStatus(status_dir);
    if (run->parsed()) {
      run_opt.out_given = out_opt->count() > 0;
      return cmdRun(run_req, run_opt);
    }
    if (mc->parsed()) {
      mc_opt.threads_given = mc_threads->count() > 0;
      mc_opt.out_given = mc_out->count() > 0;
      mc_opt.shards_given = mc_shards->count() > 0;
      return cmdMonteCarlo(mc_req, mc_opt);
    }
    if (cmp->parsed()) {
      cmp_opt.out_given = cmp_out->count() > 0;
      return cmdCompare(cmp_req, cmp_opt);
    }
    if (render->parsed()) {
      render_opt.out_given = render_out->count() > 0;
      render_opt.to_given = render_to->count() > 0;
      return cmdRender(render_req, render_opt);
    }
    if (view->parsed()) return cmdView(view_opt);
    if (flt->parsed()) {
      flt_opt.threads_given = flt_threads->count() > 0;
      flt_opt.out_given = flt_out->count() > 0;
      return cmdFaults(flt_req, flt_opt);
    }
    if (bench->parsed()) return runBenchCommand(bench_scenario, bench_repeats, !bench_no_log, bench_engines, bench_sensing);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 2;
}
