#include "amfce/control/ndo_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {
namespace {

/// One step of the first-order low-pass y += b (x - y); b = 1 passes x exactly.
inline double lowPass(double y, double x, double b) { return b >= 1.0 ? x : y + b * (x - y); }

}  // namespace

void NdoEstimator::configure(const CascadeModel& model, const ControllerParams& params) {
  dt_ = model.dt;
  mass_ = model.mass;
  J_free_ = model.J_free;
  J_pivot_ = model.J_pivot;
  pivot_axes_ = model.pivot_axes;
  cut_observer_gain_ = params.cut_observer_gain;
  side_force_deadband_ = params.side_force_deadband;
  const ChannelSet& g = params.gains;
  const std::array<const ChannelGains*, kChannels> gs{&g.roll, &g.pitch, &g.yaw, &g.x, &g.y, &g.z};
  disc_ = params.observer_discretisation == "zoh" ? NdoDiscretisation::zoh : NdoDiscretisation::euler;
  for (int i = 0; i < kChannels; ++i) {
    base_L_[i] = gs[i]->L;
    cut_L_[i] = gs[i]->L_cut;
    ndo_[i].configure(gs[i]->L, dt_, disc_);
  }
  obs_b_free_ = params.observer_filter > 0.0 ? -std::expm1(-params.observer_filter * dt_) : 1.0;
  obs_b_cut_ = params.observer_filter_cut > 0.0 ? -std::expm1(-params.observer_filter_cut * dt_) : 1.0;
  obs_b_ = obs_b_free_;
  side_live_ = !model.cut_hold && model.kerf_slides_sideways;
  side_ndo_.configure(base_L_[kY], dt_, disc_);
}

void NdoEstimator::reset(const RigidBodyState& s, const Euler& e) {
  const Vec3 rate = eulerRateMatrix(e) * s.omega_B;
  obs_b_ = obs_b_free_;  // the run starts in free flight, whatever mode the last one ended in
  saved_dhat_ = ChannelVec{};
  for (int i = 0; i < kChannels; ++i) ndo_[i].configure(base_L_[i], dt_, disc_);
  for (int i = 0; i < 3; ++i) ndo_[i].reset(J_free_[i], rate[i]);
  for (int i = 0; i < 3; ++i) ndo_[kX + i].reset(mass_, s.v_EB_E[i]);
  for (int i = 0; i < 3; ++i) {
    v_f_[i] = rate[i];
    v_f_[kX + i] = s.v_EB_E[i];
  }
  obs_filter_reset_ = true;
  side_v_f_ = -std::sin(e.psi) * s.v_EB_E.x() + std::cos(e.psi) * s.v_EB_E.y();
  side_ndo_.reset(mass_, side_v_f_);
  side_filter_reset_ = true;
}

double NdoEstimator::cuttingBandwidth(int i) const {
  // The discrete loop "rotor spin-up torque -> body rate -> L M v in d_hat -> command" has a
  // per-step gain ~ L dt (J'/J - 1) with the body's free inertia J: it must stay well below 1.
  // L J / J' keeps the free-flight velocity gain; 4 times it (0.46 per step on pitch) is the
  // largest multiple that kept the idealised cut's attitude within 1 deg. On the axes that turn
  // about O_C the multiple is controller.cut_observer_gain (4 by default; the real-world cut's
  // physical kerf, which holds the tip vertically only, takes 6 on pitch: docs/control.md). The
  // axes a physical kerf leaves free keep 4.
  constexpr double kFreeAxisGain = 4.0;
  const double gain = pivot_axes_[i] > 0.5 ? cut_observer_gain_ : kFreeAxisGain;
  return std::min(cut_L_[i], gain * cut_L_[i] * J_free_[i] / J_pivot_[i]);
}

double NdoEstimator::translationalEstimate(int axis, double psi, bool cutting) const {
  if (!cutting) return ndo_[kX + axis].estimate(mass_, v_f_[kX + axis]);
  if (!side_live_ || axis == 2) return saved_dhat_[kX + axis];  // held while cutting
  // Horizontal, physical kerf: the estimate held from the contact plus, across the heading (Y_K
  // in E: (-s(psi), c(psi))), cutAcrossExcess.
  const double excess = cutAcrossExcess(psi);
  return saved_dhat_[kX + axis] + excess * (axis == 0 ? -std::sin(psi) : std::cos(psi));
}

double NdoEstimator::cutAcrossExcess(double psi) const {
  // The live across-feed estimate's change from the held one beyond side_force_deadband (N).
  // Within the band the kerf's friction holds the blade (kerf_friction 0.35 of the 5-15 N its
  // walls carry) and the held estimate with the position law is enough: the full live estimate
  // there pushed the blade sideways through that friction towards a position estimate with
  // centimetres of error (kerf side force up to 4.9 N, roll 1.8 deg off; `amfce run cut`
  // roll/pitch deviation 1.42 deg instead of 0.88). A side force beyond it slides the blade
  // along the slot, and the estimate's change beyond the band is what the roll must answer.
  const double held = -std::sin(psi) * saved_dhat_[kX] + std::cos(psi) * saved_dhat_[kY];
  const double band = side_force_deadband_;
  const double change = side_ndo_.estimate(mass_, side_v_f_) - held;
  return change > band ? change - band : (change < -band ? change + band : 0.0);
}

