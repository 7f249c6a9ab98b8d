#include "amfce/control/cascade_common.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {

void RefFilter::update(double target, double wn, double dt) {
  // x_ddot = wn^2 (target - x) - 2 wn x_dot, integrated semi-implicitly (stable for wn dt < 2).
  xdd = wn * wn * (target - x) - 2.0 * wn * xd;
  xd += dt * xdd;
  x += dt * xd;
}

HorizontalCommand freeFlightMap(double u1, double u2, double F_t, double m, double tilt_max) {
  // eq 47 (free flight per C4): roll and pitch, no forward thrust; asin arguments clamped (C5).
  const double s_tilt = std::sin(tilt_max);
  const double F = std::max(F_t, 1e-9);
  HorizontalCommand c;
  c.phi_des = std::asin(clamp(m * u2 / F, -s_tilt, s_tilt));
  c.theta_des = -std::asin(clamp(m * u1 / (F * std::cos(c.phi_des)), -s_tilt, s_tilt));
  c.F_h = 0.0;
  return c;
}

HorizontalCommand cuttingMap(double u1, double u2, double F_t, double m, double phi, double theta, double feed_force,
                             double F_h_max, double cut_pitch_max, double tilt_max) {
  // eq 46 (cutting per C4, M13: F_h there is a force / m): theta_des = 0 and the ducts give
  // u1; F_h >= 0 and limited (C5); a backward demand the ducts cannot give is met by a small
  // pitch, at most cut_pitch_max.
  const double s_tilt = std::sin(tilt_max);
  const double F = std::max(F_t, 1e-9);
  HorizontalCommand c;
  c.phi_des = std::asin(clamp(m * u2 / F, -s_tilt, s_tilt));
  const double F_h_dem = feed_force + (m * u1 + std::cos(phi) * std::sin(theta) * F) / std::max(std::cos(theta), 1e-3);
  c.F_h = clamp(F_h_dem, 0.0, F_h_max);
  const double s_cut = std::sin(cut_pitch_max);
  const double backward = std::min(F_h_dem, 0.0);
  c.theta_des = -std::asin(clamp(backward / (F * std::cos(c.phi_des)), -s_cut, s_cut));
  return c;
}

CascadeModel::CascadeModel(const ControllerParams& params, const PlantParams& nominal)
    : airframe(makeAirframe(nominal)),
      allocator(airframe, params.gamma, airframe.saw_tip_B, params.gamma_cut < 0.0 ? params.gamma : params.gamma_cut) {
  dt = 1.0 / params.rate_inner;
  outer_every = std::max(1, static_cast<int>(std::lround(params.rate_inner / params.rate_outer)));
  mass = airframe.mass;
  gravity = nominal.environment.gravity;
  F_t_max = 4.0 * nominal.rotors.thrust_coefficient * nominal.rotors.speed_max * nominal.rotors.speed_max;
  J_free = airframe.inertia_B.diagonal();
  r_C_B = airframe.saw_tip_B;
  force_feed = params.feed_control == "force";
  cut_hold = params.cut_hold;
  cut_pitch_hold = params.cut_pitch == "hold";
  // eq 30 (M11): parallel-axis inertia about the contact point O_C.
  J_pivot = parallelAxis(airframe.inertia_B, mass, r_C_B).diagonal();
  // The physical kerf holds the blade only out of its (horizontal) plane: the tip cannot move
  // vertically, so the vehicle pitches about it, but it slides sideways against friction alone,
  // so roll (the tip 0.1 m below the CoM moves across the slot) and yaw (along the slot) turn
  // about the CoM with its own inertia and no gravity moment (docs/control.md).
  bool physical = false;
  if (nominal.contact.kerfModelKind(physical) && physical) {
    pivot_axes = Vec3(0.0, 1.0, 0.0);
    kerf_slides_sideways = true;
  }
  J_cut = pivot_axes.cwiseProduct(J_pivot) + (Vec3::Ones() - pivot_axes).cwiseProduct(J_free);
  allocator.setContactPoint(r_C_B, pivot_axes);
  allocator.setCutYawSpeedLimit(params.cut_yaw_speed_limit);
}

Vec3 CascadeModel::gravityMomentAboutContact(const Mat3& R_EB) const {
  const Vec3 F_g_B = R_EB.transpose() * Vec3(0.0, 0.0, mass * gravity);
  return -pivot_axes.cwiseProduct(r_C_B.cross(F_g_B));
}

