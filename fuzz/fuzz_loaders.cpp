// libFuzzer target for the parameter and scenario loaders (`make fuzz`). Every input must give
// either a clean load or problems; never a crash, a hang, an exception or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "amfce/io/param_io.hpp"
#include "amfce/io/scenario_io.hpp"
#include "amfce/sim/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace amfce;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<Problem> problems;
  const YAML::Node root = parseYamlText(text, "fuzz", problems);
  if (!problems.empty() || !root) return 0;
  // As a parameter file.
  Config cfg;
  applyYaml(root, cfg, "fuzz", problems);
  if (problems.empty()) validate(cfg, problems);
  for (const Problem& p : problems) (void)formatProblem(p, "fuzz");
  // As a scenario file.
  problems.clear();
  ScenarioFile sf;
  try {
    parseScenario(root, "fuzz", sf, problems);
  } catch (const YAML::Exception&) {
    // loadScenarioFile turns these into a problem; reaching here is fine for the fuzzer.
  }
  // As a --set argument.
  problems.clear();
  Config c2;
  applySet(text, c2, problems);
  return 0;
}
