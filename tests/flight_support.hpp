// Shared by the closed-loop tests: fly a scenario in-process and read its log by column name.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/model/airframe.hpp"
#include "amfce/model/allocation.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce::testing_support {

/// Rotor speeds that hold the nominal vehicle at rest, level (the allocator's own inverse).
inline RotorVec trimSpeeds(const Config& cfg) {
  const Airframe a = makeAirframe(cfg.plant);
  const Allocator alloc(a, cfg.controller.gamma, a.saw_tip_B);
  AllocationInput hover;
  hover.F_t = a.mass * cfg.plant.environment.gravity;
  return alloc.allocate(hover, AllocationMode::FreeFlight).w_cmd;
}

struct Flight {
  RunMetrics metrics;
  CsvLog log;
  std::map<std::string, int> col;
  double at(std::size_t row, const char* name) const { return log.rows()[row][col.at(name)]; }
};

/// Resolves `scenario` as `amfce run` does (with the `--set` overrides `sets`), flies it with
/// `controller` on `engine` and logs at `log_rate`.
inline Flight fly(const std::string& scenario, const std::string& controller = "ndo_nftsm",
                  const std::string& preset = "default", double log_rate = 1000.0,
                  const std::string& engine = "native", const std::vector<std::string>& sets = {}) {
  SetupRequest req;
  req.scenario = scenario;
  req.preset = preset;
  req.sets = {"simulation.log_rate=" + std::to_string(log_rate)};
  req.sets.insert(req.sets.end(), sets.begin(), sets.end());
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

/// One reference step of the hover mission (0.5 m in x, y, z or 30 deg in yaw) and how the
/// flight answered it: over the 5.9 s the step is held, the overshoot as a share of the step;
/// from 4 s after it, the largest position error (m) and attitude error (rad, largest of roll,
/// pitch and wrapped yaw).
struct StepResponse {
  const char* axis = "";
  double t = 0.0;  // s, when the reference stepped
  double overshoot = 0.0, max_pos = 0.0, max_att = 0.0;
};

inline std::vector<StepResponse> hoverSteps(const Flight& f) {
  std::vector<StepResponse> out;
  const auto& rows = f.log.rows();
  struct Axis { const char* v; const char* ref; };
  const Axis axes[] = {{"x", "x_ref"}, {"y", "y_ref"}, {"z", "z_ref"}, {"psi", "psi_ref"}};
  for (std::size_t i = 1; i < rows.size(); ++i) {
    for (const Axis& a : axes) {
      const double r0 = f.at(i - 1, a.ref), r1 = f.at(i, a.ref);
      if (std::fabs(r1 - r0) < 0.2) continue;  // a reference step (0.5 m or 0.52 rad)
      StepResponse s;
      s.axis = a.v;
      s.t = f.at(i, "t");
      const double size = r1 - r0;
      // The step is held 6 s; it must be settled from 4 s on (until just before the next step).
      for (std::size_t j = i; j < rows.size() && f.at(j, "t") < s.t + 5.9; ++j) {
        s.overshoot = std::max(s.overshoot, (f.at(j, a.v) - r1) / size);
        if (f.at(j, "t") < s.t + 4.0) continue;
        const double dp = std::hypot(std::hypot(f.at(j, "x") - f.at(j, "x_ref"), f.at(j, "y") - f.at(j, "y_ref")),
                                     f.at(j, "z") - f.at(j, "z_ref"));
        const double da = std::max({std::fabs(f.at(j, "phi") - f.at(j, "phi_ref")),
                                    std::fabs(f.at(j, "theta") - f.at(j, "theta_ref")),
                                    std::fabs(wrapAngle(f.at(j, "psi") - f.at(j, "psi_ref")))});
        s.max_pos = std::max(s.max_pos, dp);
        s.max_att = std::max(s.max_att, da);
      }
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace amfce::testing_support
