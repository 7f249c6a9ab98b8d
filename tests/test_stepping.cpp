// The stepping interface of Simulation (reset, step, step(n), finish, the read accessors and
// added observers) against run(), and the log's column table against the header and the rows.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {
namespace {

Setup resolve(const std::string& scenario) {
  SetupRequest req;
  req.scenario = scenario;
  Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  return s;
}

/// A Simulation of a scenario with its own controller and in-memory log.
struct Rig {
  Setup s;
  std::unique_ptr<Controller> ctl;
  std::unique_ptr<Simulation> sim;
  CsvLog log;
  explicit Rig(const std::string& scenario, const std::string& engine = "native") : s(resolve(scenario)) {
    ctl = makeController("ndo_nftsm", s.config);
    const PlantParams truth = s.config.truth();
    std::string error;
    auto eng = makeEngine(engine, truth, error);
    EXPECT_TRUE(eng != nullptr) << error;
    sim = std::make_unique<Simulation>(s.config, truth, s.scenario.mission, *ctl, std::move(eng));
    sim->setLogSink(&log);
  }
};

/// metrics.json of `m` without its wall time, which alone may differ between equal runs.
std::string metricsText(RunMetrics m) {
  m.wall_time_s = 0.0;
  return metricsJson(RunInfo{}, m);
}

/// Every row of `a` equals the one of `b` bit for bit.
void expectSameRows(const CsvLog& a, const CsvLog& b) {
  ASSERT_EQ(a.rows().size(), b.rows().size());
  for (std::size_t i = 0; i < a.rows().size(); ++i) {
    for (int c = 0; c < kLogColumns; ++c) {
      if (std::bit_cast<std::uint64_t>(a.rows()[i][c]) != std::bit_cast<std::uint64_t>(b.rows()[i][c])) {
        ADD_FAILURE() << "row " << i << " column " << logColumns()[c] << ": " << a.rows()[i][c] << " vs "
                      << b.rows()[i][c];
        return;
      }
    }
  }
}

void expectSameRun(const RunMetrics& a, const CsvLog& la, const RunMetrics& b, const CsvLog& lb) {
  EXPECT_EQ(metricsText(a), metricsText(b));
  EXPECT_EQ(a.control_steps, b.control_steps);
  EXPECT_EQ(a.overall.pos_rms_m, b.overall.pos_rms_m);
  EXPECT_EQ(a.cut.max_pos_dev_m, b.cut.max_pos_dev_m);
  expectSameRows(la, lb);
  EXPECT_EQ(la.text(), lb.text());
}

/// The reference: the cut scenario through run().
struct CutByRun {
  Rig rig{"cut_ideal"};
  RunMetrics m;
  CutByRun() {
    m = rig.sim->run();
    EXPECT_EQ(m.status, RunStatus::Completed) << m.reason;
    EXPECT_TRUE(m.cut.completed);
    EXPECT_GT(m.control_steps, 10000);
    EXPECT_GT(rig.log.rows().size(), 1000u);
  }
};

TEST(Stepping, OneStepAtATimeEqualsRun) {
  const CutByRun ref;
  Rig r("cut_ideal");
  Simulation& sim = *r.sim;
  long steps = 0;
  StepResult res;
  do {
    const double t0 = sim.time();
    res = sim.step();
    if (!res.ended) {
      ASSERT_EQ(res.steps, 1);
      EXPECT_NEAR(sim.time() - t0, sim.controlPeriod(), 1e-9);
    }
    steps += res.steps;
    ASSERT_EQ(sim.controlSteps(), steps);
  } while (!res.ended);
  EXPECT_EQ(res.status, RunStatus::Completed);
  EXPECT_TRUE(sim.ended());
  // Further steps do nothing.
  const double t_end = sim.time();
  const StepResult again = sim.step(5);
  EXPECT_TRUE(again.ended);
  EXPECT_EQ(again.steps, 0);
  EXPECT_EQ(sim.time(), t_end);
  expectSameRun(ref.m, ref.rig.log, sim.finish(), r.log);
}

TEST(Stepping, ChunksOfStepsEqualRun) {
  const CutByRun ref;
  Rig r("cut_ideal");
  const long chunks[] = {1, 7, 250, 1000, 3};
  StepResult res;
  for (int i = 0; !res.ended; ++i) {
    const long n = chunks[i % 5];
    const long before = r.sim->controlSteps();
    res = r.sim->step(n);
    EXPECT_EQ(r.sim->controlSteps() - before, res.steps);
    if (!res.ended) {
      ASSERT_EQ(res.steps, n);
    }
    ASSERT_LE(res.steps, n);
  }
  EXPECT_EQ(res.status, RunStatus::Completed);
  expectSameRun(ref.m, ref.rig.log, r.sim->finish(), r.log);
}

TEST(Stepping, ResetAndRunAgainRepeatTheRun) {
  const CutByRun ref;
  Rig r("cut_ideal");
  r.sim->step(3000);  // part of the way, then back to the start
  r.sim->reset();
  EXPECT_EQ(r.sim->controlSteps(), 0);
  EXPECT_EQ(r.sim->time(), 0.0);
  EXPECT_EQ(r.sim->phase(), MissionPhase::Takeoff);
  r.log = CsvLog();
  while (!r.sim->step(100).ended) {
  }
  expectSameRun(ref.m, ref.rig.log, r.sim->finish(), r.log);
  // run() after a finished run starts again from the scenario start.
  r.log = CsvLog();
  expectSameRun(ref.m, ref.rig.log, r.sim->run(), r.log);
}

#ifdef AMFCE_WITH_MUJOCO
TEST(Stepping, ChunksOfStepsEqualRunOnMuJoCo) {
  Rig a("cut_ideal", "mujoco"), b("cut_ideal", "mujoco");
  const RunMetrics ma = a.sim->run();
  ASSERT_EQ(ma.status, RunStatus::Completed) << ma.reason;
  while (!b.sim->step(333).ended) {
  }
  expectSameRun(ma, a.log, b.sim->finish(), b.log);
}
#endif

/// Checks each logged row against the simulation's accessors right after the step that wrote it.
class RowCheck final : public LogSink {
 public:
  void row(const LogRow& r) override {
    last = r;
    ++rows;
  }
  LogRow last{};
  long rows = 0;
};

double col(const LogRow& r, const char* name) {
  const int i = logColumnIndex(name);
  EXPECT_GE(i, 0) << name;
  return i < 0 ? 0.0 : r[i];
}

TEST(Stepping, AccessorsDescribeTheLastStep) {
  Rig r("cut_ideal");
  RowCheck rows;
  r.sim->setLogSink(&rows);
  Simulation& sim = *r.sim;
  std::set<MissionPhase> phases;
  long cutting_steps = 0, checked = 0;
  while (!sim.step().ended) {
    const PlantState& x = sim.truth();
    EXPECT_EQ(&x, &sim.engine().state());
    EXPECT_EQ(sim.control().mode, sim.mode());
    phases.insert(sim.phase());
    if (sim.phase() == MissionPhase::Cutting) {
      ++cutting_steps;
      EXPECT_EQ(sim.mode(), FlightMode::Cutting);
    }
    if (rows.rows > checked) {  // this step wrote a row: it shows the accessors' values
      checked = rows.rows;
      const LogRow& row = rows.last;
      EXPECT_EQ(col(row, "t"), sim.time());
      EXPECT_EQ(col(row, "x"), x.body.p_EB_E.x());
      EXPECT_EQ(col(row, "vz"), x.body.v_EB_E.z());
      EXPECT_EQ(col(row, "r"), x.body.omega_B.z());
      EXPECT_EQ(col(row, "w6"), x.w[5]);
      EXPECT_EQ(col(row, "x_ref"), sim.reference().p_E.x());
      EXPECT_EQ(col(row, "vy_ref"), sim.reference().v_E.y());
      EXPECT_EQ(col(row, "psi_ref"), sim.control().att_ref.psi);
      EXPECT_EQ(col(row, "Ft"), sim.control().demand.F_t);
      EXPECT_EQ(col(row, "dhat_z"), sim.control().d_hat[kZ]);
      EXPECT_EQ(col(row, "phase"), static_cast<double>(sim.phase()));
      EXPECT_EQ(col(row, "mode"), static_cast<double>(sim.mode()));
      EXPECT_EQ(col(row, "cut_depth"), x.cut.depth);
      EXPECT_EQ(col(row, "saw_speed"), x.saw_speed);
    }
    if (sim.controlSteps() == 15000) {  // 15 s: past the take-off
      const RunMetrics m = sim.metrics();  // so far
      EXPECT_EQ(m.control_steps, 15000);
      EXPECT_EQ(m.sim_time_s, sim.time());
      EXPECT_GT(m.overall.samples, 0);
      EXPECT_LT(m.overall.samples, 15000);
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(cutting_steps, 100);
  for (MissionPhase p : {MissionPhase::Takeoff, MissionPhase::Flight, MissionPhase::Approach, MissionPhase::Cutting,
                         MissionPhase::Recovery, MissionPhase::Landing})
    EXPECT_TRUE(phases.count(p)) << missionPhaseName(p);
  EXPECT_EQ(sim.finish().status, RunStatus::Completed);
}

TEST(Stepping, EstimateIsWhatTheControllerRead) {
  Rig r("hover");
  r.sim->step(3000);
  ASSERT_GT(r.sim->truth().body.v_EB_E.norm(), 0.01);
  // Perfect estimation: the estimate of the last step is the truth at its start, one control
  // period before the truth now, which has moved on (the vehicle is flying).
  const RigidBodyState before = r.sim->truth().body;
  const StepResult s = r.sim->step();
  ASSERT_FALSE(s.ended);
  EXPECT_EQ(r.sim->estimate().p_EB_E, before.p_EB_E);
  EXPECT_NE(r.sim->truth().body.p_EB_E, before.p_EB_E);
}

TEST(Stepping, FinishBeforeTheEndReportsAStoppedRun) {
  Rig r("cut_ideal");
  r.sim->step(2000);
  const RunMetrics m = r.sim->finish();
  EXPECT_EQ(m.status, RunStatus::Failed);
  EXPECT_NE(m.reason.find("stopped before the mission ended"), std::string::npos) << m.reason;
  EXPECT_EQ(m.control_steps, 2000);
  EXPECT_TRUE(r.sim->ended());
  EXPECT_TRUE(r.sim->step().ended);
}

/// Counts the steps it sees and ends the run once the time passes `t_stop`.
class StopAt final : public StepObserver {
 public:
  explicit StopAt(double t_stop) : t_stop_(t_stop) {}
  void begin(const Engine& engine) override {
    seen = 0;
    t_begin = engine.time();
  }
  bool observe(const StepRecord& s, RunEnd& end) override {
    ++seen;
    EXPECT_EQ(&s.truth, &s.engine.state());
    if (s.engine.time() <= t_stop_) return false;
    end.ended = true;
    end.status = RunStatus::Failed;
    end.reason = "observer stop";
    return true;
  }
  long seen = 0;
  double t_begin = -1.0;

 private:
  double t_stop_;
};

TEST(Stepping, AddedObserversSeeEveryStepAndMayEndTheRun) {
  const CutByRun ref;
  Rig r("cut_ideal");
  StopAt never(1e9);
  r.sim->addObserver(never);
  const RunMetrics m = r.sim->run();
  EXPECT_EQ(never.t_begin, 0.0);
  EXPECT_EQ(never.seen, m.control_steps);  // the mission ends without advancing: every step observed
  expectSameRun(ref.m, ref.rig.log, m, r.log);  // an observer that never ends changes nothing

  Rig q("cut_ideal");
  StopAt stop(5.0);
  q.sim->addObserver(stop);
  const RunMetrics ms = q.sim->run();
  EXPECT_EQ(ms.status, RunStatus::Failed);
  EXPECT_EQ(ms.reason, "observer stop");
  EXPECT_GT(ms.sim_time_s, 5.0);
  EXPECT_LT(ms.sim_time_s, 5.0 + 1.5 * q.sim->controlPeriod());
  EXPECT_EQ(stop.seen, ms.control_steps);
}

TEST(LogColumns, HeaderIsTheTable) {
  std::string header;
  std::set<std::string> names;
  for (const LogColumn& c : kLogTable) {
    if (!header.empty()) header += ',';
    header += c.name;
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate column " << c.name;
    EXPECT_GT(std::strlen(c.unit), 0u) << c.name;
    EXPECT_GT(std::strlen(c.frame), 0u) << c.name;
    EXPECT_GT(std::strlen(c.meaning), 0u) << c.name;
    EXPECT_NE(c.value, nullptr) << c.name;
  }
  const std::string text = CsvLog().text();
  EXPECT_EQ(text, header + "\n");
  ASSERT_EQ(static_cast<int>(std::size(kLogTable)), kLogColumns);
  for (int i = 0; i < kLogColumns; ++i) {
    EXPECT_STREQ(logColumns()[i], kLogTable[i].name);
    EXPECT_EQ(logColumnIndex(kLogTable[i].name), i);
  }
  EXPECT_EQ(logColumnIndex("no_such_column"), -1);
}

TEST(LogColumns, EnumeratedColumnsNameTheEnumValues) {
  std::string phases;
  for (int p = 0; p <= static_cast<int>(MissionPhase::Done); ++p)
    phases += (p ? ", " : "") + std::to_string(p) + " " + missionPhaseName(static_cast<MissionPhase>(p));
  EXPECT_STREQ(kLogTable[logColumnIndex("phase")].values, phases.c_str());
  const std::string modes = std::to_string(static_cast<int>(FlightMode::FreeFlight)) + " free_flight, " +
                            std::to_string(static_cast<int>(FlightMode::Cutting)) + " cutting";
  EXPECT_STREQ(kLogTable[logColumnIndex("mode")].values, modes.c_str());
  for (const char* flag : {"contact", "saw_on", "engaged"})
    EXPECT_GT(std::strlen(kLogTable[logColumnIndex(flag)].values), 0u) << flag;
  EXPECT_STREQ(kLogTable[logColumnIndex("x")].values, "");
}

}  // namespace
}  // namespace amfce
