// The land detector (control/land_detector.hpp) and what the controllers do with it: observers
// and integrators held at zero on the ground, so the ground's reaction does not wind them up.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "amfce/control/land_detector.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/metrics_observer.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/simulation.hpp"

using namespace amfce;

namespace {

RigidBodyState at(double z, double vz = 0.0) {
  RigidBodyState s;
  s.p_EB_E = Vec3(0.0, 0.0, z);
  s.v_EB_E = Vec3(0.0, 0.0, vz);
  return s;
}

constexpr double kDt = 0.002;      // s
constexpr double kWeight = 186.0;  // N

}  // namespace

// At rest on the gear (rotors stopped) the vehicle is landed; it is airborne once 5 cm above the
// ground it stood on, and not at 4.9 cm.
TEST(LandDetector, LandedAtRestAirborneAboveTheLiftoffHeight) {
  LandDetector d;
  d.configure(LandDetectorParams{}, kWeight, kDt);
  d.reset(at(-0.35), 0.0);
  EXPECT_TRUE(d.landed());
  EXPECT_TRUE(d.update(at(-0.35 - 0.049)));
  EXPECT_FALSE(d.update(at(-0.35 - 0.051)));
  EXPECT_FALSE(d.update(at(-0.35 - 0.02)));  // back below the lift-off height but moving: still airborne
}

// Started with the rotors at hover thrust, the vehicle is airborne from the start; with the
// rotors stopped in the air it falls and is airborne as soon as it moves vertically faster than
// liftoff_speed (1 m/s).
TEST(LandDetector, AirStartsAreAirborne) {
  LandDetector d;
  d.configure(LandDetectorParams{}, kWeight, kDt);
  d.reset(at(-5.0), kWeight);
  EXPECT_FALSE(d.landed());
  d.reset(at(-5.0), 0.0);
  EXPECT_TRUE(d.landed());
  EXPECT_TRUE(d.update(at(-5.0, 0.99)));
  EXPECT_FALSE(d.update(at(-5.0, 1.01)));
}

// Touchdown: below touchdown_height and slower than touchdown_speed for touchdown_time (150 steps of
// 2 ms); a faster step restarts the count.
TEST(LandDetector, TouchdownNeedsTheWholeTime) {
  LandDetectorParams p;
  LandDetector d;
  d.configure(p, kWeight, kDt);
  d.reset(at(-0.35), 0.0);
  ASSERT_FALSE(d.update(at(-1.0)));
  const int n = static_cast<int>(std::lround(p.touchdown_time / kDt));
  for (int k = 0; k < n - 1; ++k) ASSERT_FALSE(d.update(at(-0.36, 0.05))) << k;
  EXPECT_FALSE(d.update(at(-0.36, 0.2)));  // too fast: the count restarts
  for (int k = 0; k < n - 1; ++k) ASSERT_FALSE(d.update(at(-0.36, 0.05))) << k;
  EXPECT_TRUE(d.update(at(-0.36, 0.05)));
}

TEST(LandDetector, DisabledNeverLands) {
  LandDetectorParams p;
  p.enabled = false;
  LandDetector d;
  d.configure(p, kWeight, kDt);
  d.reset(at(-0.35), 0.0);
  EXPECT_FALSE(d.landed());
  EXPECT_FALSE(d.update(at(-0.35)));
}

namespace {

/// Records the largest |d_hat| of the steps flown while landed, and when the vehicle left the ground.
struct GroundWatch final : StepObserver {
  const Simulation* sim = nullptr;
  double max_dhat_landed = 0.0;
  double t_airborne = -1.0, t_true_liftoff = -1.0;
  double z0 = 0.0;
  void begin(const Engine& e) override { z0 = e.state().body.p_EB_E.z(); }
  bool observe(const StepRecord& s, RunEnd&) override {
    const double t = s.engine.time();
    if (sim->landDetector().landed()) {
      for (double d : s.control.d_hat) max_dhat_landed = std::max(max_dhat_landed, std::fabs(d));
    } else if (t_airborne < 0.0) {
      t_airborne = t;
    }
    if (t_true_liftoff < 0.0 && z0 - s.truth.body.p_EB_E.z() > 0.01) t_true_liftoff = t;
    return false;
  }
};

/// The largest roll observer estimate and roll/pitch angle in the first 8 s (take-off and hold).
struct TakeoffWatch final : StepObserver {
  double max_dhat_roll = 0.0, max_tilt_deg = 0.0;
  bool observe(const StepRecord& s, RunEnd&) override {
    if (s.engine.time() > 8.0) return false;
    max_dhat_roll = std::max(max_dhat_roll, std::fabs(s.control.d_hat[kRoll]));
    max_tilt_deg = std::max({max_tilt_deg, std::fabs(s.euler.phi) * kDegPerRad, std::fabs(s.euler.theta) * kDegPerRad});
    return false;
  }
};

}  // namespace

