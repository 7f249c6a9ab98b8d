// Monte Carlo sampling model, runner and controller comparison (issue: montecarlo).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <set>

#include "amfce/io/param_io.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/io/campaign_io.hpp"
#include "amfce/sim/montecarlo.hpp"

using namespace amfce;

namespace {

amfce::Setup setupOf(const std::string& scenario) {
  SetupRequest req;
  req.scenario = scenario;
  amfce::Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  return s;
}

double missionDuration(const amfce::Setup& s) { return expectedMissionDuration(s.config, s.scenario.mission); }

void expectSameSample(const RunSample& a, const RunSample& b) {
  EXPECT_EQ(a.mass_scale, b.mass_scale);
  EXPECT_EQ(a.inertia_scale, b.inertia_scale);
  EXPECT_EQ(a.com_shift, b.com_shift);
  EXPECT_EQ(a.branch_diameter, b.branch_diameter);
  EXPECT_EQ(a.branch_lateral, b.branch_lateral);
  EXPECT_EQ(a.branch_along, b.branch_along);
  EXPECT_EQ(a.wood_constant_scale, b.wood_constant_scale);
  EXPECT_EQ(a.cutting_power_scale, b.cutting_power_scale);
  EXPECT_EQ(a.wind_speed, b.wind_speed);
  EXPECT_EQ(a.wind_direction, b.wind_direction);
  EXPECT_EQ(a.gust_speed, b.gust_speed);
  EXPECT_EQ(a.gust_start, b.gust_start);
  EXPECT_EQ(a.gust_duration, b.gust_duration);
  EXPECT_EQ(a.position_noise, b.position_noise);
  EXPECT_EQ(a.attitude_noise, b.attitude_noise);
  EXPECT_EQ(a.rate_noise, b.rate_noise);
  EXPECT_EQ(a.noise_seed, b.noise_seed);
}

void expectSamePhase(const PhaseMetrics& a, const PhaseMetrics& b) {
  EXPECT_EQ(a.pos_rms_m, b.pos_rms_m);
  EXPECT_EQ(a.pos_max_m, b.pos_max_m);
  EXPECT_EQ(a.att_rms_deg, b.att_rms_deg);
  EXPECT_EQ(a.att_max_deg, b.att_max_deg);
  EXPECT_EQ(a.samples, b.samples);
}

void expectSameRow(const RunRow& a, const RunRow& b) {
  EXPECT_EQ(a.index, b.index);
  expectSameSample(a.sample, b.sample);
  const RunMetrics &m = a.metrics, &n = b.metrics;
  EXPECT_EQ(m.status, n.status);
  EXPECT_EQ(m.reason, n.reason);
  EXPECT_EQ(m.sim_time_s, n.sim_time_s);
  EXPECT_EQ(m.wall_time_s, n.wall_time_s);
  expectSamePhase(m.overall, n.overall);
  expectSamePhase(m.free_flight, n.free_flight);
  expectSamePhase(m.cutting, n.cutting);
  expectSamePhase(m.recovery, n.recovery);
  EXPECT_EQ(m.cut.completed, n.cut.completed);
  EXPECT_EQ(m.cut.t_contact_s, n.cut.t_contact_s);
  EXPECT_EQ(m.cut.t_release_s, n.cut.t_release_s);
  EXPECT_EQ(m.cut.max_roll_pitch_dev_deg, n.cut.max_roll_pitch_dev_deg);
  EXPECT_EQ(m.recovery_time_s, n.recovery_time_s);
  EXPECT_EQ(m.saturation_fraction, n.saturation_fraction);
  EXPECT_EQ(m.effort_rms, n.effort_rms);
  EXPECT_EQ(m.max_rotor_speed, n.max_rotor_speed);
  EXPECT_EQ(m.control_steps, n.control_steps);
  EXPECT_EQ(a.success, b.success);
}

/// The cut scenario's 8-run Monte Carlo with 1 thread, computed once for several tests.
const MonteCarloResult& cutSerial() {
  static const MonteCarloResult r = [] {
    const amfce::Setup s = setupOf("cut_ideal");
    return runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 8, 1, 42);
  }();
  return r;
}

}  // namespace

TEST(MonteCarlo, SameSeedSameSampleDifferentSeedDifferentSample) {
  const MonteCarloRanges r;
  const RunSample a = drawSample(r, 7, 3, 50.0), b = drawSample(r, 7, 3, 50.0);
  expectSameSample(a, b);
  const RunSample c = drawSample(r, 8, 3, 50.0), d = drawSample(r, 7, 4, 50.0);
  EXPECT_NE(a.mass_scale, c.mass_scale);
  EXPECT_NE(a.wind_direction, c.wind_direction);
  EXPECT_NE(a.noise_seed, c.noise_seed);
  EXPECT_NE(a.mass_scale, d.mass_scale);
  EXPECT_NE(a.noise_seed, d.noise_seed);
  // Distinct seeds of the runs of one Monte Carlo.
  std::set<std::uint64_t> seeds;
  for (std::uint64_t i = 0; i < 1000; ++i) seeds.insert(runSeed(0, i));
  EXPECT_EQ(seeds.size(), 1000u);
}

