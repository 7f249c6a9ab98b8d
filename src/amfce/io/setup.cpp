#include "amfce/io/setup.hpp"

#include <map>
#include <stdexcept>

#include "amfce/model/plant.hpp"
#ifdef AMFCE_WITH_MUJOCO
#include "amfce/mujoco/mujoco_engine.hpp"
#endif

#include <filesystem>

#include "amfce/control/controller_registry.hpp"
#include "amfce/core/text.hpp"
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

std::vector<std::string> controllerNames() { return registeredControllers(); }

std::unique_ptr<Controller> makeController(const std::string& name, const Config& cfg) {
  const ControllerEntry* entry = findController(name);
  if (entry == nullptr) return nullptr;
  ControllerParams p = cfg.controller;
  // switch_lookback -1 (auto): none with a perfect contact sensor (the switch comes at the event),
  // 50 ms with the detector (longer than its delay: docs/control.md, "Contact detection").
  if (p.switch_lookback < 0.0) p.switch_lookback = idealContactSensing(cfg) ? 0.0 : 0.05;
  const ControllerContext context{p, cfg.plant, cfg.controller.own.of(name)};
  auto controller = entry->make(context);
  if (!controller) throw std::runtime_error("controller '" + name + "': its factory returned no controller");
  return controller;
}

std::string runRecordYaml(const RunRecord& r) {
  std::string s = "run:\n";
  auto line = [&s](const char* key, const std::string& v, bool always) {
    if (!v.empty() || always) s += std::string("  ") + key + ": " + param_io_detail::leafYaml(v) + "\n";
  };
  line("scenario", r.scenario, true);
  line("preset", r.preset, false);
  line("controller", r.controller, false);
  line("engine", r.engine, false);
  line("seed", r.seed, false);
  return s;
}

namespace {

/// Records `source` as where each leaf key of `node` (dotted path under `prefix`) was last set.
void noteSources(const YAML::Node& node, const std::string& prefix, const std::string& source,
                 std::map<std::string, std::string>& where) {
  if (!node.IsMap()) {
    if (!prefix.empty()) where[prefix] = source;
    return;
  }
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) continue;
    const std::string key = kv.first.as<std::string>();
    noteSources(kv.second, prefix.empty() ? key : prefix + "." + key, source, where);
  }
}

/// Takes the `run:` section out of a --config file's document into `rec`; problems name `path`.
void takeRunSection(YAML::Node& doc, const std::string& path, RunRecord& rec, std::vector<std::string>& errors) {
  if (!doc.IsMap() || !doc["run"]) return;
  const YAML::Node run = doc["run"];
  doc.remove("run");
  if (!run.IsMap()) {
    errors.push_back("error: " + path + ": key 'run' = " + YAML::Dump(run) + ": must be a map (scenario, preset, controller, engine, seed)");
    return;
  }
  RunRecord r;
  r.present = true;
  r.source = path;
  bool has_scenario = false;
  for (const auto& kv : run) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    std::string* field = key == "scenario"     ? &r.scenario
                         : key == "preset"     ? &r.preset
                         : key == "controller" ? &r.controller
                         : key == "engine"     ? &r.engine
                         : key == "seed"       ? &r.seed
                                               : nullptr;
    if (!field) {
      errors.push_back("error: " + path + ": key 'run." + key + "' = " + YAML::Dump(v) +
                       ": unknown; the run section has scenario, preset, controller, engine, seed");
      continue;
    }
    if (!v.IsScalar() && !v.IsNull()) {
      errors.push_back("error: " + path + ": key 'run." + key + "' = " + YAML::Dump(v) + ": must be a single value");
      continue;
    }
    *field = v.IsNull() ? "" : v.as<std::string>();
    has_scenario = has_scenario || key == "scenario";
  }
  if (!has_scenario)
    errors.push_back("error: " + path + ": key 'run.scenario' = (missing): required in a run section (\"\" for the tree of no scenario)");
  rec = r;
}

}  // namespace

