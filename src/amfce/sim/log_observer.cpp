#include "amfce/sim/log_observer.hpp"

namespace amfce {
namespace {

Vec3 eulerRates(const RigidBodyState& s, const Euler& e) { return eulerRateMatrix(e) * s.omega_B; }

}  // namespace

void trueDisturbance(const StepRecord& s, ChannelVec& d) {
  const RigidBodyState& body0 = s.body0;
  const RigidBodyState& truth = s.truth.body;
  const Vec3 rate0 = eulerRates(body0, eulerFromQuaternion(body0.q_EB));
  const Vec3 rate1 = eulerRates(truth, s.euler);
  for (int i = 0; i < 3; ++i) {
    const ChannelModel& c = s.control.channel[i];
    d[i] = c.M * (rate1[i] - rate0[i]) / s.dt_ctrl + c.G - c.T;
    const ChannelModel& ct = s.control.channel[kX + i];
    d[kX + i] = ct.M * (truth.v_EB_E[i] - body0.v_EB_E[i]) / s.dt_ctrl + ct.G - ct.T;
  }
}

void LogObserver::begin(const Engine& engine) {
  next_ = 0.0;
  const double diameter = engine.params().branch.diameter;
  branch_area_ = kPi * 0.25 * diameter * diameter;
}

void LogObserver::writeRow(const StepRecord& s) {
  const double t = s.engine.time();
  trueDisturbance(s, d_true_);
  const LogInputs in{t,         s.truth,   s.euler, s.engine.forces(), branch_area_, s.mission, s.control,
                     d_true_,   s.estimate, s.sensed,  s.detector};
  fillLogRow(row_, in);
  sink_->row(row_);
  next_ += period_;
}

}  // namespace amfce
