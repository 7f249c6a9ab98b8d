#include "amfce/control/ndo_nftsm.hpp"

#include <cmath>

namespace amfce {
namespace {

/// One step of the first-order low-pass y += b (x - y); b = 1 passes x exactly.
inline double lowPass(double y, double x, double b) { return b >= 1.0 ? x : y + b * (x - y); }

}  // namespace

NdoNftsmController::NdoNftsmController(const ControllerParams& params, const PlantParams& nominal)
    : params_(params), model_(params, nominal) {
  dt_ = model_.dt;
  const ChannelSet& g = params_.gains;
  const std::array<const ChannelGains*, kChannels> gs{&g.roll, &g.pitch, &g.yaw, &g.x, &g.y, &g.z};
  disc_ = params_.observer_discretisation == "zoh" ? NdoDiscretisation::zoh : NdoDiscretisation::euler;
  for (int i = 0; i < kChannels; ++i) {
    law_[i].setGains(*gs[i]);
    base_L_[i] = gs[i]->L;
    cut_L_[i] = gs[i]->L_cut;
    ndo_[i].configure(gs[i]->L, dt_, disc_);
  }
  lag_.configure(model_.airframe, dt_);
  history_.configure(static_cast<int>(std::lround(params_.switch_lookback / dt_)));
  obs_b_free_ = params_.observer_filter > 0.0 ? -std::expm1(-params_.observer_filter * dt_) : 1.0;
  obs_b_cut_ = params_.observer_filter_cut > 0.0 ? -std::expm1(-params_.observer_filter_cut * dt_) : 1.0;
  obs_b_ = obs_b_free_;
  side_live_ = params_.observer && !model_.cut_hold && model_.kerf_slides_sideways;
  side_ndo_.configure(base_L_[kY], dt_, disc_);
}

void NdoNftsmController::reset(const RigidBodyState& s, const RotorVec& w) {
  const Euler e = eulerFromQuaternion(s.q_EB);
  const Vec3 rate = eulerRateMatrix(e) * s.omega_B;
  mode_.reset();
  lag_.reset(w);
  for (int i = 0; i < kChannels; ++i) ndo_[i].configure(base_L_[i], dt_, disc_);
  for (int i = 0; i < 3; ++i) ndo_[i].reset(model_.J_free[i], rate[i]);
  for (int i = 0; i < 3; ++i) ndo_[kX + i].reset(model_.mass, s.v_EB_E[i]);
  for (int i = 0; i < 3; ++i) {
    v_f_[i] = rate[i];
    v_f_[kX + i] = s.v_EB_E[i];
  }
  obs_filter_reset_ = true;
  side_v_f_ = -std::sin(e.psi) * s.v_EB_E.x() + std::cos(e.psi) * s.v_EB_E.y();
  side_ndo_.reset(model_.mass, side_v_f_);
  side_filter_reset_ = true;
  const AllocationInput now = model_.allocator.wrenchOf(w.cwiseProduct(w), AllocationMode::FreeFlight);
  outer_.reset(e, now, model_.outer_every);
  out_ = ControlOutput{};
  out_.demand = now;
  history_.reset(out_.demand, out_.d_hat);
}

void NdoNftsmController::setMode(FlightMode mode) { mode_.request(mode); }

double NdoNftsmController::cuttingBandwidth(int i) const {
  // The discrete loop "rotor spin-up torque -> body rate -> L M v in d_hat -> command" has a
  // per-step gain ~ L dt (J'/J - 1) with the body's free inertia J: it must stay well below 1.
  // L J / J' keeps the free-flight velocity gain; 4 times it (0.46 per step on pitch) is the
  // largest multiple that kept the idealised cut's attitude within 1 deg. On the axes that turn
  // about O_C the multiple is controller.cut_observer_gain (4 by default; the real-world cut's
  // physical kerf, which holds the tip vertically only, takes 6 on pitch: docs/control.md). The
  // axes a physical kerf leaves free keep 4.
  constexpr double kFreeAxisGain = 4.0;
  const double gain = model_.pivot_axes[i] > 0.5 ? params_.cut_observer_gain : kFreeAxisGain;
  return std::min(cut_L_[i], gain * cut_L_[i] * model_.J_free[i] / model_.J_pivot[i]);
}

double NdoNftsmController::translationalEstimate(int axis, double psi) const {
  if (!params_.observer) return 0.0;
  if (!mode_.cutting()) return ndo_[kX + axis].estimate(model_.mass, v_f_[kX + axis]);
  if (!side_live_ || axis == 2) return saved_dhat_[kX + axis];  // held while cutting
  // Horizontal, physical kerf: the estimate held from the contact plus, across the heading (Y_K
  // in E: (-s(psi), c(psi))), cutAcrossExcess.
  const double excess = cutAcrossExcess(psi);
  return saved_dhat_[kX + axis] + excess * (axis == 0 ? -std::sin(psi) : std::cos(psi));
}

double NdoNftsmController::cutAcrossExcess(double psi) const {
  // The live across-feed estimate's change from the held one beyond side_force_deadband (N).
  // Within the band the kerf's friction holds the blade (kerf_friction 0.35 of the 5-15 N its
  // walls carry) and the held estimate with the position law is enough: the full live estimate
  // there pushed the blade sideways through that friction towards a position estimate with
  // centimetres of error (kerf side force up to 4.9 N, roll 1.8 deg off; `amfce run cut`
  // roll/pitch deviation 1.42 deg instead of 0.88). A side force beyond it slides the blade
  // along the slot, and the estimate's change beyond the band is what the roll must answer.
  const double held = -std::sin(psi) * saved_dhat_[kX] + std::cos(psi) * saved_dhat_[kY];
  const double band = params_.side_force_deadband;
  const double change = side_ndo_.estimate(model_.mass, side_v_f_) - held;
  return change > band ? change - band : (change < -band ? change + band : 0.0);
}

void NdoNftsmController::updateSideObserver(const ControlOutput& out, const Vec3& rate) {
  const double m = model_.mass, cp = side_cp_, sp = side_sp_;
  const ChannelModel& cx = out.channel[kX];
  const ChannelModel& cy = out.channel[kY];
  // m v_dot = -G + T + d across the heading; K turns at psi_dot, so G = m psi_dot v_along.
  const double T = -sp * cx.T + cp * cy.T;
  const double G = m * rate[2] * (cp * cx.v + sp * cy.v);
  if (side_filter_reset_) {
    side_G_f_ = G;
    side_T_f_ = T;
    side_filter_reset_ = false;
  } else {
    side_G_f_ = lowPass(side_G_f_, G, obs_b_free_);
    side_T_f_ = lowPass(side_T_f_, T, obs_b_free_);
  }
  side_ndo_.update(m, side_v_f_, side_G_f_, side_T_f_, dt_);
}

void NdoNftsmController::outerLoop(const RigidBodyState& s, const Euler& e, const Reference& ref) {
  const double m = model_.mass;
  // Altitude, mass form (C3): the law's acceleration and the observer's force (eq 43-44).
  const NftsmTerms tz = law_[kZ].evaluate(s.p_EB_E.z() - ref.p_E.z(), s.v_EB_E.z() - ref.v_E.z());
  // Horizontal channels in E (C6, eq 48-51).
  const NftsmTerms tx = law_[kX].evaluate(s.p_EB_E.x() - ref.p_E.x(), s.v_EB_E.x() - ref.v_E.x());
  const NftsmTerms ty = law_[kY].evaluate(s.p_EB_E.y() - ref.p_E.y(), s.v_EB_E.y() - ref.v_E.y());
  OuterDemand a;
  a.v_err_x = ref.v_E.x() - s.v_EB_E.x();
  a.v_err_y = ref.v_E.y() - s.v_EB_E.y();
  a.a_ref_x = ref.a_E.x();
  a.a_ref_y = ref.a_E.y();
  a.a_z = ref.a_E.z() + tz.e2_ddot_cmd;
  a.d_z = translationalEstimate(2, e.psi);
  a.a_x = ref.a_E.x() + tx.e2_ddot_cmd - translationalEstimate(0, e.psi) / m;
  a.a_y = ref.a_E.y() + ty.e2_ddot_cmd - translationalEstimate(1, e.psi) / m;
  outer_.update(e, a, mode_.cutting(), model_, params_);
}

const ControlOutput& NdoNftsmController::update(const RigidBodyState& s, const Reference& ref) {
  const CascadeFrame f = makeFrame(model_, s, mode_.mode());
  const Euler& e = f.e;
  const Vec3& rate = f.rate;
  const bool cutting = f.cutting;
  const Vec3& J = f.J;
  const Vec3& tau_g = f.tau_g;
  const bool switching = mode_.pending();
  // The observers' velocity input, low-passed (the law itself reads the unfiltered rates).
  for (int i = 0; i < 3; ++i) {
    v_f_[i] = lowPass(v_f_[i], rate[i], obs_b_);
    v_f_[kX + i] = lowPass(v_f_[kX + i], s.v_EB_E[i], obs_b_);
  }
  if (side_live_) {
    // c(psi), s(psi): the heading X_K is the horizontal projection of X_B (Z-Y-X angles,
    // |theta| < 90 deg), which costs one square root instead of a sine and a cosine.
    const double hx = f.R_EB(0, 0), hy = f.R_EB(1, 0), inv = 1.0 / std::sqrt(hx * hx + hy * hy);
    side_cp_ = hx * inv;
    side_sp_ = hy * inv;
    const double v_side = -side_sp_ * s.v_EB_E.x() + side_cp_ * s.v_EB_E.y();  // m/s, Y_K
    side_v_f_ = lowPass(side_v_f_, v_side, obs_b_free_);
    if (landed_) side_ndo_.setEstimate(0.0, model_.mass, side_v_f_);
  }
  if (landed_) {
    // On the ground the observers would read the ground's reaction as the disturbance and wind
    // up against it (control/land_detector.hpp): held at zero until lift-off.
    for (int i = 0; i < 3; ++i) {
      ndo_[i].setEstimate(0.0, J[i], v_f_[i]);
      ndo_[kX + i].setEstimate(0.0, model_.mass, v_f_[kX + i]);
    }
  }

  if (switching) {
    // Translational estimates: saved and held while cutting, restored at release. The
    // observers change to the new mode's bandwidth and input filter; the filtered velocity
    // restarts from the measured one (the estimates are set below, so they stay bumpless).
    obs_b_ = cutting ? obs_b_cut_ : obs_b_free_;
    if (!cutting && side_live_) {
      // Released: the free-flight estimates restart from the ones the cutting mode used (held,
      // plus cutAcrossExcess across the heading): a side gust still blowing stays compensated.
      const double excess = cutAcrossExcess(e.psi);
      saved_dhat_[kX] -= excess * std::sin(e.psi);
      saved_dhat_[kY] += excess * std::cos(e.psi);
    }
    for (int i = 0; i < 3; ++i) {
      if (cutting) {  // the estimates from before the contact (SwitchHistory)
        saved_dhat_[i] = history_.dHat()[i];
        saved_dhat_[kX + i] = params_.observer ? history_.dHat()[kX + i] : 0.0;
      }
      const double d_live = ndo_[kX + i].estimate(model_.mass, v_f_[kX + i]);
      v_f_[i] = rate[i];
      v_f_[kX + i] = s.v_EB_E[i];
      ndo_[kX + i].configure(cutting ? cut_L_[kX + i] : base_L_[kX + i], dt_, disc_);
      ndo_[kX + i].setEstimate(cutting ? d_live : saved_dhat_[kX + i], model_.mass, v_f_[kX + i]);
    }
    // Bumpless transfer of the outer loop: blend from the last outputs to the new mode's.
    outer_.beginSwitch(mode_.mode());
  }
  if (outer_.due(switching)) {
    outerLoop(s, e, ref);
    outer_.blend(params_.switch_blend);
  }
  outer_.advance(dt_, params_.attitude_filter, params_.attitude_demand_filter);

  // Inner loop, eq 38 per channel: U = G - d_hat + M (q_ddot_ref - N - R) (errata N3).
  const std::array<double, 3> q{e.phi, e.theta, e.psi};
  const std::array<double, 3> q_ref{outer_.phi_f.x, outer_.theta_f.x, ref.psi};
  const std::array<double, 3> qd_ref{outer_.phi_f.xd, outer_.theta_f.xd, ref.psi_dot};
  const std::array<double, 3> qdd_ref{outer_.phi_f.xdd, outer_.theta_f.xdd, ref.psi_ddot};
  const Vec3 G = couplingTerms(rate, J);
  Vec3 a_cmd;
  for (int i = 0; i < 3; ++i) {
    const NftsmTerms t = law_[i].evaluate(wrapAngle(q[i] - q_ref[i]), rate[i] - qd_ref[i]);
    a_cmd[i] = qdd_ref[i] + t.e2_ddot_cmd;
  }
  if (switching) {
    if (cutting) {
      // Into cutting: save the free-flight estimates; hold the translational ones (the contact
      // constrains the translation, see the observer update below); choose the attitude
      // estimates so the torque command stays continuous, the last demand expressed about the
      // new rotation centre (tau_C = tau_CoM - r_C x F, M11).
      const Vec3 U_target = model_.torqueAboutContact(history_.demand());
      for (int i = 0; i < 3; ++i) {
        const double d_new = params_.observer ? G[i] + J[i] * a_cmd[i] - tau_g[i] - U_target[i] : 0.0;
        // Bound the observer's velocity gain L M: at high frequency the body still turns with J
        // (the kerf's hold is compliant), and L J' would make the loop through the rotors'
        // instant spin-up torque unstable at the sampling rate (see cuttingBandwidth).
        ndo_[i].configure(cuttingBandwidth(i), dt_, disc_);
        ndo_[i].setEstimate(d_new, J[i], v_f_[i]);
      }
    } else {
      // Out of cutting (the branch has fallen away, the kerf forces are gone): restore the
      // free-flight estimates saved at contact, so the torque on the body, not the command,
      // stays continuous across the release.
      for (int i = 0; i < 3; ++i) {
        ndo_[i].configure(base_L_[i], dt_, disc_);
        ndo_[i].setEstimate(saved_dhat_[i], J[i], v_f_[i]);
      }
    }
    obs_filter_reset_ = true;  // G and T change their meaning with the rotation centre
    mode_.done();
  }
  Vec3 U;
  for (int i = 0; i < 3; ++i) {
    const double d_hat = params_.observer ? ndo_[i].estimate(J[i], v_f_[i]) : 0.0;
    U[i] = G[i] - d_hat + J[i] * a_cmd[i] - tau_g[i];
    out_.d_hat[i] = d_hat;
  }

  finishStep(out_, model_, lag_, outer_, f, G, U, s, ref.psi, mode_.mode());
  for (int i = 0; i < 3; ++i) {
    // Logged: the live estimate (the observers keep observing the contact while cutting).
    out_.d_hat[kX + i] = params_.observer ? ndo_[kX + i].estimate(model_.mass, v_f_[kX + i]) : 0.0;
  }
  if (landed_) {
    obs_filter_reset_ = true;  // the observers restart from the inputs of the first airborne step
    side_filter_reset_ = true;
  } else if (params_.observer) {
    if (side_live_) updateSideObserver(out_, rate);
    // While cutting, the translational estimates keep tracking the contact forces (logged), but
    // the position law uses the values held from the contact instant: the kerf constrains the
    // translation, and a law that integrated the contact force would fight the constraint (the
    // lift drifts until the kerf carries part of the weight).
    for (int i = 0; i < kChannels; ++i) {
      const ChannelModel& c = out_.channel[i];
      if (obs_filter_reset_) {
        G_f_[i] = c.G;
        T_f_[i] = c.T;
      } else {
        G_f_[i] = lowPass(G_f_[i], c.G, obs_b_);
        T_f_[i] = lowPass(T_f_[i], c.T, obs_b_);
      }
      ndo_[i].update(c.M, v_f_[i], G_f_[i], T_f_[i], dt_);
    }
    obs_filter_reset_ = false;
  }
  history_.push(out_.demand, out_.d_hat);
  return out_;
}

}  // namespace amfce
