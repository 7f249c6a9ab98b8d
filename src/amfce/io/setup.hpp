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
  std::string scenario;  // built-in name or a YAML file; empty: no scenario (params), or default_scenario
  std::string default_scenario;  // the command's scenario when neither the command line nor a --config's run.scenario names one
  std::string preset = "default";
  bool preset_given = false;     // --preset was on the command line (else a --config's run.preset applies)
  std::vector<std::string> config_files;
  std::vector<std::string> sets;
  std::string sensing;  // --sensing: ideal | rtk | mocap (sensing.profile, before --set); empty: as configured
  bool allow_unsafe_gains = false;
};

/// The `run:` section of a result set's config.yaml (or of `amfce params`): how the run was made,
/// so that `amfce run --config DIR/config.yaml` alone repeats it. Values are the text written.
struct RunRecord {
  bool present = false;
  std::string source;  // the --config file it came from
  std::string scenario, preset, controller, engine, seed;
};

/// The run section's YAML ("run:" and one indented line per non-empty value).
std::string runRecordYaml(const RunRecord& r);

struct Setup {
  Config config;
  Scenario scenario;
  std::string scenario_source;  // the scenario as named (built-in name or file path); empty: none
  std::string preset;           // the preset applied (--preset, else a --config's run.preset)
  RunRecord run;                // the last --config file's run section, if any
  std::vector<std::string> warnings;  // one line each
};

/// Fills `out`; returns the one-line error messages (empty on success).
std::vector<std::string> resolveSetup(const SetupRequest& req, Setup& out);

/// The registered controllers (control/controller_registry.hpp), built-ins first.
std::vector<std::string> controllerNames();
/// The registered controller `name` for this configuration (its own parameters from
/// cfg.controller.own); nullptr if no controller of that name is registered. Throws what the
/// controller's factory throws.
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
