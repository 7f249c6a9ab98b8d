#include "amfce/sim/scenario.hpp"

namespace amfce {
namespace {

void configureHover(Config& c) { c.plant.branch.present = false; }

void configureCircle(Config& c) {
  // The tree at the centre of the circle (Section 4.3): a 0.3 m trunk, 6 m tall.
  c.plant.branch.base = Vec3::Zero();
  c.plant.branch.diameter = 0.3;
  c.plant.branch.height = 6.0;
}

void configureCutIdeal(Config& c) {
  // A saw the controller's model does not include (Section 3.2, problem 1): +4 % mass,
  // +8 % inertia, CoM 2 cm forward and 1 cm down. The observer has to find it.
  c.uncertainty.mass_scale = 1.04;
  c.uncertainty.inertia_scale = Vec3(1.08, 1.08, 1.08);
  c.uncertainty.com_shift = Vec3(0.02, 0.0, 0.01);
}

/// The vehicle as it flies outdoors (docs/control.md, "The cut with the vehicle's own sensors"):
/// RTK-GNSS, heading, IMU and ESCs fused by the Kalman filter, the contact from the detector.
void configureOutdoor(Config& c) {
  c.plant.sensing.profile = "rtk";
  c.detection.method = "signals";
}

void configureCut(Config& c) {
  configureCutIdeal(c);
  configureOutdoor(c);
  // The cutting mode for a real kerf: force feed, live altitude and roll loops, the pitch of the
  // contact held with a faster pitch observer about the tip, the main rotors' yaw kept 10 % of
  // speed_max from their limits; the kerf holds the blade only out of its plane, the blade meets
  // the branch anywhere on its front rim and starts a new kerf beside a lost one.
  c.controller.feed_control = "force";
  c.controller.cut_hold = false;
  c.controller.cut_pitch = "hold";
  c.controller.gamma_cut = 0.0;
  c.controller.cut_observer_gain = 6.0;
  c.controller.cut_yaw_speed_limit = 0.9;
  c.plant.contact.kerf_model = "physical";
  c.plant.contact.contact_point = "rim";
  c.plant.contact.recut = true;
}

void configureCircleOutdoor(Config& c) {
  configureCircle(c);
  configureOutdoor(c);
}

}  // namespace

std::vector<std::string> builtinScenarioNames() { return {"hover", "circle", "cut", "circle_ideal", "cut_ideal"}; }

bool builtinScenario(const std::string& name, Scenario& out) {
  if (name == "hover") {
    out = {"hover", "take off to 2 m, hold, 0.5 m steps in x, y, z and a 30 deg yaw step, land", hoverMission(),
           configureHover, {}};
  } else if (name == "circle") {
    out = {"circle",
           "free-flight experiment (Section 4.3): one lap of r = 4 m at 3 m around a tree, nose at the tree; rtk sensing",
           circleMission(), configureCircleOutdoor, {}};
  } else if (name == "cut") {
    out = {"cut",
           "outdoor cutting experiment (Section 4.4) with the vehicle's own sensors: creep to the branch, contact "
           "detected near 30 s, cut ~4 s, recover, land",
           cutMission(), configureCut, {}};
  } else if (name == "circle_ideal") {
    out = {"circle_ideal", "the circle with the true state (the paper's idealised setting)", circleMission(),
           configureCircle, {}};
  } else if (name == "cut_ideal") {
    out = {"cut_ideal",
           "the cut in the paper's idealised setting: true state, a perfect contact sensor, the approach aimed 3 cm "
           "into the bark, held lift and roll, the universal-joint kerf",
           cutIdealMission(), configureCutIdeal, {}};
  } else {
    return false;
  }
  return true;
}

}  // namespace amfce
