// No heap allocation inside a control or simulation step.
//
// This file replaces the global operator new / new[] / delete (every form) for the whole test
// binary. The replacements forward to malloc / aligned_alloc / free and count an allocation
// only while an AllocationCounter scope is alive on the calling thread, so the other tests are
// unaffected. To find an allocation the counter reports, break on amfceCountedAllocation in gdb
// (`break amfceCountedAllocation`, then `bt`).
//
// Not seen here: malloc called directly (Eigen's dynamic-size types use it; the step code
// uses fixed-size types only).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "amfce/model/airframe.hpp"
#include "amfce/control/ndo.hpp"
#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/control/nftsm.hpp"
#include "amfce/model/allocation.hpp"
#include "amfce/model/plant.hpp"
#ifdef AMFCE_WITH_MUJOCO
#include "amfce/mujoco/mujoco_engine.hpp"
#endif
#include "amfce/sim/config.hpp"
#include "amfce/sim/faults.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "sensing_support.hpp"

namespace {

thread_local bool t_counting = false;
thread_local long t_allocations = 0;
thread_local std::size_t t_first_size = 0;

}  // namespace

/// Called for every counted allocation: a place for a debugger breakpoint.
extern "C" __attribute__((noinline)) void amfceCountedAllocation(std::size_t size) {
  if (t_allocations == 0) t_first_size = size;
  ++t_allocations;
  asm volatile("" ::: "memory");  // keep the call
}

