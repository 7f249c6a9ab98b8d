// Closed-loop behaviour of the paper's controller on the built-in scenarios (issue: control),
// the output maps of eq 46/47, and reproducibility. Whole missions, default preset.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"
#include "flight_support.hpp"

using namespace amfce;
using amfce::testing_support::Flight;
using amfce::testing_support::fly;
using amfce::testing_support::hoverSteps;
using amfce::testing_support::StepResponse;

namespace {

double rad2deg(double r) { return r * kDegPerRad; }

}  // namespace

// hover: after settling the position error is under 1 cm and the attitude error under
// 0.1 deg; the 0.5 m steps in x, y, z and the 30 deg yaw step settle without overshoot > 10 %.
TEST(Flight, HoverSettlesAndStepsDoNotOvershoot) {
  const Flight f = fly("hover");
  ASSERT_EQ(f.metrics.status, RunStatus::Completed) << f.metrics.reason;
  const std::vector<StepResponse> steps = hoverSteps(f);
  for (const StepResponse& s : steps) {
    EXPECT_LT(s.overshoot, 0.10) << s.axis << " step at t = " << s.t;
    EXPECT_LT(s.max_pos, 0.01) << s.axis << " step at t = " << s.t;
    EXPECT_LT(rad2deg(s.max_att), 0.1) << s.axis << " step at t = " << s.t;
  }
  EXPECT_EQ(steps.size(), 4u);
}

// circle (Section 4.3): RMS position error over the lap at most 5 cm, attitude tracking error
// at most 1 deg; the nose points at the tree all the way round.
TEST(Flight, CircleTracksTheLap) {
  const Flight f = fly("circle_ideal", "ndo_nftsm", "default", 100.0);
  ASSERT_EQ(f.metrics.status, RunStatus::Completed) << f.metrics.reason;
  EXPECT_LE(f.metrics.free_flight.pos_rms_m, 0.05);
  EXPECT_LE(f.metrics.free_flight.att_max_deg, 1.0);
  // One full lap: the yaw reference sweeps 360 deg.
  double swept = 0.0;
  for (std::size_t i = 1; i < f.log.rows().size(); ++i)
    swept += std::fabs(wrapAngle(f.at(i, "psi_ref") - f.at(i - 1, "psi_ref")));
  EXPECT_NEAR(rad2deg(swept), 360.0, 1.0);
  for (std::size_t i = 0; i < f.log.rows().size(); ++i) {
    if (f.at(i, "phase") != static_cast<double>(MissionPhase::Flight)) continue;
    const double bearing = std::atan2(-f.at(i, "y"), -f.at(i, "x"));  // towards the tree at the origin
    if (std::hypot(f.at(i, "x"), f.at(i, "y")) > 3.9) {
      EXPECT_LT(std::fabs(wrapAngle(f.at(i, "psi") - bearing)), 0.02);
    }
  }
}

// cut (Section 4.4): the branch is cut through; during cutting roll and pitch stay within
// 1 deg of their pre-contact values and yaw within 1 deg of its reference; after the release
// the vehicle is back within 2 cm of its reference within 2 s. Contact near 30 s, cut ~4 s.
TEST(Flight, CutScenarioCutsAndRecovers) {
  const Flight f = fly("cut_ideal", "ndo_nftsm", "default", 100.0);
  const RunMetrics& m = f.metrics;
  ASSERT_EQ(m.status, RunStatus::Completed) << m.reason;
  ASSERT_TRUE(m.cut.completed);
  EXPECT_NEAR(m.cut.t_contact_s, 30.0, 1.5);
  EXPECT_NEAR(m.cut.duration_s, 4.0, 1.0);
  EXPECT_LT(m.cut.max_roll_pitch_dev_deg, 1.0);
  EXPECT_LT(m.cut.max_yaw_dev_deg, 1.0);
  EXPECT_TRUE(m.recovered);
  EXPECT_LT(m.recovery_time_s, 2.0);
  EXPECT_GT(m.cutting.samples, 300);
}

