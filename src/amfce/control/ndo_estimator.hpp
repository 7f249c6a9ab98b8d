// The paper's disturbance estimator: one NDO per channel (eq 36-37, 43, 50; errata N4), the
// `ndo_nftsm` controller's. The observers see the force and torque actually applied (the
// allocation's saturated output through the rotor-lag model, out.channel).
//
// * Inputs: the rate or velocity v, the coupling G and the applied T of every channel through one
//   first-order low-pass (controller.observer_filter, observer_filter_cut while cutting), so
//   that the model M v_dot = -G + T + d still holds for the filtered signals and d_hat estimates
//   the filtered disturbance, while the velocity feedthrough c M v no longer passes sensor noise
//   above the cutoff.
// * Translation while cutting: the estimates from before the contact (SwitchHistory) are held
//   for the position law (the kerf constrains the translation; a law that integrated the
//   contact force would fight the constraint), the live ones are logged; at the release the
//   held ones come back.
// * Attitude at a switch: into cutting the estimates are chosen so that the torque command stays
//   continuous, with the bandwidth bound of cuttingBandwidth; out of cutting the free-flight
//   estimates saved at contact come back, so the torque on the body stays continuous.
// * Across the feed (Y_K, the horizontal axis normal to the heading) a physical kerf holds the
//   blade by friction alone (CascadeModel::kerf_slides_sideways): a side gust pushes the vehicle
//   along the slot, and an estimate held from before the contact leaves only the slow position
//   law against it (a 10 m/s gust slid the blade 8 cm sideways off the branch). A side observer
//   runs in free flight and in the cut alike, with the free-flight bandwidth gains.y.L and input
//   filter (observer_filter): channel m v_dot = -G + T + d with v = -s(psi) v_x + c(psi) v_y
//   (m/s), T the applied force across the heading (N) and G = m psi_dot v_along, the rotation
//   of K. While cutting its estimate's change beyond side_force_deadband is added to the held
//   one across the feed; along the feed the held estimate stays (the kerf's bottom resists).
//   Only with cut_hold off and a kerf that lets the blade slide sideways.
// * On the ground (land detector) the observers are held at zero.
#pragma once

#include <array>

#include "amfce/control/disturbance_estimator.hpp"
#include "amfce/control/ndo.hpp"

namespace amfce {

class NdoEstimator final : public DisturbanceEstimator {
 public:
  void configure(const CascadeModel& model, const ControllerParams& params) override;
  void reset(const RigidBodyState& s, const Euler& e) override;
  void observe(const CascadeFrame& f, const RigidBodyState& s, bool landed) override;
  void beginSwitch(const CascadeFrame& f, const RigidBodyState& s, const SwitchHistory& history) override;
  Vec3 force(const CascadeFrame& f) const override;
  void switchAttitude(const CascadeFrame& f, const Vec3& d_continuous) override;
  Vec3 torque(const CascadeFrame& f) const override;
  Vec3 liveForce() const override;
  void update(const ControlOutput& out, const CascadeFrame& f, bool landed) override;

 private:
  /// Observer estimate of a translational channel (N, E axes) for the position law; held while
  /// cutting, except across the feed with side_live_.
  double translationalEstimate(int axis, double psi, bool cutting) const;
  /// While cutting with side_live_: what the position law adds to the held estimate across the
  /// feed (N, along Y_K).
  double cutAcrossExcess(double psi) const;
  /// One step of the across-feed observer (side_ndo_), after the allocation (N, K frame).
  void updateSideObserver(const ControlOutput& out, const Vec3& rate);
  /// Observer bandwidth of attitude channel i while cutting (1/s).
  double cuttingBandwidth(int i) const;

  double dt_ = 1e-3;  // s, inner period
  double mass_ = 0.0;                 // kg, nominal
  Vec3 J_free_ = Vec3::Zero();        // kg m^2, about the CoM
  Vec3 J_pivot_ = Vec3::Zero();       // kg m^2, about O_C
  Vec3 pivot_axes_ = Vec3::Ones();    // per B axis: 1 turns about O_C while cutting
  double cut_observer_gain_ = 4.0;    // -, controller.cut_observer_gain
  double side_force_deadband_ = 0.0;  // N
  std::array<Ndo, kChannels> ndo_{};
  ChannelVec base_L_{};  // 1/s, observer bandwidths of Table 2 layout (free flight)
  ChannelVec cut_L_{};   // 1/s, the same while cutting (before the contact-inertia bound)
  NdoDiscretisation disc_ = NdoDiscretisation::euler;
  ChannelVec saved_dhat_{};  // estimates saved at contact (attitude: free flight; translation: held)
  double obs_b_ = 1.0;       // -, filter step 1 - exp(-w_f dt) of the present mode (1: no filter)
  double obs_b_free_ = 1.0, obs_b_cut_ = 1.0;
  ChannelVec v_f_{}, G_f_{}, T_f_{};
  bool obs_filter_reset_ = true;  // set G_f, T_f to the next inputs (start, mode switch)
  bool side_live_ = false;
  Ndo side_ndo_;
  double side_v_f_ = 0.0, side_G_f_ = 0.0, side_T_f_ = 0.0;  // m/s, N, N (filtered inputs)
  double side_cp_ = 1.0, side_sp_ = 0.0;  // -, c(psi), s(psi) of this step's estimate (heading)
  bool side_filter_reset_ = true;
};

}  // namespace amfce