namespace {

void* allocate(std::size_t size) {
  if (t_counting) amfceCountedAllocation(size);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void* allocateAligned(std::size_t size, std::align_val_t align) {
  if (t_counting) amfceCountedAllocation(size);
  const std::size_t a = static_cast<std::size_t>(align) < sizeof(void*) ? sizeof(void*) : static_cast<std::size_t>(align);
  const std::size_t n = (size + a - 1) / a * a;  // aligned_alloc wants a multiple of the alignment
  if (void* p = std::aligned_alloc(a, n == 0 ? a : n)) return p;
  throw std::bad_alloc();
}

}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return allocate(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return allocate(n); } catch (...) { return nullptr; }
}
void* operator new(std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try { return allocateAligned(n, a); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try { return allocateAligned(n, a); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

using namespace amfce;

namespace {

/// Counts the allocations made on this thread while alive (no nesting).
class AllocationCounter {
 public:
  AllocationCounter() {
    t_allocations = 0;
    t_first_size = 0;
    t_counting = true;
  }
  ~AllocationCounter() { t_counting = false; }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  long count() const { return t_allocations; }
  std::size_t firstSize() const { return t_first_size; }
};

/// The built-in scenario's configuration as `amfce run NAME` resolves it (default preset).
Config scenarioConfig(const std::string& name, Scenario& sc) {
  Config cfg;
  EXPECT_TRUE(builtinScenario(name, sc));
  EXPECT_TRUE(applyPreset("default", cfg));
  if (sc.configure != nullptr) sc.configure(cfg);
  return cfg;
}

/// The closed loop of Simulation::run, by hand: plant (truth), controller (nominal), mission.
struct ClosedLoop {
  Scenario sc;  // before cfg: scenarioConfig fills it
  Config cfg;
  Plant plant;
  NdoNftsmController controller;
  Mission mission;
  int n_ctrl = 1;
  ContactDetector detector;
  double dt_ctrl = 1e-3, gravity = 9.81;  // s, m/s^2
  Vec3 v_prev = Vec3::Zero(), thrust_prev = Vec3::Zero();
  long steps = 0;
  bool saw_takeoff = false, saw_cutting_mode = false, saw_recovery = false;

  explicit ClosedLoop(const std::string& name)
      : sc(),
        cfg(scenarioConfig(name, sc)),
        plant(cfg.truth()),
        controller(cfg.controller, cfg.plant),
        mission(sc.mission, cfg.plant) {
    plant.reset(startState(sc.mission), RotorVec::Zero());
    n_ctrl = std::max(1, static_cast<int>(std::lround(1.0 / (cfg.controller.rate_inner * plant.dt()))));
    dt_ctrl = n_ctrl * plant.dt();
    gravity = cfg.plant.environment.gravity;
    detector.configure(cfg.detection, makeAirframe(cfg.plant).mass, dt_ctrl, cfg.plant.saw.speed_ref,
                       cfg.plant.environment.gravity, idealContactSensing(cfg));
    controller.reset(plant.state().body, plant.state().w);
    mission.start(plant.time());
    detector.reset();
    v_prev = plant.state().body.v_EB_E;
    thrust_prev.setZero();
  }

  /// One control period; false when the mission is over or the plant diverged.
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
    saw_takeoff = saw_takeoff || mo.phase == MissionPhase::Takeoff;
    saw_recovery = saw_recovery || mo.phase == MissionPhase::Recovery;
    controller.setMode(mo.mode);
    const ControlOutput& co = controller.update(ps.body, mo.ref);
    thrust_prev = co.thrust_applied_B;
    saw_cutting_mode = saw_cutting_mode || co.mode == FlightMode::Cutting;
    PlantInput u;
    u.w_cmd = co.w_cmd;
    u.saw_on = mo.saw_on;
    for (int k = 0; k < n_ctrl; ++k)
      if (plant.step(u) != PlantStatus::Ok) return false;
    ++steps;
    return true;
  }
};

}  // namespace

std::vector<double>* volatile g_escape = nullptr;  // keeps the compiler from eliding the test's new

TEST(NoAlloc, CounterSeesAllocations) {
  // The counter itself works: a vector allocates, and only inside the scope.
  long inside = 0;
  {
    AllocationCounter c;
    g_escape = new std::vector<double>(16);
    inside = c.count();
  }
  delete g_escape;
  EXPECT_EQ(inside, 2);  // the vector object and its buffer
  AllocationCounter c;
  EXPECT_EQ(c.count(), 0);
}

// Take-off, free flight, approach, contact, the whole cut in the kerf, release and recovery:
// every control period (mission, mode switch, controller, plant) without one allocation.
TEST(NoAlloc, CutClosedLoopThroughContactAndRelease) {
  ClosedLoop loop("cut_ideal");
  long allocations = 0;
  std::size_t first = 0;
  bool alive = true;
  {
    AllocationCounter c;
    // Until release, then 1 s of recovery (mode switched back, observers restored).
    long after_release = -1;
    while (alive && (after_release < 0 || after_release < 1000)) {
      alive = loop.period();
      if (after_release >= 0) ++after_release;
      else if (loop.plant.state().cut.branch_cut) after_release = 0;
      if (loop.steps > 200000) break;  // guard: the cut never finished
    }
    allocations = c.count();
    first = c.firstSize();
  }
  const CutState& cs = loop.plant.state().cut;
  ASSERT_TRUE(alive) << "the mission ended or the plant diverged at step " << loop.steps;
  EXPECT_TRUE(loop.saw_takeoff);
  EXPECT_GT(cs.t_contact, 0.0);
  EXPECT_TRUE(cs.branch_cut);
  EXPECT_TRUE(loop.saw_cutting_mode);
  EXPECT_TRUE(loop.saw_recovery);
  EXPECT_GT(loop.steps, 30000);  // take-off to release at ~33 s
  EXPECT_EQ(allocations, 0) << "first allocation: " << first << " bytes (break on amfceCountedAllocation)";
}

// The first 5000 periods of the hover scenario (take-off and its steps) and of the circle.
TEST(NoAlloc, HoverAndCircleFirstPeriods) {
  for (const char* name : {"hover", "circle_ideal"}) {
    ClosedLoop loop(name);
    long allocations = 0;
    bool alive = true;
    {
      AllocationCounter c;
      for (int i = 0; i < 5000 && alive; ++i) alive = loop.period();
      allocations = c.count();
    }
    EXPECT_TRUE(alive) << name;
    EXPECT_TRUE(loop.saw_takeoff) << name;
    EXPECT_EQ(allocations, 0) << name;
  }
}

// Simulation::run without a log sink: the whole mission, metrics included.
// Faults in flight: starting, acting and ending, every type at once, allocate nothing per step
// (the injector sizes everything when it is built, before the loop).
TEST(NoAlloc, FaultInjectionSteps) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut_ideal", sc);
  Plant plant(cfg.truth());
  plant.reset(startState(sc.mission), RotorVec::Constant(plant.hoverSpeed()));
  std::vector<FaultSpec> faults;
  const std::vector<std::string> types = faultTypeNames();
  for (int t = 0; t < static_cast<int>(types.size()); ++t) {
    FaultSpec f;
    f.type = types[static_cast<std::size_t>(t)];
    f.start = 0.01 * t;
    f.duration = 0.05;
    f.noise_position = 0.01;
    f.bias_position = Vec3(0.0, 0.01, 0.0);
    f.steps = 3;
    faults.push_back(f);
  }
  PerfectEstimator perfect;
  FaultInjector inj(faults, plant.params(), plant.dt(), perfect, nullptr);
  plant.setExternalWrench(&inj.wrench());
  inj.estimator().reset(plant.state().body);
  PlantInput u;
  u.w_cmd = RotorVec::Constant(plant.hoverSpeed());
  long allocations = 0;
  double sum = 0.0;
  {
    AllocationCounter c;
    for (int k = 0; k < 300; ++k) {
      inj.update(plant.time(), plant);
      sum += inj.estimator().estimate(plant.time(), plant.state().body).p_EB_E.x();
      plant.step(u);
    }
    allocations = c.count();
  }
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_TRUE(plant.state().cut.broken);  // the branch_break fault did act
  EXPECT_EQ(allocations, 0);
}

/// Simulation::run of the cut mission on the native or the MuJoCo engine, counting allocations.
void expectCutRunAllocatesNothing(bool mujoco) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut_ideal", sc);
  NdoNftsmController controller(cfg.controller, cfg.plant);
  const PlantParams truth = cfg.truth();
  std::unique_ptr<Engine> engine;
#ifdef AMFCE_WITH_MUJOCO
  if (mujoco) engine = std::make_unique<mj::MujocoEngine>(truth);
#endif
  ASSERT_EQ(mujoco, engine != nullptr);
  Simulation sim(cfg, truth, sc.mission, controller, std::move(engine));
  long allocations = 0;
  RunMetrics m;
  {
    AllocationCounter c;
    m = sim.run();
    allocations = c.count();
  }
  EXPECT_EQ(m.status, RunStatus::Completed) << m.reason;
  EXPECT_TRUE(m.cut.completed);
  EXPECT_EQ(allocations, 0);
}

