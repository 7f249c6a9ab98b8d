// `amfce compare`: every controller on the identical scenario (truth, gust and noise of one draw).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "amfce/core/text.hpp"
#include "amfce/io/campaign_io.hpp"
#include "amfce/io/log_schema.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "commands.hpp"

namespace amfce {
namespace {

std::string num(double x, int digits = 9) {
  if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, digits);
  return std::string(buf, res.ptr);
}

std::string outcome(const CompareRow& r, bool cuts) {
  std::string s = runStatusName(r.metrics.status);
  if (cuts) s += r.metrics.cut.completed ? ", cut through" : ", not cut through";
  return s;
}

std::string vec(const Vec3& v, int decimals) {
  return "(" + fixed(v.x(), decimals) + ", " + fixed(v.y(), decimals) + ", " + fixed(v.z(), decimals) + ")";
}

std::string compareCsv(const std::vector<CompareRow>& rows) {
  std::string s =
      "controller,status,success,cut_through,"
      "ff_pos_rms_m,ff_pos_max_m,ff_att_rms_deg,ff_att_max_deg,"
      "cut_pos_rms_m,cut_pos_max_m,cut_att_rms_deg,cut_att_max_deg,"
      "rec_pos_rms_m,rec_pos_max_m,rec_att_rms_deg,rec_att_max_deg,"
      "all_pos_rms_m,all_pos_max_m,all_att_rms_deg,all_att_max_deg,"
      "effort_rms,saturation_fraction,cut_duration_s,recovery_time_s,cut_roll_pitch_dev_deg,cut_pos_dev_m,cut_rotor_speed_ratio,"
      "sim_time_s,wall_time_s,reason\n";
  for (const CompareRow& r : rows) {
    const RunMetrics& m = r.metrics;
    s += r.controller;
    s += ',';
    s += runStatusName(m.status);
    s += r.success ? ",1," : ",0,";
    s += m.cut.completed ? "1" : "0";
    auto put = [&s](const std::string& x) {
      s += ',';
      s += x;
    };
    for (const PhaseMetrics* p : {&m.free_flight, &m.cutting, &m.recovery, &m.overall}) {
      put(num(p->pos_rms_m));
      put(num(p->pos_max_m));
      put(num(p->att_rms_deg));
      put(num(p->att_max_deg));
    }
    for (double x : {m.effort_rms, m.saturation_fraction, m.cut.duration_s, m.recovery_time_s,
                     m.cut.max_roll_pitch_dev_deg, m.cut.max_pos_dev_m, m.cut.max_rotor_speed_ratio, m.sim_time_s})
      put(num(x));
    put(num(m.wall_time_s, 4));
    put(csvText(m.reason));
    s += '\n';
  }
  return s;
}

std::string truthText(const Config& cfg, const CompareRow& r, bool nominal) {
  const PlantParams& t = r.truth;
  const RunSample& a = r.sample;
  std::string s;
  s += "- mass " + fixed(t.vehicle.mass, 3) + " kg (controller's model " + fixed(cfg.plant.vehicle.mass, 3) +
       "), inertia " + vec(t.vehicle.inertia, 3) + " kg m^2 (model " + vec(cfg.plant.vehicle.inertia, 3) +
       "), CoM offset " + vec(t.vehicle.com_offset, 4) + " m\n";
  if (t.branch.present)
    s += "- branch at " + vec(t.branch.base, 4) + " m (aimed at " + vec(cfg.plant.branch.base, 4) + "), diameter " +
         fixed(100.0 * t.branch.diameter, 2) + " cm (model " + fixed(100.0 * cfg.plant.branch.diameter, 2) +
         "), K " + num(t.branch.wood_constant, 4) + " J/m^3, P_c " + fixed(t.saw.cutting_power, 2) + " W\n";
  s += "- steady wind " + vec(t.environment.wind, 2) + " m/s";
  if (a.gust_speed > 0.0)
    s += "; 1-cos gust " + fixed(a.gust_speed, 2) + " m/s from t = " + fixed(a.gust_start, 2) + " s for " +
         fixed(a.gust_duration, 2) + " s";
  s += "\n- sensor noise (std): position " + fixed(1000.0 * a.position_noise, 2) + " mm, attitude " +
       fixed(a.attitude_noise * kDegPerRad, 3) + " deg, rates " + fixed(a.rate_noise, 4) + " rad/s\n";
  if (nominal) s += "- no sampled perturbation (--nominal)\n";
  return s;
}

std::string compareMarkdown(const std::string& scenario, const std::string& preset, std::uint64_t seed,
                            bool nominal, const Config& cfg, const std::vector<CompareRow>& rows, bool cuts) {
  std::string s = "# Controller comparison: " + scenario + "\n\n";
  s += "Preset `" + preset + "`, seed " + std::to_string(seed) +
       ". Every controller flies the identical truth, gust and sensor noise:\n\n";
  if (!rows.empty()) s += truthText(cfg, rows.front(), nominal);
  s += "\n## Tracking error per phase\n\n";
  s += "| controller | phase | pos rms (mm) | pos max (mm) | att rms (deg) | att max (deg) |\n";
  s += "|---|---|---:|---:|---:|---:|\n";
  for (const CompareRow& r : rows) {
    const RunMetrics& m = r.metrics;
    const std::pair<const char*, const PhaseMetrics*> phases[] = {
        {"free flight", &m.free_flight}, {"cutting", &m.cutting}, {"recovery", &m.recovery}, {"overall", &m.overall}};
    for (const auto& [name, p] : phases) {
      if (p->samples == 0) continue;
      s += "| " + r.controller + " | " + name + " | " + fixed(1000.0 * p->pos_rms_m, 2) + " | " +
           fixed(1000.0 * p->pos_max_m, 2) + " | " + fixed(p->att_rms_deg, 3) + " | " + fixed(p->att_max_deg, 3) +
           " |\n";
    }
  }
  s += "\n## Effort and outcome\n\n";
  s += "| controller | outcome | effort rms | saturation (%) | cut duration (s) | recovery (s) | cut roll/pitch dev (deg) |\n";
  s += "|---|---|---:|---:|---:|---:|---:|\n";
  for (const CompareRow& r : rows) {
    const RunMetrics& m = r.metrics;
    const bool through = m.cut.completed;
    s += "| " + r.controller + " | " + outcome(r, cuts) + " | " + fixed(m.effort_rms, 4) + " | " +
         fixed(100.0 * m.saturation_fraction, 2) + " | " + (through ? fixed(m.cut.duration_s, 2) : "-") + " | " +
         (through ? fixed(m.recovery_time_s, 2) : "-") + " | " +
         (m.cut.t_contact_s >= 0.0 ? fixed(m.cut.max_roll_pitch_dev_deg, 3) : "-") + " |\n";
  }
  bool any_reason = false;
  for (const CompareRow& r : rows) any_reason = any_reason || !r.metrics.reason.empty();
  if (any_reason) {
    s += "\n";
    for (const CompareRow& r : rows)
      if (!r.metrics.reason.empty()) s += "- " + r.controller + ": " + r.metrics.reason + "\n";
  }
  return s;
}

void printTable(const std::string& scenario, std::uint64_t seed, const std::vector<CompareRow>& rows, bool cuts,
                const std::string& dir) {
  std::printf("compare %s, seed %llu (identical truth, gust and noise)\n", scenario.c_str(),
              static_cast<unsigned long long>(seed));
  std::printf("  %-12s %-12s %10s %10s %11s %11s\n", "controller", "phase", "pos rms m", "pos max m", "att rms deg",
              "att max deg");
  for (const CompareRow& r : rows) {
    const RunMetrics& m = r.metrics;
    const std::pair<const char*, const PhaseMetrics*> phases[] = {
        {"free_flight", &m.free_flight}, {"cutting", &m.cutting}, {"recovery", &m.recovery}, {"overall", &m.overall}};
    for (const auto& [name, p] : phases)
      if (p->samples > 0)
        std::printf("  %-12s %-12s %10.4f %10.4f %11.3f %11.3f\n", r.controller.c_str(), name, p->pos_rms_m,
                    p->pos_max_m, p->att_rms_deg, p->att_max_deg);
  }
  std::printf("  %-12s %-28s %8s %7s %8s %8s\n", "controller", "outcome", "effort", "sat %", "cut s", "recov s");
  // "-" for what did not happen: no cut through, no recovery within the band.
  auto seconds = [](bool happened, double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", x);
    return happened ? std::string(b) : std::string("-");
  };
  for (const CompareRow& r : rows) {
    const RunMetrics& m = r.metrics;
    std::printf("  %-12s %-28s %8.4f %7.2f %8s %8s\n", r.controller.c_str(), outcome(r, cuts).c_str(), m.effort_rms,
                100.0 * m.saturation_fraction, seconds(m.cut.completed, m.cut.duration_s).c_str(),
                seconds(m.recovered, m.recovery_time_s).c_str());
  }
  for (const CompareRow& r : rows)
    if (!r.metrics.reason.empty()) std::printf("  %s: %s\n", r.controller.c_str(), r.metrics.reason.c_str());
  std::printf("  results in %s/\n", dir.c_str());
}

}  // namespace

