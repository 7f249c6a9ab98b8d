// Faults in flight: the scenario section, each fault's effect where it acts (plant, estimator,
// wrench, command), the default controller's survival of the documented faults in `cut`, and a
// one-hour soak of hover in gusty wind.
#include <gtest/gtest.h>

#include <limits>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/io/scenario_io.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/fault_table.hpp"
#include "amfce/sim/faults.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {
namespace {

// --- the scenario section ---------------------------------------------------------------------

TEST(FaultSpecs, ScenarioFileFaultsSectionParses) {
  const YAML::Node doc = YAML::Load(
      "mission:\n"
      "  - {type: takeoff, altitude: 2, duration: 4}\n"
      "  - {type: cut}\n"
      "faults:\n"
      "  - {type: rotor_loss, rotor: 2, loss: 0.3, at: 12.5}\n"
      "  - {type: rotor_stuck, rotor: 6, after_contact: 1, duration: 0.5}\n"
      "  - {type: saw_jam, scale: 8, after_contact: 0.5}\n"
      "  - {type: branch_break, after_contact: 2}\n"
      "  - {type: contact_loss, after_contact: 1, duration: 0.25}\n"
      "  - {type: gust, speed: 4, direction_deg: -90, duration: 2, at: 10}\n"
      "  - {type: sensor_noise, position: 0.004, attitude_deg: 0.3, rate: 0.02, seed: 9, at: 0}\n"
      "  - {type: sensor_bias, position: [0, 0.01, 0], attitude_deg: [1, 0, 0], rate: [0, 0, 0.1], at: 3}\n"
      "  - {type: estimate_delay, delay: 0.02, at: 5, duration: 1}\n"
      "  - {type: dropped_step, steps: 7, at: 6}\n");
  ScenarioFile sf;
  std::vector<Problem> problems;
  parseScenario(doc, "test", sf, problems);
  ASSERT_TRUE(problems.empty()) << problems[0].key << " = " << problems[0].value << ": " << problems[0].rule;
  const auto& f = sf.scenario.faults;
  ASSERT_EQ(f.size(), 10u);
  EXPECT_EQ(f[0].type, "rotor_loss");
  EXPECT_FALSE(f[0].after_contact);
  EXPECT_EQ(f[0].start, 12.5);
  EXPECT_EQ(f[0].rotor, 2);
  EXPECT_EQ(f[0].loss, 0.3);
  EXPECT_EQ(f[0].duration, 0.0);  // permanent
  EXPECT_EQ(f[1].type, "rotor_stuck");
  EXPECT_TRUE(f[1].after_contact);
  EXPECT_EQ(f[1].rotor, 6);
  EXPECT_EQ(f[1].duration, 0.5);
  EXPECT_EQ(f[2].scale, 8.0);
  EXPECT_EQ(f[2].duration, 0.2);  // saw_jam's default
  EXPECT_EQ(f[3].type, "branch_break");
  EXPECT_EQ(f[3].start, 2.0);
  EXPECT_EQ(f[4].duration, 0.25);
  EXPECT_EQ(f[5].speed, 4.0);
  EXPECT_NEAR(f[5].direction, -0.5 * kPi, 1e-15);
  EXPECT_EQ(f[5].duration, 2.0);
  EXPECT_EQ(f[6].noise_position, 0.004);
  EXPECT_NEAR(f[6].noise_attitude * kDegPerRad, 0.3, 1e-12);
  EXPECT_EQ(f[6].noise_rate, 0.02);
  EXPECT_EQ(f[6].seed, 9u);
  EXPECT_EQ(f[7].bias_position, Vec3(0.0, 0.01, 0.0));
  EXPECT_NEAR(f[7].bias_attitude.x() * kDegPerRad, 1.0, 1e-12);
  EXPECT_EQ(f[7].bias_rate, Vec3(0.0, 0.0, 0.1));
  EXPECT_EQ(f[8].delay, 0.02);
  EXPECT_EQ(f[8].duration, 1.0);
  EXPECT_EQ(f[9].steps, 7);
}

TEST(FaultSpecs, CutFaultsNeedACutSegment) {
  const YAML::Node doc = YAML::Load(
      "mission:\n  - {type: hold, duration: 1}\n"
      "faults:\n  - {type: branch_break, at: 1}\n  - {type: gust, after_contact: 1}\n");
  ScenarioFile sf;
  std::vector<Problem> problems;
  parseScenario(doc, "test", sf, problems);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].key, "faults[0].type");
  EXPECT_NE(problems[0].rule.find("needs a cut segment"), std::string::npos);
  EXPECT_EQ(problems[1].key, "faults[1].after_contact");
}

// --- the plant ----------------------------------------------------------------------------------

PlantParams quiet() {
  PlantParams p;
  p.ground.enabled = false;
  p.branch.present = false;
  return p;
}

RigidBodyState hoverState() {
  RigidBodyState s;
  s.p_EB_E = Vec3(0.0, 0.0, -5.0);
  return s;
}