TEST(MonteCarlo, SampledValuesInsideTheirRanges) {
  const MonteCarloRanges r;
  const double T = 50.0;
  double wind_max = 0.0, pos_noise_max = 0.0;
  for (std::uint64_t i = 0; i < 2000; ++i) {
    const RunSample s = drawSample(r, 123, i, T);
    EXPECT_LE(std::fabs(s.mass_scale - 1.0), 0.05);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::fabs(s.inertia_scale[k] - 1.0), 0.10);
      EXPECT_LE(std::fabs(s.com_shift[k]), r.com_shift[k]);
    }
    EXPECT_LE(std::fabs(s.com_shift.x()), 0.02);
    EXPECT_LE(std::fabs(s.com_shift.y()), 0.01);
    EXPECT_LE(std::fabs(s.com_shift.z()), 0.01);
    EXPECT_LE(std::fabs(s.branch_diameter), 0.005);
    EXPECT_LE(std::fabs(s.branch_lateral), 0.01);
    EXPECT_LE(std::fabs(s.branch_along), 0.02);
    EXPECT_LE(std::fabs(s.wood_constant_scale - 1.0), 0.20);
    EXPECT_LE(std::fabs(s.cutting_power_scale - 1.0), 0.15);
    EXPECT_GE(s.wind_speed, 0.0);
    EXPECT_LE(s.wind_speed, 2.0);
    EXPECT_GE(s.wind_direction, -kPi);
    EXPECT_LE(s.wind_direction, kPi);
    EXPECT_GE(s.gust_speed, 0.0);
    EXPECT_LE(s.gust_speed, 2.0);
    EXPECT_GE(s.gust_duration, 0.5);
    EXPECT_LE(s.gust_duration, 2.0);
    EXPECT_GE(s.gust_start, 0.0);
    EXPECT_LE(s.gust_start + s.gust_duration, T);
    EXPECT_GE(s.position_noise, 0.0);
    EXPECT_LE(s.position_noise, 0.005);
    EXPECT_GE(s.attitude_noise, 0.0);
    EXPECT_LE(s.attitude_noise, 0.2 / kDegPerRad);
    EXPECT_GE(s.rate_noise, 0.0);
    EXPECT_LE(s.rate_noise, 0.01);
    wind_max = std::max(wind_max, s.wind_speed);
    pos_noise_max = std::max(pos_noise_max, s.position_noise);
  }
  EXPECT_GT(wind_max, 1.9);  // the ranges are used, not just respected
  EXPECT_GT(pos_noise_max, 0.0045);

  // Diameter from the configured one: 3 cm -> 2.5..3.5 cm; the truth moves, the model does not.
  const amfce::Setup s = setupOf("cut_ideal");
  for (std::uint64_t i = 0; i < 200; ++i) {
    const RunSample a = drawSample(r, 5, i, T);
    const PlantParams t = applySample(s.config, s.scenario.mission, a);
    EXPECT_GE(t.branch.diameter, 0.025 - 1e-12);
    EXPECT_LE(t.branch.diameter, 0.035 + 1e-12);
    EXPECT_NEAR(t.branch.base.x(), s.config.plant.branch.base.x(), 0.02 + 1e-12);  // along the approach (x)
    EXPECT_NEAR(t.branch.base.y(), s.config.plant.branch.base.y(), 0.01 + 1e-12);
    EXPECT_NEAR(t.vehicle.mass, s.config.truth().vehicle.mass * a.mass_scale, 1e-12);
    EXPECT_NEAR(t.environment.wind.norm(), a.wind_speed, 1e-12);
  }
  EXPECT_EQ(s.config.plant.branch.diameter, 0.03);
  // The gust window is the mission as flown (~49 s for cut), not its budget with the timeouts.
  EXPECT_NEAR(missionDuration(s), 49.4, 1.0);

  // Range rules.
  MonteCarloRanges bad;
  bad.gust_duration_min = 3.0;
  std::vector<Problem> problems;
  validate(bad, problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].key, "gust_duration_min");
}