int cmdCompare(SetupRequest& req, CompareOptions& opt) {
  namespace fs = std::filesystem;
  req.default_scenario = "cut";
  std::uint64_t seed = 0;
  if (const std::string e = cmd_detail::parseSeed(opt.seed_text, seed); !e.empty()) return printErrors({e});
  if (opt.out_given && opt.out.empty())
    return printErrors({"error: --out: key 'out' = \"\": must name a directory (omit --out for results/compare_SCENARIO)"});
  MonteCarloRanges ranges;
  if (auto errors = resolveRanges(opt.range_files, opt.range_sets, ranges); !errors.empty())
    return printErrors(errors);
  if (const std::string e = checkEngineName(opt.engine); !e.empty()) return printErrors({e});
  Setup s;
  if (auto errors = resolveSetup(req, s); !errors.empty()) return printErrors(errors);
  std::vector<std::string> names;
  if (const std::string e = cmd_detail::parseControllerList(opt.controllers, "--controllers", s.config, names);
      !e.empty())
    return printErrors({e});
  const std::string dir = opt.out.empty() ? "results/compare_" + s.scenario.name : opt.out;
  const std::string created = firstMissingDir(dir);
  OutputLock out_lock;  // held until the results are written: a second writer is refused
  if (const std::string e = prepareOutputDir(dir, opt.force, &out_lock); !e.empty()) return printErrors({"error: --out: " + e});
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  const double duration = expectedMissionDuration(s.config, s.scenario.mission);
  const RunSample sample = opt.nominal ? nominalSample() : drawSample(ranges, seed, 0, duration);
  const bool cuts = missionCuts(s.config, s.scenario.mission);
  // The set is staged beside the directory while the controllers fly: with --logs each flight's
  // log streams into it as log_CONTROLLER.csv (io/results.hpp), then all of it is published in
  // one rename.
  std::vector<std::string> set_names{"compare.csv", "compare.md", "config.yaml"};
  if (opt.logs) {
    set_names.insert(set_names.end(), {"truth.yaml", "log.schema.json"});
    for (const std::string& n : names) set_names.insert(set_names.end(), {"log_" + n + ".csv", "metrics_" + n + ".json"});
  }
  // An earlier set's logs, metrics and replay page (of other controllers, or of a run with --logs)
  // do not describe this one: named in the set, they are dropped when it is published, not
  // carried over as a user's own files are.
  {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      const bool ours = n == "truth.yaml" || n == "log.schema.json" || n == "replay.html" ||
                        (n.rfind("log_", 0) == 0 && n.size() > 8 && n.compare(n.size() - 4, 4, ".csv") == 0) ||
                        (n.rfind("metrics_", 0) == 0 && n.size() > 13 && n.compare(n.size() - 5, 5, ".json") == 0);
      if (ours && std::find(set_names.begin(), set_names.end(), n) == set_names.end()) set_names.push_back(n);
    }
  }
  StagedResultSet set;
  bool io_error = false;
  if (const std::string e = set.begin(dir, created, set_names, &io_error, &out_lock); !e.empty())
    return printWriteError(e, io_error);
  std::vector<std::unique_ptr<CsvFileLog>> logs;
  std::vector<LogSink*> sinks;
  if (opt.logs)
    for (const std::string& n : names) {
      logs.push_back(std::make_unique<CsvFileLog>());
      if (const std::string e = logs.back()->open(set.path("log_" + n + ".csv")); !e.empty()) return printWriteError(e, true);
      sinks.push_back(logs.back().get());
    }
  ProgressLine line("compare " + s.scenario.name, "controllers", opt.quiet);
  const std::vector<CompareRow> rows = compareControllers(s.config, s.scenario, names, makeController, sample,
                                                          engineFactory(opt.engine),
                                                          [&line](long done, long total) { line.update(done, total); },
                                                          sinks);
  line.finish();
  for (auto& log : logs)
    if (const std::string e = log->close(); !e.empty()) return printWriteError(e, true);

  const std::string title = s.scenario.name + (opt.engine == "native" ? "" : ", engine " + opt.engine);
  std::vector<std::pair<std::string, std::string>> files{
      {"compare.csv", compareCsv(rows)},
      {"compare.md", compareMarkdown(title, req.preset, seed, opt.nominal, s.config, rows, cuts) + "\nMade by " +
                         versionLine() + ".\n"},
      {"config.yaml", "# " + versionLine() + "\n" + dumpYaml(s.config)}};
  if (opt.logs && !rows.empty()) {
    // The flown truth (the same for every controller) as a parameter tree: what `amfce view`
    // draws. Its uncertainty is applied already.
    Config flown = s.config;
    flown.plant = rows.front().truth;
    flown.uncertainty = UncertaintyParams{};
    files.push_back({"truth.yaml", "# " + versionLine() + "; the truth every controller flew (sample of seed " +
                                       std::to_string(seed) + ")\n" + dumpYaml(flown)});
    files.push_back({"log.schema.json", logSchemaJson()});
    for (const CompareRow& r : rows) {
      const RunInfo info{s.scenario.name, r.controller, s.preset, opt.engine, seed, s.config.plant.sensing.profile,
                         buildProvenance()};
      files.push_back({"metrics_" + r.controller + ".json", metricsJson(info, r.metrics)});
    }
  }
  // All files or none.
  if (const std::string e = set.publish(files, &io_error); !e.empty()) return printWriteError(e, io_error);
  if (!opt.quiet) printTable(s.scenario.name, seed, rows, cuts, dir);
  for (const CompareRow& r : rows)
    if (r.metrics.status != RunStatus::Completed) return 1;
  return 0;
}

}  // namespace amfce