TEST(PlantFaults, RotorLossReducesThatRotorsThrustAndDragByTheShare) {
  Plant healthy(quiet()), faulty(quiet());
  const double wh = healthy.hoverSpeed();
  const RotorVec w0 = RotorVec::Constant(wh);
  healthy.reset(hoverState(), w0);
  faulty.reset(hoverState(), w0);
  PlantFaults f;
  f.effectiveness[0] = 0.7;  // rotor 1 loses 30 %
  faulty.setFaults(f);
  PlantInput u;
  u.w_cmd = w0;
  healthy.step(u);
  faulty.step(u);
  const SpinningPart& r = healthy.airframe().rotors[0];
  const Vec3 f1 = r.thrust_coefficient * wh * wh * r.thrust_dir_B;  // rotor 1's healthy thrust
  const Vec3 m1 = r.position_B.cross(f1) - r.drag_coefficient * wh * wh * r.spin_axis_B;
  const Wrench& a = healthy.forces().main_rotors;
  const Wrench& b = faulty.forces().main_rotors;
  EXPECT_LT((a.force_B - b.force_B - 0.3 * f1).norm(), 1e-9 * f1.norm());
  EXPECT_LT((a.torque_B - b.torque_B - 0.3 * m1).norm(), 1e-9 * (1.0 + m1.norm()));
  // Healthy faults again: the healthy plant bit for bit.
  faulty.setFaults(PlantFaults{});
  healthy.reset(hoverState(), w0);
  faulty.reset(hoverState(), w0);
  for (int i = 0; i < 10; ++i) {
    healthy.step(u);
    faulty.step(u);
  }
  EXPECT_EQ(healthy.state().body.p_EB_E, faulty.state().body.p_EB_E);
  EXPECT_EQ(healthy.state().body.q_EB.coeffs(), faulty.state().body.q_EB.coeffs());
}

TEST(PlantFaults, StuckRotorTurnsAtZeroWhateverItsCommand) {
  Plant p(quiet());
  p.reset(hoverState(), RotorVec::Constant(p.hoverSpeed()));
  PlantFaults f;
  f.stuck[4] = true;  // front duct 5
  p.setFaults(f);
  EXPECT_EQ(p.state().w[4], 0.0);
  PlantInput u;
  u.w_cmd = RotorVec::Constant(1500.0);
  for (int i = 0; i < 50; ++i) {
    p.step(u);
    ASSERT_EQ(p.state().w[4], 0.0) << "step " << i;
  }
  for (int k = 0; k < kRotors; ++k)
    if (k != 4) {
      EXPECT_GT(p.state().w[k], 1000.0) << k;
    }
  p.setFaults(PlantFaults{});  // freed: it spins up towards its command
  for (int i = 0; i < 50; ++i) p.step(u);
  EXPECT_GT(p.state().w[4], 100.0);
}

// --- the closed loop ----------------------------------------------------------------------------

struct CutRun {
  RunMetrics m;
  CsvLog log;
  PlantState end;
  long updates = 0;
  std::vector<RotorVec> commands;  // w_cmd of every plant step
  int col(const char* n) const {
    for (int i = 0; i < kLogColumns; ++i)
      if (std::string(logColumns()[i]) == n) return i;
    return -1;
  }
};

/// Counts the controller's updates.
class CountingController final : public Controller {
 public:
  CountingController(std::unique_ptr<Controller> c, long& n) : c_(std::move(c)), n_(n) {}
  const char* name() const override { return c_->name(); }
  void reset(const RigidBodyState& s, const RotorVec& w) override { c_->reset(s, w); }
  void setMode(FlightMode m) override { c_->setMode(m); }
  const ControlOutput& update(const RigidBodyState& e, const Reference& r) override {
    ++n_;
    return c_->update(e, r);
  }

 private:
  std::unique_ptr<Controller> c_;
  long& n_;
};

/// The native plant, recording every step's command.
class RecordingEngine final : public Engine {
 public:
  RecordingEngine(const PlantParams& p, std::vector<RotorVec>& cmds) : p_(p), cmds_(cmds) {}
  const char* name() const override { return "recording"; }
  void reset(const RigidBodyState& s, const RotorVec& w, double t0) override { p_.reset(s, w, t0); }
  PlantStatus step(const PlantInput& u) override {
    cmds_.push_back(u.w_cmd);
    return p_.step(u);
  }
  double time() const override { return p_.time(); }
  double dt() const override { return p_.dt(); }
  const PlantState& state() const override { return p_.state(); }
  const ForceBreakdown& forces() const override { return p_.forces(); }
  const Airframe& airframe() const override { return p_.airframe(); }
  const PlantParams& params() const override { return p_.params(); }
  void setExternalWrench(const ExternalWrenchSource* s) override { p_.setExternalWrench(s); }
  void setFaults(const PlantFaults& f) override { p_.setFaults(f); }

 private:
  Plant p_;
  std::vector<RotorVec>& cmds_;
};

/// `cut` with the default controller and `faults`, logged at 1 kHz.
CutRun flyCut(const std::vector<FaultSpec>& faults, bool record = false, const std::string& engine = "native") {
  SetupRequest req;
  req.scenario = "cut_ideal";
  req.sets = {"simulation.log_rate=1000"};
  amfce::Setup s;
  EXPECT_TRUE(resolveSetup(req, s).empty());
  CutRun r;
  CountingController ctl(makeController("ndo_nftsm", s.config), r.updates);
  const PlantParams truth = s.config.truth();
  std::unique_ptr<Engine> eng;
  if (record) eng = std::make_unique<RecordingEngine>(truth, r.commands);
  std::string error;
  if (!record && engine != "native") eng = makeEngine(engine, truth, error);
  EXPECT_TRUE(record || engine == "native" || eng != nullptr) << error;
  Simulation sim(s.config, truth, s.scenario.mission, ctl, std::move(eng));
  sim.setLogSink(&r.log);
  sim.setFaults(faults);
  r.m = sim.run();
  r.end = sim.engine().state();
  return r;
}

FaultSpec afterContact(const std::string& t, double s) {
  FaultSpec f;
  f.type = t;
  f.after_contact = true;
  f.start = s;
  return f;
}

