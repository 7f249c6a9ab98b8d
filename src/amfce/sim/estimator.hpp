// The estimate the controller reads: the interface every state estimator implements, and the
// perfect one (the truth). The sensed one (sim/sensed_estimator.hpp) runs the vehicle's sensors
// and Kalman filter; the fault schedule wraps either (sim/faults.hpp).
#pragma once

#include "amfce/model/state.hpp"
#include "amfce/sensing/pipeline.hpp"

namespace amfce {

class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  virtual void reset(const RigidBodyState& truth) = 0;
  /// The estimate at time t (s), once per control period in time order; `truth` is what the
  /// sensors of an estimator sample.
  virtual const RigidBodyState& estimate(double t, const RigidBodyState& truth) = 0;
  /// The sensing layer's full estimate (biases, covariance, ESC readings) of the last call;
  /// null for an estimator without sensors.
  virtual const EstimatedState* sensed() const { return nullptr; }
};

class PerfectEstimator final : public StateEstimator {
 public:
  void reset(const RigidBodyState& truth) override { s_ = truth; }
  const RigidBodyState& estimate(double, const RigidBodyState& truth) override {
    s_ = truth;
    return s_;
  }

 private:
  RigidBodyState s_{};
};

}  // namespace amfce
