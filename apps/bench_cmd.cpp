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

namespace {

/// One configuration measured: a sensing profile's setup flown by one engine.
struct BenchConfig {
  const Setup* setup;
  std::string engine;
  Sample first_logged, logged, last;
  std::vector<double> wall, rate;  // per repeat (logging off)
  bool all_completed = true;
};

/// Prints one configuration's figures: median steps/s over its repeats, the logging overhead.
void printConfig(const BenchConfig& c, const std::string& scenario, int repeats, bool with_log) {
  const double wall_med = median(c.wall);
  std::printf("bench %s, engine %s: %ld control steps, sim %.2f s, %d repeat%s, status %s\n", scenario.c_str(),
              c.engine.c_str(), c.last.steps, c.last.sim_s, repeats, repeats == 1 ? "" : "s", runStatusName(c.last.status));
  std::printf("  logging off: %12.0f steps/s (median), %8.3f ms per mission (median, min %.3f), real-time x%.0f\n",
              median(c.rate), 1e3 * wall_med, 1e3 * *std::min_element(c.wall.begin(), c.wall.end()),
              wall_med > 0.0 ? c.last.sim_s / wall_med : 0.0);
  if (!with_log) return;
  const Sample& l = c.logged;
  std::printf("  logging on:  %12.0f steps/s (one run),  %8.3f ms per mission, real-time x%.0f\n",
              l.wall_s > 0.0 ? l.steps / l.wall_s : 0.0, 1e3 * l.wall_s, l.wall_s > 0.0 ? l.sim_s / l.wall_s : 0.0);
  auto pct = [&](double w) { return wall_med > 0.0 ? 100.0 * (w / wall_med - 1.0) : 0.0; };
  std::printf("  logging overhead: %+.1f %% of the median (CsvLog rows at simulation.log_rate, in memory); "
              "%+.1f %% in the first logged run of the process (row buffer faulted in)\n",
              pct(l.wall_s), pct(c.first_logged.wall_s));
  std::printf("  formatting the rows as CSV text (CsvLog::text, after the run): %.3f ms\n", 1e3 * l.format_s);
}

/// The ratio of two configurations' speeds, b / a: the median of the ratios of the missions flown
/// side by side in each round (so that the machine's drift cancels), with their range.
void printPairedRatio(const char* what, const BenchConfig& a, const BenchConfig& b) {
  std::vector<double> r;
  for (std::size_t i = 0; i < a.rate.size() && i < b.rate.size(); ++i)
    if (a.rate[i] > 0.0) r.push_back(b.rate[i] / a.rate[i]);
  if (r.empty()) {
    std::printf("  %s steps per second: n/a (no pair of missions with a speed)\n", what);
    return;
  }
  std::printf("  %s steps per second: %.3f (median of %zu side-by-side pairs, range %.3f to %.3f)\n", what, median(r),
              r.size(), *std::min_element(r.begin(), r.end()), *std::max_element(r.begin(), r.end()));
}

}  // namespace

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

  // Every configuration (profile x engine) is warmed up, then the repeats are flown in rounds of
  // one mission of each configuration, so that a shared machine's drift (another job starting,
  // the clock changing) falls on all of them alike; the ratios below pair the missions of a round.
  std::vector<BenchConfig> configs;  // [profile][engine], row-major
  for (const Setup& s : setups)
    for (const std::string& engine : engines) configs.push_back(BenchConfig{&s, engine, {}, {}, {}, {}, {}, true});
  for (BenchConfig& c : configs) {
    (void)flyOnce(*c.setup, c.engine, false);  // warm-up: caches, page faults, lazy library initialisation
    // The first logged run of a process also faults in the row buffer (what one `amfce run`
    // pays); the later one is the steady-state cost of logging.
    if (with_log) c.first_logged = flyOnce(*c.setup, c.engine, true);
  }
  for (int i = 0; i < repeats; ++i)
    for (BenchConfig& c : configs) {
      c.last = flyOnce(*c.setup, c.engine, false);
      c.all_completed = c.all_completed && c.last.status == RunStatus::Completed;
      c.wall.push_back(c.last.wall_s);
      c.rate.push_back(c.last.wall_s > 0.0 ? c.last.steps / c.last.wall_s : 0.0);
    }
  bool ok = true;
  for (BenchConfig& c : configs) {
    if (with_log) {
      c.logged = flyOnce(*c.setup, c.engine, true);  // once, with the CsvLog sink `amfce run` uses
      c.all_completed = c.all_completed && c.logged.status == RunStatus::Completed;
    }
    ok = ok && c.all_completed;
  }
  const std::size_t ne = engines.size();
  for (std::size_t k = 0; k < setups.size(); ++k) {
    std::printf("sensing %s\n", setups[k].config.plant.sensing.profile.c_str());
    for (std::size_t i = 0; i < ne; ++i) printConfig(configs[k * ne + i], req.scenario, repeats, with_log);
  }
  for (std::size_t i = 1; i < ne; ++i)
    printPairedRatio((engines[i] + " / " + engines[0]).c_str(), configs[0], configs[i]);
  for (std::size_t k = 1; k < setups.size(); ++k)
    for (std::size_t i = 0; i < ne; ++i) {
      std::string what = "sensing " + setups[k].config.plant.sensing.profile;
      what += " / " + setups[0].config.plant.sensing.profile + " (engine " + engines[i] + ")";
      printPairedRatio(what.c_str(), configs[i], configs[k * ne + i]);
    }
  std::printf("  (figures compare only between runs on the same machine)\n");
  return ok ? 0 : 1;
}

}  // namespace amfce