/// Index of the first log row at or after t.
std::size_t rowAt(const CsvLog& log, double t) {
  const auto& rows = log.rows();
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i][0] >= t - 1e-9) return i;
  return rows.size();
}

TEST(FlightFaults, SawJamScalesTheCuttingForceForItsDuration) {
  const CutRun h = flyCut({});
  FaultSpec f = afterContact("saw_jam", 1.0);
  f.scale = 5.0;
  f.duration = 0.2;
  const CutRun j = flyCut({f});
  ASSERT_EQ(h.m.status, RunStatus::Completed);
  const double t0 = j.m.cut.t_contact_s + 1.0;
  EXPECT_EQ(h.m.cut.t_contact_s, j.m.cut.t_contact_s);
  const int F = h.col("F_cut");
  // The step after the control step that starts the jam: identical states, so exactly x5.
  const std::size_t i = rowAt(j.log, t0) + 1;
  ASSERT_GT(h.log.rows()[i][F], 0.1);
  EXPECT_NEAR(j.log.rows()[i][F], 5.0 * h.log.rows()[i][F], 1e-9 * h.log.rows()[i][F]);
  // After the jam the force is back to the model's F_x = P_c / v (at most what the healthy cut takes).
  const std::size_t k = rowAt(j.log, t0 + 0.5);
  EXPECT_LT(j.log.rows()[k][F], 1.2 * h.log.rows()[k][F]);
}

TEST(FlightFaults, EarlyBreakEndsTheCutBeforeItIsThrough) {
  const CutRun r = flyCut({afterContact("branch_break", 0.5)});
  EXPECT_EQ(r.m.status, RunStatus::Completed) << r.m.reason;
  EXPECT_TRUE(r.end.cut.branch_cut);
  EXPECT_TRUE(r.end.cut.broken);
  EXPECT_NEAR(r.m.cut.t_release_s - r.m.cut.t_contact_s, 0.5, 2e-3);
  const double d = r.end.cut.depth, D = 0.03;
  EXPECT_LT(d, 0.5 * D) << "half a second of a ~4 s cut cannot be half way through";
}

TEST(FlightFaults, LostContactLeavesTheKerfForItsDuration) {
  FaultSpec f = afterContact("contact_loss", 1.0);
  f.duration = 0.3;
  const CutRun r = flyCut({f});
  const double t0 = r.m.cut.t_contact_s + 1.0;
  const int C = r.col("contact"), E = r.col("engaged"), Fx = r.col("Fc_x"), A = r.col("cut_progress");
  ASSERT_EQ(r.log.rows()[rowAt(r.log, t0 - 0.01)][C], 1.0) << "in the kerf before the fault";
  const double area0 = r.log.rows()[rowAt(r.log, t0)][A];
  for (std::size_t i = rowAt(r.log, t0) + 1; i < rowAt(r.log, t0 + 0.3); ++i) {
    ASSERT_EQ(r.log.rows()[i][C], 0.0) << "t = " << r.log.rows()[i][0];
    ASSERT_EQ(r.log.rows()[i][E], 0.0);
    ASSERT_EQ(r.log.rows()[i][Fx], 0.0);
    ASSERT_EQ(r.log.rows()[i][A], area0) << "no wood removed while out of the kerf";
  }
}

#ifdef AMFCE_WITH_MUJOCO
// The MuJoCo engine honours the plant-side faults: a stopped duct through the shared rotor
// model, an early break by releasing MuJoCo's crown, a lost contact by taking the tip out of
// MuJoCo's collisions.
TEST(FlightFaults, MujocoEngineHonoursThePlantFaults) {
  {
    FaultSpec f = afterContact("rotor_stuck", 1.0);
    f.rotor = 5;
    const CutRun r = flyCut({f}, false, "mujoco");
    const double t0 = r.m.cut.t_contact_s + 1.0;
    const int W5 = r.col("w5");
    ASSERT_GT(r.log.rows()[rowAt(r.log, t0 - 0.01)][W5], 100.0) << "the duct pushes the feed before the fault";
    for (std::size_t i = rowAt(r.log, t0) + 1; i < r.log.rows().size(); i += 97) ASSERT_EQ(r.log.rows()[i][W5], 0.0);
  }
  {
    const CutRun r = flyCut({afterContact("branch_break", 0.5)}, false, "mujoco");
    EXPECT_EQ(r.m.status, RunStatus::Completed) << r.m.reason;
    EXPECT_TRUE(r.end.cut.broken);
    EXPECT_NEAR(r.m.cut.t_release_s - r.m.cut.t_contact_s, 0.5, 2e-3);
  }
  {
    FaultSpec f = afterContact("contact_loss", 1.0);
    f.duration = 0.3;
    const CutRun r = flyCut({f}, false, "mujoco");
    const double t0 = r.m.cut.t_contact_s + 1.0;
    const int C = r.col("contact"), Fx = r.col("Fc_x"), A = r.col("cut_progress");
    ASSERT_EQ(r.log.rows()[rowAt(r.log, t0 - 0.01)][C], 1.0) << "in the kerf before the fault";
    const double area0 = r.log.rows()[rowAt(r.log, t0)][A];
    for (std::size_t i = rowAt(r.log, t0) + 2; i < rowAt(r.log, t0 + 0.3); ++i) {
      ASSERT_EQ(r.log.rows()[i][C], 0.0) << "t = " << r.log.rows()[i][0];
      ASSERT_EQ(r.log.rows()[i][Fx], 0.0) << "t = " << r.log.rows()[i][0];
      ASSERT_EQ(r.log.rows()[i][A], area0) << "no wood removed while out of the kerf";
    }
  }
}
#endif

