// Flies the paper's cutting experiment (`cut`) with example_pd through the library, as
// `amfce run cut --controller example_pd` does, and prints the run's metrics.json to stdout.
//   fly_cut [--set KEY=VALUE]...   e.g. fly_cut --set controller.example_pd.kp_pos=3
// Exit: 0 the mission completed with the branch cut through, 1 it did not, 2 bad input (one line
// per error on stderr).
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <amfce/io/results.hpp>
#include <amfce/io/setup.hpp>
#include <amfce/sim/simulation.hpp>

int main(int argc, char** argv) {
  amfce::SetupRequest req;
  req.scenario = "cut";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--set" && i + 1 < argc) {
      req.sets.emplace_back(argv[++i]);
    } else {
      std::cerr << "error: argument '" << a << "': expected --set KEY=VALUE\n";
      return 2;
    }
  }
  amfce::Setup setup;
  const std::vector<std::string> errors = amfce::resolveSetup(req, setup);  // the CLI's validation
  for (const std::string& e : errors) std::cerr << e << "\n";
  if (!errors.empty()) return 2;

  auto controller = amfce::makeController("example_pd", setup.config);  // found in the registry
  if (!controller) {
    std::cerr << "error: controller 'example_pd' is not registered (is pd_controller.cpp linked in?)\n";
    return 2;
  }
  const amfce::PlantParams truth = setup.config.truth();  // the vehicle as flown (its unmodelled payload)
  std::string engine_error;
  auto engine = amfce::makeEngine("native", truth, engine_error);
  if (!engine) {
    std::cerr << engine_error << "\n";
    return 2;
  }
  amfce::Simulation sim(setup.config, truth, setup.scenario.mission, *controller, std::move(engine));
  sim.setSeed(0);  // the sensors' noise
  // Step by step: print the mission phase as it changes (sim.run() would fly it in one call).
  amfce::MissionPhase phase = sim.phase();
  while (!sim.step(10).ended) {
    if (sim.phase() != phase) {
      phase = sim.phase();
      std::fprintf(stderr, "t = %6.2f s  %-9s %s\n", sim.time(), amfce::missionPhaseName(phase),
                   sim.mode() == amfce::FlightMode::Cutting ? "cutting" : "free flight");
    }
  }
  const amfce::RunMetrics m = sim.finish();
  amfce::RunInfo info;
  info.scenario = setup.scenario.name;
  info.controller = "example_pd";
  info.preset = setup.preset;
  info.sensing = setup.config.plant.sensing.profile;
  std::cout << amfce::metricsJson(info, m);
  return m.status == amfce::RunStatus::Completed && m.cut.completed ? 0 : 1;
}
