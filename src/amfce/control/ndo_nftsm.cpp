#include "amfce/control/ndo_nftsm.hpp"

namespace amfce {

void RefFilter::update(double target, double wn, double dt) {
  // x_ddot = wn^2 (target - x) - 2 wn x_dot, integrated semi-implicitly (stable for wn dt < 2).
  xdd = wn * wn * (target - x) - 2.0 * wn * xd;
  xd += dt * xdd;
  x += dt * xd;
}

NdoNftsmController::NdoNftsmController(const ControllerParams& params, const PlantParams& nominal)
    : params_(params),
      nominal_(nominal),
      airframe_(makeAirframe(nominal)),
      allocator_(airframe_, params.gamma, airframe_.saw_tip_B) {
  dt_ = 1.0 / params_.rate_inner;
  outer_every_ = std::max(1, static_cast<int>(std::lround(params_.rate_inner / params_.rate_outer)));
  mass_ = airframe_.mass;
  J_free_ = airframe_.inertia_B.diagonal();
  r_C_B_ = airframe_.saw_tip_B;
  // eq 30 (M11): parallel-axis inertia about the contact point O_C.
  J_cut_ = parallelAxis(airframe_.inertia_B, mass_, r_C_B_).diagonal();
  const ChannelSet& g = params_.gains;
  const std::array<const ChannelGains*, kChannels> gs{&g.roll, &g.pitch, &g.yaw, &g.x, &g.y, &g.z};
  disc_ = params_.observer_discretisation == "zoh" ? NdoDiscretisation::zoh : NdoDiscretisation::euler;
  for (int i = 0; i < kChannels; ++i) {
    law_[i].setGains(*gs[i]);
    base_L_[i] = gs[i]->L;
    ndo_[i].configure(gs[i]->L, dt_, disc_);
  }
  for (int k = 0; k < kRotors; ++k) {
    lag_half_[k] = std::exp(-0.5 * dt_ / airframe_.time_constant[k]);
    lag_full_[k] = std::exp(-dt_ / airframe_.time_constant[k]);
  }
}

void NdoNftsmController::reset(const RigidBodyState& s, const RotorVec& w) {
  const Euler e = eulerFromQuaternion(s.q_EB);
  const Vec3 rate = eulerRateMatrix(e) * s.omega_B;
  mode_ = FlightMode::FreeFlight;
  switch_pending_ = false;
  step_ = 0;
  w_model_ = w;
  for (int i = 0; i < kChannels; ++i) ndo_[i].configure(base_L_[i], dt_, disc_);
  for (int i = 0; i < 3; ++i) ndo_[i].reset(J_free_[i], rate[i]);
  for (int i = 0; i < 3; ++i) ndo_[kX + i].reset(mass_, s.v_EB_E[i]);
  phi_f_.reset(e.phi);
  theta_f_.reset(e.theta);
  const AllocationInput now = allocator_.wrenchOf(w.cwiseProduct(w), AllocationMode::FreeFlight);
  F_t_ = now.F_t;
  F_h_ = now.F_h;
  phi_des_ = e.phi;
  theta_des_ = e.theta;
  out_ = ControlOutput{};
  out_.demand = now;
}

void NdoNftsmController::setMode(FlightMode mode) {
  if (mode == mode_) return;
  mode_ = mode;
  switch_pending_ = true;
}

double NdoNftsmController::cuttingBandwidth(int i) const {
  // The discrete loop "rotor spin-up torque -> body rate -> L M v in d_hat -> command" has a
  // per-step gain ~ L dt (J'/J - 1) with the body's free inertia J: it must stay well below 1.
  // L J / J' keeps the free-flight velocity gain; kCutObserverGain times it is the largest
  // multiple that kept the cut scenario's attitude within 1 deg (docs/control.md).
  constexpr double kCutObserverGain = 4.0;
  return std::min(base_L_[i], kCutObserverGain * base_L_[i] * J_free_[i] / J_cut_[i]);
}

double NdoNftsmController::translationalEstimate(int axis, double v_E) const {
  if (!params_.observer) return 0.0;
  if (mode_ == FlightMode::Cutting) return saved_dhat_[kX + axis];  // held while cutting
  return ndo_[kX + axis].estimate(mass_, v_E);
}

Vec3 NdoNftsmController::gravityMomentAboutContact(const Mat3& R_EB) const {
  // Gravity acts at the CoM, r = -r_C from O_C: moment (-r_C) x F_g (B frame).
  const Vec3 F_g_B = R_EB.transpose() * Vec3(0.0, 0.0, mass_ * nominal_.environment.gravity);
  return -r_C_B_.cross(F_g_B);
}

void NdoNftsmController::outerLoop(const RigidBodyState& s, const Euler& e, const Reference& ref) {
  const double m = mass_, g = nominal_.environment.gravity;
  const double cf = std::cos(e.phi), ct = std::cos(e.theta), st = std::sin(e.theta);

  // Altitude, mass form (C3): m z_ddot = m g + T_z + d_z, T_z = -c(phi)c(theta) F_t - s(theta) F_h.
  const NftsmTerms tz = law_[kZ].evaluate(s.p_EB_E.z() - ref.p_E.z(), s.v_EB_E.z() - ref.v_E.z());
  const double a_z = ref.a_E.z() + tz.e2_ddot_cmd;
  const double d_z = translationalEstimate(2, s.v_EB_E.z());
  const double tilt = std::max(cf * ct, std::cos(params_.tilt_max));
  const double F_t_max = 4.0 * nominal_.rotors.thrust_coefficient * nominal_.rotors.speed_max * nominal_.rotors.speed_max;
  const bool cutting = mode_ == FlightMode::Cutting;
  if (cutting) {
    // The kerf holds the saw tip: height and lateral position are constrained. Their loops
    // hold the lift and roll they had at contact (a loop fighting the constraint would make
    // the kerf carry part of the weight, or roll against the kerf's lateral hold).
    if (!hold_valid_) {
      hold_F_t_ = F_t_;
      hold_phi_ = phi_des_;
      hold_valid_ = true;
    }
    F_t_ = hold_F_t_;
  } else {
    hold_valid_ = false;
    F_t_ = clamp((m * (g - a_z) + d_z - st * F_h_) / tilt, 0.0, F_t_max);
  }

  // Horizontal channels in E (C6), then into K (eq 39): (u1, u2) of eq 45.
  const NftsmTerms tx = law_[kX].evaluate(s.p_EB_E.x() - ref.p_E.x(), s.v_EB_E.x() - ref.v_E.x());
  const NftsmTerms ty = law_[kY].evaluate(s.p_EB_E.y() - ref.p_E.y(), s.v_EB_E.y() - ref.v_E.y());
  const double dx = translationalEstimate(0, s.v_EB_E.x());
  const double dy = translationalEstimate(1, s.v_EB_E.y());
  const double a_x = ref.a_E.x() + tx.e2_ddot_cmd - dx / m;
  const double a_y = ref.a_E.y() + ty.e2_ddot_cmd - dy / m;
  const double cp = std::cos(e.psi), sp = std::sin(e.psi);
  const double u1 = cp * a_x + sp * a_y;
  const double u2 = -sp * a_x + cp * a_y;
  const double F_t = std::max(F_t_, 1e-3 * m * g);  // guards the divisions below (C5)

  if (mode_ == FlightMode::FreeFlight) {
    const HorizontalCommand c = freeFlightMap(u1, u2, F_t, m, params_.tilt_max);
    phi_des_ = c.phi_des;
    theta_des_ = c.theta_des;
    F_h_ = c.F_h;
  } else {
    // A constant feed force is held against the kerf on top of the x_K law; the roll is held
    // from the contact instant (the kerf constrains the lateral position, see above).
    const HorizontalCommand c = cuttingMap(u1, u2, F_t, m, e.phi, e.theta, params_.feed_force,
                                           params_.feed_force_max, params_.cut_pitch_max, params_.tilt_max);
    phi_des_ = hold_phi_;
    theta_des_ = c.theta_des;
    F_h_ = c.F_h;
  }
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

const ControlOutput& NdoNftsmController::update(const RigidBodyState& s, const Reference& ref) {
  const Mat3 R_EB = s.q_EB.toRotationMatrix();
  const Euler e = eulerFromRotation(R_EB);
  const Vec3 rate = eulerRateMatrix(e) * s.omega_B;  // eq 8
  const bool cutting = mode_ == FlightMode::Cutting;
  const AllocationMode amode = cutting ? AllocationMode::Cutting : AllocationMode::FreeFlight;
  const Vec3& J = cutting ? J_cut_ : J_free_;
  const Vec3 tau_g = cutting ? gravityMomentAboutContact(R_EB) : Vec3::Zero();

  if (switch_pending_) {
    // Translational estimates: saved and held while cutting, restored at release.
    for (int i = 0; i < 3; ++i) {
      if (cutting) {
        saved_dhat_[i] = out_.d_hat[i];
        saved_dhat_[kX + i] = params_.observer ? ndo_[kX + i].estimate(mass_, s.v_EB_E[i]) : 0.0;
      } else {
        ndo_[kX + i].setEstimate(saved_dhat_[kX + i], mass_, s.v_EB_E[i]);
      }
    }
  }
  if (switch_pending_) {
    // Bumpless transfer of the outer loop: blend from the last outputs to the new mode's.
    blend_from_ = {phi_des_, theta_des_, F_t_, F_h_};
    blend_elapsed_ = 0.0;
  }
  if (step_ % outer_every_ == 0 || switch_pending_) {
    outerLoop(s, e, ref);
    const double T_b = params_.switch_blend;
    if (T_b > 0.0 && blend_elapsed_ < T_b) {
      const double x = blend_elapsed_ / T_b, w = 1.0 - x * x * (3.0 - 2.0 * x);  // smoothstep
      phi_des_ += w * (blend_from_[0] - phi_des_);
      theta_des_ += w * (blend_from_[1] - theta_des_);
      F_t_ += w * (blend_from_[2] - F_t_);
      F_h_ += w * (blend_from_[3] - F_h_);
    }
  }
  blend_elapsed_ += dt_;
  ++step_;
  phi_f_.update(phi_des_, params_.attitude_filter, dt_);
  theta_f_.update(theta_des_, params_.attitude_filter, dt_);

  // Inner loop, eq 38 per channel: U = G - d_hat + M (q_ddot_ref - N - R) (PAPER_NOTES 3).
  const std::array<double, 3> q{e.phi, e.theta, e.psi};
  const std::array<double, 3> q_ref{phi_f_.x, theta_f_.x, ref.psi};
  const std::array<double, 3> qd_ref{phi_f_.xd, theta_f_.xd, ref.psi_dot};
  const std::array<double, 3> qdd_ref{phi_f_.xdd, theta_f_.xdd, ref.psi_ddot};
  // Coupling terms of eq 10/30: J_x phi_ddot = theta_dot psi_dot (J_y - J_z) + U + d, G = -(...).
  const Vec3 G(-rate.y() * rate.z() * (J.y() - J.z()), -rate.x() * rate.z() * (J.z() - J.x()),
               -rate.x() * rate.y() * (J.x() - J.y()));
  Vec3 a_cmd;
  for (int i = 0; i < 3; ++i) {
    const NftsmTerms t = law_[i].evaluate(wrapAngle(q[i] - q_ref[i]), rate[i] - qd_ref[i]);
    a_cmd[i] = qdd_ref[i] + t.e2_ddot_cmd;
  }
  if (switch_pending_) {
    if (cutting) {
      // Into cutting: save the free-flight estimates; hold the translational ones (the contact
      // constrains the translation, see the observer update below); choose the attitude
      // estimates so the torque command stays continuous, the last demand expressed about the
      // new rotation centre (tau_C = tau_CoM - r_C x F, M11).
      const Vec3 F_thr_B(out_.demand.F_h, 0.0, -out_.demand.F_t);
      const Vec3 U_target = out_.demand.U_B - r_C_B_.cross(F_thr_B);
      for (int i = 0; i < 3; ++i) {
        const double d_new = params_.observer ? G[i] + J[i] * a_cmd[i] - tau_g[i] - U_target[i] : 0.0;
        // Bound the observer's velocity gain L M: at high frequency the body still turns with J
        // (the kerf's hold is compliant), and L J' would make the loop through the rotors'
        // instant spin-up torque unstable at the sampling rate (see cuttingBandwidth).
        ndo_[i].configure(cuttingBandwidth(i), dt_, disc_);
        ndo_[i].setEstimate(d_new, J[i], rate[i]);
      }
    } else {
      // Out of cutting (the branch has fallen away, the kerf forces are gone): restore the
      // free-flight estimates saved at contact, so the torque on the body, not the command,
      // stays continuous across the release.
      for (int i = 0; i < 3; ++i) {
        ndo_[i].configure(base_L_[i], dt_, disc_);
        ndo_[i].setEstimate(saved_dhat_[i], J[i], rate[i]);
      }
    }
    switch_pending_ = false;
  }
  Vec3 U;
  for (int i = 0; i < 3; ++i) {
    const double d_hat = params_.observer ? ndo_[i].estimate(J[i], rate[i]) : 0.0;
    U[i] = G[i] - d_hat + J[i] * a_cmd[i] - tau_g[i];
    out_.d_hat[i] = d_hat;
  }

  out_.demand = AllocationInput{F_t_, F_h_, U};
  out_.allocation = allocator_.allocate(out_.demand, amode);
  out_.w_cmd = out_.allocation.w_cmd;
  out_.att_ref = Euler{phi_f_.x, theta_f_.x, ref.psi};
  out_.mode = mode_;

  // What the rotors will actually give over this step: the rotor-lag model at mid-step.
  const RotorVec w_mid = out_.w_cmd + (w_model_ - out_.w_cmd).cwiseProduct(lag_half_);
  AllocationInput applied = allocator_.wrenchOf(w_mid.cwiseProduct(w_mid), amode);
  // The rotors' spin-up reaction -J_k w_dot_k s_k acts at once, without the lag: with the small
  // C_M of Table 1 it is as large as the yaw torque a speed change is for. Known, so modelled
  // (otherwise the observer's velocity feedthrough closes a loop on it at the sampling rate).
  const RotorVec w_next = out_.w_cmd + (w_model_ - out_.w_cmd).cwiseProduct(lag_full_);
  for (int k = 0; k < kRotors; ++k) {
    const SpinningPart& r = airframe_.rotors[k];
    applied.U_B -= r.spin_inertia * (w_next[k] - w_model_[k]) / dt_ * r.spin_axis_B;
  }
  const Vec3 F_app_E = R_EB * Vec3(applied.F_h, 0.0, -applied.F_t);
  const double m = mass_;
  for (int i = 0; i < 3; ++i) {
    ChannelModel& c = out_.channel[i];
    c = ChannelModel{J[i], G[i], applied.U_B[i] + tau_g[i], rate[i]};
    ChannelModel& t = out_.channel[kX + i];
    t = ChannelModel{m, i == 2 ? -m * nominal_.environment.gravity : 0.0, F_app_E[i], s.v_EB_E[i]};
    // Logged: the live estimate (the observers keep observing the contact while cutting).
    out_.d_hat[kX + i] = params_.observer ? ndo_[kX + i].estimate(m, s.v_EB_E[i]) : 0.0;
  }
  if (params_.observer) {
    // While cutting, the translational estimates keep tracking the contact forces (logged), but
    // the position law uses the values held from the contact instant: the kerf constrains the
    // translation, and a law that integrated the contact force would fight the constraint (the
    // lift drifts until the kerf carries part of the weight).
    for (int i = 0; i < kChannels; ++i) {
      const ChannelModel& c = out_.channel[i];
      ndo_[i].update(c.M, c.v, c.G, c.T, dt_);
    }
  }
  w_model_ = w_next;
  return out_;
}

}  // namespace amfce
