#include "bench_cmd.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {
namespace {

struct Sample {
  double wall_s = 0.0;    // Simulation::run
  double format_s = 0.0;  // CsvLog::text afterwards (logged run only)
  double sim_s = 0.0;
  long steps = 0;
  RunStatus status = RunStatus::Completed;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// One whole mission, fresh controller and simulation (construction is not timed).
Sample flyOnce(const Setup& s, const std::string& engine, bool log) {
  auto controller = makeController("ndo_nftsm", s.config);
  const PlantParams truth = s.config.truth();
  std::string error;
  auto eng = makeEngine(engine, truth, error);  // built (MuJoCo: compiled) before the clock starts
  Simulation sim(s.config, truth, s.scenario.mission, *controller, std::move(eng));
  CsvLog sink;
  if (log) sim.setLogSink(&sink);
  const auto t0 = std::chrono::steady_clock::now();
  const RunMetrics m = sim.run();
  const auto t1 = std::chrono::steady_clock::now();
  Sample r;
  r.wall_s = std::chrono::duration<double>(t1 - t0).count();
  if (log) {
    const std::string text = sink.text();
    r.format_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (text.empty()) r.format_s = -1.0;  // never: keeps the formatting from being optimised away
  }
  r.sim_s = m.sim_time_s;
  r.steps = m.control_steps;
  r.status = m.status;
  return r;
}

}  // namespace

/// One engine's figures: median steps/s over `repeats` missions (and the logging overhead).
static bool benchEngine(const Setup& s, const std::string& scenario, const std::string& engine, int repeats, bool with_log,
                 std::vector<double>& rates) {
  (void)flyOnce(s, engine, false);  // warm-up: caches, page faults, lazy library initialisation
  // The first logged run of a process also faults in the row buffer (what one `amfce run`
  // pays); the later one is the steady-state cost of logging.
  Sample first_logged;
  if (with_log) first_logged = flyOnce(s, engine, true);
  std::vector<double> wall, rate;
  Sample last;
  bool all_completed = true;
  for (int i = 0; i < repeats; ++i) {
    last = flyOnce(s, engine, false);
    all_completed = all_completed && last.status == RunStatus::Completed;
    wall.push_back(last.wall_s);
    rate.push_back(last.wall_s > 0.0 ? last.steps / last.wall_s : 0.0);
  }
  Sample logged;
  if (with_log) {
    logged = flyOnce(s, engine, true);  // once, with the CsvLog sink `amfce run` uses
    all_completed = all_completed && logged.status == RunStatus::Completed;
  }

  const double wall_med = median(wall);
  std::printf("bench %s, engine %s: %ld control steps, sim %.2f s, %d repeat%s, status %s\n", scenario.c_str(),
              engine.c_str(), last.steps, last.sim_s, repeats, repeats == 1 ? "" : "s", runStatusName(last.status));
  std::printf("  logging off: %12.0f steps/s (median), %8.3f ms per mission (median, min %.3f), real-time x%.0f\n",
              median(rate), 1e3 * wall_med, 1e3 * *std::min_element(wall.begin(), wall.end()),
              wall_med > 0.0 ? last.sim_s / wall_med : 0.0);
  if (with_log) {
    std::printf("  logging on:  %12.0f steps/s (one run),  %8.3f ms per mission, real-time x%.0f\n",
                logged.wall_s > 0.0 ? logged.steps / logged.wall_s : 0.0, 1e3 * logged.wall_s,
                logged.wall_s > 0.0 ? logged.sim_s / logged.wall_s : 0.0);
    auto pct = [&](double w) { return wall_med > 0.0 ? 100.0 * (w / wall_med - 1.0) : 0.0; };
    std::printf("  logging overhead: %+.1f %% of the median (CsvLog rows at simulation.log_rate, in memory); "
                "%+.1f %% in the first logged run of the process (row buffer faulted in)\n",
                pct(logged.wall_s), pct(first_logged.wall_s));
    std::printf("  formatting the rows as CSV text (CsvLog::text, after the run): %.3f ms\n", 1e3 * logged.format_s);
  }
  rates.push_back(median(rate));
  return all_completed;
}

int runBenchCommand(const std::string& scenario, int repeats, bool with_log, const std::vector<std::string>& engines,
                    const std::vector<std::string>& sensing) {
  if (repeats < 1) {
    std::cerr << "error: --repeats: key 'repeats' = " << repeats << ": must be >= 1\n";
    return 2;
  }
  if (engines.empty()) {
    std::cerr << "error: --engines: key 'engines' = \"\": must name at least one engine\n";
    return 2;
  }
  for (const auto& e : engines) {
    if (const std::string err = checkEngineName(e, "--engines"); !err.empty()) {
      std::cerr << err << "\n";
      return 2;
    }
  }
  const std::vector<std::string> profiles = sensing.empty() ? std::vector<std::string>{""} : sensing;
  std::vector<Setup> setups(profiles.size());
  SetupRequest req;
  req.scenario = scenario.empty() ? "cut" : scenario;
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    req.sensing = profiles[k];
    const auto errors = resolveSetup(req, setups[k]);
    if (!errors.empty()) {
      for (const auto& e : errors) std::cerr << e << "\n";
      return 2;
    }
  }
  for (const auto& w : setups[0].warnings) std::cerr << w << "\n";

  bool ok = true;
  std::vector<double> rates;  // [profile][engine], row-major
  for (const Setup& s : setups) {
    std::printf("sensing %s\n", s.config.plant.sensing.profile.c_str());
    for (const std::string& engine : engines) ok = benchEngine(s, req.scenario, engine, repeats, with_log, rates) && ok;
  }
  const std::size_t ne = engines.size();
  for (std::size_t i = 1; i < ne; ++i)
    std::printf("  %s / %s steps per second: %.3f\n", engines[i].c_str(), engines[0].c_str(),
                rates[0] > 0.0 ? rates[i] / rates[0] : 0.0);
  for (std::size_t k = 1; k < setups.size(); ++k)
    for (std::size_t i = 0; i < ne; ++i)
      std::printf("  sensing %s / %s steps per second (engine %s): %.3f\n",
                  setups[k].config.plant.sensing.profile.c_str(), setups[0].config.plant.sensing.profile.c_str(),
                  engines[i].c_str(), rates[i] > 0.0 ? rates[k * ne + i] / rates[i] : 0.0);
  std::printf("  (figures compare only between runs on the same machine)\n");
  return ok ? 0 : 1;
}

}  // namespace amfce