Vec3 CascadeModel::torqueAboutContact(const AllocationInput& demand) const {
  const Vec3 F_thr_B(demand.F_h, 0.0, -demand.F_t);
  return demand.U_B - pivot_axes.cwiseProduct(r_C_B.cross(F_thr_B));
}

Vec3 CascadeModel::torqueAboutCoM(const AllocationInput& demand) const {
  const Vec3 F_thr_B(demand.F_h, 0.0, -demand.F_t);
  return demand.U_B + pivot_axes.cwiseProduct(r_C_B.cross(F_thr_B));
}

Vec3 TorqueBlend::apply(const Vec3& U, double T_b, double dt) {
  Vec3 out = U;
  if (T_b > 0.0 && elapsed_ < T_b) {
    const double x = elapsed_ / T_b, w = 1.0 - x * x * (3.0 - 2.0 * x);  // smoothstep, as OuterStage::blend
    out += w * offset_;
  }
  elapsed_ += dt;
  return out;
}

Vec3 couplingTerms(const Vec3& rate, const Vec3& J) {
  return Vec3(-rate.y() * rate.z() * (J.y() - J.z()), -rate.x() * rate.z() * (J.z() - J.x()),
              -rate.x() * rate.y() * (J.x() - J.y()));
}

LinearisedChannel linearisedNftsm(const ChannelGains& g) {
  LinearisedChannel l;
  const double d = std::min(g.delta, g.Delta);
  l.msat_slope = d > 0.0 ? std::pow(d / g.Delta, clamp(g.alpha, 0.0, 1.0)) / d : 0.0;
  const double K = l.msat_slope * g.k3 + g.k4;  // 1/s^2
  const double C = 1.0 / (g.k2 * g.mu) + K * g.mu;  // 1/s
  l.wn = std::sqrt(K);
  l.zeta = l.wn > 0.0 ? C / (2.0 * l.wn) : 0.0;
  return l;
}

CascadeFrame makeFrame(const CascadeModel& m, const RigidBodyState& s, FlightMode mode) {
  CascadeFrame f;
  f.R_EB = s.q_EB.toRotationMatrix();
  f.e = eulerFromRotation(f.R_EB);
  f.rate = eulerRateMatrix(f.e) * s.omega_B;  // eq 8
  f.cutting = mode == FlightMode::Cutting;
  f.amode = f.cutting ? AllocationMode::Cutting : AllocationMode::FreeFlight;
  f.J = f.cutting ? m.J_cut : m.J_free;
  f.tau_g = f.cutting ? m.gravityMomentAboutContact(f.R_EB) : Vec3::Zero();
  return f;
}

void OuterStage::reset(const Euler& e, const AllocationInput& now, int outer_every) {
  every_ = std::max(1, outer_every);
  step_ = 0;
  blend_elapsed_ = 1e9;
  hold_valid_ = false;
  pitch_hold_valid_ = false;
  phi_f.reset(e.phi);
  theta_f.reset(e.theta);
  phi_lp = e.phi;
  theta_lp = e.theta;
  F_t = now.F_t;
  F_h = now.F_h;
  phi_des = e.phi;
  theta_des = e.theta;
  u1 = u2 = 0.0;
}

void OuterStage::beginSwitch(FlightMode to) {
  blend_from_ = {phi_des, theta_des, F_t, F_h};
  blend_elapsed_ = 0.0;
  blend_feed_ = to == FlightMode::Cutting;
}

