// The sensing layer's facade: sensors, estimator and rate filters between the plant and the
// controller (docs/sensing.md). One call per control period:
//
//   SensingPipeline s;                       // allocates its buffers once
//   s.reset(params.sensing, seed, truth0);
//   const EstimatedState& e = s.step(truth); // e.body is what a controller reads
//
// The ideal profile returns the truth unchanged (bit-identical body, zero biases and covariance,
// the true rotor and saw speeds).
#pragma once

#include <array>
#include <cstdint>

#include "amfce/model/sensing_params.hpp"
#include "amfce/sensing/eskf.hpp"
#include "amfce/sensing/filters.hpp"
#include "amfce/sensing/sensors.hpp"

namespace amfce {

struct EstimatedState {
  double t = 0.0;                     // s, time of the estimate
  RigidBodyState body{};              // p, v, q from the filter; omega_B gyro - bias, then filtered
  Vec3 omega_unfiltered_B = Vec3::Zero();  // rad/s, gyro - estimated bias, before the rate filters
  Vec3 gyro_bias = Vec3::Zero();      // rad/s, estimated
  Vec3 accel_bias = Vec3::Zero();     // m/s^2, estimated
  Vec3 specific_force_B = Vec3::Zero();  // m/s^2, the last IMU sample's specific force minus the estimated bias
  Vec15 covariance_diagonal = Vec15::Zero();  // [p, v, theta, b_g, b_a] variances
  RotorVec w = RotorVec::Zero();      // rad/s, latest ESC readings of rotors 1..6
  double saw_speed = 0.0;             // rad/s, latest ESC reading of the saw
  double esc_time = 0.0;              // s, measurement time of the latest ESC reading
};

/// Body-rate filter chain of the inner loop: optional dynamic notches at the rotor and saw 1P
/// lines (centre from the ESC reading, folded to the sampled band), then a 2nd-order Butterworth
/// low-pass.
class RateFilter {
 public:
  void reset(const EstimatorParams& p, double sample_rate, const Vec3& omega0);
  /// Re-centres the notches on the ESC reading (rad/s).
  void setLines(const RotorVec& w, double saw_speed);
  Vec3 apply(const Vec3& omega);

 private:
  static constexpr int kLines = kRotors + 1;
  EstimatorParams p_{};
  double fs_ = 1000.0;
  Biquad3 lpf_{};
  std::array<Biquad3, kLines> notch_{};
  std::array<bool, kLines> notch_on_{};
};

class SensingPipeline {
 public:
  void reset(const SensingParams& p, std::uint64_t seed, const SensorTruth& truth, double gravity = 9.81);
  const EstimatedState& step(const SensorTruth& truth);
  const EstimatedState& estimate() const { return est_; }
  const SensorFrame& frame() const { return sensors_.frame(); }
  const SensorSuite& sensors() const { return sensors_; }
  const Eskf& eskf() const { return eskf_; }

 private:
  SensingProfile profile_ = SensingProfile::Ideal;
  SensorSuite sensors_{};
  Eskf eskf_{};
  RateFilter rates_{};
  bool rates_ready_ = false;
  EstimatorParams est_params_{};
  EstimatedState est_{};
};

}  // namespace amfce