void NdoEstimator::observe(const CascadeFrame& f, const RigidBodyState& s, bool landed) {
  // The observers' velocity input, low-passed (the laws read the unfiltered rates).
  for (int i = 0; i < 3; ++i) {
    v_f_[i] = lowPass(v_f_[i], f.rate[i], obs_b_);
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
    if (landed) side_ndo_.setEstimate(0.0, mass_, side_v_f_);
  }
  if (landed) {
    // On the ground the observers would read the ground's reaction as the disturbance and wind
    // up against it (control/land_detector.hpp): held at zero until lift-off.
    for (int i = 0; i < 3; ++i) {
      ndo_[i].setEstimate(0.0, f.J[i], v_f_[i]);
      ndo_[kX + i].setEstimate(0.0, mass_, v_f_[kX + i]);
    }
  }
}

void NdoEstimator::beginSwitch(const CascadeFrame& f, const RigidBodyState& s, const SwitchHistory& history) {
  // Translational estimates: saved and held while cutting, restored at release. The observers
  // change to the new mode's bandwidth and input filter; the filtered velocity restarts from
  // the measured one (the estimates are set below, so they stay bumpless).
  const bool cutting = f.cutting;
  obs_b_ = cutting ? obs_b_cut_ : obs_b_free_;
  if (!cutting && side_live_) {
    // Released: the free-flight estimates restart from the ones the cutting mode used (held,
    // plus cutAcrossExcess across the heading): a side gust still blowing stays compensated.
    const double excess = cutAcrossExcess(f.e.psi);
    saved_dhat_[kX] -= excess * std::sin(f.e.psi);
    saved_dhat_[kY] += excess * std::cos(f.e.psi);
  }
  for (int i = 0; i < 3; ++i) {
    if (cutting) {  // the estimates from before the contact (SwitchHistory)
      saved_dhat_[i] = history.dHat()[i];
      saved_dhat_[kX + i] = history.dHat()[kX + i];
    }
    const double d_live = ndo_[kX + i].estimate(mass_, v_f_[kX + i]);
    v_f_[i] = f.rate[i];
    v_f_[kX + i] = s.v_EB_E[i];
    ndo_[kX + i].configure(cutting ? cut_L_[kX + i] : base_L_[kX + i], dt_, disc_);
    ndo_[kX + i].setEstimate(cutting ? d_live : saved_dhat_[kX + i], mass_, v_f_[kX + i]);
  }
}

Vec3 NdoEstimator::force(const CascadeFrame& f) const {
  return Vec3(translationalEstimate(0, f.e.psi, f.cutting), translationalEstimate(1, f.e.psi, f.cutting),
              translationalEstimate(2, f.e.psi, f.cutting));
}

void NdoEstimator::switchAttitude(const CascadeFrame& f, const Vec3& d_continuous) {
  for (int i = 0; i < 3; ++i) {
    if (f.cutting) {
      // Into cutting: the torque command stays continuous. Bound the observer's velocity gain
      // L M: at high frequency the body still turns with J (the kerf's hold is compliant), and
      // L J' would make the loop through the rotors' instant spin-up torque unstable at the
      // sampling rate (see cuttingBandwidth).
      ndo_[i].configure(cuttingBandwidth(i), dt_, disc_);
      ndo_[i].setEstimate(d_continuous[i], f.J[i], v_f_[i]);
    } else {
      // Out of cutting (the branch has fallen away, the kerf forces are gone): the free-flight
      // estimates saved at contact, so the torque on the body, not the command, stays continuous.
      ndo_[i].configure(base_L_[i], dt_, disc_);
      ndo_[i].setEstimate(saved_dhat_[i], f.J[i], v_f_[i]);
    }
  }
  obs_filter_reset_ = true;  // G and T change their meaning with the rotation centre
}

Vec3 NdoEstimator::torque(const CascadeFrame& f) const {
  return Vec3(ndo_[0].estimate(f.J[0], v_f_[0]), ndo_[1].estimate(f.J[1], v_f_[1]), ndo_[2].estimate(f.J[2], v_f_[2]));
}

Vec3 NdoEstimator::liveForce() const {
  return Vec3(ndo_[kX].estimate(mass_, v_f_[kX]), ndo_[kY].estimate(mass_, v_f_[kY]),
              ndo_[kZ].estimate(mass_, v_f_[kZ]));
}

void NdoEstimator::updateSideObserver(const ControlOutput& out, const Vec3& rate) {
  const double m = mass_, cp = side_cp_, sp = side_sp_;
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

void NdoEstimator::update(const ControlOutput& out, const CascadeFrame& f, bool landed) {
  if (landed) {
    obs_filter_reset_ = true;  // the observers restart from the inputs of the first airborne step
    side_filter_reset_ = true;
    return;
  }
  if (side_live_) updateSideObserver(out, f.rate);
  // While cutting, the translational estimates keep tracking the contact forces (logged, and
  // liveForce), while force() gives the values held from the contact instant.
  for (int i = 0; i < kChannels; ++i) {
    const ChannelModel& c = out.channel[i];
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

}  // namespace amfce
