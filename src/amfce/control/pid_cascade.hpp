// Baseline `pid`: a cascaded PID in the style of PX4's multicopter position and attitude
// controllers, behind the same Controller interface, allocator and operating modes as the
// paper's controller (docs/baselines.md).
//
// Position (rate_outer, per E axis): v_sp = v_ref + sat(P (p_ref - p), vel_max); velocity PID
//   a = a_ref + vel_P e_v + I - vel_D (a_meas - a_ref),  I_dot = vel_I e_v (anti-windup below),
// a_meas the low-passed difference of the measured velocity (derivative on measurement, no
// kick from a reference step). The desired acceleration goes through the shared outer stage:
// F_t from the altitude demand (mass form), (a_x, a_y) into K, eq 47 in free flight and eq 46
// while cutting, with the lift and roll held from contact, the feed force, and the blend.
// Anti-windup as PX4: the vertical integrator stops while the lift is at a limit in the
// error's direction; the horizontal one has tracking anti-windup (gain 2 / vel_P) on the
// acceleration the tilt limit lets through; both are limited to +-i_max. Cascade anti-windup:
// all three hold while the attitude lags its (prefiltered) reference by more than track_zone
// (the inner loop cannot deliver the demand yet). While cutting the integrators are held (as
// the paper's controller holds its translational estimates).
//
// Attitude (rate_inner): Euler errors -> Euler-rate setpoint qd_ref + sat(P e, rate_max) ->
// body-rate setpoint (inverse of eq 8); body-rate PID with derivative on the measured angular
// acceleration:
//   alpha_cmd = alpha_ff + rate_P e_w - rate_D (alpha_meas - alpha_ff),
//   U = J alpha_cmd + I_tau (- tau_g while cutting),  I_tau_dot = J rate_I e_w,
// J the inertia about the CoM in free flight and J' about the contact point while cutting
// (eq 30); the integral is a torque, frozen while the allocator sacrifices that axis and
// limited to +-i_max. At contact it is set so the torque command is continuous (the last
// demand expressed about O_C); at release the free-flight value saved at contact comes back
// (as the paper's controller does with its attitude estimates).
#pragma once

#include "amfce/control/cascade.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// The tuning rule of docs/baselines.md for one P -> PI(D) cascade channel: the lag-free
/// closed loop has the linearised NFTSM's (omega_n, zeta) and a third (integrator) pole at
/// omega_n / integrator_ratio; tau_D (s) is the D/P ratio, and P, I are scaled by (1 + D) so
/// the derivative on measurement leaves that closed loop unchanged. The P-term limit is the
/// speed with which the NFTSM channel approaches from |e1| = Delta (msat saturated).
struct MatchedPid {
  double P = 0.0;       // 1/s, outer (position or attitude) gain
  double inner_P = 0.0; // 1/s
  double inner_I = 0.0; // 1/s^2
  double inner_D = 0.0; // -
  double limit = 0.0;   // u/s, limit of the P term (the NFTSM channel's approach speed from |e1| = Delta)
};
inline constexpr double kPidIntegratorRatio = 10.0;
MatchedPid matchedPid(const ChannelGains& nftsm, double tau_D, double integrator_ratio = kPidIntegratorRatio);

class PidCascadeController final : public CascadeController {
 public:
  PidCascadeController(const ControllerParams& params, const PlantParams& nominal);

  const char* name() const override { return "pid"; }

 private:
  void resetLaws(const RigidBodyState& s, const Euler& e) override;
  void beginStep(const CascadeFrame& f, const RigidBodyState& s, bool switching) override;
  OuterDemand positionLaw(const CascadeFrame& f, const RigidBodyState& s, const Reference& ref) override;
  /// The position integrators' anti-windup and step, on the outer stage's outputs.
  void afterPositionLaw(const CascadeFrame& f) override;
  Vec3 attitudeLaw(const CascadeFrame& f, const RigidBodyState& s, const AttitudeTarget& t, const Vec3& G,
                   bool switching) override;
  void endStep(const CascadeFrame& f) override;

  std::array<const PidPositionGains*, 3> pos_{};
  std::array<const PidAttitudeGains*, 3> att_{};
  // Position loop.
  Vec3 vel_int_ = Vec3::Zero();  // m/s^2, integral term
  Vec3 v_prev_ = Vec3::Zero();   // m/s, velocity at the last outer step
  Vec3 acc_f_ = Vec3::Zero();    // m/s^2, low-passed measured acceleration
  double outer_elapsed_ = 0.0;   // s since the last outer step
  double outer_dt_ = 0.0;        // s, the period of this outer step
  Vec3 e_v_ = Vec3::Zero();      // m/s, E: velocity error of this outer step
  Vec3 a_dem_ = Vec3::Zero();    // m/s^2, E: acceleration demand of this outer step
  // Attitude loop.
  Vec3 rate_int_ = Vec3::Zero();        // N m, integral torque
  Vec3 rate_int_saved_ = Vec3::Zero();  // N m, free-flight value saved at contact
  Vec3 omega_prev_ = Vec3::Zero();      // rad/s
  Vec3 alpha_f_ = Vec3::Zero();         // rad/s^2, low-passed measured angular acceleration
  double beta_rate_ = 0.0;              // low-pass coefficient per inner step
};

}  // namespace amfce
