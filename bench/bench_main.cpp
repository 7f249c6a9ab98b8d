// Google Benchmark targets of the native hot path (build/amfce_bench).
//
// Results compare only between runs on the same machine (and the same build type, Release):
// the absolute figures depend on the CPU, its clock and whatever else runs on it. For steadier
// numbers pin one core, e.g. `taskset -c 1 ./build/amfce_bench --benchmark_repetitions=5`.
//
// Every object is built before the timed loop; the loops allocate nothing (tests/test_no_alloc.cpp)
// and every result goes through benchmark::DoNotOptimize.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "amfce/model/airframe.hpp"
#include "amfce/control/ndo.hpp"
#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/control/nftsm.hpp"
#include "amfce/model/allocation.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "../tests/sensing_support.hpp"

using namespace amfce;

namespace {

/// A built-in scenario's configuration as `amfce run NAME` resolves it (default preset).
Config scenarioConfig(const std::string& name, Scenario& sc) {
  Config cfg;
  builtinScenario(name, sc);
  applyPreset("default", cfg);
  if (sc.configure != nullptr) sc.configure(cfg);
  return cfg;
}

/// The closed loop of Simulation::run without metrics or logging: mission, controller, plant.
struct ClosedLoop {
  Scenario sc;
  Config cfg;
  Plant plant;
  NdoNftsmController controller;
  Mission mission;
  int n_ctrl = 1;
  ContactDetector detector;
  double dt_ctrl = 1e-3, gravity = 9.81;  // s, m/s^2
  Vec3 v_prev = Vec3::Zero(), thrust_prev = Vec3::Zero();

  explicit ClosedLoop(const std::string& name)
      : sc(), cfg(scenarioConfig(name, sc)), plant(cfg.truth()), controller(cfg.controller, cfg.plant),
        mission(sc.mission, cfg.plant) {
    n_ctrl = std::max(1, static_cast<int>(std::lround(1.0 / (cfg.controller.rate_inner * plant.dt()))));
    dt_ctrl = n_ctrl * plant.dt();
    gravity = cfg.plant.environment.gravity;
    detector.configure(cfg.detection, makeAirframe(cfg.plant).mass, dt_ctrl, cfg.plant.saw.speed_ref,
                       cfg.plant.environment.gravity, idealContactSensing(cfg));
    restart();
  }

  void restart() {
    plant.reset(startState(sc.mission), RotorVec::Zero());
    controller.reset(plant.state().body, plant.state().w);
    mission.start(plant.time());
    detector.reset();
    v_prev = plant.state().body.v_EB_E;
    thrust_prev.setZero();
  }

  /// One control period; false when the mission is over (or the plant diverged).
  bool period() {
    const PlantState& ps = plant.state();
    // The contact detector on the true specific force of the last period (an ideal IMU).
    const ContactSignals sg =
        truthContactSignals(plant.time(), ps, v_prev, dt_ctrl, gravity, thrust_prev, mission.output().saw_on);
    v_prev = ps.body.v_EB_E;
    MissionSensors sensors;
    sensors.contact = detector.update(sg);
    sensors.p_E = ps.body.p_EB_E;
    sensors.q_EB = ps.body.q_EB;
    const MissionOutput& mo = mission.update(plant.time(), sensors);
    if (mo.done) return false;
    controller.setMode(mo.mode);
    const ControlOutput& co = controller.update(ps.body, mo.ref);
    thrust_prev = co.thrust_applied_B;
    PlantInput u;
    u.w_cmd = co.w_cmd;
    u.saw_on = mo.saw_on;
    for (int k = 0; k < n_ctrl; ++k)
      if (plant.step(u) != PlantStatus::Ok) return false;
    return true;
  }

  /// Flies until the saw is in the kerf and the blade cuts (then a little further).
  void flyIntoCut() {
    while (plant.state().cut.phase != ContactPhase::InKerf && period()) {
    }
    for (int i = 0; i < 500 && period(); ++i) {
    }
  }
};

// --- Control laws and observers ---

void BM_NftsmEvaluate6(benchmark::State& state) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut", sc);
  const ChannelSet& g = cfg.controller.gains;
  const std::array<Nftsm, kChannels> laws{Nftsm(g.roll), Nftsm(g.pitch), Nftsm(g.yaw),
                                          Nftsm(g.x),    Nftsm(g.y),     Nftsm(g.z)};
  // Errors across the zones of msat (linear, middle, saturated) and both signs.
  constexpr int kN = 64;
  std::array<double, kN> e1{}, e2{};
  for (int k = 0; k < kN; ++k) {
    e1[k] = 0.2 * std::sin(0.37 * k) * std::pow(10.0, -(k % 4));
    e2[k] = 0.5 * std::cos(0.53 * k) * std::pow(10.0, -(k % 3));
  }
  int k = 0;
  for (auto _ : state) {
    for (int i = 0; i < kChannels; ++i) {
      NftsmTerms t = laws[i].evaluate(e1[k], e2[k]);
      benchmark::DoNotOptimize(t);
    }
    k = (k + 1) % kN;
  }
  state.SetItemsProcessed(state.iterations() * kChannels);
}
BENCHMARK(BM_NftsmEvaluate6);

