// The paper's controller (Section 3): NFTSM per channel in the cascade, with a disturbance
// estimator (the NDO set for `ndo_nftsm`, none for `nftsm`).
//
// Outer loop (position, rate_outer): altitude in mass form (eq 41-44, C3) gives F_t; the two
// horizontal channels run in E (C6) and are rotated into the yaw frame K (eq 39) to give
// (u1, u2) of eq 45, mapped to (phi_des, theta_des, F_h) by eq 47 in free flight and eq 46
// while cutting (labels per C4). Inner loop (attitude, rate_inner): eq 38 for roll, pitch and
// yaw; in cutting mode the inertia is J' about the contact point (eq 30, M11), the allocation
// is eq 31, and the gravity moment about O_C is a known term. The estimates d_hat come from a
// DisturbanceEstimator (control/disturbance_estimator.hpp): NdoEstimator (eq 36-37, 43, 50,
// errata N4) or NullDisturbanceEstimator. The sequence of a step, the maps, the cutting holds,
// the blend, the rotor-lag model and the nominal model are shared with the baselines
// (cascade.hpp, cascade_common.hpp).
#pragma once

#include <memory>
#include <string>

#include "amfce/control/cascade.hpp"
#include "amfce/control/disturbance_estimator.hpp"
#include "amfce/control/nftsm.hpp"

namespace amfce {

class NdoNftsmController final : public CascadeController {
 public:
  /// `ndo_nftsm` with NdoEstimator, or `nftsm` with NullDisturbanceEstimator when
  /// params.observer is false. `nominal` is the controller's model of the vehicle.
  NdoNftsmController(const ControllerParams& params, const PlantParams& nominal);
  /// The NFTSM laws with the given estimator (configured here), reporting `name`.
  NdoNftsmController(const ControllerParams& params, const PlantParams& nominal,
                     std::unique_ptr<DisturbanceEstimator> estimator, std::string name);

  const char* name() const override { return name_.c_str(); }

 private:
  void resetLaws(const RigidBodyState& s, const Euler& e) override;
  void beginStep(const CascadeFrame& f, const RigidBodyState& s, bool switching) override;
  OuterDemand positionLaw(const CascadeFrame& f, const RigidBodyState& s, const Reference& ref) override;
  Vec3 attitudeLaw(const CascadeFrame& f, const RigidBodyState& s, const AttitudeTarget& t, const Vec3& G,
                   bool switching) override;
  void endStep(const CascadeFrame& f) override;

  std::array<Nftsm, kChannels> law_{};
  std::unique_ptr<DisturbanceEstimator> estimator_;
  std::string name_;
};

}  // namespace amfce
