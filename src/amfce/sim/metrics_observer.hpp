// The run's metrics as an observer of the control steps: per-phase tracking errors, the cut's
// deviations, saturation, effort, peak rotor speed and the recovery time after release.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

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

/// The distribution of the free-flight position error (m) in 1 mm bins up to 1 m (beyond: the
/// last bin), for its quantiles; fixed size, no heap.
class ErrorHistogram {
 public:
  static constexpr int kBins = 1000;
  static constexpr double kBinWidth = 1e-3;  // m
  void add(double err_m) {
    const int k = err_m >= kBins * kBinWidth ? kBins - 1 : static_cast<int>(err_m / kBinWidth);
    ++bins_[static_cast<std::size_t>(std::max(k, 0))];
    ++n_;
  }
  /// The error (m) below which a share q of the samples lies: the upper edge of its bin; 0
  /// with no samples.
  double quantile(double q) const {
    if (n_ == 0) return 0.0;
    const double need = q * static_cast<double>(n_);
    long c = 0;
    for (int k = 0; k < kBins; ++k) {
      c += bins_[static_cast<std::size_t>(k)];
      if (static_cast<double>(c) >= need) return (k + 1) * kBinWidth;
    }
    return kBins * kBinWidth;
  }

 private:
  std::array<long, kBins> bins_{};
  long n_ = 0;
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
  /// Never ends the run. Inline: Simulation calls it once per control step.
  [[gnu::always_inline]] bool observe(const StepRecord& s, RunEnd& end) override;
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
  double cut_speed_ratio_ = 0.0;           // -, max of w_k / w_max,k during the cutting phase
  double last_out_of_band_ = -1.0;         // s, last recovery step beyond the band; -1: none
  ErrorHistogram free_flight_err_;          // m, the free-flight position error before the recovery
  double recovery_band_ = -1.0;             // m, set when the recovery starts; -1: not yet
  bool recovery_closed_ = false;            // the reference moved on: the recovery window is over
  bool recovery_rested_ = false;            // the reference came to rest after the release
  bool recovery_saw_on_ = false;            // the saw command when the recovery started
  bool recovery_in_band_ = false;           // the last step of the open window was within the band
};

namespace metrics_detail {

// Recovered: the position error is back within the band, and stays there, for the rest of the
// recovery phase. The band is the larger of 2 cm and the error the same vehicle showed 99 % of
// the time in free flight before the cut: with sensor noise (the rtk profile's 1-1.5 cm) a fixed
// 2 cm band measures the noise floor, not the recovery (docs/results.md, "Metrics").
inline constexpr double kRecoveryBand = 0.02;        // m, the least band: "back within 2 cm"
inline constexpr double kRecoveryBandQuantile = 0.99;  // -, of the free-flight error
// The recovery is judged while the reference rests after the cut: its stop (at the feed speed,
// about 1 cm/s) comes to rest, and the window closes at the mission's next action, the first step
// at which the reference moves again or the saw is switched (the cut scenario's saw-off and
// back-off 2.5 s after the release): their tracking error and the saw's spin-down torque belong
// to the next manoeuvre, not to the recovery. A reference that never rests closes the window when
// it moves faster than kRecoveryRefSpeed.
inline constexpr double kRecoveryRestSpeed = 1e-4;  // m/s, the reference is at rest below this
inline constexpr double kRecoveryMoveSpeed = 1e-3;  // m/s, ... and moves again above this
inline constexpr double kRecoveryRefSpeed = 0.05;   // m/s

}  // namespace metrics_detail

inline void PhaseAccumulator::add(double pos_m, double att_deg) {
  ++n_;
  pos2_ += pos_m * pos_m;
  att2_ += att_deg * att_deg;
  pos_max_ = std::max(pos_max_, pos_m);
  att_max_ = std::max(att_max_, att_deg);
}

inline void CutDeviation::add(MissionPhase phase, const Euler& e, double yaw_err, double pos_err) {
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

inline bool MetricsObserver::observe(const StepRecord& s, RunEnd&) {
  const RigidBodyState& b = s.truth.body;
  const MissionOutput& mo = s.mission;
  const ControlOutput& co = s.control;
  const Euler& e1 = s.euler;
  const double pos_err = (b.p_EB_E - mo.ref.p_E).norm();
  const Vec3 att_err(wrapAngleFast(e1.phi - co.att_ref.phi), wrapAngleFast(e1.theta - co.att_ref.theta),
                     wrapAngleFast(e1.psi - co.att_ref.psi));
  const double att_deg = att_err.norm() * kDegPerRad;
  const RotorVec r = s.truth.w.cwiseQuotient(speed_max_);  // -, each rotor's speed over its limit
  if (mo.phase != MissionPhase::Takeoff && mo.phase != MissionPhase::Landing) {
    overall_.add(pos_err, att_deg);
    ++airborne_;
    if (co.allocation.saturated) ++saturated_;
    double eff = 0.0;
    for (int k = 0; k < kRotors; ++k) eff += r[k] * r[k];
    effort2_ += (eff / kRotors) * (eff / kRotors);
  }
  double w_max = max_rotor_speed_;
  for (int k = 0; k < kRotors; ++k) w_max = std::max(w_max, s.truth.w[k]);
  max_rotor_speed_ = w_max;
  switch (mo.phase) {
    case MissionPhase::Flight:
    case MissionPhase::Approach:
      free_flight_.add(pos_err, att_deg);
      if (recovery_band_ < 0.0) free_flight_err_.add(pos_err);
      break;
    case MissionPhase::Cutting:
      cutting_.add(pos_err, att_deg);
      cut_speed_ratio_ = std::max(cut_speed_ratio_, r.maxCoeff());
      break;
    case MissionPhase::Recovery: recovery_.add(pos_err, att_deg); break;
    default: break;
  }
  cut_.add(mo.phase, e1, att_err.z(), pos_err);
  if (mo.phase == MissionPhase::Recovery && !recovery_closed_) {
    if (recovery_band_ < 0.0) {
      recovery_band_ = std::max(metrics_detail::kRecoveryBand,
                                free_flight_err_.quantile(metrics_detail::kRecoveryBandQuantile));
      recovery_saw_on_ = mo.saw_on;
    }
    const double v_ref = mo.ref.v_E.norm();
    if (v_ref < metrics_detail::kRecoveryRestSpeed) recovery_rested_ = true;
    if (v_ref > metrics_detail::kRecoveryRefSpeed || mo.saw_on != recovery_saw_on_ ||
        (recovery_rested_ && v_ref > metrics_detail::kRecoveryMoveSpeed))
      recovery_closed_ = true;  // the mission's next action: its tracking error is not the cut's
    else {
      recovery_in_band_ = pos_err <= recovery_band_;
      if (!recovery_in_band_) last_out_of_band_ = s.engine.time();
    }
  }
  return false;
}

}  // namespace amfce