// After a contact_loss the branch meets the blade where its tip is now. The real-world cut's
// approach creeps on while the branch is away, so after 0.1 s the tip is 2-3 mm inside the wood:
// both engines take it into the kerf at once with the kerf bottom at the tip (CutModel::
// updatePhase). On MuJoCo the bark contact used to act first and throw the tip out of the wood
// (0.4 m/s backwards within 20 ms; the blade then lost the kerf and the cut did not finish).
TEST(FlightFaults, ATipInsideTheWoodAfterALostContactRejoinsTheKerfOnBothEngines) {
  std::vector<std::string> engines{"native"};
#ifdef AMFCE_WITH_MUJOCO
  engines.push_back("mujoco");
#endif
  for (const std::string& engine : engines) {
    SetupRequest req;
    req.scenario = "cut";
    req.sets = {"simulation.log_rate=1000"};
    amfce::Setup s;
    ASSERT_TRUE(resolveSetup(req, s).empty());
    std::unique_ptr<Controller> ctl = makeController("ndo_nftsm", s.config);
    std::string error;
    std::unique_ptr<Engine> eng = engine == "native" ? nullptr : makeEngine(engine, s.config.truth(), error);
    ASSERT_TRUE(engine == "native" || eng != nullptr) << error;
    Simulation sim(s.config, s.config.truth(), s.scenario.mission, *ctl, std::move(eng));
    CutRun r;
    CsvLog& log = r.log;
    sim.setLogSink(&log);
    FaultSpec f = afterContact("contact_loss", 1.0);
    f.duration = 0.1;
    sim.setFaults({f});
    const RunMetrics m = sim.run();
    EXPECT_EQ(m.status, RunStatus::Completed) << engine << ": " << m.reason;
    EXPECT_TRUE(sim.engine().state().cut.branch_cut) << engine;
    const int C = r.col("contact"), D = r.col("cut_depth"), VX = r.col("vx");
    const double t1 = m.cut.t_contact_s + 1.1;  // s, the branch is back
    const std::size_t i1 = rowAt(log, t1);
    ASSERT_EQ(log.rows()[i1 - 5][C], 0.0) << engine << ": out of the kerf while the branch is away";
    std::size_t back = i1;
    while (back < log.rows().size() && log.rows()[back][C] != 1.0) ++back;
    ASSERT_LT(back, i1 + 3) << engine << ": in the kerf again within 2 ms";
    EXPECT_GT(log.rows()[back][D] - log.rows()[i1 - 5][D], 5e-4) << engine << ": the kerf bottom taken at the tip";
    for (std::size_t i = i1; i < rowAt(log, t1 + 0.3); ++i)
      ASSERT_GT(log.rows()[i][VX], -0.05) << engine << ": thrown back at t = " << log.rows()[i][0];
  }
}

TEST(FlightFaults, DroppedStepsHoldThePreviousCommand) {
  const CutRun h = flyCut({});
  FaultSpec f = afterContact("dropped_step", 1.0);
  f.steps = 20;
  const CutRun r = flyCut({f}, true);
  EXPECT_EQ(h.updates, h.m.control_steps);
  EXPECT_EQ(r.updates, r.m.control_steps - 20);
  // One plant step per control step (1 kHz both): the 20 steps from the fault hold the command
  // of the step before it, which differs from the next computed one.
  const auto k0 = static_cast<std::size_t>(std::lround((r.m.cut.t_contact_s + 1.0) / 1e-3));
  std::size_t first = 0;
  for (std::size_t k = k0 - 2; k < k0 + 3 && first == 0; ++k)
    if (r.commands[k] == r.commands[k - 1]) first = k;
  ASSERT_GT(first, 0u) << "no held command near the fault's start";
  for (std::size_t k = first; k < first + 20; ++k) EXPECT_EQ(r.commands[k], r.commands[first - 1]) << k;
  EXPECT_NE(r.commands[first + 20], r.commands[first - 1]);
}

// --- the estimator faults, through the injector ---------------------------------------------------

TEST(EstimatorFaults, DelayDelaysByTheStatedTime) {
  Plant plant(quiet());
  FaultSpec f;
  f.type = "estimate_delay";
  f.start = 0.05;
  f.delay = 0.02;
  PerfectEstimator perfect;
  const double dt = 1e-3;
  FaultInjector inj({f}, plant.params(), dt, perfect, nullptr);
  RigidBodyState truth;
  inj.estimator().reset(truth);
  for (int k = 0; k < 200; ++k) {
    const double t = k * dt;
    truth.p_EB_E.x() = t;  // the position is the time: the estimate shows how old it is
    inj.update(t, plant);
    const RigidBodyState& e = inj.estimator().estimate(t, truth);
    if (t < 0.05 - 1e-9) {
      ASSERT_EQ(e.p_EB_E.x(), t) << k;
    } else {
      ASSERT_NEAR(e.p_EB_E.x(), t - 0.02, 1e-12) << k;
    }
  }
}