void BM_NdoUpdate6(benchmark::State& state) {
  std::array<Ndo, kChannels> ndo{};
  for (int i = 0; i < kChannels; ++i) {
    ndo[i].configure(20.0 + 10.0 * i, 1e-3, NdoDiscretisation::euler);
    ndo[i].reset(1.0 + i, 0.0);
  }
  double v = 0.0;
  for (auto _ : state) {
    v = v > 1.0 ? -1.0 : v + 1e-3;
    for (int i = 0; i < kChannels; ++i) {
      ndo[i].update(1.0 + i, v, 0.1 * v, 0.2, 1e-3);
      double d = ndo[i].estimate(1.0 + i, v);
      benchmark::DoNotOptimize(d);
    }
  }
  state.SetItemsProcessed(state.iterations() * kChannels);
}
BENCHMARK(BM_NdoUpdate6);

// --- Allocation ---

void allocateBench(benchmark::State& state, AllocationMode mode) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut", sc);
  const Airframe af = makeAirframe(cfg.plant);
  const Allocator alloc(af, cfg.controller.gamma, af.saw_tip_B);
  const double hover = af.mass * cfg.plant.environment.gravity;
  // Demands around hover; every 8th one saturates (the priorities' slow path).
  constexpr int kN = 64;
  std::array<AllocationInput, kN> d{};
  for (int k = 0; k < kN; ++k) {
    const double s = std::sin(0.41 * k);
    const double big = k % 8 == 0 ? 20.0 : 1.0;
    d[k] = {hover * (1.0 + 0.05 * s), mode == AllocationMode::Cutting ? 15.0 + 5.0 * s : 0.0,
            Vec3(0.2 * s, -0.15 * s, 0.05 * s) * big};
  }
  int k = 0;
  for (auto _ : state) {
    AllocationResult r = alloc.allocate(d[k], mode);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % kN;
  }
}
void BM_AllocateFreeFlight(benchmark::State& state) { allocateBench(state, AllocationMode::FreeFlight); }
void BM_AllocateCutting(benchmark::State& state) { allocateBench(state, AllocationMode::Cutting); }
BENCHMARK(BM_AllocateFreeFlight);
BENCHMARK(BM_AllocateCutting);

// --- Plant ---