TEST(NoAlloc, SimulationRunWithoutSink) { expectCutRunAllocatesNothing(false); }

/// Counts the rows (allocates nothing).
class CountingSink final : public LogSink {
 public:
  void row(const LogRow& r) override {
    ++rows;
    last_t = r[0];
  }
  long rows = 0;
  double last_t = -1.0;
};

// The cut mission one Simulation::step at a time, logging into a sink that keeps nothing: the
// steps (metrics, end conditions and the log rows included) allocate nothing. The run's set-up
// (reset) and finish are outside the count.
TEST(NoAlloc, SimulationStepByStepWithLogRows) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut_ideal", sc);
  NdoNftsmController controller(cfg.controller, cfg.plant);
  Simulation sim(cfg, cfg.truth(), sc.mission, controller);
  CountingSink sink;
  sim.setLogSink(&sink);
  sim.reset();
  long allocations = 0;
  {
    AllocationCounter c;
    while (!sim.step().ended) {
    }
    allocations = c.count();
  }
  const RunMetrics m = sim.finish();
  EXPECT_EQ(m.status, RunStatus::Completed) << m.reason;
  EXPECT_TRUE(m.cut.completed);
  EXPECT_GT(sink.rows, 1000);
  EXPECT_EQ(allocations, 0);
}

#ifdef AMFCE_WITH_MUJOCO
// The same with the MuJoCo engine: the engine's own step code allocates nothing (MuJoCo itself
// works in the arena mj_makeData allocated once, and is C: malloc, not counted here).
TEST(NoAlloc, SimulationRunWithoutSinkMujocoEngine) { expectCutRunAllocatesNothing(true); }
#endif

TEST(NoAlloc, AllocatorAllocate) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut_ideal", sc);
  const Airframe af = makeAirframe(cfg.plant);
  const Allocator alloc(af, cfg.controller.gamma, af.saw_tip_B);
  const double hover = af.mass * cfg.plant.environment.gravity;
  double sink = 0.0;
  long allocations = 0;
  {
    AllocationCounter c;
    for (int i = 0; i < 2000; ++i) {
      const double s = (i % 40 - 20) / 20.0;  // -1 .. 1, includes saturating demands
      AllocationInput d{hover * (1.0 + 0.8 * s), 10.0 * (s + 1.0), Vec3(3.0 * s, -2.0 * s, 0.5 * s)};
      sink += alloc.allocate(d, AllocationMode::FreeFlight).w_sq.sum();
      sink += alloc.allocate(d, AllocationMode::Cutting).w_sq.sum();
      sink += alloc.wrenchOf(RotorVec::Constant(1e5 * (2.0 + s)), AllocationMode::Cutting).F_t;
    }
    allocations = c.count();
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(allocations, 0);
}

