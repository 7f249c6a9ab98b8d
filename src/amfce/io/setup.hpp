// Resolving a run's configuration: defaults -> preset -> scenario -> --config files -> --set.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "amfce/control/controller.hpp"
#include "amfce/model/engine.hpp"
#include "amfce/io/scenario_io.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {

struct SetupRequest {
  std::string scenario;  // built-in name or a YAML file; empty: no scenario (params)
  std::string preset = "default";
  std::vector<std::string> config_files;
  std::vector<std::string> sets;
  std::string sensing;  // --sensing: ideal | rtk | mocap (sensing.profile, before --set); empty: as configured
  bool allow_unsafe_gains = false;
};

struct Setup {
  Config config;
  Scenario scenario;
  std::vector<std::string> warnings;  // one line each
};

/// Fills `out`; returns the one-line error messages (empty on success).
std::vector<std::string> resolveSetup(const SetupRequest& req, Setup& out);

std::vector<std::string> controllerNames();
/// nullptr if the name is unknown.
std::unique_ptr<Controller> makeController(const std::string& name, const Config& cfg);

/// The physics engines of this build: "native", and "mujoco" when built with MuJoCo.
std::vector<std::string> engineNames();
/// The engine `name` integrating `truth`; nullptr and a one-line `error` (naming the key, the
/// value and the rule) if the name is unknown or the engine cannot be built.
std::unique_ptr<Engine> makeEngine(const std::string& name, const PlantParams& truth, std::string& error);
/// A factory for Simulation and the campaign runners; throws std::runtime_error with the
/// one-line error if the engine cannot be built. Check the name first with checkEngineName.
EngineFactory engineFactory(const std::string& name);
/// The one-line error for an engine name given with `option` (e.g. "--engine"), empty when it
/// names an engine of this build.
std::string checkEngineName(const std::string& name, const std::string& option = "--engine");

}  // namespace amfce