void BM_PlantStepHover(benchmark::State& state) {
  // The nominal vehicle hovering at 2 m on the hover speed (airborne: no ground, no contact).
  Scenario sc;
  const Config cfg = scenarioConfig("hover", sc);
  Plant plant(cfg.plant);
  RigidBodyState s0;
  s0.p_EB_E = Vec3(0.0, 0.0, -2.0);
  RotorVec w0 = RotorVec::Zero();
  w0.head<kMainRotors>().setConstant(plant.hoverSpeed());
  w0.tail<kDucts>().setConstant(cfg.plant.ducts.speed_min);
  plant.reset(s0, w0);
  const PlantState start = plant.state();
  PlantInput u;
  u.w_cmd = w0;
  int n = 0;
  for (auto _ : state) {
    if (++n == 4096) {  // stay near the start (the state is a few hundred bytes: negligible)
      n = 0;
      plant.mutableState() = start;
    }
    PlantStatus st = plant.step(u);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(plant.state().body.p_EB_E);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStepHover);

void BM_PlantStepInKerf(benchmark::State& state) {
  // The cut scenario flown to the middle of the cut: contact force, cutting force, cut progress.
  ClosedLoop loop("cut");
  loop.flyIntoCut();
  PlantInput u;
  u.w_cmd = loop.controller.update(loop.plant.state().body, loop.mission.output().ref).w_cmd;
  u.saw_on = true;
  const PlantState start = loop.plant.state();
  int n = 0;
  for (auto _ : state) {
    if (++n == 256) {  // back to the snapshot before the held command drifts out of the kerf
      n = 0;
      loop.plant.mutableState() = start;
    }
    PlantStatus st = loop.plant.step(u);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(loop.plant.state().body.p_EB_E);
  }
  if (loop.plant.state().cut.phase != ContactPhase::InKerf) state.SkipWithError("left the kerf");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStepInKerf);

// --- Controller and closed loop ---

void BM_ControllerUpdate(benchmark::State& state) {
  // NdoNftsmController::update on a hovering state, tracking a reference 5 cm away.
  Scenario sc;
  const Config cfg = scenarioConfig("cut", sc);
  NdoNftsmController controller(cfg.controller, cfg.plant);
  RigidBodyState s;
  s.p_EB_E = Vec3(0.0, 0.0, -2.0);
  s.q_EB = quaternionFromEuler({0.01, -0.02, 0.1});
  s.omega_B = Vec3(0.01, 0.02, -0.01);
  RotorVec w = RotorVec::Constant(600.0);
  controller.reset(s, w);
  Reference ref;
  ref.p_E = Vec3(0.05, 0.0, -2.0);
  ref.psi = 0.1;
  for (auto _ : state) {
    const ControlOutput& co = controller.update(s, ref);
    benchmark::DoNotOptimize(co.w_cmd);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerUpdate);

void BM_ClosedLoopPeriod(benchmark::State& state) {
  // One control period of the cut mission (mission + controller + plant, no logging, no
  // metrics), flown continuously through all its phases; restarted when the mission ends.
  ClosedLoop loop("cut");
  for (auto _ : state) {
    if (!loop.period()) loop.restart();
    benchmark::DoNotOptimize(loop.plant.state().body.p_EB_E);
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopPeriod);

/// The whole `cut` mission (metrics on, no log sink), each time a fresh Simulation built outside
/// the timed region: through Simulation::run (steps_per_call 0) or stepped from outside,
/// Simulation::step(n) until it ends and then finish(). sim_steps_per_s counts control periods
/// per wall second, real_time_factor simulated seconds per wall second.
void flyCutMission(benchmark::State& state, long steps_per_call) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut", sc);
  const PlantParams truth = cfg.truth();
  double steps = 0.0, sim_s = 0.0;
  bool ok = true;
  for (auto _ : state) {
    state.PauseTiming();
    auto controller = std::make_unique<NdoNftsmController>(cfg.controller, cfg.plant);
    auto sim = std::make_unique<Simulation>(cfg, truth, sc.mission, *controller);
    state.ResumeTiming();
    RunMetrics m;
    if (steps_per_call == 0) {
      m = sim->run();
    } else {
      while (!sim->step(steps_per_call).ended) benchmark::DoNotOptimize(sim->truth().body.p_EB_E);
      m = sim->finish();
    }
    benchmark::DoNotOptimize(m.overall);
    steps += static_cast<double>(m.control_steps);
    sim_s += m.sim_time_s;
    ok = ok && m.status == RunStatus::Completed;
  }
  if (!ok) state.SkipWithError("the cut mission did not complete");
  state.counters["sim_steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["real_time_factor"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}

void BM_CutMission(benchmark::State& state) { flyCutMission(state, 0); }
BENCHMARK(BM_CutMission)->Unit(benchmark::kMillisecond);

// The stepping interface's cost against run(): range(0) control periods per call (1: a caller
// reading the state after every period).
void BM_CutMissionStepped(benchmark::State& state) { flyCutMission(state, state.range(0)); }
BENCHMARK(BM_CutMissionStepped)->Arg(1)->Arg(100)->Unit(benchmark::kMillisecond);

void sensingStep(benchmark::State& state, const char* profile) {
  // One SensingPipeline::step (sensors + ESKF predict, delayed fusion with re-propagation when a
  // sample arrives, rate filters) at 1 kHz along the closed-form test flight (tests/sensing_support.hpp).
  // The truth is computed before the timed loop; the flight restarts after 60 s.
  SensingParams p;
  p.profile = profile;
  std::vector<SensorTruth> truth;
  for (int k = 0; k <= 60000; ++k) truth.push_back(test::closedFormTruth(k * 1e-3));
  auto pipe = std::make_unique<SensingPipeline>();
  pipe->reset(p, 1, truth[0]);
  std::size_t k = 1;
  for (auto _ : state) {
    if (k == truth.size()) {
      state.PauseTiming();
      pipe->reset(p, 1, truth[0]);
      k = 1;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(pipe->step(truth[k++]).body.p_EB_E);
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_SensingStepRtk(benchmark::State& state) { sensingStep(state, "rtk"); }
void BM_SensingStepMocap(benchmark::State& state) { sensingStep(state, "mocap"); }
void BM_SensingStepIdeal(benchmark::State& state) { sensingStep(state, "ideal"); }
BENCHMARK(BM_SensingStepRtk);
BENCHMARK(BM_SensingStepMocap);
BENCHMARK(BM_SensingStepIdeal);

}  // namespace
