// Ground contact from the vehicle's own signals (the `land_detector` group), as flight stacks
// detect it to keep their integrators from winding up on the ground (docs/control.md, "The land
// detector").
//
// On its gear the vehicle is held by the ground: an observer or an integrator reads the ground's
// reaction as a disturbance and winds up against it. With a roll estimate 0.5 deg off on the
// ground (RTK heading and IMU bias at rest) the roll observer of the NDO + NFTSM controller reached
// -31 N m while the gear held the vehicle level; when the lift took the weight off the gear the
// wound-up torque rolled the vehicle over (docs/control.md). While this detector says "landed" the
// controllers hold their observers and integrators at zero (Controller::setLanded).
//
// The rule, on the estimate the controller reads and the rotors' ESC speeds:
// - at reset: landed when the main rotors' thrust (ESC speeds through the nominal model) is below
//   ground_thrust of the nominal weight (a vehicle at rest on its gear; one that starts in the air
//   starts with its rotors at hover speed). The estimated height at reset is the ground's height.
// - landed -> airborne: the estimated height above that ground exceeds liftoff_height, or the
//   estimated vertical speed exceeds liftoff_speed either way (the ground holds a landed vehicle
//   all but still: settling into its gear at the start it moves at 0.4 m/s for 50 ms; a vehicle
//   started in the air with its rotors stopped falls, passes 1 m/s after 0.1 s, and is airborne).
// - airborne -> landed: below touchdown_height with an estimated speed under touchdown_speed,
//   for touchdown_time.
// The ground is the level of the start (the scenarios' flat ground, z = 0 under the gear). No heap,
// no I/O.
#pragma once

#include <cmath>
#include <string>

#include "amfce/core/math.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/model/state.hpp"

namespace amfce {

struct LandDetectorParams {
  bool enabled = true;
  double liftoff_height = 0.05;    // m above the ground, estimated
  double liftoff_speed = 1.0;      // m/s, estimated vertical speed (above the gear's settling at the start, 0.4 m/s)
  double touchdown_height = 0.03;  // m above the ground, estimated
  double touchdown_speed = 0.1;    // m/s, estimated speed
  double touchdown_time = 0.3;     // s
  double ground_thrust = 0.5;      // -, share of the nominal weight

  template <class V>
  void visit(V& v) {
    v.field("enabled", enabled, {});
    v.field("liftoff_height", liftoff_height, {closed(0.0, 1.0), "m", "default (5 x the rtk vertical noise)"});
    v.field("liftoff_speed", liftoff_speed, {closed(0.0, 10.0), "m/s", "default"});
    v.field("touchdown_height", touchdown_height, {closed(0.0, 1.0), "m", "default"});
    v.field("touchdown_speed", touchdown_speed, {closed(0.0, 5.0), "m/s", "default"});
    v.field("touchdown_time", touchdown_time, {closed(0.0, 10.0), "s", "default"});
    v.field("ground_thrust", ground_thrust, {closed(0.0, 1.0), "-", "default"});
  }
  void check(ProblemList& p, const std::string& prefix) const {
    p.require(touchdown_height <= liftoff_height, prefix + "touchdown_height", touchdown_height,
              "must be <= land_detector.liftoff_height");
  }
};

class LandDetector {
 public:
  /// weight: the controller's nominal weight (N); dt: the control period (s).
  void configure(const LandDetectorParams& p, double weight, double dt) {
    p_ = p;
    weight_ = weight;
    touchdown_steps_ = static_cast<long>(std::ceil(p.touchdown_time / dt - 1e-9));
  }
  /// est: the state estimate at reset; main_thrust: the main rotors' thrust from their ESC speeds (N).
  void reset(const RigidBodyState& est, double main_thrust) {
    z_ground_E_ = est.p_EB_E.z();
    landed_ = p_.enabled && main_thrust < p_.ground_thrust * weight_;
    count_ = 0;
  }
  /// One control period on the estimate the controller reads; true while landed.
  bool update(const RigidBodyState& est) {
    if (!p_.enabled) return false;
    const double h = z_ground_E_ - est.p_EB_E.z();  // m, NED: up is -z
    if (landed_) {
      if (h > p_.liftoff_height || std::fabs(est.v_EB_E.z()) > p_.liftoff_speed) {
        landed_ = false;
        count_ = 0;
      }
    } else if (h < p_.touchdown_height && est.v_EB_E.norm() < p_.touchdown_speed) {
      if (++count_ >= touchdown_steps_) landed_ = true;
    } else {
      count_ = 0;
    }
    return landed_;
  }
  bool landed() const { return landed_; }

 private:
  LandDetectorParams p_{};
  double weight_ = 0.0;
  double z_ground_E_ = 0.0;
  long touchdown_steps_ = 1;
  long count_ = 0;
  bool landed_ = false;
};

}  // namespace amfce
