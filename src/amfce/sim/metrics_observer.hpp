// The run's metrics as an observer of the control steps: per-phase tracking errors, the cut's
// deviations, saturation, effort, peak rotor speed and the recovery time after release.
#pragma once

#include <array>

#include "amfce/sim/run_metrics.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

/// Rms and max of one phase's position error (m) and attitude error (deg).
class PhaseAccumulator {
 public:
  void add(double pos_m, double att_deg);
  PhaseMetrics result() const;

 private:
  long n_ = 0;
  double pos2_ = 0.0, pos_max_ = 0.0, att2_ = 0.0, att_max_ = 0.0;
};

/// While cutting: the largest roll and pitch deviation from the attitude held just before
/// contact (the mean over the last kHistory control steps before the first Cutting step), and
/// the largest yaw and position deviation from the reference.
class CutDeviation {
 public:
  static constexpr int kHistory = 50;
  /// One control step: phase, true Euler angles (rad), yaw error (rad), position error (m).
  void add(MissionPhase phase, const Euler& e, double yaw_err, double pos_err);
  /// Fills the deviation fields of `m` (deg, m).
  void fill(CutMetrics& m) const;

 private:
  std::array<double, kHistory> phi_hist_{}, theta_hist_{};
  int hist_n_ = 0;
  double phi_c_ = 0.0, theta_c_ = 0.0;  // rad, attitude held before contact
  bool in_cut_ = false;
  double roll_pitch_max_deg_ = 0.0, yaw_max_deg_ = 0.0, pos_max_m_ = 0.0;
};

class MetricsObserver final : public StepObserver {
 public:
  void begin(const Engine& engine) override;
  /// Never ends the run.
  bool observe(const StepRecord& s, RunEnd& end) override;
  /// The metrics so far into `m`: phases, cut (from the engine's cut state `cs`), recovery,
  /// saturation, effort, peak rotor speed. Status, times and step count are not touched.
  void fill(RunMetrics& m, const CutState& cs) const;

 private:
  PhaseAccumulator overall_, free_flight_, cutting_, recovery_;
  CutDeviation cut_;
  RotorVec speed_max_ = RotorVec::Ones();  // rad/s, the engine's rotor limits
  long saturated_ = 0, airborne_ = 0;      // airborne control steps, and those saturated
  double effort2_ = 0.0;
  double max_rotor_speed_ = 0.0;           // rad/s
  double last_out_of_band_ = -1.0;         // s, last recovery step beyond the band; -1: none
};

}  // namespace amfce
