// Baseline `smc`: a classical linear sliding mode law per channel in the paper's cascade, in
// place of the NFTSM, with no observer (docs/baselines.md). Everything else is the `nftsm`
// controller's: the outer stage (eq 41-47, the cutting holds, the feed force, the blend), the
// inner loop U = G + M (q_ddot_ref + e2_dot_cmd) (- tau_g about O_C while cutting, M = J'),
// the allocator and the rotor-lag model.
//
// Per channel, e1 = q - q_ref clamped to +-e1_max (as the NFTSM channel), e2 = e1_dot:
//   s = e2 + c e1,   e2_dot_cmd = -c e2 - k sat(s / phi) - k_s s
// (boundary layer phi: linear inside, k sign(s) + k_s s outside). Then s_dot = -k sat - k_s s.
//
// Bumpless switches: without an observer to re-initialise, the change of inertia J -> J' at
// contact would step the torque command by (J' - J) q_ddot_cmd (the `nftsm` controller does
// this: ~680 rad/s of main-rotor command in the cut scenario). With smc.torque_blend the
// offset to the last demand (expressed about the new rotation centre) is faded out over
// switch_blend, as the outer-loop outputs are (TorqueBlend).
#pragma once

#include "amfce/control/cascade.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// One channel's law; finite for every input (NaN errors count as 0).
class LinearSmc {
 public:
  LinearSmc() = default;
  explicit LinearSmc(const SmcChannelGains& g) : g_(g) {}
  void setGains(const SmcChannelGains& g) { g_ = g; }
  const SmcChannelGains& gains() const { return g_; }
  /// Commanded error acceleration (u/s^2) for e1 (u), e2 (u/s).
  double evaluate(double e1, double e2) const;
  /// The sliding variable s = e2 + c e1 (u/s), e1 clamped.
  double surface(double e1, double e2) const;

 private:
  SmcChannelGains g_{};
};

/// The tuning rule of docs/baselines.md: inside the boundary layer the law is
///   e_ddot = -c K e1 - (c + K) e2,  K = k / phi + k_s,
/// so c K = omega_n^2 and c + K = 2 zeta_s omega_n with the linearised NFTSM's omega_n and
/// zeta_s = max(zeta, 1) (c + K >= 2 sqrt(c K): the linear law cannot be underdamped); c is
/// the root nearer to the NFTSM's surface slope 1/mu; k = k3; K is split between k / phi and
/// k_s as the NFTSM's R splits between k3 msat and k4 (msat slope sl: sl k3 : k4).
SmcChannelGains matchedSmc(const ChannelGains& nftsm);

class LinearSmcController final : public CascadeController {
 public:
  LinearSmcController(const ControllerParams& params, const PlantParams& nominal);

  const char* name() const override { return "smc"; }

 private:
  void resetLaws(const RigidBodyState& s, const Euler& e) override;
  OuterDemand positionLaw(const CascadeFrame& f, const RigidBodyState& s, const Reference& ref) override;
  Vec3 attitudeLaw(const CascadeFrame& f, const RigidBodyState& s, const AttitudeTarget& t, const Vec3& G,
                   bool switching) override;
  void endStep(const CascadeFrame& f) override;

  std::array<LinearSmc, kChannels> law_{};
  TorqueBlend torque_blend_;
};

}  // namespace amfce
