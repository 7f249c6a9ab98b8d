// The NDO + NFTSM cascade under measurement noise (docs/control.md, "Sensor noise"): white
// noise on the estimate (the Monte Carlo's and `amfce compare`'s model) and the error class of
// a navigation filter (tests/estimate_error_support.hpp). Each case is flown by `ndo_nftsm`
// and the matched `pid` baseline on the identical estimate error.
#include <gtest/gtest.h>

#include <string>

#include "amfce/io/setup.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/simulation.hpp"
#include "estimate_error_support.hpp"

using namespace amfce;
using amfce::testing_support::EstimateErrorEstimator;
using amfce::testing_support::EstimateErrorLevels;

namespace {

/// Flies `scenario` with `controller` reading `est` (default preset, native engine).
RunMetrics flyWith(const std::string& scenario, const std::string& controller, StateEstimator& est) {
  SetupRequest req;
  req.scenario = scenario;
  Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  auto ctl = makeController(controller, s.config);
  EXPECT_TRUE(ctl != nullptr);
  if (!ctl) return {};
  const PlantParams truth = s.config.truth();
  Simulation sim(s.config, truth, s.scenario.mission, *ctl);
  sim.setEstimator(&est);
  return sim.run();
}

/// The noise `amfce compare cut` draws with seed 0: 2.7 mm position, 0.001 deg attitude,
/// 0.0025 rad/s rate noise (white, per control step).
RunSample compareNoise() {
  RunSample s = nominalSample();
  s.position_noise = 0.0027;
  s.attitude_noise = 0.001 / kDegPerRad;
  s.rate_noise = 0.0025;
  s.noise_seed = 1;
  return s;
}

}  // namespace

// White rate noise of 0.0025 rad/s used to keep the allocation saturated a third of the time
// (the yaw observer's velocity feedthrough, 1.7 N m of white torque) and the free-flight
// position error at 16 cm. Now: free flight within 1 cm and better than the PID's, roll/pitch in
// the cut within 1 deg and no worse than the PID's, saturation under 5 %.
TEST(Noise, WhiteRateAndPositionNoiseInTheCut) {
  NoisyEstimator e1(compareNoise()), e2(compareNoise());
  const RunMetrics ndo = flyWith("cut_ideal", "ndo_nftsm", e1);
  const RunMetrics pid = flyWith("cut_ideal", "pid", e2);
  ASSERT_EQ(ndo.status, RunStatus::Completed) << ndo.reason;
  ASSERT_TRUE(ndo.cut.completed);
  ASSERT_TRUE(pid.cut.completed);
  EXPECT_LT(ndo.free_flight.pos_rms_m, 0.01);
  EXPECT_LT(ndo.free_flight.pos_rms_m, pid.free_flight.pos_rms_m);
  EXPECT_LT(ndo.cut.max_roll_pitch_dev_deg, 1.0);
  EXPECT_LE(ndo.cut.max_roll_pitch_dev_deg, pid.cut.max_roll_pitch_dev_deg);
  EXPECT_LT(ndo.saturation_fraction, 0.05);
}

// The same noise on the circle: the lap within 1 cm and no worse than the PID's, no saturation.
// (At 0.005 rad/s of white rate noise the lap is 12.5 mm against the PID's 5.5 mm: docs/control.md.)
TEST(Noise, WhiteRateAndPositionNoiseOnTheCircle) {
  NoisyEstimator e1(compareNoise()), e2(compareNoise());
  const RunMetrics ndo = flyWith("circle_ideal", "ndo_nftsm", e1);
  const RunMetrics pid = flyWith("circle_ideal", "pid", e2);
  ASSERT_EQ(ndo.status, RunStatus::Completed) << ndo.reason;
  EXPECT_LT(ndo.free_flight.pos_rms_m, 0.01);
  EXPECT_LE(ndo.free_flight.pos_rms_m, pid.free_flight.pos_rms_m);
  EXPECT_LT(ndo.saturation_fraction, 0.05);
}

// The error class of a navigation filter (1.5 cm position, 2 cm/s velocity, 0.2 deg attitude,
// slowly varying; 0.005 rad/s gyro noise after an 80 Hz low-pass). The tracking error is
// bounded below by the estimate's own (2.6 cm rms in norm); the cut still goes through.
TEST(Noise, NavigationFilterErrorClassInTheCut) {
  EstimateErrorLevels l;
  l.velocity_tau = 0.5;
  EstimateErrorEstimator e1(l), e2(l);
  const RunMetrics ndo = flyWith("cut_ideal", "ndo_nftsm", e1);
  const RunMetrics pid = flyWith("cut_ideal", "pid", e2);
  ASSERT_EQ(ndo.status, RunStatus::Completed) << ndo.reason;
  ASSERT_TRUE(ndo.cut.completed);
  EXPECT_LT(ndo.free_flight.pos_rms_m, 0.05);
  EXPECT_LE(ndo.free_flight.pos_rms_m, pid.free_flight.pos_rms_m);
  EXPECT_LE(ndo.cut.max_roll_pitch_dev_deg, pid.cut.max_roll_pitch_dev_deg);
}