TEST(MonteCarlo, GustAndNoiseModels) {
  RunSample a = nominalSample();
  a.gust_speed = 2.0;
  a.gust_start = 10.0;
  a.gust_duration = 1.0;
  a.wind_direction = 0.5 * kPi;  // towards East
  PlantParams p;
  GustWrench g(a, p);
  EXPECT_EQ(g.speed(9.99), 0.0);
  EXPECT_NEAR(g.speed(10.5), 2.0, 1e-12);
  EXPECT_EQ(g.speed(11.01), 0.0);
  RigidBodyState still;
  Vec3 f, t;
  g.wrench(10.5, still, f, t);
  EXPECT_NEAR(f.y(), p.vehicle.drag_coefficient.y() * 4.0, 1e-9);  // pushed East by c v^2
  EXPECT_NEAR(f.x(), 0.0, 1e-12);
  EXPECT_EQ(t, Vec3::Zero());
  g.wrench(5.0, still, f, t);
  EXPECT_EQ(f, Vec3::Zero());

  // Zero noise: the truth; noise: the same sequence from the same sample.
  RigidBodyState truth;
  truth.p_EB_E = Vec3(1.0, 2.0, -3.0);
  NoisyEstimator quiet(nominalSample());
  const RigidBodyState& e0 = quiet.estimate(0.0, truth);
  EXPECT_EQ(e0.p_EB_E, truth.p_EB_E);
  const RunSample n = drawSample(MonteCarloRanges{}, 1, 0, 50.0);
  NoisyEstimator n1(n), n2(n);
  double sum2 = 0.0;
  const int N = 4000;
  for (int k = 0; k < N; ++k) {
    const RigidBodyState a1 = n1.estimate(0.0, truth);
    const RigidBodyState& a2 = n2.estimate(0.0, truth);
    EXPECT_EQ(a1.p_EB_E, a2.p_EB_E);
    EXPECT_EQ(a1.omega_B, a2.omega_B);
    sum2 += (a1.p_EB_E - truth.p_EB_E).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum2 / (3 * N)), n.position_noise, 0.1 * n.position_noise);
}

#ifdef AMFCE_WITH_MUJOCO
// A campaign on the MuJoCo engine: every run builds its own MuJoCo model and data, so the runs
// stay independent of the thread count and of each other.
TEST(MonteCarlo, MujocoEngineCampaignIsDeterministicAcrossThreadCounts) {
  const amfce::Setup s = setupOf("hover");
  const EngineFactory mujoco = engineFactory("mujoco");
  const MonteCarloResult r1 =
      runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 4, 1, 7, {}, nullptr, mujoco);
  const MonteCarloResult r2 =
      runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 4, 2, 7, {}, nullptr, mujoco);
  const MonteCarloResult native =
      runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 4, 1, 7);
  ASSERT_EQ(r1.rows.size(), 4u);
  EXPECT_EQ(runsCsv(r1.rows), runsCsv(r2.rows));
  EXPECT_NE(runsCsv(r1.rows), runsCsv(native.rows)) << "the factory must reach the simulation";
  for (std::size_t i = 0; i < r1.rows.size(); ++i) {
    EXPECT_EQ(r1.rows[i].metrics.status, native.rows[i].metrics.status) << i;
    EXPECT_NEAR(r1.rows[i].metrics.free_flight.pos_rms_m, native.rows[i].metrics.free_flight.pos_rms_m,
                0.1 * native.rows[i].metrics.free_flight.pos_rms_m + 1e-3) << i;
  }
}
#endif

TEST(MonteCarlo, EverySampledBodyIsPhysical) {
  // The sampled truth is a rigid body: its inertia passes the same check as a user's config.
  const amfce::Setup s = setupOf("cut_ideal");
  int cut_to_limit = 0;
  for (long i = 0; i < 2000; ++i) {
    const RunSample smp = drawSample(MonteCarloRanges{}, 3, i, 60.0);
    const PlantParams t = applySample(s.config, s.scenario.mission, smp);
    ProblemList problems;
    t.vehicle.check(problems, "vehicle.");
    ASSERT_TRUE(problems.empty()) << "run " << i << ": " << problems.items().front().rule;
    const Vec3& J = t.vehicle.inertia;
    if (J.y() == J.x() + J.z()) ++cut_to_limit;
  }
  EXPECT_GT(cut_to_limit, 0) << "the +-10 % ranges do reach the limit (why the cut exists)";
}