TEST(EstimatorFaults, BiasAndNoiseActOnlyWhileOn) {
  Plant plant(quiet());
  FaultSpec b;
  b.type = "sensor_bias";
  b.start = 0.01;
  b.duration = 0.02;
  b.bias_position = Vec3(0.0, 0.05, 0.0);
  b.bias_rate = Vec3(0.0, 0.0, 0.1);
  FaultSpec n;
  n.type = "sensor_noise";
  n.start = 0.05;
  n.noise_position = 0.01;
  PerfectEstimator perfect;
  FaultInjector inj({b, n}, plant.params(), 1e-3, perfect, nullptr);
  RigidBodyState truth;
  inj.estimator().reset(truth);
  double sum2 = 0.0;
  int cnt = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 1e-3;
    inj.update(t, plant);
    const RigidBodyState& e = inj.estimator().estimate(t, truth);
    const bool bias_on = t >= 0.01 - 1e-9 && t < 0.03 - 1e-9;
    if (t < 0.05 - 1e-9) {
      EXPECT_NEAR(e.p_EB_E.y(), bias_on ? 0.05 : 0.0, 1e-15) << k;
      EXPECT_NEAR(e.omega_B.z(), bias_on ? 0.1 : 0.0, 1e-15) << k;
    } else {
      sum2 += e.p_EB_E.squaredNorm();
      ++cnt;
    }
  }
  const double sd = std::sqrt(sum2 / (3.0 * cnt));
  EXPECT_NEAR(sd, 0.01, 0.001);  // 1950 x 3 samples: ~1.3 % standard error
}

// The run's seed reaches a sensor_noise fault: added to the fault's own seed, so two run seeds fly
// two noise realisations and seed 0 is the fault's own stream (the run of a simulation never seeded).
TEST(EstimatorFaults, TheRunSeedVariesTheSensorNoiseFault) {
  SetupRequest req;
  req.scenario = "hover";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  FaultSpec f;
  f.type = "sensor_noise";
  f.noise_position = 0.003;
  f.start = 6.0;
  auto fly = [&](long seed) {
    auto ctl = makeController("ndo_nftsm", s.config);
    Simulation sim(s.config, s.config.truth(), s.scenario.mission, *ctl);
    if (seed >= 0) sim.setSeed(static_cast<std::uint64_t>(seed));
    sim.setFaults({f});
    return sim.run();
  };
  const RunMetrics unseeded = fly(-1), s0 = fly(0), s7 = fly(7), s8 = fly(8);
  EXPECT_EQ(s0.overall.pos_rms_m, unseeded.overall.pos_rms_m);
  EXPECT_EQ(s0.overall.att_rms_deg, unseeded.overall.att_rms_deg);
  EXPECT_NE(s7.overall.pos_rms_m, s8.overall.pos_rms_m);
  EXPECT_NE(s7.overall.pos_rms_m, s0.overall.pos_rms_m);
}

TEST(EstimatorFaults, GustFollowsTheOneMinusCosineFromItsStart) {
  Plant plant(quiet());
  FaultSpec g;
  g.type = "gust";
  g.start = 1.0;
  g.speed = 5.0;
  g.duration = 2.0;
  g.direction = 0.0;  // towards North
  PerfectEstimator perfect;
  FaultInjector inj({g}, plant.params(), 1e-3, perfect, nullptr);
  ASSERT_TRUE(inj.hasGust());
  RigidBodyState s;
  Vec3 F, M;
  inj.update(0.5, plant);
  inj.wrench().wrench(0.5, s, F, M);
  EXPECT_EQ(F, Vec3::Zero());
  inj.update(1.0, plant);
  inj.wrench().wrench(2.0, s, F, M);  // the peak
  RunSample ref;
  ref.gust_speed = 5.0;
  ref.gust_start = 1.0;
  ref.gust_duration = 2.0;
  ref.wind_direction = 0.0;
  const GustWrench expect(ref, plant.params());
  Vec3 Fe, Me;
  expect.wrench(2.0, s, Fe, Me);
  EXPECT_GT(Fe.x(), 0.0);
  EXPECT_EQ(F, Fe);
  inj.wrench().wrench(3.5, s, F, M);
  EXPECT_EQ(F, Vec3::Zero());
}

// --- survival of the default controller in `cut` ----------------------------------------------------

/// Every row of a fault table: a documented failure (`fails`) must still not survive within 15 deg;
/// each other row goes to `survivor` with its one-line description.
template <class Fails, class Survivor>
void checkFaultRows(const std::vector<FaultRow>& rows, Fails fails, Survivor survivor) {
  for (const FaultRow& r : rows) {
    const std::string what = r.fault.fault + ", " + r.fault.severity + ": " + runStatusName(r.metrics.status) + " " +
                             r.metrics.reason;
    if (fails(r)) {
      EXPECT_FALSE(r.success && r.worst_att_deg < 15.0) << "documented as a failure, now survives: " << what;
      continue;
    }
    survivor(r, what);
  }
}

// The documented set (docs/reliability.md): every case of `amfce faults cut` for ndo_nftsm, with
// the outcome measured. Survived = completed with the branch off; `worst` bounds the worst
// attitude error (deg) from the fault's start for the survivors.
TEST(FaultSurvival, DefaultControllerInCutMatchesTheDocumentedTable) {
  SetupRequest req;
  req.scenario = "cut_ideal";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  const std::vector<FaultCase> cases = faultCatalogue(true, 0.0);
  const std::vector<FaultRow> rows = runFaultTable(s.config, s.scenario, cases, {"ndo_nftsm"}, makeController, 2);
  ASSERT_EQ(rows.size(), 34u);
  auto fails = [](const FaultRow& r) {
    // Measured failures: a lost contact of any length (the mission keeps cutting mode, whose
    // vertical loop relied on the kerf: the vehicle sinks and the cut is not finished), a 50 %
    // rotor loss (completes, but yaw is lost: the vehicle turns continuously). The 10 ms
    // estimate delay, a crash during landing with Table 2's observer bandwidths, is survived
    // since the free-flight bandwidths were lowered (docs/control.md, "Sensor noise").
    return r.fault.fault == "contact_loss" || (r.fault.fault == "rotor_loss" && r.fault.specs[0].loss > 0.4);
  };
  int survived = 0;
  checkFaultRows(rows, fails, [&](const FaultRow& r, const std::string& what) {
    EXPECT_TRUE(r.success) << what;
    EXPECT_EQ(r.metrics.status, RunStatus::Completed) << what;
    EXPECT_TRUE(r.metrics.cut.completed) << what;
    EXPECT_LT(r.worst_att_deg, 15.0) << what;
    EXPECT_LT(r.worst_pos_m, 0.5) << what;
    if (r.fault.fault != "none") survived += r.success ? 1 : 0;
  });
  EXPECT_EQ(survived, 29);  // of the 33 faults (28 with Table 2's free-flight observer bandwidths)
}