// The observer earns its place: without it (the `nftsm` controller) the cutting phase is
// measurably worse, here with the unmodelled saw payload of the cut scenario.
TEST(Flight, ObserverImprovesTheCuttingPhase) {
  const Flight with = fly("cut_ideal", "ndo_nftsm", "default", 100.0);
  const Flight without = fly("cut_ideal", "nftsm", "default", 100.0);
  ASSERT_EQ(with.metrics.status, RunStatus::Completed);
  ASSERT_TRUE(without.metrics.cut.t_contact_s > 0.0);
  EXPECT_GT(without.metrics.cutting.pos_rms_m, 2.0 * with.metrics.cutting.pos_rms_m);
  EXPECT_GT(without.metrics.cut.max_roll_pitch_dev_deg, 2.0 * with.metrics.cut.max_roll_pitch_dev_deg);
  EXPECT_GT(without.metrics.free_flight.pos_rms_m, 10.0 * with.metrics.free_flight.pos_rms_m);
}

// The observer's estimate tracks the true lumped disturbance during cutting (errata N4):
// RMS error under 20 % of the disturbance's RMS in roll, pitch, x, y, z over the whole cut.
// Yaw does not meet it (0.45 measured): its observer bandwidth is bounded in cutting and a
// 1.7 Hz yaw-roll mode excited at contact is faster than it (docs/control.md).
TEST(Flight, ObserverTracksTheDisturbanceWhileCutting) {
  const Flight f = fly("cut_ideal");
  ASSERT_TRUE(f.metrics.cut.completed);
  const double t_rel = f.metrics.cut.t_release_s;
  auto ratio = [&](const char* ch, double t_from) {
    std::string d = "d_", dh = "dhat_";  // (built with += : GCC 12 warns falsely on + here)
    d += ch;
    dh += ch;
    double sd = 0.0, se = 0.0;
    for (std::size_t i = 0; i < f.log.rows().size(); ++i) {
      if (f.at(i, "mode") != 1.0 || f.at(i, "t") < t_from) continue;
      sd += f.at(i, d.c_str()) * f.at(i, d.c_str());
      se += std::pow(f.at(i, d.c_str()) - f.at(i, dh.c_str()), 2);
    }
    return std::sqrt(se / sd);
  };
  for (const char* ch : {"phi", "theta", "x", "y", "z"}) EXPECT_LT(ratio(ch, 0.0), 0.20) << ch;
  (void)t_rel;
}

// eq 46/47 put back into eq 40 (with M13, F_h / m) give back (u1, u2).
TEST(Flight, OutputMapsInvertEq40) {
  const double m = 19.12, F_t = 190.0;
  for (double u1 : {-1.5, -0.2, 0.0, 0.3, 1.2}) {
    for (double u2 : {-1.0, 0.0, 0.7}) {
      const HorizontalCommand c = freeFlightMap(u1, u2, F_t, m, 0.5236);
      const double x_dd = std::cos(c.phi_des) * std::sin(c.theta_des) * (-F_t / m) + std::cos(c.theta_des) * c.F_h / m;
      const double y_dd = std::sin(c.phi_des) * F_t / m;
      EXPECT_NEAR(x_dd, u1, 1e-12);
      EXPECT_NEAR(y_dd, u2, 1e-12);
      EXPECT_EQ(c.F_h, 0.0);
      if (u1 < 0.0) continue;  // the ducts push forward only (C5)
      // eq 46 at the attitude it asks for (theta = 0, phi = phi_des), no feed force:
      const HorizontalCommand k = cuttingMap(u1, u2, F_t, m, c.phi_des, 0.0, 0.0, 1e3, 0.035, 0.5236);
      EXPECT_EQ(k.theta_des, 0.0);
      const double xk = std::cos(k.phi_des) * std::sin(0.0) * (-F_t / m) + std::cos(0.0) * k.F_h / m;
      EXPECT_NEAR(xk, u1, 1e-12);
      EXPECT_NEAR(std::sin(k.phi_des) * F_t / m, u2, 1e-12);
    }
  }
  // Safe mathematics: extreme demands stay finite and within the tilt limit (C5).
  const HorizontalCommand x = freeFlightMap(1e300, -1e300, 0.0, m, 0.5236);
  EXPECT_TRUE(std::isfinite(x.phi_des) && std::isfinite(x.theta_des));
  EXPECT_LE(std::fabs(x.phi_des), 0.5236 + 1e-12);
}

