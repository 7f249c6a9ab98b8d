#include "amfce/io/setup.hpp"

#include <stdexcept>

#include "amfce/model/plant.hpp"
#ifdef AMFCE_WITH_MUJOCO
#include "amfce/mujoco/mujoco_engine.hpp"
#endif

#include <filesystem>

#include "amfce/control/linear_smc.hpp"
#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/control/pid_cascade.hpp"
#include "amfce/io/param_io.hpp"

namespace amfce {
namespace {

bool sameGains(const ChannelSet& a, const ChannelSet& b) { return dumpYaml(a) == dumpYaml(b); }

}  // namespace

std::vector<std::string> engineNames() {
#ifdef AMFCE_WITH_MUJOCO
  return {"native", "mujoco"};
#else
  return {"native"};
#endif
}

std::string checkEngineName(const std::string& name, const std::string& option) {
  std::string names;
  for (const auto& n : engineNames()) {
    if (n == name) return "";
    names += (names.empty() ? "" : ", ") + n;
  }
  const std::string key = option.size() > 2 ? option.substr(2) : option;
  return "error: " + option + ": key '" + key + "' = " + name + ": must be one of: " + names +
         (name == "mujoco" ? " (this build has no MuJoCo)" : "");
}

std::unique_ptr<Engine> makeEngine(const std::string& name, const PlantParams& truth, std::string& error) {
  error = checkEngineName(name);
  if (!error.empty()) return nullptr;
  if (name == "native") return std::make_unique<Plant>(truth);
#ifdef AMFCE_WITH_MUJOCO
  try {
    return std::make_unique<mj::MujocoEngine>(truth);
  } catch (const std::exception& e) {
    error = std::string("error: --engine: key 'engine' = mujoco: ") + e.what();
  }
#endif
  return nullptr;
}

EngineFactory engineFactory(const std::string& name) {
  if (name == "native") return {};
  return [name](const PlantParams& truth) {
    std::string error;
    auto e = makeEngine(name, truth, error);
    if (!e) throw std::runtime_error(error);
    return e;
  };
}

std::vector<std::string> controllerNames() { return {"ndo_nftsm", "nftsm", "pid", "smc"}; }

std::unique_ptr<Controller> makeController(const std::string& name, const Config& cfg) {
  ControllerParams p = cfg.controller;
  // switch_lookback -1 (auto): none with a perfect contact sensor (the switch comes at the event),
  // 50 ms with the detector (longer than its delay: docs/control.md, "Contact detection").
  if (p.switch_lookback < 0.0) p.switch_lookback = idealContactSensing(cfg) ? 0.0 : 0.05;
  if (name == "ndo_nftsm") return std::make_unique<NdoNftsmController>(p, cfg.plant);
  if (name == "nftsm") {
    p.observer = false;
    return std::make_unique<NdoNftsmController>(p, cfg.plant);
  }
  // Baselines, tuned to the default NFTSM gains' closed-loop bandwidth (docs/baselines.md).
  if (name == "pid") return std::make_unique<PidCascadeController>(p, cfg.plant);
  if (name == "smc") return std::make_unique<LinearSmcController>(p, cfg.plant);
  return nullptr;
}

std::vector<std::string> resolveSetup(const SetupRequest& req, Setup& out) {
  std::vector<std::string> errors;
  std::vector<Problem> problems;
  Config& cfg = out.config;
  cfg = Config{};
  if (!applyPreset(req.preset, cfg)) {
    std::string names;
    for (const auto& n : presetNames()) names += (names.empty() ? "" : ", ") + n;
    errors.push_back("error: --preset: key 'preset' = " + req.preset + ": must be one of: " + names);
    return errors;
  }
  const ChannelSet preset_gains = cfg.controller.gains;

  if (!req.scenario.empty()) {
    if (builtinScenario(req.scenario, out.scenario)) {
      out.scenario.configure(cfg);
    } else if (std::filesystem::exists(req.scenario) || req.scenario.find('/') != std::string::npos ||
               req.scenario.find(".yaml") != std::string::npos || req.scenario.find(".yml") != std::string::npos) {
      ScenarioFile sf;
      loadScenarioFile(req.scenario, sf, problems);
      if (problems.empty() && sf.params && !sf.params.IsNull()) applyYaml(sf.params, cfg, req.scenario + ": params", problems);
      for (const Problem& p : problems) errors.push_back(formatProblem(p, req.scenario));
      if (!errors.empty()) return errors;
      out.scenario = sf.scenario;
      if (out.scenario.name.empty()) out.scenario.name = std::filesystem::path(req.scenario).stem().string();
    } else {
      std::string names;
      for (const auto& n : builtinScenarioNames()) names += (names.empty() ? "" : ", ") + n;
      errors.push_back("error: scenario: key 'scenario' = " + req.scenario + ": must be a built-in (" + names +
                       ") or an existing YAML file");
      return errors;
    }
  }
  for (const std::string& f : req.config_files) {
    problems.clear();
    loadYamlFile(f, cfg, problems);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, f));
  }
  if (!req.sensing.empty()) {
    SensingProfile kind{};
    if (parseSensingProfile(req.sensing, kind))
      cfg.plant.sensing.profile = req.sensing;
    else
      errors.push_back("error: --sensing: key 'sensing' = " + req.sensing + ": must be one of: ideal, rtk, mocap");
  }
  for (const std::string& s : req.sets) {
    problems.clear();
    applySet(s, cfg, problems);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, "--set"));
  }
  if (!errors.empty()) return errors;
  problems.clear();
  validate(cfg, problems);
  for (const Problem& p : problems) errors.push_back(formatProblem(p, "config"));
  if (!errors.empty()) return errors;

  // NFTSM conditions (errata N3): warnings for the unchanged paper preset, errors otherwise.
  const std::vector<Problem> gv =
      gainConditionViolations(cfg.controller.gains, "controller.gains.", 1.0 / cfg.controller.rate_inner);
  const bool paper_as_printed = req.preset == "paper" && sameGains(cfg.controller.gains, preset_gains);
  for (const Problem& p : gv) {
    std::string line = formatProblem(p, "gains");
    if (paper_as_printed || req.allow_unsafe_gains) {
      out.warnings.push_back("warning" + line.substr(5));
    } else {
      errors.push_back(line + " (use --allow-unsafe-gains to run anyway)");
    }
  }
  return errors;
}

}  // namespace amfce
