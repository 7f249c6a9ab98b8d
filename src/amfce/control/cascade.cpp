#include "amfce/control/cascade.hpp"

#include <cmath>

namespace amfce {

CascadeController::CascadeController(const ControllerParams& params, const PlantParams& nominal)
    : params_(params), model_(params, nominal) {
  lag_.configure(model_.airframe, model_.dt);
  history_.configure(static_cast<int>(std::lround(params_.switch_lookback / model_.dt)));
}

void CascadeController::reset(const RigidBodyState& s, const RotorVec& w) {
  const Euler e = eulerFromQuaternion(s.q_EB);
  mode_.reset();
  lag_.reset(w);
  const AllocationInput now = model_.allocator.wrenchOf(w.cwiseProduct(w), AllocationMode::FreeFlight);
  outer_.reset(e, now, model_.outer_every);
  resetLaws(s, e);
  out_ = ControlOutput{};
  out_.demand = now;
  history_.reset(out_.demand, out_.d_hat);
}

const ControlOutput& CascadeController::update(const RigidBodyState& s, const Reference& ref) {
  const CascadeFrame f = makeFrame(model_, s, mode_.mode());
  const bool switching = mode_.pending();
  beginStep(f, s, switching);
  // Bumpless transfer of the outer loop: blend from the last outputs to the new mode's.
  if (switching) outer_.beginSwitch(mode_.mode());
  if (outer_.due(switching)) {
    outer_.update(f.e, positionLaw(f, s, ref), f.cutting, model_, params_);
    afterPositionLaw(f);
    outer_.blend(params_.switch_blend);
  }
  outer_.advance(model_.dt, params_.attitude_filter, params_.attitude_demand_filter);

  AttitudeTarget t;
  t.q = {f.e.phi, f.e.theta, f.e.psi};
  t.q_ref = {outer_.phi_f.x, outer_.theta_f.x, ref.psi};
  t.qd_ref = {outer_.phi_f.xd, outer_.theta_f.xd, ref.psi_dot};
  t.qdd_ref = {outer_.phi_f.xdd, outer_.theta_f.xdd, ref.psi_ddot};
  const Vec3 G = couplingTerms(f.rate, f.J);
  const Vec3 U = attitudeLaw(f, s, t, G, switching);
  if (switching) mode_.done();

  finishStep(f, G, U, s, ref.psi);
  endStep(f);
  history_.push(out_.demand, out_.d_hat);
  return out_;
}

void CascadeController::finishStep(const CascadeFrame& f, const Vec3& G, const Vec3& U, const RigidBodyState& s,
                                   double psi_ref) {
  out_.demand = AllocationInput{outer_.F_t, outer_.F_h, U};
  out_.allocation = model_.allocator.allocate(out_.demand, f.amode);
  out_.w_cmd = out_.allocation.w_cmd;
  out_.att_ref = Euler{outer_.phi_f.x, outer_.theta_f.x, psi_ref};
  out_.mode = mode_.mode();

  const AllocationInput applied = lag_.applied(model_.allocator, out_.w_cmd, f.amode);
  out_.thrust_applied_B = Vec3(applied.F_h, 0.0, -applied.F_t);
  const Vec3 F_app_E = f.R_EB * out_.thrust_applied_B;
  for (int i = 0; i < 3; ++i) {
    out_.channel[i] = ChannelModel{f.J[i], G[i], applied.U_B[i] + f.tau_g[i], f.rate[i]};
    out_.channel[kX + i] = ChannelModel{model_.mass, i == 2 ? -model_.mass * model_.gravity : 0.0, F_app_E[i], s.v_EB_E[i]};
  }
  lag_.advance();
}

}  // namespace amfce
