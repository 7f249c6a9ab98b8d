// The paper's controller (Section 3): NDO + NFTSM per channel, cascaded.
//
// Outer loop (position, rate_outer): altitude in mass form (eq 41-44, C3) gives F_t; the two
// horizontal channels run in E (C6) and are rotated into the yaw frame K (eq 39) to give
// (u1, u2) of eq 45, mapped to (phi_des, theta_des, F_h) by eq 47 in free flight and eq 46
// while cutting (labels per C4). Inner loop (attitude, rate_inner): eq 38 for roll, pitch and
// yaw; in cutting mode the inertia is J' about the contact point (eq 30, M11), the allocation
// is eq 31, and the gravity moment about O_C is a known term. Observers (eq 36-37, 43, 50,
// errata N4) see the force and torque actually applied: the allocation's saturated output
// passed through a model of the rotor lag (T_r, Table 1). The maps, the cutting holds, the
// blend, the rotor-lag model and the nominal model are shared with the baselines
// (cascade_common.hpp).
#pragma once

#include "amfce/control/cascade_common.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/control/ndo.hpp"
#include "amfce/control/nftsm.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

class NdoNftsmController final : public Controller {
 public:
  /// `nominal` is the controller's model of the vehicle (the plant may differ from it).
  NdoNftsmController(const ControllerParams& params, const PlantParams& nominal);

  const char* name() const override { return params_.observer ? "ndo_nftsm" : "nftsm"; }
  void reset(const RigidBodyState& s, const RotorVec& w) override;
  void setMode(FlightMode mode) override;
  void setLanded(bool landed) override { landed_ = landed; }
  const ControlOutput& update(const RigidBodyState& estimate, const Reference& ref) override;

  double dt() const { return dt_; }

 private:
  void outerLoop(const RigidBodyState& s, const Euler& e, const Reference& ref);
  /// Observer estimate of a translational channel (N, E axes); held while cutting, except across
  /// the feed with a kerf that lets the blade slide sideways (side_live_).
  double translationalEstimate(int axis, double psi) const;
  /// While cutting with side_live_: what the position law adds to the held estimate across the
  /// feed (N, along Y_K).
  double cutAcrossExcess(double psi) const;
  /// One step of the across-feed observer (side_ndo_), after the allocation (N, K frame).
  void updateSideObserver(const ControlOutput& out, const Vec3& rate);
  /// Observer bandwidth of attitude channel i while cutting (1/s).
  double cuttingBandwidth(int i) const;

  ControllerParams params_;
  CascadeModel model_;
  double dt_ = 1e-3;  // s, inner period
  std::array<Nftsm, kChannels> law_{};
  std::array<Ndo, kChannels> ndo_{};
  ChannelVec base_L_{};  // 1/s, observer bandwidths of Table 2 layout (free flight)
  ChannelVec cut_L_{};   // 1/s, the same while cutting (before the contact-inertia bound)
  NdoDiscretisation disc_ = NdoDiscretisation::euler;
  RotorLagModel lag_;
  ModeSwitch mode_;
  SwitchHistory history_;
  OuterStage outer_;
  ChannelVec saved_dhat_{};  // estimates saved at contact (attitude: free flight; translation: held)
  // Observer inputs through one first-order low-pass (controller.observer_filter): the rate or
  // velocity v, the coupling G and the applied T of every channel, so that the observer's
  // model M v_dot = -G + T + d still holds for the filtered signals and d_hat estimates the
  // filtered disturbance, while the velocity feedthrough c M v no longer passes sensor noise
  // above the cutoff.
  double obs_b_ = 1.0;       // -, filter step 1 - exp(-w_f dt) of the present mode (1: no filter)
  double obs_b_free_ = 1.0, obs_b_cut_ = 1.0;
  ChannelVec v_f_{}, G_f_{}, T_f_{};
  bool obs_filter_reset_ = true;  // set G_f, T_f to the next inputs (start, mode switch)
  // Across the feed (Y_K, the horizontal axis normal to the heading) a physical kerf holds the
  // blade by friction alone (CascadeModel::kerf_slides_sideways): a side gust pushes the vehicle
  // along the slot, and an estimate held from before the contact leaves only the slow position
  // law against it (a 10 m/s gust slid the blade 8 cm sideways off the branch). This observer
  // runs in free flight and in the cut alike, with the free-flight bandwidth gains.y.L and input
  // filter (observer_filter): channel m v_dot = -G + T + d with v = -s(psi) v_x + c(psi) v_y
  // (m/s), T the applied force across the heading (N) and G = m psi_dot v_along, the rotation of
  // K. While cutting its estimate replaces the held one across the feed; along the feed the
  // held estimate stays (the kerf's bottom resists there).
  bool side_live_ = false;
  Ndo side_ndo_;
  double side_v_f_ = 0.0, side_G_f_ = 0.0, side_T_f_ = 0.0;  // m/s, N, N (filtered inputs)
  double side_cp_ = 1.0, side_sp_ = 0.0;  // -, c(psi), s(psi) of this step's estimate (heading)
  bool side_filter_reset_ = true;
  bool landed_ = false;           // on the ground (land detector): observers held at zero
  ControlOutput out_{};
};

}  // namespace amfce
