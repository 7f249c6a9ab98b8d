// Shared by the closed-loop tests: fly a scenario in-process and read its log by column name.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce::testing_support {

struct Flight {
  RunMetrics metrics;
  CsvLog log;
  std::map<std::string, int> col;
  double at(std::size_t row, const char* name) const { return log.rows()[row][col.at(name)]; }
};

/// Resolves `scenario` as `amfce run` does, flies it with `controller` and logs at `log_rate`.
inline Flight fly(const std::string& scenario, const std::string& controller = "ndo_nftsm",
                  const std::string& preset = "default", double log_rate = 1000.0,
                  const std::string& engine = "native") {
  SetupRequest req;
  req.scenario = scenario;
  req.preset = preset;
  req.sets = {"simulation.log_rate=" + std::to_string(log_rate)};
  Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  auto ctl = makeController(controller, s.config);
  EXPECT_TRUE(ctl != nullptr) << controller;
  Flight f;
  if (!ctl) return f;
  const PlantParams truth = s.config.truth();
  std::string engine_error;
  auto eng = makeEngine(engine, truth, engine_error);
  EXPECT_TRUE(eng != nullptr) << engine_error;
  if (!eng) return f;
  Simulation sim(s.config, truth, s.scenario.mission, *ctl, std::move(eng));
  sim.setLogSink(&f.log);
  f.metrics = sim.run();
  for (int i = 0; i < kLogColumns; ++i) f.col[logColumns()[i]] = i;
  return f;
}

}  // namespace amfce::testing_support
