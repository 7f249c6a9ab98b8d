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

void configureCut(Config&) {}

}  // namespace

std::vector<std::string> builtinScenarioNames() { return {"hover", "circle", "cut"}; }

bool builtinScenario(const std::string& name, Scenario& out) {
  if (name == "hover") {
    out = {"hover", "take off to 2 m, hold, 0.5 m steps in x, y, z and a 30 deg yaw step, land", hoverMission(),
           configureHover};
  } else if (name == "circle") {
    out = {"circle", "free-flight experiment (Section 4.3): one lap of r = 4 m at 3 m around a tree, nose at the tree",
           circleMission(), configureCircle};
  } else if (name == "cut") {
    out = {"cut", "outdoor cutting experiment (Section 4.4): approach, contact near 30 s, cut ~4 s, recover, land",
           cutMission(), configureCut};
  } else {
    return false;
  }
  return true;
}

}  // namespace amfce
