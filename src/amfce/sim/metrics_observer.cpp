#include "amfce/sim/metrics_observer.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {
namespace {

constexpr double kRecoveryBand = 0.02;  // m, "back within 2 cm"

/// wrapAngle (core/math.hpp) without the fmod call when a + pi is already in [0, 2 pi):
/// fmod returns its argument unchanged there, so the result is identical.
inline double wrapAngleFast(double a) {
  double x = a + kPi;
  if (!(x >= 0.0 && x < 2.0 * kPi)) x = std::fmod(x, 2.0 * kPi);
  if (x <= 0.0) x += 2.0 * kPi;
  return x - kPi;
}

}  // namespace

void PhaseAccumulator::add(double pos_m, double att_deg) {
  ++n_;
  pos2_ += pos_m * pos_m;
  att2_ += att_deg * att_deg;
  pos_max_ = std::max(pos_max_, pos_m);
  att_max_ = std::max(att_max_, att_deg);
}

PhaseMetrics PhaseAccumulator::result() const {
  PhaseMetrics m;
  m.samples = n_;
  if (n_ == 0) return m;
  m.pos_rms_m = std::sqrt(pos2_ / n_);
  m.att_rms_deg = std::sqrt(att2_ / n_);
  m.pos_max_m = pos_max_;
  m.att_max_deg = att_max_;
  return m;
}

void CutDeviation::add(MissionPhase phase, const Euler& e, double yaw_err, double pos_err) {
  if (phase == MissionPhase::Cutting) {
    if (!in_cut_) {
      in_cut_ = true;
      const int n = std::min(hist_n_, kHistory);
      for (int k = 0; k < n; ++k) { phi_c_ += phi_hist_[k] / n; theta_c_ += theta_hist_[k] / n; }
    }
    roll_pitch_max_deg_ = std::max(
        {roll_pitch_max_deg_, std::fabs(e.phi - phi_c_) * kDegPerRad, std::fabs(e.theta - theta_c_) * kDegPerRad});
    yaw_max_deg_ = std::max(yaw_max_deg_, std::fabs(yaw_err) * kDegPerRad);
    pos_max_m_ = std::max(pos_max_m_, pos_err);
  } else {
    phi_hist_[hist_n_ % kHistory] = e.phi;
    theta_hist_[hist_n_ % kHistory] = e.theta;
    ++hist_n_;
  }
}

void CutDeviation::fill(CutMetrics& m) const {
  m.max_roll_pitch_dev_deg = roll_pitch_max_deg_;
  m.max_yaw_dev_deg = yaw_max_deg_;
  m.max_pos_dev_m = pos_max_m_;
}

void MetricsObserver::begin(const Engine& engine) {
  *this = MetricsObserver();
  speed_max_ = engine.airframe().speed_max;
}

bool MetricsObserver::observe(const StepRecord& s, RunEnd&) {
  const RigidBodyState& b = s.truth.body;
  const MissionOutput& mo = s.mission;
  const ControlOutput& co = s.control;
  const Euler& e1 = s.euler;
  const double pos_err = (b.p_EB_E - mo.ref.p_E).norm();
  const Vec3 att_err(wrapAngleFast(e1.phi - co.att_ref.phi), wrapAngleFast(e1.theta - co.att_ref.theta),
                     wrapAngleFast(e1.psi - co.att_ref.psi));
  const double att_deg = att_err.norm() * kDegPerRad;
  if (mo.phase != MissionPhase::Takeoff && mo.phase != MissionPhase::Landing) {
    overall_.add(pos_err, att_deg);
    ++airborne_;
    if (co.allocation.saturated) ++saturated_;
    const RotorVec r = s.truth.w.cwiseQuotient(speed_max_);  // the same divisions, packed
    double eff = 0.0;
    for (int k = 0; k < kRotors; ++k) eff += r[k] * r[k];
    effort2_ += (eff / kRotors) * (eff / kRotors);
  }
  for (int k = 0; k < kRotors; ++k) max_rotor_speed_ = std::max(max_rotor_speed_, s.truth.w[k]);
  switch (mo.phase) {
    case MissionPhase::Flight:
    case MissionPhase::Approach: free_flight_.add(pos_err, att_deg); break;
    case MissionPhase::Cutting: cutting_.add(pos_err, att_deg); break;
    case MissionPhase::Recovery: recovery_.add(pos_err, att_deg); break;
    default: break;
  }
  cut_.add(mo.phase, e1, att_err.z(), pos_err);
  if (mo.phase == MissionPhase::Recovery && pos_err > kRecoveryBand) last_out_of_band_ = s.engine.time();
  return false;
}

void MetricsObserver::fill(RunMetrics& m, const CutState& cs) const {
  m.cut.completed = cs.branch_cut;
  m.cut.t_contact_s = cs.t_contact;
  m.cut.t_release_s = cs.t_release;
  m.cut.duration_s = cs.branch_cut ? cs.t_release - cs.t_contact : 0.0;
  cut_.fill(m.cut);
  m.recovery_time_s = 0.0;
  if (cs.branch_cut) m.recovery_time_s = last_out_of_band_ < 0.0 ? 0.0 : last_out_of_band_ - cs.t_release;
  m.overall = overall_.result();
  m.free_flight = free_flight_.result();
  m.cutting = cutting_.result();
  m.recovery = recovery_.result();
  m.saturation_fraction = airborne_ > 0 ? static_cast<double>(saturated_) / airborne_ : 0.0;
  m.effort_rms = airborne_ > 0 ? std::sqrt(effort2_ / airborne_) : 0.0;
  m.max_rotor_speed = max_rotor_speed_;
}

}  // namespace amfce
