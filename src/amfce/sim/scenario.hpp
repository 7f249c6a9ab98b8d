// Built-in scenarios: a mission plus the parameter changes it needs.
#pragma once

#include <string>
#include <vector>

#include "amfce/sim/config.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/mission.hpp"

namespace amfce {

struct Scenario {
  std::string name;
  std::string description;
  MissionSpec mission;
  void (*configure)(Config&) = nullptr;  // parameter changes of the scenario (built-ins only)
  std::vector<FaultSpec> faults;          // faults in flight (scenario files; none in the built-ins)
};

std::vector<std::string> builtinScenarioNames();
/// False if `name` is not a built-in scenario.
bool builtinScenario(const std::string& name, Scenario& out);

}  // namespace amfce
