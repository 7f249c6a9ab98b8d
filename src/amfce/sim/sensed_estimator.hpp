// The closed loop's estimator when the vehicle senses its own state (sensing.profile rtk or
// mocap): the sensing layer's sensors and error-state Kalman filter (sensing/pipeline.hpp) fed
// from the engine's truth. The controller then reads the filter's estimate, never the truth.
#pragma once

#include <cstdint>

#include "amfce/model/engine.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "amfce/sim/estimator.hpp"

namespace amfce {

class SensedEstimator final : public StateEstimator {
 public:
  /// `engine` gives the rotor and saw speeds the ESCs read; `seed` the sensors' noise.
  SensedEstimator(const SensingParams& params, const Engine& engine, double gravity);
  void setSeed(std::uint64_t seed) { seed_ = seed; }
  void reset(const RigidBodyState& truth) override;
  /// The IMU's specific force is the mean over the last control period (a delta-velocity IMU):
  /// f_B = R_EB^T ((v_E(t) - v_E(t_prev)) / (t - t_prev) - g_E), g_E = (0, 0, g) in NED.
  const RigidBodyState& estimate(double t, const RigidBodyState& truth) override;
  const EstimatedState* sensed() const override { return &pipeline_.estimate(); }

 private:
  SensorTruth truthSample(double t, const RigidBodyState& truth) const;

  SensingParams params_;
  const Engine& engine_;
  double gravity_;
  std::uint64_t seed_ = 0;
  SensingPipeline pipeline_;
  double t_prev_ = 0.0;
  Vec3 v_prev_E_ = Vec3::Zero();
};

}  // namespace amfce
