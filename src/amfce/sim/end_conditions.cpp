#include "amfce/sim/end_conditions.hpp"

#include <cmath>
#include <string>

namespace amfce {
namespace {

/// Ends a run with `status` and the reason head + [to_string(*x) + mid] + to_string(t) + " s"
/// (the bracket only when x is given). Out of line and cold, so that the message building stays
/// out of the step's code.
[[gnu::cold, gnu::noinline]] bool endRun(RunEnd& end, RunStatus status, const char* head, const double* x,
                                         const char* mid, double t) {
  end.ended = true;
  end.status = status;
  std::string r = head;
  if (x != nullptr) r += std::to_string(*x) + mid;
  end.reason = r + std::to_string(t) + " s";
  return true;
}

[[gnu::cold, gnu::noinline]] bool endRun(RunEnd& end, RunStatus status, const char* reason) {
  end.ended = true;
  end.status = status;
  end.reason = reason;
  return true;
}

[[gnu::cold, gnu::noinline]] bool endNonFinite(RunEnd& end, const char* quantity, double t) {
  end.ended = true;
  end.status = RunStatus::Diverged;
  end.reason = std::string("non-finite ") + quantity + " at t = " + std::to_string(t) + " s";
  return true;
}

}  // namespace

EndConditions::EndConditions(const SimulationParams& p, double t_end) : p_(p), t_end_(t_end) {}

void EndConditions::begin(const Engine& engine) {
  // A larger cos(tilt) is surely within the limit, so acos (which only decides the crash and
  // names the angle) is needed only near or beyond it.
  cos_tilt_ok_ = std::cos(p_.tilt_limit) + 1e-9;
  ground_z_ = -engine.airframe().gear_B[0].z() - 0.02;
  was_airborne_ = false;
}

bool EndConditions::timeLimit(double t, RunEnd& end) const {
  if (t > t_end_) return endRun(end, RunStatus::Failed, "time limit reached before the mission ended");
  return false;
}

bool EndConditions::nonFinite(PlantStatus st, const Engine& engine, RunEnd& end) const {
  if (st != PlantStatus::Ok) return endNonFinite(end, engine.nonFiniteQuantity(), engine.time());
  return false;
}

bool EndConditions::observe(const StepRecord& s, RunEnd& end) {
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
