#include "amfce/control/pid_cascade.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {
namespace {

/// An integrator step that may not grow beyond +-lim (it may start beyond it after a
/// bumpless re-initialisation; then it may only shrink).
double limitedStep(double current, double next, double lim) {
  if (!(next == next)) return current;
  if (std::fabs(next) <= lim || std::fabs(next) <= std::fabs(current)) return next;
  return std::fabs(current) > lim ? current : std::copysign(lim, next);
}

}  // namespace

MatchedPid matchedPid(const ChannelGains& nftsm, double tau_D, double integrator_ratio) {
  // Lag-free closed loop of "P -> PI" on a double integrator, e = q - q_ref:
  //   s^3 + Kv s^2 + (Kv Kp + Ki) s + Ki Kp = (s^2 + 2 zeta wn s + wn^2)(s + p),
  // Kv, Ki the inner gains divided by (1 + D) (the derivative on measurement scales the
  // loop by 1 / (1 + D) and nothing else), p = wn / integrator_ratio.
  const LinearisedChannel l = linearisedNftsm(nftsm);
  const double wn = l.wn, z = l.zeta;
  const double p = integrator_ratio > 0.0 ? wn / integrator_ratio : 0.0;
  const double Kv = 2.0 * z * wn + p;
  const double B = wn * wn + 2.0 * z * wn * p;
  const double disc = std::max(B * B - 4.0 * Kv * wn * wn * p, 0.0);
  MatchedPid m;
  m.P = (B + std::sqrt(disc)) / (2.0 * Kv);  // the root that tends to wn / (2 zeta) as p -> 0
  const double Ki = m.P > 0.0 ? wn * wn * p / m.P : 0.0;
  m.inner_D = tau_D * Kv;
  m.inner_P = (1.0 + m.inner_D) * Kv;
  m.inner_I = (1.0 + m.inner_D) * Ki;
  // Large signal: the P term saturates at the speed with which the NFTSM channel approaches
  // from an error of Delta, where its equivalent term balances the saturated reaching term:
  // v / (k2 mu) = k3 + k4 (Delta - mu v)^lambda, solved for lambda = 1 (the default shape).
  m.limit = (nftsm.k3 + nftsm.k4 * nftsm.Delta) / (1.0 / (nftsm.k2 * nftsm.mu) + nftsm.k4 * nftsm.mu);
  return m;
}

PidCascadeController::PidCascadeController(const ControllerParams& params, const PlantParams& nominal)
    : CascadeController(params, nominal) {
  const PidParams& p = params_.pid;
  pos_ = {&p.x, &p.y, &p.z};
  att_ = {&p.roll, &p.pitch, &p.yaw};
  beta_rate_ = 1.0 - std::exp(-p.rate_d_cutoff * model_.dt);
}

void PidCascadeController::resetLaws(const RigidBodyState& s, const Euler&) {
  vel_int_.setZero();
  v_prev_ = s.v_EB_E;
  acc_f_.setZero();
  outer_elapsed_ = 0.0;
  rate_int_.setZero();
  rate_int_saved_.setZero();
  omega_prev_ = s.omega_B;
  alpha_f_.setZero();
}

void PidCascadeController::beginStep(const CascadeFrame&, const RigidBodyState&, bool) { outer_elapsed_ += model_.dt; }