TEST(MonteCarlo, DeterministicAcrossThreadCounts) {
  const amfce::Setup s = setupOf("cut_ideal");
  const MonteCarloResult& r1 = cutSerial();
  long calls = 0;
  const MonteCarloResult r2 = runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 8, 2,
                                            42, [&](const MonteCarloProgress& p) {
                                              ++calls;
                                              EXPECT_EQ(p.total, 8);
                                            });
  EXPECT_GE(calls, 1);
  EXPECT_EQ(r2.threads, 2);
  ASSERT_EQ(r1.rows.size(), 8u);
  ASSERT_EQ(r2.rows.size(), 8u);
  for (std::size_t i = 0; i < r1.rows.size(); ++i) {
    EXPECT_EQ(r1.rows[i].index, static_cast<long>(i));
    expectSameRow(r1.rows[i], r2.rows[i]);
  }
  EXPECT_EQ(runsCsv(r1.rows), runsCsv(r2.rows));
  EXPECT_FALSE(r1.summary.interrupted);
  EXPECT_EQ(r1.summary.finished, 8);
  long ok = 0;
  for (const RunRow& row : r1.rows) ok += row.success ? 1 : 0;
  EXPECT_EQ(r1.summary.succeeded, ok);
  EXPECT_GT(r1.summary.completed, 0) << runsCsv(r1.rows);
  EXPECT_EQ(r1.summary.cut_duration_s.n, r1.summary.cut_through);
  // The runs differ from each other (the sample reaches the plant and the sensors).
  EXPECT_NE(r1.rows[0].metrics.free_flight.pos_rms_m, r1.rows[1].metrics.free_flight.pos_rms_m);
  // One line per run plus the header.
  const std::string csv = runsCsv(r1.rows);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
}

TEST(MonteCarlo, StopFlagKeepsFinishedRows) {
  const amfce::Setup s = setupOf("cut_ideal");
  std::atomic<bool> stop{false};
  std::atomic<int> made{0};
  // The factory is called once to check the name, then once per run: the third run raises the
  // flag while it starts, so runs 0..2 finish and no further run starts.
  const ControllerFactory make = [&](const std::string& name, const Config& cfg) {
    if (++made == 4) stop = true;
    return makeController(name, cfg);
  };
  const MonteCarloResult r = runMonteCarlo(s.config, s.scenario, "ndo_nftsm", make, MonteCarloRanges{}, 50, 1, 42, {}, &stop);
  EXPECT_TRUE(r.summary.interrupted);
  EXPECT_EQ(r.summary.requested, 50);
  ASSERT_EQ(r.rows.size(), 3u);
  EXPECT_EQ(r.summary.finished, 3);
  const MonteCarloResult& full = cutSerial();
  for (std::size_t i = 0; i < 3; ++i) expectSameRow(r.rows[i], full.rows[i]);
  EXPECT_NE(summaryJson(r, MonteCarloRanges{}, "default").find("\"interrupted\": true"), std::string::npos);

  // Stopped before it starts: nothing run, nothing lost.
  const MonteCarloResult none =
      runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, MonteCarloRanges{}, 5, 2, 42, {}, &stop);
  EXPECT_TRUE(none.rows.empty());
  EXPECT_TRUE(none.summary.interrupted);
}

TEST(MonteCarlo, BadArgumentsThrow) {
  const amfce::Setup s = setupOf("hover");
  EXPECT_THROW(runMonteCarlo(s.config, s.scenario, "nope", makeController, {}, 1, 1, 0), std::invalid_argument);
  EXPECT_THROW(runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, {}, 0, 1, 0), std::invalid_argument);
  EXPECT_THROW(runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, {}, 1, 0, 0), std::invalid_argument);
}

TEST(MonteCarlo, CompareOnHoverOneRowPerControllerSameTruth) {
  const amfce::Setup s = setupOf("hover");
  const std::vector<std::string> names = controllerNames();
  ASSERT_GE(names.size(), 2u);
  const RunSample sample = drawSample(MonteCarloRanges{}, 9, 0, missionDuration(s));
  const std::vector<CompareRow> rows = compareControllers(s.config, s.scenario, names, makeController, sample);
  ASSERT_EQ(rows.size(), names.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].controller, names[k]);
    expectSameSample(rows[k].sample, sample);
    EXPECT_EQ(dumpYaml(rows[k].truth), dumpYaml(rows.front().truth));
    EXPECT_GT(rows[k].metrics.control_steps, 0);
  }
  EXPECT_NE(rows.front().truth.vehicle.mass, s.config.plant.vehicle.mass);  // the sample is applied
  EXPECT_EQ(rows.front().metrics.status, RunStatus::Completed) << rows.front().metrics.reason;
  // The draw of compare --seed 9 is run 0 of a Monte Carlo with seed 9: the same flight.
  const MonteCarloResult mc = runMonteCarlo(s.config, s.scenario, names.front(), makeController, MonteCarloRanges{}, 1, 1, 9);
  ASSERT_EQ(mc.rows.size(), 1u);
  expectSameSample(mc.rows[0].sample, sample);
  EXPECT_EQ(mc.rows[0].metrics.overall.pos_rms_m, rows.front().metrics.overall.pos_rms_m);
  EXPECT_EQ(mc.rows[0].metrics.control_steps, rows.front().metrics.control_steps);
  EXPECT_THROW(compareControllers(s.config, s.scenario, {"ndo_nftsm", "nope"}, makeController, sample),
               std::invalid_argument);
}
