// The simulator's end conditions (not the mission's): the time limit before a step, a non-finite
// engine state after it, then as an observer tilt, ground impact, speed and rate runaway and the
// flight volume (config: simulation.*).
#pragma once

#include <cmath>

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
  bool timeLimit(double t, RunEnd& end) const {
    return t > t_end_ && endRun(end, RunStatus::Failed, "time limit reached before the mission ended");
  }
  /// After the engine's substeps: true (and `end` filled) unless `st` is Ok.
  bool nonFinite(PlantStatus st, const Engine& engine, RunEnd& end) const {
    return st != PlantStatus::Ok && endNonFinite(end, engine);
  }
  /// Tilt beyond simulation.tilt_limit, ground impact faster than impact_speed after having been
  /// airborne (Crashed); speed, body rate or distance from the origin beyond their limits
  /// (Diverged). Inline: Simulation calls it once per control step.
  bool observe(const StepRecord& s, RunEnd& end) override;

 private:
  /// Ends a run with `status` and the reason head + [to_string(*x) + mid] + to_string(t) + " s"
  /// (the bracket only when x is given). Out of line and cold, so that the message building
  /// stays out of the step's code. Returns true.
  [[gnu::cold, gnu::noinline]] static bool endRun(RunEnd& end, RunStatus status, const char* head, const double* x,
                                                  const char* mid, double t);
  [[gnu::cold, gnu::noinline]] static bool endRun(RunEnd& end, RunStatus status, const char* reason);
  [[gnu::cold, gnu::noinline]] static bool endNonFinite(RunEnd& end, const Engine& engine);

  SimulationParams p_;
  double t_end_;
  double cos_tilt_ok_ = 1.0;  // cos of the tilt limit plus a margin
  double ground_z_ = 0.0;     // m, E: a CoM lower than this (z above it) stands on the gear
  bool was_airborne_ = false;
};

inline bool EndConditions::observe(const StepRecord& s, RunEnd& end) {
  const RigidBodyState& truth = s.truth.body;
  const Euler& e1 = s.euler;
  // cos(phi) cos(theta) equals R_zz up to rounding (~1e-13 while R_zz > 1e-3): well inside
  // the margin, the tilt is within the limit without the cosines.
  double tilt = 0.0;  // 0: only "within the limit" matters
  if (!(e1.phi == e1.phi && s.R_EB(2, 2) > 1e-3 && s.R_EB(2, 2) > cos_tilt_ok_ + 1e-6)) {
    const double cos_tilt = clamp(e1.phi == e1.phi ? std::cos(e1.phi) * std::cos(e1.theta) : -1.0, -1.0, 1.0);
    tilt = cos_tilt > cos_tilt_ok_ ? 0.0 : std::acos(cos_tilt);
  }
  const bool on_ground = truth.p_EB_E.z() > ground_z_;
  if (!on_ground) was_airborne_ = true;
  if (tilt > p_.tilt_limit) {
    const double deg = tilt * kDegPerRad;
    return endRun(end, RunStatus::Crashed, "tilt ", &deg, " deg beyond the limit at t = ", s.engine.time());
  }
  if (was_airborne_ && on_ground && truth.v_EB_E.z() > p_.impact_speed) {
    const double vz = truth.v_EB_E.z();
    return endRun(end, RunStatus::Crashed, "ground impact at ", &vz, " m/s at t = ", s.engine.time());
  }
  // A runaway before anything is non-finite: far faster than the vehicle can fly or turn.
  if (const double speed = truth.v_EB_E.norm(); speed > p_.speed_limit)
    return endRun(end, RunStatus::Diverged, "runaway velocity ", &speed, " m/s (simulation.speed_limit) at t = ",
                  s.engine.time());
  if (const double rate = truth.omega_B.norm(); rate > p_.rate_limit)
    return endRun(end, RunStatus::Diverged, "runaway body rate ", &rate, " rad/s (simulation.rate_limit) at t = ",
                  s.engine.time());
  if (truth.p_EB_E.norm() > p_.flight_radius)
    return endRun(end, RunStatus::Diverged, "left the flight volume at t = ", nullptr, "", s.engine.time());
  return false;
}

}  // namespace amfce
