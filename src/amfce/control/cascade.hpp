// The cascade's sequence, shared by every cascaded controller (ndo_nftsm / nftsm, pid, smc):
// one control step is
//
//   frame (attitude, Euler rates, mode's inertia and gravity moment; makeFrame)
//   -> beginStep            the laws' per-step inputs (an estimator's measurement update)
//   -> at a pending switch: the outer stage's bumpless blend starts (OuterStage::beginSwitch)
//   -> when due (rate_outer, and at a switch):
//        positionLaw -> OuterStage::update (eq 41-47, the cutting holds) -> afterPositionLaw
//        -> OuterStage::blend
//   -> OuterStage::advance  (the prefiltered attitude reference, its rate and acceleration)
//   -> attitudeLaw          U per Euler channel, and at a switch its own bumpless transfer
//   -> allocation of [F_t, F_h, U], the rotor-lag model, the channel models (finishStep)
//   -> endStep              the laws' updates after the applied wrench is known
//   -> SwitchHistory::push
//
// A controller derives from CascadeController and supplies only its laws: resetLaws,
// positionLaw, attitudeLaw (pure), and the optional beginStep, afterPositionLaw, endStep.
// See docs/api.md ("Where extensions go") and docs/control.md.
#pragma once

#include <array>

#include "amfce/control/cascade_common.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// The attitude channels' present angles and reference in one step: roll and pitch from the
/// outer stage's prefilter, yaw from the mission (Euler Z-Y-X, rad, rad/s, rad/s^2).
struct AttitudeTarget {
  std::array<double, 3> q{};        // rad, present (phi, theta, psi)
  std::array<double, 3> q_ref{};    // rad
  std::array<double, 3> qd_ref{};   // rad/s
  std::array<double, 3> qdd_ref{};  // rad/s^2
};

class CascadeController : public Controller {
 public:
  void reset(const RigidBodyState& s, const RotorVec& w) final;
  void setMode(FlightMode mode) final { mode_.request(mode); }
  void setLanded(bool landed) final { landed_ = landed; }
  const ControlOutput& update(const RigidBodyState& estimate, const Reference& ref) final;

  double dt() const { return model_.dt; }  // s, inner period

 protected:
  /// `nominal` is the controller's model of the vehicle (the plant may differ from it).
  CascadeController(const ControllerParams& params, const PlantParams& nominal);

  /// At reset, after the shared state: the laws' own state (integrators, estimators) from the
  /// state s at rest, Euler angles e.
  virtual void resetLaws(const RigidBodyState& s, const Euler& e) = 0;
  /// Every step, before the outer loop; `switching`: the first step in a new mode (mode_ and f
  /// are already the new mode's).
  virtual void beginStep(const CascadeFrame& f, const RigidBodyState& s, bool switching) {
    (void)f, (void)s, (void)switching;
  }
  /// The position law, when the outer loop is due: accelerations in E and the lift's extra force.
  virtual OuterDemand positionLaw(const CascadeFrame& f, const RigidBodyState& s, const Reference& ref) = 0;
  /// After OuterStage::update turned the demand into (F_t, F_h, phi_des, theta_des), before the blend.
  virtual void afterPositionLaw(const CascadeFrame& f) { (void)f; }
  /// The attitude law: U per Euler channel (N m; about the CoM in free flight, about O_C on the
  /// pivot axes while cutting), given the coupling terms G (eq 10/30). Fills out_.d_hat[0..2].
  /// With `switching`, makes its own transfer bumpless (out_.demand still holds the last demand).
  virtual Vec3 attitudeLaw(const CascadeFrame& f, const RigidBodyState& s, const AttitudeTarget& t, const Vec3& G,
                           bool switching) = 0;
  /// After the allocation (out_ holds this step's demand, applied wrench and channel models):
  /// out_.d_hat[kX..kZ] and the laws' updates.
  virtual void endStep(const CascadeFrame& f) { (void)f; }

  ControllerParams params_;
  CascadeModel model_;
  ModeSwitch mode_;
  SwitchHistory history_;
  OuterStage outer_;
  bool landed_ = false;  // on the ground (land detector): observers and integrators held at zero
  ControlOutput out_{};

 private:
  /// Allocates [F_t, F_h, U], fills the outputs, runs the rotor-lag model and fills the channel
  /// models (inertia, coupling G, applied torque plus tau_g; mass, gravity, applied force in E).
  void finishStep(const CascadeFrame& f, const Vec3& G, const Vec3& U, const RigidBodyState& s, double psi_ref);

  RotorLagModel lag_;
};

}  // namespace amfce
