#include "amfce/sim/sensed_estimator.hpp"

namespace amfce {

SensedEstimator::SensedEstimator(const SensingParams& params, const Engine& engine, double gravity)
    : params_(params), engine_(engine), gravity_(gravity) {}

SensorTruth SensedEstimator::truthSample(double t, const RigidBodyState& truth) const {
  SensorTruth s;
  s.t = t;
  s.body = truth;
  const double dt = t - t_prev_;
  const Vec3 a_E = dt > 0.0 ? Vec3((truth.v_EB_E - v_prev_E_) / dt) : Vec3::Zero();
  s.specific_force_B = truth.q_EB.conjugate() * (a_E - Vec3(0.0, 0.0, gravity_));
  s.w = engine_.state().w;
  s.saw_speed = engine_.state().saw_speed;
  return s;
}

void SensedEstimator::reset(const RigidBodyState& truth) {
  t_prev_ = engine_.time();
  v_prev_E_ = truth.v_EB_E;
  pipeline_.reset(params_, seed_, truthSample(t_prev_, truth), gravity_);
}

const RigidBodyState& SensedEstimator::estimate(double t, const RigidBodyState& truth) {
  const SensorTruth s = truthSample(t, truth);
  t_prev_ = t;
  v_prev_E_ = truth.v_EB_E;
  return pipeline_.step(s).body;
}

}  // namespace amfce