// The built-in cut (rtk sensing) over five sensor-noise seeds, with and without the land detector.
// On the gear the roll estimate is some tenths of a degree off; without the detector the roll
// observer winds up against the ground's reaction (10-15 N m by lift-off, measured) and the
// vehicle lifts off with that torque; with it the observers start at lift-off (0.3-0.7 N m in the
// first 8 s), which the detector says within 0.5 s of the true one. Monte Carlo run 847
// of the first rtk campaign rolled over this way (60 deg at 2.96 s, observer at -31 N m).
TEST(LandDetector, TheObserversDoNotWindUpOnTheGround) {
  double sum_on = 0.0, sum_off = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    for (bool enabled : {false, true}) {
      SetupRequest req;
      req.scenario = "cut";
      req.sets = {std::string("land_detector.enabled=") + (enabled ? "true" : "false")};
      amfce::Setup su;
      ASSERT_TRUE(resolveSetup(req, su).empty());
      auto ctl = makeController("ndo_nftsm", su.config);
      Simulation sim(su.config, su.config.truth(), su.scenario.mission, *ctl);
      sim.setSeed(seed);
      GroundWatch g;
      g.sim = &sim;
      TakeoffWatch w;
      sim.addObserver(g);
      sim.addObserver(w);
      const RunMetrics m = sim.run();
      ASSERT_EQ(m.status, RunStatus::Completed) << seed << " " << enabled << ": " << m.reason;
      std::printf("seed %d, land detector %s: roll observer up to %.2f N m, tilt up to %.2f deg in the first 8 s\n",
                  static_cast<int>(seed), enabled ? "on " : "off", w.max_dhat_roll, w.max_tilt_deg);
      (enabled ? sum_on : sum_off) += w.max_dhat_roll;
      if (enabled) {
        EXPECT_EQ(g.max_dhat_landed, 0.0) << seed;
        ASSERT_GT(g.t_true_liftoff, 0.0) << seed;
        EXPECT_GT(g.t_airborne, g.t_true_liftoff - 0.1) << seed;
        EXPECT_LT(g.t_airborne, g.t_true_liftoff + 0.5) << seed;
      } else {
        EXPECT_LT(g.t_airborne, 0.01) << "disabled: airborne from the first step";
      }
    }
  }
  EXPECT_LT(sum_on, 0.2 * sum_off);  // measured: 2.4 N m against 59 N m over the five seeds
}

// The recovery band: the p99 of the free-flight error, at least 2 cm. The histogram's quantile is
// the upper edge of the 1 mm bin that holds it.
TEST(RecoveryBand, HistogramQuantile) {
  ErrorHistogram h;
  EXPECT_EQ(h.quantile(0.99), 0.0);
  for (int k = 0; k < 100; ++k) h.add(0.0005 + 0.001 * k);  // one sample in each of the first 100 bins
  EXPECT_NEAR(h.quantile(0.99), 0.099, 1e-12);
  EXPECT_NEAR(h.quantile(0.5), 0.050, 1e-12);
  h.add(5.0);  // beyond 1 m: the last bin
  EXPECT_NEAR(h.quantile(1.0), 1.0, 1e-12);
}

// Ideal sensing keeps the 2 cm band (its free-flight error is millimetres); rtk's centimetre noise
// widens it to its own free-flight p99, between 2 and 5 cm.
TEST(RecoveryBand, IdealKeepsTwoCentimetresRtkWidensToItsNoise) {
  for (const char* scenario : {"cut_ideal", "cut"}) {
    SetupRequest req;
    req.scenario = scenario;
    amfce::Setup su;
    ASSERT_TRUE(resolveSetup(req, su).empty());
    auto ctl = makeController("ndo_nftsm", su.config);
    Simulation sim(su.config, su.config.truth(), su.scenario.mission, *ctl);
    sim.setSeed(1);
    const RunMetrics m = sim.run();
    ASSERT_TRUE(m.cut.completed) << scenario;
    if (std::string(scenario) == "cut_ideal") {
      EXPECT_EQ(m.recovery_band_m, 0.02);
    } else {
      EXPECT_GT(m.recovery_band_m, 0.02);
      EXPECT_LT(m.recovery_band_m, 0.05);
      EXPECT_GT(m.recovery_band_m, 1.5 * m.free_flight.pos_rms_m);
    }
  }
}
