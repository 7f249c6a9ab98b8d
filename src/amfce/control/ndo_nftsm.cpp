#include "amfce/control/ndo_nftsm.hpp"

#include <utility>

#include "amfce/control/ndo_estimator.hpp"

namespace amfce {
namespace {

std::unique_ptr<DisturbanceEstimator> estimatorFor(const ControllerParams& params) {
  if (params.observer) return std::make_unique<NdoEstimator>();
  return std::make_unique<NullDisturbanceEstimator>();
}

}  // namespace

NdoNftsmController::NdoNftsmController(const ControllerParams& params, const PlantParams& nominal)
    : NdoNftsmController(params, nominal, estimatorFor(params), params.observer ? "ndo_nftsm" : "nftsm") {}

NdoNftsmController::NdoNftsmController(const ControllerParams& params, const PlantParams& nominal,
                                       std::unique_ptr<DisturbanceEstimator> estimator, std::string name)
    : CascadeController(params, nominal), estimator_(std::move(estimator)), name_(std::move(name)) {
  if (!estimator_) estimator_ = std::make_unique<NullDisturbanceEstimator>();
  const ChannelSet& g = params_.gains;
  const std::array<const ChannelGains*, kChannels> gs{&g.roll, &g.pitch, &g.yaw, &g.x, &g.y, &g.z};
  for (int i = 0; i < kChannels; ++i) law_[i].setGains(*gs[i]);
  estimator_->configure(model_, params_);
}

void NdoNftsmController::resetLaws(const RigidBodyState& s, const Euler& e) { estimator_->reset(s, e); }

void NdoNftsmController::beginStep(const CascadeFrame& f, const RigidBodyState& s, bool switching) {
  estimator_->observe(f, s, landed_);
  if (switching) estimator_->beginSwitch(f, s, history_);
}

OuterDemand NdoNftsmController::positionLaw(const CascadeFrame& f, const RigidBodyState& s, const Reference& ref) {
  const double m = model_.mass;
  // Altitude, mass form (C3): the law's acceleration and the estimator's force (eq 43-44).
  const NftsmTerms tz = law_[kZ].evaluate(s.p_EB_E.z() - ref.p_E.z(), s.v_EB_E.z() - ref.v_E.z());
  // Horizontal channels in E (C6, eq 48-51).
  const NftsmTerms tx = law_[kX].evaluate(s.p_EB_E.x() - ref.p_E.x(), s.v_EB_E.x() - ref.v_E.x());
  const NftsmTerms ty = law_[kY].evaluate(s.p_EB_E.y() - ref.p_E.y(), s.v_EB_E.y() - ref.v_E.y());
  const Vec3 d_F = estimator_->force(f);  // N, E
  OuterDemand a;
  a.v_err_x = ref.v_E.x() - s.v_EB_E.x();
  a.v_err_y = ref.v_E.y() - s.v_EB_E.y();
  a.a_ref_x = ref.a_E.x();
  a.a_ref_y = ref.a_E.y();
  a.a_z = ref.a_E.z() + tz.e2_ddot_cmd;
  a.d_z = d_F.z();
  a.a_x = ref.a_E.x() + tx.e2_ddot_cmd - d_F.x() / m;
  a.a_y = ref.a_E.y() + ty.e2_ddot_cmd - d_F.y() / m;
  return a;
}

Vec3 NdoNftsmController::attitudeLaw(const CascadeFrame& f, const RigidBodyState&, const AttitudeTarget& t,
                                     const Vec3& G, bool switching) {
  // eq 38 per channel: U = G - d_hat + M (q_ddot_ref - N - R) (errata N3), M = J or J'.
  Vec3 a_cmd;
  for (int i = 0; i < 3; ++i) {
    const NftsmTerms n = law_[i].evaluate(wrapAngle(t.q[i] - t.q_ref[i]), f.rate[i] - t.qd_ref[i]);
    a_cmd[i] = t.qdd_ref[i] + n.e2_ddot_cmd;
  }
  if (switching) {
    // Into cutting: the estimate that keeps the torque command continuous, the last demand
    // (from before the contact, SwitchHistory) expressed about the new rotation centre
    // (tau_C = tau_CoM - r_C x F, M11).
    Vec3 d_continuous = Vec3::Zero();
    if (f.cutting) {
      const Vec3 U_target = model_.torqueAboutContact(history_.demand());
      for (int i = 0; i < 3; ++i) d_continuous[i] = G[i] + f.J[i] * a_cmd[i] - f.tau_g[i] - U_target[i];
    }
    estimator_->switchAttitude(f, d_continuous);
  }
  const Vec3 d_hat = estimator_->torque(f);
  Vec3 U;
  for (int i = 0; i < 3; ++i) {
    U[i] = G[i] - d_hat[i] + f.J[i] * a_cmd[i] - f.tau_g[i];
    out_.d_hat[i] = d_hat[i];
  }
  return U;
}

void NdoNftsmController::endStep(const CascadeFrame& f) {
  // Logged: the live estimate (an estimator may keep observing the contact while cutting).
  const Vec3 d_F = estimator_->liveForce();
  for (int i = 0; i < 3; ++i) out_.d_hat[kX + i] = d_F[i];
  estimator_->update(out_, f, landed_);
}

}  // namespace amfce