// The built-in `cut` (the vehicle's own sensors, force feed, physical kerf): every case of `amfce
// faults cut` for ndo_nftsm (docs/reliability.md). It survives a lost contact of every length
// (the mission waits 1 s for the branch without the feed force, which nothing resists any more,
// and creeps on from where the vehicle is: the creep's push finds a branch that came back with
// the blade in its slot), front duct 5 stopped for 1 s or for good (the ducts carry the yaw while
// cutting, and the main rotors take over what a stopped duct cannot give), saw jams and the 10 ms
// estimate delay; a rotor loss that keeps the force residual from vanishing ends in the lurch rule
// (an advance past the branch is a cut through). It survives the 10 m/s side gust: across the feed
// the cutting mode answers the live estimate's change beyond the kerf's friction (before, the
// estimate held from the contact let the gust slide the blade 8 cm along the slot and off the
// branch). Measured failure: the 50 % loss of rotor 1 (yaw lost, as in cut_ideal).
TEST(FaultSurvival, DefaultRealWorldCutSurvivesLostContactsDuctStopsAndTheEstimateDelay) {
  SetupRequest req;
  req.scenario = "cut";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  const std::vector<FaultCase> cases = faultCatalogue(true, 0.0);
  const std::vector<FaultRow> rows = runFaultTable(s.config, s.scenario, cases, {"ndo_nftsm"}, makeController, 2);
  auto fails = [](const FaultRow& r) {
    return r.fault.fault == "rotor_loss" && r.fault.specs[0].loss > 0.4;
  };
  int contact_loss = 0, delay10 = 0, duct_stopped = 0, side_gust = 0;
  checkFaultRows(rows, fails, [&](const FaultRow& r, const std::string& what) {
    EXPECT_TRUE(r.success) << what;
    EXPECT_TRUE(r.metrics.cut.completed) << what;
    EXPECT_LT(r.worst_pos_m, 0.8) << what;
    if (r.fault.fault == "contact_loss") ++contact_loss;
    if (r.fault.fault == "estimate_delay" && r.fault.specs[0].delay > 0.009) ++delay10;
    if (r.fault.fault == "rotor_stuck") ++duct_stopped;
    if (r.fault.fault == "gust" && r.fault.specs[0].speed > 8.0) ++side_gust;
    EXPECT_LT(r.worst_att_deg, 15.0) << what;
  });
  EXPECT_EQ(contact_loss, 3);
  EXPECT_EQ(delay10, 1);
  EXPECT_EQ(duct_stopped, 3);
  EXPECT_EQ(side_gust, 1);
}

#ifdef AMFCE_WITH_MUJOCO
// The same cut on MuJoCo (docs/reliability.md, "On MuJoCo"): the two demands on both
// engines, the lost contact of every length and the 10 ms estimate delay, and the 10 m/s side
// gust, each completed with the branch cut through and the attitude within 15 deg.
TEST(FaultSurvival, RealWorldCutOnMujocoSurvivesEveryLostContactAndTheEstimateDelay) {
  SetupRequest req;
  req.scenario = "cut";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  std::vector<FaultCase> cases;
  for (const FaultCase& c : faultCatalogue(true, 0.0)) {
    if (c.specs.empty()) continue;
    const FaultSpec& f = c.specs[0];
    if (f.type == "contact_loss" || (f.type == "estimate_delay" && f.delay > 0.009) ||
        (f.type == "gust" && f.speed > 8.0))
      cases.push_back(c);
  }
  ASSERT_EQ(cases.size(), 5u);
  const std::vector<FaultRow> rows =
      runFaultTable(s.config, s.scenario, cases, {"ndo_nftsm"}, makeController, 2, engineFactory("mujoco"));
  ASSERT_EQ(rows.size(), 5u);
  for (const FaultRow& r : rows) {
    const std::string what = r.fault.fault + ", " + r.fault.severity + ": " + runStatusName(r.metrics.status) + " " +
                             r.metrics.reason;
    EXPECT_TRUE(r.success) << what;
    EXPECT_TRUE(r.metrics.cut.completed) << what;
    EXPECT_LT(r.worst_att_deg, 15.0) << what;
    EXPECT_LT(r.worst_pos_m, 0.8) << what;
  }
}
#endif

// --- the simulator's end conditions --------------------------------------------------------------------

RunMetrics flyHover(const std::vector<std::string>& sets, const std::vector<FaultSpec>& faults = {},
                    const ExternalWrenchSource* push = nullptr, const std::string& engine = "native") {
  SetupRequest req;
  req.scenario = "hover";
  req.sets = sets;
  amfce::Setup s;
  EXPECT_TRUE(resolveSetup(req, s).empty());
  auto ctl = makeController("ndo_nftsm", s.config);
  const PlantParams truth = s.config.truth();
  std::string error;
  Simulation sim(s.config, truth, s.scenario.mission, *ctl, makeEngine(engine, truth, error));
  sim.setFaults(faults);
  if (push != nullptr) sim.engine().setExternalWrench(push);
  return sim.run();
}

