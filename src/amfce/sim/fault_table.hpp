// The fault survival table of `amfce faults`: each fault of a fixed catalogue at a few
// severities, flown by each controller on a scenario (on top of the scenario's own faults).
// No I/O: the rows are returned; apps/cmd_faults.cpp prints and writes them.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {

/// One fault at one severity. `fault` names the row ("rotor_loss", "sensor_bias (attitude)", or
/// "none" for the healthy reference run, which has no spec).
struct FaultCase {
  std::string fault;
  std::string severity;  // e.g. "rotor 1 loses 30 %"
  std::string trigger;   // e.g. "contact + 1 s"
  std::vector<FaultSpec> specs;
  /// s: when the worst errors start to count. With `after_contact`, from the first contact;
  /// otherwise from t = 0. The healthy run counts from the same time as the faults.
  bool from_contact = false;
  double from = 0.0;
};

/// The catalogue for a mission: with a cut, every fault starts 1 s after the first contact (the
/// branch break at 0.5, 1.5 and 3 s after it); without one, the cut faults are left out and the
/// others start at `t_start` (s). First the healthy run ("none").
std::vector<FaultCase> faultCatalogue(bool cuts, double t_start);

struct FaultRow {
  FaultCase fault;
  std::string controller;
  RunMetrics metrics;  // wall_time_s zeroed: rows are deterministic
  /// Worst errors from the fault's start to the end of the run, airborne phases only (take-off
  /// and landing left out, as in RunMetrics), at every control step: attitude (deg, norm of the
  /// wrapped roll, pitch, yaw errors) and position (m). 0 when the fault never started.
  double worst_att_deg = 0.0, worst_pos_m = 0.0;
  double fault_start_s = -1.0;  // s, -1: never started (e.g. no contact)
  bool success = false;  // completed and, when the mission cuts, the branch off (cut or broken)
  bool broken = false;   // the branch broke off (the branch_break fault) rather than being cut through
};

/// Flies one case with one controller: the scenario's truth (cfg.truth()), no other disturbance.
FaultRow flyFaultCase(const Config& cfg, const Scenario& scenario, const FaultCase& fc, const std::string& controller,
                      const ControllerFactory& make, const EngineFactory& engine = {});

/// Every case for every controller on `threads` worker threads; rows in (case, controller) order.
/// `progress` (optional) is called after each flight, by the worker that flew it, one at a time.
/// Throws std::invalid_argument on an unknown controller or threads < 1.
std::vector<FaultRow> runFaultTable(const Config& cfg, const Scenario& scenario, const std::vector<FaultCase>& cases,
                                    const std::vector<std::string>& controllers, const ControllerFactory& make,
                                    int threads, const EngineFactory& engine = {}, const TaskProgressFn& progress = {});

}  // namespace amfce