TEST(NoAlloc, PlantStepHoverAndInKerf) {
  // Hover: nominal vehicle at 2 m, rotors at the hover speed.
  {
    Scenario sc;
    const Config cfg = scenarioConfig("hover", sc);
    Plant plant(cfg.plant);
    RigidBodyState s0;
    s0.p_EB_E = Vec3(0.0, 0.0, -2.0);
    RotorVec w0 = RotorVec::Zero();
    w0.head<kMainRotors>().setConstant(plant.hoverSpeed());
    w0.tail<kDucts>().setConstant(cfg.plant.ducts.speed_min);
    plant.reset(s0, w0);
    PlantInput u;
    u.w_cmd = w0;
    long allocations = 0;
    {
      AllocationCounter c;
      for (int i = 0; i < 2000; ++i) ASSERT_EQ(plant.step(u), PlantStatus::Ok);
      allocations = c.count();
    }
    EXPECT_EQ(allocations, 0);
  }
  // In the kerf: the cut scenario flown (not counted) to contact, then the plant alone.
  {
    ClosedLoop loop("cut_ideal");
    while (loop.plant.state().cut.phase != ContactPhase::InKerf && loop.steps < 60000) ASSERT_TRUE(loop.period());
    ASSERT_EQ(loop.plant.state().cut.phase, ContactPhase::InKerf);
    for (int i = 0; i < 500; ++i) ASSERT_TRUE(loop.period());  // into the cut, blade engaged
    PlantInput u;
    u.w_cmd = loop.controller.update(loop.plant.state().body, loop.mission.output().ref).w_cmd;
    u.saw_on = true;
    long allocations = 0;
    {
      AllocationCounter c;
      for (int i = 0; i < 200; ++i) ASSERT_EQ(loop.plant.step(u), PlantStatus::Ok);
      allocations = c.count();
    }
    EXPECT_EQ(loop.plant.state().cut.phase, ContactPhase::InKerf);
    EXPECT_EQ(allocations, 0);
  }
}

TEST(NoAlloc, ControlLawsAndObservers) {
  Scenario sc;
  const Config cfg = scenarioConfig("cut_ideal", sc);
  const ChannelSet& g = cfg.controller.gains;
  const std::array<Nftsm, kChannels> laws{Nftsm(g.roll), Nftsm(g.pitch), Nftsm(g.yaw),
                                          Nftsm(g.x),    Nftsm(g.y),     Nftsm(g.z)};
  std::array<Ndo, kChannels> ndo{};
  for (int i = 0; i < kChannels; ++i) ndo[i].configure(50.0, 1e-3, NdoDiscretisation::zoh);
  double sink = 0.0;
  long allocations = 0;
  {
    AllocationCounter c;
    for (int k = 0; k < 1000; ++k) {
      const double e = 1e-3 * (k % 200 - 100);
      for (int i = 0; i < kChannels; ++i) {
        sink += laws[i].evaluate(e, -0.5 * e).e2_ddot_cmd;
        ndo[i].update(1.0, e, 0.1, 0.2, k % 2 == 0 ? 1e-3 : 2e-3);
        sink += ndo[i].estimate(1.0, e);
      }
    }
    allocations = c.count();
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(allocations, 0);
}

TEST(NoAlloc, SensingPipelineStep) {
  // Sensors + ESKF (with delayed-fusion replays) + rate filters, every profile, notches on.
  for (const char* name : {"rtk", "mocap", "ideal"}) {
    SensingParams p;
    p.profile = name;
    p.estimator.rate_notch = true;
    p.imu.vibration_rotor_gyro = 0.01;
    auto pipe = std::make_unique<SensingPipeline>();  // construction allocates the history once
    pipe->reset(p, 5, test::closedFormTruth(0.0));
    {
      AllocationCounter c;
      for (int k = 1; k <= 20000; ++k) pipe->step(test::closedFormTruth(k * 1e-3));
      EXPECT_EQ(c.count(), 0) << name << ": first allocation of " << c.firstSize() << " bytes";
    }
    EXPECT_DOUBLE_EQ(pipe->estimate().t, 20.0) << name;
    const std::string n = name;
    if (n == "rtk") {
      EXPECT_GT(pipe->eskf().output().fused_gnss, 100);
    } else if (n == "mocap") {
      EXPECT_GT(pipe->eskf().output().fused_mocap, 3000);
    }
  }
}

// The cut mission one step at a time with the vehicle's own sensors and Kalman filter (rtk) as
// the controller's estimate, logging the estimate beside the truth: nothing allocates.
TEST(NoAlloc, SimulationStepsWithRtkSensing) {
  Scenario sc;
  Config cfg = scenarioConfig("cut_ideal", sc);
  cfg.plant.sensing.profile = "rtk";
  NdoNftsmController controller(cfg.controller, cfg.plant);
  Simulation sim(cfg, cfg.truth(), sc.mission, controller);
  sim.setSeed(3);
  CountingSink sink;
  sim.setLogSink(&sink);
  sim.reset();
  long allocations = 0;
  {
    AllocationCounter c;
    while (!sim.step().ended) {
    }
    allocations = c.count();
  }
  const RunMetrics m = sim.finish();
  EXPECT_EQ(m.status, RunStatus::Completed) << m.reason;
  EXPECT_GT(m.estimation.free_flight.pos_rms_m, 0.0);  // the estimate is not the truth
  EXPECT_GT(sink.rows, 1000);
  EXPECT_EQ(allocations, 0);
}