/// From t0 on: a force (E) and a torque (B), which may be NaN.
class Push final : public ExternalWrenchSource {
 public:
  Push(double t0, const Vec3& f_E, const Vec3& m_B) : t0_(t0), f_(f_E), m_(m_B) {}
  void wrench(double t, const RigidBodyState&, Vec3& f, Vec3& m) const override {
    f = t >= t0_ ? f_ : Vec3::Zero();
    m = t >= t0_ ? m_ : Vec3::Zero();
  }

 private:
  double t0_;
  Vec3 f_, m_;
};

TEST(EndConditions, NonFiniteAndRunawayStatesEndAsDivergedNamingTheQuantity) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> engines{"native"};
#ifdef AMFCE_WITH_MUJOCO
  engines.push_back("mujoco");
#endif
  for (const std::string& e : engines) {
    const Push nan_force(12.0, Vec3(nan, 0.0, 0.0), Vec3::Zero());
    const RunMetrics f = flyHover({}, {}, &nan_force, e);
    EXPECT_EQ(f.status, RunStatus::Diverged) << e;
    // The reason lists every quantity that is not finite after the step (within one RK4 step a
    // non-finite force reaches the position and, through the stages, the rates too).
    EXPECT_EQ(f.reason.rfind("non-finite velocity, ", 0), 0u) << e << ": " << f.reason;
    EXPECT_NE(f.reason.find("position at t = 12.00"), std::string::npos) << e << ": " << f.reason;
    const Push nan_torque(12.0, Vec3::Zero(), Vec3(0.0, nan, 0.0));
    const RunMetrics m = flyHover({}, {}, &nan_torque, e);
    EXPECT_EQ(m.status, RunStatus::Diverged) << e;
    EXPECT_NE(m.reason.find("body rate, attitude"), std::string::npos) << e << ": " << m.reason;
    EXPECT_NE(m.reason.find("at t = 12.00"), std::string::npos) << e << ": " << m.reason;
    // 500 N m about Z_B spins the vehicle up at ~90 rad/s^2 without tilting it.
    const Push spin(12.0, Vec3::Zero(), Vec3(0.0, 0.0, 500.0));
    const RunMetrics r = flyHover({}, {}, &spin, e);
    EXPECT_EQ(r.status, RunStatus::Diverged) << e;
    EXPECT_NE(r.reason.find("runaway body rate"), std::string::npos) << e << ": " << r.reason;
    EXPECT_LT(r.sim_time_s, 13.0) << e;
    const Push shove(12.0, Vec3(2e4, 0.0, 0.0), Vec3::Zero());  // 1000 m/s^2 along x
    const RunMetrics v = flyHover({}, {}, &shove, e);
    EXPECT_EQ(v.status, RunStatus::Diverged) << e;
    EXPECT_NE(v.reason.find("runaway velocity"), std::string::npos) << e << ": " << v.reason;
  }
}

TEST(EndConditions, EachEndsTheRunWithItsStatusAndReason) {
  const RunMetrics radius = flyHover({"simulation.flight_radius=1"});  // the hover climbs to 2 m
  EXPECT_EQ(radius.status, RunStatus::Diverged);
  EXPECT_NE(radius.reason.find("left the flight volume"), std::string::npos) << radius.reason;
  const RunMetrics time = flyHover({"simulation.duration_max=3"});
  EXPECT_EQ(time.status, RunStatus::Failed);
  EXPECT_NE(time.reason.find("time limit"), std::string::npos) << time.reason;
  EXPECT_NEAR(time.sim_time_s, 3.0, 2e-3);
  const RunMetrics impact = flyHover({"simulation.impact_speed=0.05"});  // the landing touches down faster
  EXPECT_EQ(impact.status, RunStatus::Crashed);
  EXPECT_NE(impact.reason.find("ground impact"), std::string::npos) << impact.reason;
  FaultSpec stop;  // rotor 1 stopped in the hover: it rolls over
  stop.type = "rotor_stuck";
  stop.rotor = 1;
  stop.start = 10.0;
  const RunMetrics tilt = flyHover({}, {stop});
  EXPECT_EQ(tilt.status, RunStatus::Crashed);
  EXPECT_NE(tilt.reason.find("beyond the limit"), std::string::npos) << tilt.reason;
  EXPECT_LT(tilt.sim_time_s, 12.0);
}

// A mission is completed only where it is meant to end: a take-off to 30 m with a 0.01 s landing
// ends with the vehicle far up, which is a failure naming the distance; the same mission with a
// landing long enough for the height completes on the ground.
TEST(EndConditions, MissionEndingAwayFromItsEndPointFails) {
  auto fly = [](double land_duration) {
    SetupRequest req;
    req.scenario = "hover";
    amfce::Setup s;
    EXPECT_TRUE(resolveSetup(req, s).empty());
    MissionSpec m = s.scenario.mission;
    m.segments.clear();
    Segment up;
    up.type = "takeoff";
    up.altitude = 30.0;
    up.duration = 15.0;
    Segment down;
    down.type = "land";
    down.duration = land_duration;
    m.segments = {up, down};
    auto ctl = makeController("ndo_nftsm", s.config);
    const PlantParams truth = s.config.truth();
    std::string error;
    Simulation sim(s.config, truth, m, *ctl, makeEngine("native", truth, error));
    return sim.run();
  };
  const RunMetrics short_landing = fly(0.01);
  EXPECT_EQ(short_landing.status, RunStatus::Failed);
  EXPECT_NE(short_landing.reason.find("m from its end point"), std::string::npos) << short_landing.reason;
  const RunMetrics landed = fly(20.0);
  EXPECT_EQ(landed.status, RunStatus::Completed) << landed.reason;
}