void OuterStage::update(const Euler& e, const OuterDemand& a, bool cutting, const CascadeModel& model,
                        const ControllerParams& p) {
  const double m = model.mass, g = model.gravity;
  const double cf = std::cos(e.phi), ct = std::cos(e.theta), st = std::sin(e.theta);

  // Altitude, mass form (C3): m z_ddot = m g + T_z + d_z, T_z = -c(phi)c(theta) F_t - s(theta) F_h.
  const double tilt = std::max(cf * ct, std::cos(p.tilt_max));
  if (cutting && model.cut_hold) {
    // The kerf holds the saw tip: height and lateral position are constrained. Their loops
    // hold the lift and roll they had at contact (a loop fighting the constraint would make
    // the kerf carry part of the weight, or roll against the kerf's lateral hold).
    if (!hold_valid_) {
      hold_F_t_ = F_t;
      hold_phi_ = phi_des;
      hold_valid_ = true;
    }
    F_t = hold_F_t_;
  } else {
    hold_valid_ = false;
    F_t = clamp((m * (g - a.a_z) + a.d_z - st * F_h) / tilt, 0.0, model.F_t_max);
  }

  // Horizontal channels in E (C6), then into K (eq 39): (u1, u2) of eq 45.
  const double cp = std::cos(e.psi), sp = std::sin(e.psi);
  u1 = cp * a.a_x + sp * a.a_y;
  u2 = -sp * a.a_x + cp * a.a_y;
  if (cutting && model.force_feed) {
    // Force feed: along the heading only the reference's acceleration and velocity damping on top
    // of feed_force; no position term, so an error of the position estimate cannot pull the blade
    // out of the kerf (the kerf bottom, not the estimate, sets where the saw is along the feed).
    u1 = cp * a.a_ref_x + sp * a.a_ref_y + p.feed_damping * (cp * a.v_err_x + sp * a.v_err_y);
  }
  const double F = std::max(F_t, 1e-3 * m * g);  // guards the divisions below (C5)

  if (!cutting) {
    pitch_hold_valid_ = false;
    const HorizontalCommand c = freeFlightMap(u1, u2, F, m, p.tilt_max);
    phi_des = c.phi_des;
    theta_des = c.theta_des;
    F_h = c.F_h;
  } else {
    // A constant feed force is held against the kerf on top of the x_K law; the roll is held
    // from the contact instant (the kerf constrains the lateral position, see above).
    const HorizontalCommand c =
        cuttingMap(u1, u2, F, m, e.phi, e.theta, p.feed_force, p.feed_force_max, p.cut_pitch_max, p.tilt_max);
    phi_des = model.cut_hold ? hold_phi_ : c.phi_des;
    if (model.cut_pitch_hold && !pitch_hold_valid_) {
      hold_theta_ = e.theta;  // the estimated pitch the blade entered the kerf with
      pitch_hold_valid_ = true;
    }
    theta_des = (model.cut_pitch_hold ? hold_theta_ : 0.0) + c.theta_des;
    F_h = c.F_h;
  }
}

void OuterStage::blend(double T_b) {
  if (T_b > 0.0 && blend_elapsed_ < T_b) {
    const double x = blend_elapsed_ / T_b, w = 1.0 - x * x * (3.0 - 2.0 * x);  // smoothstep
    phi_des += w * (blend_from_[0] - phi_des);
    theta_des += w * (blend_from_[1] - theta_des);
    F_t += w * (blend_from_[2] - F_t);
    if (blend_feed_) F_h += w * (blend_from_[3] - F_h);
  }
}

void OuterStage::advance(double dt, double filter_wn, double demand_wn) {
  blend_elapsed_ += dt;
  ++step_;
  if (demand_wn > 0.0) {
    const double b = -std::expm1(-demand_wn * dt);  // exact discretisation of the first-order lag
    phi_lp += b * (phi_des - phi_lp);
    theta_lp += b * (theta_des - theta_lp);
  } else {
    phi_lp = phi_des;
    theta_lp = theta_des;
  }
  phi_f.update(phi_lp, filter_wn, dt);
  theta_f.update(theta_lp, filter_wn, dt);
}

void RotorLagModel::configure(const Airframe& a, double dt) {
  dt_ = dt;
  for (int k = 0; k < kRotors; ++k) {
    lag_half_[k] = std::exp(-0.5 * dt / a.time_constant[k]);
    lag_full_[k] = std::exp(-dt / a.time_constant[k]);
    spin_inertia_[k] = a.rotors[k].spin_inertia;
    spin_axis_[k] = a.rotors[k].spin_axis_B;
  }
}

AllocationInput RotorLagModel::applied(const Allocator& alloc, const RotorVec& w_cmd, AllocationMode mode) {
  // What the rotors will actually give over this step: the rotor-lag model at mid-step.
  const RotorVec w_mid = w_cmd + (w_ - w_cmd).cwiseProduct(lag_half_);
  AllocationInput a = alloc.wrenchOf(w_mid.cwiseProduct(w_mid), mode);
  // The rotors' spin-up reaction -J_k w_dot_k s_k acts at once, without the lag: with the small
  // C_M of Table 1 it is as large as the yaw torque a speed change is for. Known, so modelled
  // (otherwise an observer's velocity feedthrough closes a loop on it at the sampling rate).
  w_next_ = w_cmd + (w_ - w_cmd).cwiseProduct(lag_full_);
  for (int k = 0; k < kRotors; ++k) a.U_B -= spin_inertia_[k] * (w_next_[k] - w_[k]) / dt_ * spin_axis_[k];
  return a;
}

}  // namespace amfce