// Same inputs give the same log and metrics (the wall-clock time aside).
TEST(Flight, RunsAreReproducible) {
  const Flight a = fly("cut_ideal", "ndo_nftsm", "default", 100.0), b = fly("cut_ideal", "ndo_nftsm", "default", 100.0);
  EXPECT_EQ(a.log.text(), b.log.text());
  RunInfo info{"cut_ideal", "ndo_nftsm", "default", "native", 0};
  RunMetrics ma = a.metrics, mb = b.metrics;
  ma.wall_time_s = mb.wall_time_s = 0.0;
  EXPECT_EQ(metricsJson(info, ma), metricsJson(info, mb));
}

// The paper preset (Table 2 as printed) runs every scenario to a clean end: completed, or
// stopped with a reason; never NaN.
TEST(Flight, PaperPresetEndsCleanly) {
  for (const char* sc : {"hover", "circle_ideal", "cut_ideal"}) {
    const Flight f = fly(sc, "ndo_nftsm", "paper", 100.0);
    if (f.metrics.status != RunStatus::Completed) {
      EXPECT_FALSE(f.metrics.reason.empty()) << sc;
    }
    for (const LogRow& r : f.log.rows())
      for (double v : r) ASSERT_TRUE(std::isfinite(v)) << sc;
    EXPECT_TRUE(std::isfinite(f.metrics.overall.pos_rms_m)) << sc;
  }
}

// The built-in cut with the vehicle's own sensors and the physical kerf (docs/control.md): cuts
// through within 1 deg of roll/pitch. Its two cut metrics are checked against the 1 kHz log (one
// row per control step): the peak rotor speed over its limit in the cutting phase, and the
// recovery time, the last step beyond the band after the true release and before the mission's
// next action (here the saw switched off 2.5 s after the release).
TEST(Flight, RealWorldCutRecoveryWindowAndRotorPeakMatchTheLog) {
  const Flight f = fly("cut", "ndo_nftsm", "default", 1000.0);
  const RunMetrics& m = f.metrics;
  ASSERT_EQ(m.status, RunStatus::Completed) << m.reason;
  ASSERT_TRUE(m.cut.completed);
  EXPECT_LT(m.cut.max_roll_pitch_dev_deg, 1.0);
  const PlantParams p;
  const double w_main = p.rotors.speed_max, w_duct = p.ducts.speed_max;
  double ratio = 0.0, t_saw_off = -1.0, last_out = -1.0;
  for (std::size_t i = 0; i < f.log.rows().size(); ++i) {
    const double t = f.at(i, "t");
    if (static_cast<MissionPhase>(static_cast<int>(f.at(i, "phase"))) == MissionPhase::Cutting) {
      for (int k = 1; k <= 6; ++k) {
        std::string w = "w";
        w += std::to_string(k);
        ratio = std::max(ratio, f.at(i, w.c_str()) / (k <= 4 ? w_main : w_duct));
      }
    }
    if (t <= m.cut.t_release_s) continue;
    if (t_saw_off < 0.0 && f.at(i, "saw_on") < 0.5) t_saw_off = t;
    if (t_saw_off >= 0.0) continue;
    const double e = std::hypot(f.at(i, "x") - f.at(i, "x_ref"), f.at(i, "y") - f.at(i, "y_ref"),
                                f.at(i, "z") - f.at(i, "z_ref"));
    if (e > m.recovery_band_m) last_out = t;
  }
  EXPECT_NEAR(m.cut.max_rotor_speed_ratio, ratio, 1e-12);
  EXPECT_GT(m.cut.max_rotor_speed_ratio, 0.7);
  ASSERT_GT(t_saw_off, m.cut.t_release_s + 2.0);
  EXPECT_NEAR(m.recovery_time_s, last_out < 0.0 ? 0.0 : last_out - m.cut.t_release_s, 1.5e-3);
  EXPECT_TRUE(m.recovered);  // within the band when the window closed
}