// --- soak -----------------------------------------------------------------------------------------------

/// The Monte Carlo 1-cos gust, repeated every `period` s.
class RepeatingGust final : public ExternalWrenchSource {
 public:
  RepeatingGust(const RunSample& s, const PlantParams& truth, double period) : g_(s, truth), period_(period) {}
  void wrench(double t, const RigidBodyState& s, Vec3& f, Vec3& m) const override {
    g_.wrench(std::fmod(t, period_), s, f, m);
  }

 private:
  GustWrench g_;
  double period_;
};

/// Checks every control step (the log runs at the control rate) on the engine's true state.
class SoakMonitor final : public LogSink {
 public:
  explicit SoakMonitor(const Engine& e) : e_(e) {}
  void row(const LogRow& r) override {
    const PlantState& x = e_.state();
    max_q_err = std::max(max_q_err, std::fabs(x.body.q_EB.norm() - 1.0));
    for (int k = 0; k < kRotors; ++k) {
      w_min = std::min(w_min, x.w[k]);
      w_max = std::max(w_max, x.w[k]);
    }
    if (r[phase_] != static_cast<double>(MissionPhase::Flight)) return;  // hold only (airborne, not take-off)
    ++n;
    for (int k = 0; k < 3; ++k) {
      dhat_att = std::max(dhat_att, std::fabs(r[dhat_ + k]));
      dhat_pos = std::max(dhat_pos, std::fabs(r[dhat_ + 3 + k]));
    }
    pos_err = std::max(pos_err, (x.body.p_EB_E - Vec3(r[ref_], r[ref_ + 1], r[ref_ + 2])).norm());
    finite = finite && r[dhat_] == r[dhat_] && x.body.p_EB_E.allFinite();
  }
  double max_q_err = 0.0, w_min = 1e9, w_max = 0.0, dhat_att = 0.0, dhat_pos = 0.0, pos_err = 0.0;
  long n = 0;
  bool finite = true;

 private:
  const Engine& e_;
  int phase_ = col("phase"), dhat_ = col("dhat_phi"), ref_ = col("x_ref");
  static int col(const char* name) {
    for (int i = 0; i < kLogColumns; ++i)
      if (std::string(logColumns()[i]) == name) return i;
    return -1;
  }
};

/// The hold's length: one hour, or AMFCE_SOAK_SECONDS (>= 10). ctest sets 600 s in the
/// sanitizer build only (CMakeLists.txt), where the hour takes minutes; docs/reliability.md.
double soakSeconds() {
  if (const char* v = std::getenv("AMFCE_SOAK_SECONDS")) {
    const double s = std::atof(v);
    if (s >= 10.0) return s;
  }
  return 3600.0;
}

TEST(Soak, HourOfHoverInGustyWindStaysBounded) {
  const double hold = soakSeconds();
  SetupRequest req;
  req.scenario = "hover";
  req.sets = {"simulation.log_rate=1000", "environment.wind=[3, 1, 0]"};
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  MissionSpec mission;
  mission.segments.resize(3);
  mission.segments[0].type = "takeoff";
  mission.segments[0].altitude = 2.0;
  mission.segments[0].duration = 5.0;
  mission.segments[1].type = "hold";
  mission.segments[1].duration = hold;
  mission.segments[2].type = "land";
  mission.segments[2].duration = 5.0;
  auto ctl = makeController("ndo_nftsm", s.config);
  const PlantParams truth = s.config.truth();
  Simulation sim(s.config, truth, mission, *ctl);
  // A 3 m/s gust across the 3.2 m/s steady wind, rising and falling over 2 s, every 7 s.
  RunSample g;
  g.gust_speed = 3.0;
  g.gust_start = 1.0;
  g.gust_duration = 2.0;
  g.wind_direction = 0.5 * kPi;
  RepeatingGust gust(g, truth, 7.0);
  sim.engine().setExternalWrench(&gust);
  SoakMonitor mon(sim.engine());
  sim.setLogSink(&mon);
  const RunMetrics m = sim.run();
  EXPECT_EQ(m.status, RunStatus::Completed) << m.reason;
  EXPECT_GE(m.sim_time_s, hold);
  EXPECT_GT(mon.n, static_cast<long>(hold * 1000.0) - 10);
  EXPECT_TRUE(mon.finite);
  EXPECT_LT(mon.max_q_err, 1e-9);
  // Rotor speeds within the motors' range (rotors.speed_min/max, ducts' own range).
  EXPECT_GE(mon.w_min, 0.0);
  EXPECT_LE(mon.w_max, std::max(truth.rotors.speed_max, truth.ducts.speed_max));
  // Observer estimates: the wind and gust drag and the model error the observers find are a few N
  // and N m; bounded by a tenth of the weight and by 0.1 N m (the weight on a 5 mm arm: 0.9 N m).
  // Position within 5 cm of the hover point (the cut needs the tip within the 1.5 cm branch radius).
  const double weight = truth.vehicle.mass * truth.environment.gravity;
  EXPECT_LT(mon.dhat_pos, 0.1 * weight);
  EXPECT_LT(mon.dhat_att, 0.1);
  EXPECT_LT(mon.pos_err, 0.05);
  std::printf("soak %.0f s: |q|-1 %.2e, w [%.1f, %.1f] rad/s, |dhat| pos %.3f N att %.4f N m, pos err %.4f m\n",
              hold, mon.max_q_err, mon.w_min, mon.w_max, mon.dhat_pos, mon.dhat_att, mon.pos_err);
}

}  // namespace
}  // namespace amfce