OuterDemand PidCascadeController::positionLaw(const CascadeFrame&, const RigidBodyState& s, const Reference& ref) {
  const PidParams& pp = params_.pid;
  outer_dt_ = outer_elapsed_;
  outer_elapsed_ = 0.0;

  // Measured acceleration: low-passed difference of the velocity (derivative on measurement).
  if (outer_dt_ > 0.0) {
    const double beta = 1.0 - std::exp(-pp.vel_d_cutoff * outer_dt_);
    acc_f_ += beta * ((s.v_EB_E - v_prev_) / outer_dt_ - acc_f_);
  }
  v_prev_ = s.v_EB_E;

  // Position P -> velocity setpoint (limited) -> velocity PID with acceleration feedforward.
  for (int k = 0; k < 3; ++k) {
    const PidPositionGains& g = *pos_[k];
    const double v_sp = ref.v_E[k] + clamp(g.P * (ref.p_E[k] - s.p_EB_E[k]), -g.vel_max, g.vel_max);
    e_v_[k] = v_sp - s.v_EB_E[k];
    a_dem_[k] = ref.a_E[k] + g.vel_P * e_v_[k] + vel_int_[k] - g.vel_D * (acc_f_[k] - ref.a_E[k]);
  }
  OuterDemand d;
  d.v_err_x = ref.v_E.x() - s.v_EB_E.x();
  d.v_err_y = ref.v_E.y() - s.v_EB_E.y();
  d.a_ref_x = ref.a_E.x();
  d.a_ref_y = ref.a_E.y();
  d.a_x = a_dem_.x();
  d.a_y = a_dem_.y();
  d.a_z = a_dem_.z();
  return d;
}

void PidCascadeController::afterPositionLaw(const CascadeFrame& f) {
  const Euler& e = f.e;
  if (f.cutting) return;  // integrators held while cutting (the kerf constrains the translation)
  if (landed_) {          // on the ground: held at zero (control/land_detector.hpp)
    vel_int_.setZero();
    return;
  }

  // Anti-windup as PX4. Vertical: no integration while the lift is at a limit in the error's
  // direction (NED: a negative velocity error asks for more lift).
  Vec3 e_v = e_v_;
  const double m = model_.mass;
  if ((outer_.F_t >= model_.F_t_max && e_v.z() < 0.0) || (outer_.F_t <= 0.0 && e_v.z() > 0.0)) e_v.z() = 0.0;
  // Horizontal: tracking anti-windup on the acceleration the tilt limit lets through (eq 40
  // at the commanded attitude), gain 2 / vel_P.
  const double F = std::max(outer_.F_t, 1e-3 * m * model_.gravity) / m;
  const double u1_p = -std::cos(outer_.phi_des) * std::sin(outer_.theta_des) * F;
  const double u2_p = std::sin(outer_.phi_des) * F;
  if (outer_.u1 * outer_.u1 + outer_.u2 * outer_.u2 > u1_p * u1_p + u2_p * u2_p) {
    const double cp = std::cos(e.psi), sp = std::sin(e.psi);
    const double ax_p = cp * u1_p - sp * u2_p, ay_p = sp * u1_p + cp * u2_p;
    if (pos_[0]->vel_P > 0.0) e_v.x() -= 2.0 / pos_[0]->vel_P * (a_dem_.x() - ax_p);
    if (pos_[1]->vel_P > 0.0) e_v.y() -= 2.0 / pos_[1]->vel_P * (a_dem_.y() - ay_p);
  }
  // Cascade anti-windup: the position integrators hold while the attitude loop lags its
  // reference by more than track_zone (the inner loop cannot deliver the acceleration yet;
  // integrating that lag winds the integrators up on a step, docs/baselines.md).
  if (std::max(std::fabs(outer_.phi_f.x - e.phi), std::fabs(outer_.theta_f.x - e.theta)) > params_.pid.track_zone) return;
  for (int k = 0; k < 3; ++k) {
    const PidPositionGains& g = *pos_[k];
    vel_int_[k] = limitedStep(vel_int_[k], vel_int_[k] + g.vel_I * e_v[k] * outer_dt_, g.i_max);
  }
}

