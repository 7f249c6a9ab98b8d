// The disturbance estimator of the NFTSM cascade (eq 38: U = G - d_hat + M (q_ddot_ref - N - R);
// eq 43-44, 50-51: the position law subtracts the translational estimate). The NFTSM laws read
// the estimates through this interface only; the estimator decides how it observes, what it
// holds while cutting and how it stays bumpless across a mode switch.
//
// The controller calls, in each step (control/cascade.hpp for the whole sequence):
//   observe            before the laws: this step's state (and, on the ground, hold at zero)
//   beginSwitch        at a switch, before the outer loop (SwitchHistory: the estimates of
//                      controller.switch_lookback before the switch)
//   force              in the position law (when the outer loop runs)
//   switchAttitude     at a switch, in the attitude law
//   torque             in the attitude law
//   liveForce, update  after the allocation (out.channel: the applied wrench of this step)
//
// Implementations: NdoEstimator (control/ndo_estimator.hpp, the paper's NDO set, `ndo_nftsm`)
// and NullDisturbanceEstimator (no estimate, `nftsm`). No heap allocation in any step call.
#pragma once

#include "amfce/control/cascade_common.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"

namespace amfce {

class DisturbanceEstimator {
 public:
  virtual ~DisturbanceEstimator() = default;
  /// Once, by the controller's constructor: the nominal model and the loop timing, the parameters.
  virtual void configure(const CascadeModel& model, const ControllerParams& params) = 0;
  /// At the controller's reset: state s at rest, Euler angles e; estimates 0.
  virtual void reset(const RigidBodyState& s, const Euler& e) = 0;
  /// Start of each step: f the frame of this step (the new mode's at a switch), s the state
  /// estimate; `landed`: on the ground, the estimates are held at zero.
  virtual void observe(const CascadeFrame& f, const RigidBodyState& s, bool landed) = 0;
  /// First step in a new mode (f.cutting), before the position law; `history` holds the
  /// controller's logged estimates of switch_lookback before the switch.
  virtual void beginSwitch(const CascadeFrame& f, const RigidBodyState& s, const SwitchHistory& history) = 0;
  /// The force the position law compensates (N, E, per axis): a_E -= F / m horizontally, and
  /// F_z is added to the lift equation m (g - a_z) + F_z.
  virtual Vec3 force(const CascadeFrame& f) const = 0;
  /// First step in a new mode, in the attitude law: into cutting, d_continuous (N m per Euler
  /// channel) is the attitude estimate that keeps the torque command continuous (the last
  /// demand about the new rotation centre); out of cutting it is not computed (zero).
  virtual void switchAttitude(const CascadeFrame& f, const Vec3& d_continuous) = 0;
  /// The attitude estimate (N m per Euler channel) the law subtracts.
  virtual Vec3 torque(const CascadeFrame& f) const = 0;
  /// The live translational estimate (N, E) the log shows (it may differ from force() while
  /// cutting, when the law uses values held from the contact instant).
  virtual Vec3 liveForce() const = 0;
  /// End of the step: out.channel[i] is channel i's model with the applied input of this step.
  virtual void update(const ControlOutput& out, const CascadeFrame& f, bool landed) = 0;
};

/// No estimate: every estimate is zero (the `nftsm` controller: the NFTSM laws alone).
class NullDisturbanceEstimator final : public DisturbanceEstimator {
 public:
  void configure(const CascadeModel&, const ControllerParams&) override {}
  void reset(const RigidBodyState&, const Euler&) override {}
  void observe(const CascadeFrame&, const RigidBodyState&, bool) override {}
  void beginSwitch(const CascadeFrame&, const RigidBodyState&, const SwitchHistory&) override {}
  Vec3 force(const CascadeFrame&) const override { return Vec3::Zero(); }
  void switchAttitude(const CascadeFrame&, const Vec3&) override {}
  Vec3 torque(const CascadeFrame&) const override { return Vec3::Zero(); }
  Vec3 liveForce() const override { return Vec3::Zero(); }
  void update(const ControlOutput&, const CascadeFrame&, bool) override {}
};

}  // namespace amfce
