#include "amfce/sim/metrics_observer.hpp"

namespace amfce {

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

void CutDeviation::fill(CutMetrics& m) const {
  m.max_roll_pitch_dev_deg = roll_pitch_max_deg_;
  m.max_yaw_dev_deg = yaw_max_deg_;
  m.max_pos_dev_m = pos_max_m_;
}

void MetricsObserver::begin(const Engine& engine) {
  *this = MetricsObserver();
  speed_max_ = engine.airframe().speed_max;
}

void MetricsObserver::fill(RunMetrics& m, const CutState& cs) const {
  m.cut.completed = cs.branch_cut;
  m.cut.t_contact_s = cs.t_contact;
  m.cut.t_release_s = cs.t_release;
  m.cut.duration_s = cs.branch_cut ? cs.t_release - cs.t_contact : 0.0;
  cut_.fill(m.cut);
  m.cut.max_rotor_speed_ratio = cut_speed_ratio_;
  m.recovery_time_s = 0.0;
  if (cs.branch_cut) m.recovery_time_s = last_out_of_band_ < 0.0 ? 0.0 : last_out_of_band_ - cs.t_release;
  m.recovered = cs.branch_cut && recovery_band_ >= 0.0 && recovery_in_band_;
  m.recovery_band_m = recovery_band_ < 0.0 ? 0.0 : recovery_band_;
  m.overall = overall_.result();
  m.free_flight = free_flight_.result();
  m.cutting = cutting_.result();
  m.recovery = recovery_.result();
  m.saturation_fraction = airborne_ > 0 ? static_cast<double>(saturated_) / airborne_ : 0.0;
  m.effort_rms = airborne_ > 0 ? std::sqrt(effort2_ / airborne_) : 0.0;
  m.max_rotor_speed = max_rotor_speed_;
}

}  // namespace amfce