std::vector<std::string> resolveSetup(const SetupRequest& req, Setup& out) {
  std::vector<std::string> errors;
  std::vector<Problem> problems;
  std::map<std::string, std::string> set_by;  // dotted key -> the source (file, --set) that last set it
  Config& cfg = out.config;
  cfg = Config{};
  // The --config files first read whole: a run section (a result set's config.yaml, `amfce params`)
  // says which scenario's parameter changes the tree holds, and how the run was made.
  std::vector<YAML::Node> config_docs;
  for (const std::string& f : req.config_files) {
    problems.clear();
    YAML::Node doc = readYamlFile(f, problems);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, f));
    if (problems.empty()) takeRunSection(doc, f, out.run, errors);
    config_docs.push_back(doc);
  }
  if (!errors.empty()) return errors;
  std::string scenario_name = req.scenario;
  if (out.run.present) {
    const std::string& rs = out.run.scenario;
    if (!req.scenario.empty() && rs != req.scenario) {
      errors.push_back("error: " + out.run.source + ": key 'run.scenario' = " + param_io_detail::leafYaml(rs) + ": " +
                       (rs.empty() ? std::string("the file is the parameter tree of no scenario")
                                   : "the file's tree holds scenario " + rs + "'s parameter changes") +
                       "; applied to " + req.scenario + " it would replace " + req.scenario +
                       "'s own (dump them with `amfce params --scenario " + req.scenario +
                       "`, or delete the file's run section to apply it as plain overrides)");
      return errors;
    }
    if (req.scenario.empty()) {
      if (rs.empty() && !req.default_scenario.empty()) {
        errors.push_back("error: " + out.run.source + ": key 'run.scenario' = \"\": the file is the parameter tree of no " +
                         "scenario; name the scenario to fly (its own parameter changes would be replaced: dump them " +
                         "with `amfce params --scenario NAME`), or delete the file's run section");
        return errors;
      }
      scenario_name = rs;
    }
  }
  if (scenario_name.empty()) scenario_name = req.default_scenario;  // (a run section's "" with a default refused above)
  out.scenario_source = scenario_name;
  const std::string preset = !req.preset_given && out.run.present && !out.run.preset.empty() ? out.run.preset : req.preset;
  out.preset = preset;
  if (!applyPreset(preset, cfg)) {
    std::string names;
    for (const auto& n : presetNames()) names += (names.empty() ? "" : ", ") + n;
    errors.push_back("error: --preset: key 'preset' = " + preset + ": must be one of: " + names);
    return errors;
  }
  const ChannelSet preset_gains = cfg.controller.gains;

  if (!scenario_name.empty()) {
    if (builtinScenario(scenario_name, out.scenario)) {
      out.scenario.configure(cfg);
    } else if (std::filesystem::exists(scenario_name) || scenario_name.find('/') != std::string::npos ||
               scenario_name.find(".yaml") != std::string::npos || scenario_name.find(".yml") != std::string::npos) {
      ScenarioFile sf;
      loadScenarioFile(scenario_name, sf, problems);
      if (problems.empty() && sf.params && !sf.params.IsNull()) {
        applyYaml(sf.params, cfg, scenario_name + ": params", problems);
        noteSources(sf.params, "", scenario_name, set_by);
      }
      for (const Problem& p : problems) errors.push_back(formatProblem(p, scenario_name));
      if (!errors.empty()) return errors;
      out.scenario = sf.scenario;
      if (out.scenario.name.empty()) out.scenario.name = std::filesystem::path(scenario_name).stem().string();
    } else {
      std::string names;
      for (const auto& n : builtinScenarioNames()) names += (names.empty() ? "" : ", ") + n;
      errors.push_back("error: scenario: key 'scenario' = " + scenario_name + ": must be a built-in (" + names +
                       ") or an existing YAML file");
      return errors;
    }
  }
  for (std::size_t i = 0; i < req.config_files.size(); ++i) {
    problems.clear();
    applyYaml(config_docs[i], cfg, req.config_files[i], problems);
    noteSources(config_docs[i], "", req.config_files[i], set_by);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, req.config_files[i]));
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
    set_by[trim(s.substr(0, s.find('=')))] = "--set";
    for (const Problem& p : problems) errors.push_back(formatProblem(p, "--set"));
  }
  if (!errors.empty()) return errors;
  problems.clear();
  validate(cfg, problems);
  // A rule across keys (force_off < force_on, ...) names where the offending key was last set (the
  // scenario, a --config file or --set), else where the other key its rule names was; "config"
  // when both are defaults or a preset's values.
  for (const Problem& p : problems) {
    std::string source = "config";
    if (const auto it = set_by.find(p.key); it != set_by.end()) {
      source = it->second;
    } else {  // the key kept its default: the other key the rule names was set
      for (const auto& [key, by] : set_by)
        if (p.rule.find(key) != std::string::npos) source = by;
    }
    errors.push_back(formatProblem(p, source));
  }
  if (!errors.empty()) return errors;
  // The start: on or above the ground (the gear's bottom at z <= 0, E down) and inside the flight
  // volume; a start underground was thrown out by the ground spring at 100 m/s.
  const Vec3& p0 = out.scenario.mission.start_position;
  const std::string where = scenario_name.empty() ? "scenario" : scenario_name;
  const std::string p0_text = param_io_detail::leafYaml(p0);
  const double z_floor = -cfg.plant.vehicle.gear_half_extent.z();
  if (cfg.plant.ground.enabled && p0.z() > z_floor + 1e-6)
    errors.push_back("error: " + where + ": key 'start.position' = " + p0_text + ": must be on or above the ground: z <= " +
                     formatNumber(z_floor) + " m (E is z down; the gear, vehicle.gear_half_extent, on the ground)");
  if (p0.norm() >= cfg.simulation.flight_radius)
    errors.push_back("error: " + where + ": key 'start.position' = " + p0_text + ": must be inside the flight volume, |p| < " +
                     formatNumber(cfg.simulation.flight_radius) + " m (simulation.flight_radius)");
  if (!errors.empty()) return errors;

  // NFTSM conditions (errata N3): warnings for the unchanged paper preset, errors otherwise.
  const std::vector<Problem> gv =
      gainConditionViolations(cfg.controller.gains, "controller.gains.", 1.0 / cfg.controller.rate_inner);
  const bool paper_as_printed = preset == "paper" && sameGains(cfg.controller.gains, preset_gains);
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