Vec3 PidCascadeController::attitudeLaw(const CascadeFrame& f, const RigidBodyState& s, const AttitudeTarget& t,
                                       const Vec3&, bool switching) {
  const Euler& e = f.e;
  const double dt = model_.dt;
  const std::uint8_t last_flags = out_.allocation.flags;  // the last step's allocation
  // Attitude P on the Euler errors -> Euler-rate setpoint (limited), feedforward from the
  // prefiltered reference; into body rates with the inverse of eq 8.
  Vec3 qd_sp, qdd_ff;
  for (int i = 0; i < 3; ++i) {
    const PidAttitudeGains& g = *att_[i];
    qd_sp[i] = t.qd_ref[i] + clamp(g.P * wrapAngle(t.q_ref[i] - t.q[i]), -g.rate_max, g.rate_max);
    qdd_ff[i] = t.qdd_ref[i];
  }
  const double cf = std::cos(e.phi), sf = std::sin(e.phi), ct = std::cos(e.theta), st = std::sin(e.theta);
  Mat3 W_inv;  // omega_B = W_inv Theta_dot
  W_inv << 1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct;
  const Vec3 w_sp = W_inv * qd_sp;
  const Vec3 alpha_ff = W_inv * qdd_ff;
  const Vec3 e_w = w_sp - s.omega_B;

  // Body-rate PID, derivative on the measured angular acceleration (low-passed difference).
  alpha_f_ += beta_rate_ * ((s.omega_B - omega_prev_) / dt - alpha_f_);
  omega_prev_ = s.omega_B;
  Vec3 alpha_cmd;
  for (int i = 0; i < 3; ++i) {
    const PidAttitudeGains& g = *att_[i];
    alpha_cmd[i] = alpha_ff[i] + g.rate_P * e_w[i] - g.rate_D * (alpha_f_[i] - alpha_ff[i]);
  }
  // Torque = J alpha (J' about O_C while cutting, plus the known gravity moment about O_C).
  const Vec3 U_pd = f.J.cwiseProduct(alpha_cmd) - f.tau_g;
  if (switching) {
    if (f.cutting) {
      // Into cutting: the integral torque takes the value that keeps the torque command
      // continuous, the last demand expressed about the new rotation centre (M11).
      // Both from before the contact (SwitchHistory): d_hat holds -rate_int_.
      for (int i = 0; i < 3; ++i) rate_int_saved_[i] = -history_.dHat()[i];
      // The PD part is taken at its value in steady flight (alpha_cmd = 0: -tau_g), not its
      // present one: the switch comes after the impact, whose transient would stay in the
      // integral once it has passed.
      // With no look-back (a perfect contact sensor, the switch at the event) the present PD part.
      rate_int_ = model_.torqueAboutContact(history_.demand()) - (history_.lookback() > 0 ? Vec3(-f.tau_g) : U_pd);
    } else {
      // Out of cutting: the free-flight integral saved at contact (the kerf forces are gone).
      rate_int_ = rate_int_saved_;
    }
  }
  const Vec3 U = U_pd + rate_int_;
  for (int i = 0; i < 3; ++i) out_.d_hat[i] = -rate_int_[i];  // the integral as a disturbance estimate

  // Integral torque, frozen on an axis the allocator sacrificed in the last step (PX4 stops
  // the integrator in the saturating direction; the allocator reports the axis only).
  const bool sat_rp = (last_flags & allocation_flag::kRollPitch) != 0;
  const bool sat_yaw = (last_flags & allocation_flag::kYaw) != 0;
  if (landed_) rate_int_.setZero();  // on the ground: held at zero (control/land_detector.hpp)
  for (int i = 0; i < 3 && !landed_; ++i) {
    if ((i < 2 && sat_rp) || (i == 2 && sat_yaw)) continue;
    const PidAttitudeGains& g = *att_[i];
    rate_int_[i] = limitedStep(rate_int_[i], rate_int_[i] + f.J[i] * g.rate_I * e_w[i] * dt, g.i_max);
  }
  return U;
}

void PidCascadeController::endStep(const CascadeFrame&) {
  for (int i = 0; i < 3; ++i) out_.d_hat[kX + i] = -model_.mass * vel_int_[i];
}

}  // namespace amfce
