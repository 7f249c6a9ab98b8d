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
  /// Observer estimate of a translational channel (N, E axes); held while cutting.
  double translationalEstimate(int axis) const;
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
  bool landed_ = false;           // on the ground (land detector): observers held at zero
  ControlOutput out_{};
};

}  // namespace amfce
