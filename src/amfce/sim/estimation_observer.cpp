#include "amfce/sim/estimation_observer.hpp"

#include <cmath>

namespace amfce {

void EstimationObserver::Acc::add(double p, double v, double a, double w) {
  ++n;
  p2 += p * p;
  v2 += v * v;
  a2 += a * a;
  w2 += w * w;
}

EstimationPhase EstimationObserver::Acc::result() const {
  EstimationPhase r;
  r.samples = n;
  if (n == 0) return r;
  r.pos_rms_m = std::sqrt(p2 / n);
  r.vel_rms_mps = std::sqrt(v2 / n);
  r.att_rms_deg = std::sqrt(a2 / n) * kDegPerRad;
  r.rate_rms_dps = std::sqrt(w2 / n) * kDegPerRad;
  return r;
}

void EstimationObserver::begin(const Engine&) { overall_ = free_flight_ = cutting_ = recovery_ = Acc{}; }

bool EstimationObserver::observe(const StepRecord& s, RunEnd&) {
  // The estimate was taken at the start of the period: compare with the truth of that instant.
  const RigidBodyState& tr = s.body0;
  const RigidBodyState& es = s.estimate;
  const double p = (es.p_EB_E - tr.p_EB_E).norm();
  const double v = (es.v_EB_E - tr.v_EB_E).norm();
  const double a = Eigen::AngleAxisd(tr.q_EB.conjugate() * es.q_EB).angle();  // rad, rotation between them
  const double w = (es.omega_B - tr.omega_B).norm();
  const MissionPhase ph = s.mission.phase;
  if (ph == MissionPhase::Takeoff || ph == MissionPhase::Landing) return false;
  overall_.add(p, v, a, w);
  switch (ph) {
    case MissionPhase::Flight:
    case MissionPhase::Approach: free_flight_.add(p, v, a, w); break;
    case MissionPhase::Cutting: cutting_.add(p, v, a, w); break;
    case MissionPhase::Recovery: recovery_.add(p, v, a, w); break;
    default: break;
  }
  return false;
}

EstimationMetrics EstimationObserver::result() const {
  return EstimationMetrics{overall_.result(), free_flight_.result(), cutting_.result(), recovery_.result()};
}

}  // namespace amfce
