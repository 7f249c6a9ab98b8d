// The simulator's end conditions (not the mission's): the time limit before a step, a non-finite
// engine state after it, then as an observer tilt, ground impact, speed and rate runaway and the
// flight volume (config: simulation.*).
#pragma once

#include "amfce/model/engine.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

class EndConditions final : public StepObserver {
 public:
  /// `t_end` (s): the time limit, beyond which a step ends the run as Failed.
  EndConditions(const SimulationParams& p, double t_end);

  void begin(const Engine& engine) override;
  /// Before a step at time t (s): true (and `end` filled) beyond the time limit.
  bool timeLimit(double t, RunEnd& end) const;
  /// After the engine's substeps: true (and `end` filled) unless `st` is Ok.
  bool nonFinite(PlantStatus st, const Engine& engine, RunEnd& end) const;
  /// Tilt beyond simulation.tilt_limit, ground impact faster than impact_speed after having been
  /// airborne (Crashed); speed, body rate or distance from the origin beyond their limits (Diverged).
  bool observe(const StepRecord& s, RunEnd& end) override;

 private:
  SimulationParams p_;
  double t_end_;
  double cos_tilt_ok_ = 1.0;  // cos of the tilt limit plus a margin
  double ground_z_ = 0.0;     // m, E: a CoM lower than this (z above it) stands on the gear
  bool was_airborne_ = false;
};

}  // namespace amfce
