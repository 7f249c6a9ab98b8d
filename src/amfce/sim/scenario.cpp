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

void configureCut(Config& c) {
  // A saw the controller's model does not include (Section 3.2, problem 1): +4 % mass,
  // +8 % inertia, CoM 2 cm forward and 1 cm down. The observer has to find it.
  c.uncertainty.mass_scale = 1.04;
  c.uncertainty.inertia_scale = Vec3(1.08, 1.08, 1.08);
  c.uncertainty.com_shift = Vec3(0.02, 0.0, 0.01);
}

}  // namespace

std::vector<std::string> builtinScenarioNames() { return {"hover", "circle", "cut"}; }

bool builtinScenario(const std::string& name, Scenario& out) {
  if (name == "hover") {
    out = {"hover", "take off to 2 m, hold, 0.5 m steps in x, y, z and a 30 deg yaw step, land", hoverMission(),
           configureHover, {}};
  } else if (name == "circle") {
    out = {"circle", "free-flight experiment (Section 4.3): one lap of r = 4 m at 3 m around a tree, nose at the tree",
           circleMission(), configureCircle, {}};
  } else if (name == "cut") {
    out = {"cut", "outdoor cutting experiment (Section 4.4): approach, contact near 30 s, cut ~4 s, recover, land",
           cutMission(), configureCut, {}};
  } else {
    return false;
  }
  return true;
}

}  // namespace amfce
