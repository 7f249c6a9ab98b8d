#include "amfce/sim/end_conditions.hpp"

#include <string>

namespace amfce {

bool EndConditions::endRun(RunEnd& end, RunStatus status, const char* head, const double* x, const char* mid,
                           double t) {
  end.ended = true;
  end.status = status;
  std::string r = head;
  if (x != nullptr) r += std::to_string(*x) + mid;
  end.reason = r + std::to_string(t) + " s";
  return true;
}

bool EndConditions::endRun(RunEnd& end, RunStatus status, const char* reason) {
  end.ended = true;
  end.status = status;
  end.reason = reason;
  return true;
}

bool EndConditions::endNonFinite(RunEnd& end, const Engine& engine) {
  end.ended = true;
  end.status = RunStatus::Diverged;
  end.reason =
      std::string("non-finite ") + engine.nonFiniteQuantity() + " at t = " + std::to_string(engine.time()) + " s";
  return true;
}

EndConditions::EndConditions(const SimulationParams& p, double t_end) : p_(p), t_end_(t_end) {}

void EndConditions::begin(const Engine& engine) {
  // A larger cos(tilt) is surely within the limit, so acos (which only decides the crash and
  // names the angle) is needed only near or beyond it.
  cos_tilt_ok_ = std::cos(p_.tilt_limit) + 1e-9;
  ground_z_ = -engine.airframe().gear_B[0].z() - 0.02;
  was_airborne_ = false;
}

}  // namespace amfce
