// Scenario files (scenarios/*.yaml): name, description, start pose, parameter overrides
// and the mission's segments. Format in docs/scenarios.md.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "amfce/core/reflect.hpp"
#include "amfce/sim/scenario.hpp"

namespace amfce {

struct ScenarioFile {
  Scenario scenario;
  YAML::Node params;  // overrides of the parameter tree (may be null)
};

/// Parses a scenario document; problems name the key, the value and the rule.
void parseScenario(const YAML::Node& root, const std::string& source, ScenarioFile& out, std::vector<Problem>& problems);
/// Reads and parses a scenario file.
void loadScenarioFile(const std::string& path, ScenarioFile& out, std::vector<Problem>& problems);

}  // namespace amfce
