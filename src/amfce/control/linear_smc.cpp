#include "amfce/control/linear_smc.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {
namespace {

constexpr double kSmcRateCap = 1e6;  // u/s, numerical guard on e2 (as the NFTSM's)

inline double finiteOr0(double x) { return x == x ? x : 0.0; }

}  // namespace

double LinearSmc::surface(double e1, double e2) const {
  const double e1c = clamp(finiteOr0(e1), -g_.e1_max, g_.e1_max);
  const double e2c = clamp(finiteOr0(e2), -kSmcRateCap, kSmcRateCap);
  return e2c + g_.c * e1c;
}

double LinearSmc::evaluate(double e1, double e2) const {
  const double e2c = clamp(finiteOr0(e2), -kSmcRateCap, kSmcRateCap);
  const double s = surface(e1, e2);
  const double sat = g_.phi > 0.0 ? clamp(s / g_.phi, -1.0, 1.0) : sign(s);
  return -g_.c * e2c - g_.k * sat - g_.k_s * s;
}

SmcChannelGains matchedSmc(const ChannelGains& nftsm) {
  const LinearisedChannel l = linearisedNftsm(nftsm);
  const double wn = l.wn, z = std::max(l.zeta, 1.0);
  const double r = std::sqrt(z * z - 1.0);
  const double c_hi = wn * (z + r), c_lo = wn * (z - r);
  const double slope = 1.0 / nftsm.mu;
  SmcChannelGains g;
  g.c = std::fabs(c_hi - slope) <= std::fabs(c_lo - slope) ? c_hi : c_lo;
  const double K = wn * wn / g.c;
  const double share = l.msat_slope * nftsm.k3 / (l.msat_slope * nftsm.k3 + nftsm.k4);  // of the switching part
  g.k = nftsm.k3;
  g.phi = share > 0.0 ? g.k / (share * K) : 1.0;
  g.k_s = (1.0 - share) * K;
  g.e1_max = nftsm.e1_max;
  return g;
}

LinearSmcController::LinearSmcController(const ControllerParams& params, const PlantParams& nominal)
    : CascadeController(params, nominal) {
  const SmcParams& g = params_.smc;
  const std::array<const SmcChannelGains*, kChannels> gs{&g.roll, &g.pitch, &g.yaw, &g.x, &g.y, &g.z};
  for (int i = 0; i < kChannels; ++i) law_[i].setGains(*gs[i]);
}

void LinearSmcController::resetLaws(const RigidBodyState&, const Euler&) { torque_blend_.reset(); }

OuterDemand LinearSmcController::positionLaw(const CascadeFrame&, const RigidBodyState& s, const Reference& ref) {
  OuterDemand a;
  a.v_err_x = ref.v_E.x() - s.v_EB_E.x();
  a.v_err_y = ref.v_E.y() - s.v_EB_E.y();
  a.a_ref_x = ref.a_E.x();
  a.a_ref_y = ref.a_E.y();
  a.a_z = ref.a_E.z() + law_[kZ].evaluate(s.p_EB_E.z() - ref.p_E.z(), s.v_EB_E.z() - ref.v_E.z());
  a.a_x = ref.a_E.x() + law_[kX].evaluate(s.p_EB_E.x() - ref.p_E.x(), s.v_EB_E.x() - ref.v_E.x());
  a.a_y = ref.a_E.y() + law_[kY].evaluate(s.p_EB_E.y() - ref.p_E.y(), s.v_EB_E.y() - ref.v_E.y());
  return a;
}

Vec3 LinearSmcController::attitudeLaw(const CascadeFrame& f, const RigidBodyState&, const AttitudeTarget& t,
                                      const Vec3& G, bool switching) {
  // U = G + M (q_ddot_ref + e2_dot_cmd) - tau_g, as eq 38 without d_hat.
  Vec3 U;
  for (int i = 0; i < 3; ++i) {
    const double a_cmd = t.qdd_ref[i] + law_[i].evaluate(wrapAngle(t.q[i] - t.q_ref[i]), f.rate[i] - t.qd_ref[i]);
    U[i] = G[i] + f.J[i] * a_cmd - f.tau_g[i];
  }
  if (switching && params_.smc.torque_blend) {
    // The last demand, about the new rotation centre (M11): O_C into cutting, the CoM out of it.
    // The last demand (no state of its own to keep clean of the impact's transient).
    const Vec3 U_target = f.cutting ? model_.torqueAboutContact(out_.demand) : model_.torqueAboutCoM(out_.demand);
    torque_blend_.begin(U_target, U);
  }
  return torque_blend_.apply(U, params_.switch_blend, model_.dt);
}

void LinearSmcController::endStep(const CascadeFrame&) { out_.d_hat = ChannelVec{}; }  // no observer

}  // namespace amfce
