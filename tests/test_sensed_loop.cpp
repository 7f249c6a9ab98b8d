// The vehicle's own sensors and Kalman filter in the closed loop (sensing.profile rtk, mocap):
// the controller reads the estimate, the ideal profile is the truth, seeds repeat runs, and the
// estimation error metrics measure what the log shows.
#include <gtest/gtest.h>

#include <cmath>

#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {
namespace {

amfce::Setup setupOf(const std::string& scenario, const std::string& sensing) {
  SetupRequest req;
  req.scenario = scenario;
  req.sensing = sensing;
  amfce::Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  return s;
}

/// Keeps every row's estimate and truth columns that the test reads.
class RowSink final : public LogSink {
 public:
  void row(const LogRow& r) override { rows.push_back(r); }
  std::vector<LogRow> rows;
};

RunMetrics fly(const amfce::Setup& s, std::uint64_t seed, RowSink* sink = nullptr) {
  NdoNftsmController ctl(s.config.controller, s.config.plant);
  Simulation sim(s.config, s.config.truth(), s.scenario.mission, ctl);
  sim.setSeed(seed);
  if (sink != nullptr) sim.setLogSink(sink);
  return sim.run();
}

TEST(SensedLoop, IdealProfileReadsTheTruthExactly) {
  const amfce::Setup s = setupOf("hover", "ideal");
  const RunMetrics m = fly(s, 0);
  ASSERT_EQ(m.status, RunStatus::Completed) << m.reason;
  EXPECT_EQ(m.estimation.overall.pos_rms_m, 0.0);
  EXPECT_EQ(m.estimation.overall.att_rms_deg, 0.0);
  EXPECT_EQ(m.estimation.overall.rate_rms_dps, 0.0);
  EXPECT_GT(m.estimation.overall.samples, 1000);
}

TEST(SensedLoop, RtkHoverFliesOnTheEstimateWithCentimetreErrors) {
  const amfce::Setup s = setupOf("hover", "rtk");
  RowSink sink;
  const RunMetrics m = fly(s, 5, &sink);
  ASSERT_EQ(m.status, RunStatus::Completed) << m.reason;
  const EstimationPhase& e = m.estimation.free_flight;
  // RTK class: centimetre position and velocity; attitude within a degree (roll and pitch are
  // only as good as accel bias / g in hover, docs/sensing.md).
  EXPECT_GT(e.pos_rms_m, 1e-4);
  EXPECT_LT(e.pos_rms_m, 0.02);
  EXPECT_LT(e.vel_rms_mps, 0.05);
  EXPECT_LT(e.att_rms_deg, 1.0);
  // The hover mission's steps dominate its tracking rms (0.153 m on the truth): flying on the
  // estimate costs less than a centimetre of it (measured 0.157 m, seed 5).
  const RunMetrics truth = fly(setupOf("hover", "ideal"), 5);
  EXPECT_LT(m.free_flight.pos_rms_m - truth.free_flight.pos_rms_m, 0.01);
  // The logged estimate is what the metrics measured: some row's x_est differs from x.
  const int ix = logColumnIndex("x"), ixe = logColumnIndex("x_est"), ibg = logColumnIndex("bg_y");
  ASSERT_GE(ixe, 0);
  ASSERT_GE(ibg, 0);
  double max_dx = 0.0, max_bg = 0.0;
  for (const LogRow& r : sink.rows) {
    max_dx = std::max(max_dx, std::fabs(r[ixe] - r[ix]));
    max_bg = std::max(max_bg, std::fabs(r[ibg]));
  }
  EXPECT_GT(max_dx, 1e-4);
  EXPECT_LT(max_dx, 0.1);
  EXPECT_GT(max_bg, 0.0);  // the filter estimates a gyro bias
}

TEST(SensedLoop, MocapIsTighterThanRtk) {
  const RunMetrics rtk = fly(setupOf("hover", "rtk"), 2);
  const RunMetrics mocap = fly(setupOf("hover", "mocap"), 2);
  ASSERT_EQ(mocap.status, RunStatus::Completed) << mocap.reason;
  EXPECT_LT(mocap.estimation.free_flight.pos_rms_m, 0.25 * rtk.estimation.free_flight.pos_rms_m);
  EXPECT_LT(mocap.estimation.free_flight.att_rms_deg, rtk.estimation.free_flight.att_rms_deg);
}

TEST(SensedLoop, TheSeedRepeatsAndChangesTheSensorNoise) {
  const amfce::Setup s = setupOf("hover", "rtk");
  const RunMetrics a = fly(s, 7), b = fly(s, 7), c = fly(s, 8);
  EXPECT_EQ(a.estimation.overall.pos_rms_m, b.estimation.overall.pos_rms_m);
  EXPECT_EQ(a.free_flight.pos_rms_m, b.free_flight.pos_rms_m);
  EXPECT_NE(a.estimation.overall.pos_rms_m, c.estimation.overall.pos_rms_m);
}

TEST(SensedLoop, BadProfileIsOneLineNamingTheKey) {
  SetupRequest req;
  req.scenario = "hover";
  req.sensing = "gps";
  amfce::Setup s;
  const auto errors = resolveSetup(req, s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("--sensing"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("gps"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("ideal, rtk, mocap"), std::string::npos) << errors[0];
}

}  // namespace
}  // namespace amfce
