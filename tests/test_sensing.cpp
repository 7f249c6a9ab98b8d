// Tests of the sensing layer: sensor noise statistics and timing, the ESKF on a closed-form
// flight (convergence, consistency, bias estimation, delayed fusion) and the ideal profile.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "amfce/model/params.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "sensing_support.hpp"

using namespace amfce;

namespace {

constexpr double kDt = 1e-3;  // s, control period of the tests

SensorTruth stationaryTruth(double t) {
  SensorTruth s;
  s.t = t;
  s.body.p_EB_E = Vec3(1.0, 2.0, -3.0);
  s.specific_force_B = Vec3(0.0, 0.0, -9.81);
  return s;
}

ImuParams noiseOnlyImu() {
  ImuParams p;
  p.gyro_bias_walk = 0.0;
  p.accel_bias_walk = 0.0;
  p.gyro_turn_on_bias = 0.0;
  p.accel_turn_on_bias = 0.0;
  return p;
}

double stdDev(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

// --- noise source ------------------------------------------------------------------------------

TEST(SensingNoise, ZigguratNormalsHaveGaussianMomentsAndTails) {
  NoiseSource n;
  n.seed(2024);
  const int count = 2000000;
  double sum = 0.0, sq = 0.0, q4 = 0.0;
  long beyond2 = 0, beyond3 = 0, beyond35 = 0;  // 3.5 lies in the tail beyond the base strip (3.44)
  for (int i = 0; i < count; ++i) {
    const double x = n.normal();
    sum += x;
    sq += x * x;
    q4 += x * x * x * x;
    beyond2 += std::fabs(x) > 2.0;
    beyond3 += std::fabs(x) > 3.0;
    beyond35 += std::fabs(x) > 3.5;
  }
  const double c = count;
  EXPECT_NEAR(sum / c, 0.0, 0.003);
  EXPECT_NEAR(sq / c, 1.0, 0.004);
  EXPECT_NEAR(q4 / c, 3.0, 0.03);                  // kurtosis of a normal
  EXPECT_NEAR(beyond2 / c, 0.0455003, 0.0006);     // 2 erfc(2 / sqrt 2)
  EXPECT_NEAR(beyond3 / c, 0.0026998, 0.00015);
  EXPECT_NEAR(beyond35 / c, 0.00046527, 0.00006);
}

// --- IMU ---------------------------------------------------------------------------------------

TEST(SensingImu, WhiteNoiseStdMatchesDensityAtTheRate) {
  const ImuParams p = noiseOnlyImu();
  Imu imu;
  imu.reset(p, 7, 0.0);
  const int n = 100000;
  std::vector<double> g(static_cast<std::size_t>(3 * n)), a(static_cast<std::size_t>(3 * n));
  for (int k = 0; k < n; ++k) {
    const SensorTruth tr = stationaryTruth((k + 1) * kDt);
    const ImuSample& s = imu.sample(tr);
    for (int i = 0; i < 3; ++i) {
      g[static_cast<std::size_t>(3 * k + i)] = s.gyro_B[i] - tr.body.omega_B[i];
      a[static_cast<std::size_t>(3 * k + i)] = s.accel_B[i] - tr.specific_force_B[i];
    }
  }
  const double g_expected = p.gyro_noise_density / std::sqrt(kDt);
  const double a_expected = p.accel_noise_density / std::sqrt(kDt);
  std::printf("[imu] gyro std %.4g rad/s (expected %.4g), accel std %.4g m/s^2 (expected %.4g)\n", stdDev(g),
              g_expected, stdDev(a), a_expected);
  EXPECT_NEAR(stdDev(g) / g_expected, 1.0, 0.02);
  EXPECT_NEAR(stdDev(a) / a_expected, 1.0, 0.02);
}

TEST(SensingImu, WhiteNoiseScalesWithTheSampleRate) {
  const ImuParams p = noiseOnlyImu();
  for (const double dt : {2.5e-4, 4e-3}) {
    Imu imu;
    imu.reset(p, 11, 0.0);
    std::vector<double> g;
    for (int k = 0; k < 30000; ++k) g.push_back(imu.sample(stationaryTruth((k + 1) * dt)).gyro_B.x());
    EXPECT_NEAR(stdDev(g) / (p.gyro_noise_density / std::sqrt(dt)), 1.0, 0.03) << "dt " << dt;
  }
}

TEST(SensingImu, BiasRandomWalkGrowsAsSqrtTime) {
  ImuParams p = noiseOnlyImu();
  p.gyro_bias_walk = 1e-4;
  p.accel_bias_walk = 2e-3;
  const int runs = 300;
  std::vector<double> g1, g4, a4;
  for (int r = 0; r < runs; ++r) {
    Imu imu;
    imu.reset(p, 1000 + static_cast<std::uint64_t>(r), 0.0);
    for (int k = 1; k <= 4000; ++k) {
      imu.sample(stationaryTruth(k * kDt));
      if (k == 1000)
        for (int i = 0; i < 3; ++i) g1.push_back(imu.gyroBias()[i]);
    }
    for (int i = 0; i < 3; ++i) {
      g4.push_back(imu.gyroBias()[i]);
      a4.push_back(imu.accelBias()[i]);
    }
  }
  std::printf("[imu] gyro bias std at 1 s %.4g, at 4 s %.4g (expected %.4g, %.4g)\n", stdDev(g1), stdDev(g4),
              p.gyro_bias_walk * 1.0, p.gyro_bias_walk * 2.0);
  EXPECT_NEAR(stdDev(g1) / (p.gyro_bias_walk * std::sqrt(1.0)), 1.0, 0.1);
  EXPECT_NEAR(stdDev(g4) / (p.gyro_bias_walk * std::sqrt(4.0)), 1.0, 0.1);
  EXPECT_NEAR(stdDev(a4) / (p.accel_bias_walk * std::sqrt(4.0)), 1.0, 0.1);
}

TEST(SensingImu, TurnOnBiasIsBoundedAndFillsTheBound) {
  const ImuParams p;  // defaults
  double g_max = 0.0, a_max = 0.0;
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    Imu imu;
    imu.reset(p, seed, 0.0);
    g_max = std::max(g_max, imu.gyroBias().cwiseAbs().maxCoeff());
    a_max = std::max(a_max, imu.accelBias().cwiseAbs().maxCoeff());
  }
  EXPECT_LE(g_max, p.gyro_turn_on_bias);
  EXPECT_LE(a_max, p.accel_turn_on_bias);
  EXPECT_GT(g_max, 0.95 * p.gyro_turn_on_bias);
  EXPECT_GT(a_max, 0.95 * p.accel_turn_on_bias);
}

TEST(SensingImu, SameSeedSameSamplesDifferentSeedDifferent) {
  const SensingParams p = [] {
    SensingParams s;
    s.profile = "rtk";
    return s;
  }();
  std::vector<double> esc;
  auto run = [&](std::uint64_t seed) {
    SensorSuite suite;
    suite.reset(p, seed, test::closedFormTruth(0.0));
    std::vector<double> out;
    for (int k = 1; k <= 300; ++k) {
      const SensorFrame& f = suite.sample(test::closedFormTruth(k * kDt));
      out.push_back(f.imu.gyro_B.x());
      out.push_back(f.imu.accel_B.z());
      if (f.has_gnss) out.push_back(f.gnss.p_E.x());
      if (f.has_heading) out.push_back(f.heading.psi);
      if (f.has_esc) esc.push_back(f.esc.w[0]);
    }
    return out;
  };
  const auto a = run(42);
  const std::vector<double> esc_a = esc;
  esc.clear();
  const auto b = run(42);
  EXPECT_EQ(esc, esc_a);
  const auto c = run(43);
  EXPECT_EQ(a, b);
  ASSERT_EQ(a.size(), c.size());
  int same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == c[i];
  EXPECT_EQ(same, 0);
  EXPECT_NE(esc, esc_a);  // quantised readings may coincide one by one, not all 150
}

TEST(SensingImu, VibrationLineAtTheRotorSpeed) {
  ImuParams p = noiseOnlyImu();
  p.gyro_noise_density = p.accel_noise_density = 0.0;
  p.vibration_rotor_accel = 2.0;
  Imu imu;
  imu.reset(p, 3, 0.0);
  // One rotor at 100 Hz (628.3 rad/s) with the amplitude referred to that speed, the others
  // stopped: the X and Y accelerometer axes show a 2 m/s^2 line at 100 Hz (a vector turning with
  // the rotor), Z nothing.
  p.vibration_rotor_speed = 2.0 * kPi * 100.0;
  imu.reset(p, 3, 0.0);
  SensorTruth tr = stationaryTruth(0.0);
  tr.w.setZero();
  tr.w[0] = 2.0 * kPi * 100.0;
  double c = 0.0, s = 0.0, peak_z = 0.0;
  const int n = 1000;
  for (int k = 1; k <= n; ++k) {
    tr.t = k * kDt;
    const Vec3 e = imu.sample(tr).accel_B - tr.specific_force_B;
    c += e.x() * std::cos(2.0 * kPi * 100.0 * tr.t);
    s += e.x() * std::sin(2.0 * kPi * 100.0 * tr.t);
    peak_z = std::max(peak_z, std::fabs(e.z()));
  }
  EXPECT_NEAR(2.0 * std::hypot(c, s) / n, 2.0, 1e-6);
  EXPECT_EQ(peak_z, 0.0);
}

// --- GNSS, heading, mocap, ESC timing -----------------------------------------------------------

TEST(SensingGnss, RateLatencyAndTruthOfTheMeasurementTime) {
  SensingParams p;
  p.profile = "rtk";
  p.gnss.horizontal_sigma = p.gnss.vertical_sigma = p.gnss.velocity_sigma = p.gnss.baseline = 0.0;
  p.gnss.lever_arm_B = Vec3(0.2, -0.1, -0.3);
  SensorSuite suite;
  suite.reset(p, 1, test::closedFormTruth(0.0));
  std::vector<double> t_meas;
  for (int k = 1; k <= 30000; ++k) {
    const double t = k * kDt;
    const SensorFrame& f = suite.sample(test::closedFormTruth(t));
    if (!f.has_gnss) continue;
    t_meas.push_back(f.gnss.t_meas);
    EXPECT_NEAR(f.gnss.t_avail - f.gnss.t_meas, p.gnss.latency, 1e-9);
    EXPECT_NEAR(t, f.gnss.t_avail, 0.5 * kDt);  // delivered at the first step after t_avail
    const SensorTruth then = test::closedFormTruth(f.gnss.t_meas);
    const Mat3 R = then.body.q_EB.toRotationMatrix();
    EXPECT_LT((f.gnss.p_E - (then.body.p_EB_E + R * p.gnss.lever_arm_B)).norm(), 1e-9);
    EXPECT_LT((f.gnss.v_E - (then.body.v_EB_E + R * then.body.omega_B.cross(p.gnss.lever_arm_B))).norm(), 1e-9);
  }
  ASSERT_EQ(t_meas.size(), 299u);  // 30 s at 10 Hz, from 0.1 s; the one taken at 30 s is in flight
  for (std::size_t i = 1; i < t_meas.size(); ++i) EXPECT_NEAR(t_meas[i] - t_meas[i - 1], 0.1, 1e-9);
}

TEST(SensingGnss, NoiseMatchesTheRtkSigmas) {
  SensingParams p;
  p.profile = "rtk";
  SensorSuite suite;
  suite.reset(p, 5, stationaryTruth(0.0));
  std::vector<double> ex, ez, ev;
  for (int k = 1; k <= 600000; ++k) {
    const SensorTruth tr = stationaryTruth(k * kDt);
    const SensorFrame& f = suite.sample(tr);
    if (!f.has_gnss) continue;
    ex.push_back(f.gnss.p_E.x() - tr.body.p_EB_E.x());
    ez.push_back(f.gnss.p_E.z() - tr.body.p_EB_E.z());
    ev.push_back(f.gnss.v_E.y());
  }
  ASSERT_EQ(ex.size(), 5999u);
  EXPECT_NEAR(stdDev(ex) / p.gnss.horizontalSigma(), 1.0, 0.05);
  EXPECT_NEAR(stdDev(ez) / p.gnss.vertical_sigma, 1.0, 0.05);
  EXPECT_NEAR(stdDev(ev) / p.gnss.velocity_sigma, 1.0, 0.05);
}

TEST(SensingMocapEsc, RatesLatenciesAndQuantisation) {
  SensingParams p;
  p.profile = "mocap";
  SensorSuite suite;
  suite.reset(p, 9, test::closedFormTruth(0.0));
  int n_mocap = 0, n_esc = 0;
  for (int k = 1; k <= 1000; ++k) {
    const SensorFrame& f = suite.sample(test::closedFormTruth(k * kDt));
    EXPECT_FALSE(f.has_gnss || f.has_heading);
    if (f.has_mocap) {
      ++n_mocap;
      EXPECT_NEAR(f.mocap.t_avail - f.mocap.t_meas, p.mocap.latency, 1e-9);
      const SensorTruth then = test::closedFormTruth(f.mocap.t_meas);
      EXPECT_LT((f.mocap.p_E - then.body.p_EB_E).norm(), 6.0 * p.mocap.position_sigma);
      EXPECT_LT(then.body.q_EB.angularDistance(f.mocap.q_EB), 6.0 * p.mocap.attitude_sigma);
    }
    if (f.has_esc) {
      ++n_esc;
      EXPECT_NEAR(f.esc.t_avail - f.esc.t_meas, p.esc.latency, 1e-9);
      for (int i = 0; i < kRotors; ++i) {
        const double q = f.esc.w[i] / p.esc.quantum;
        EXPECT_NEAR(q, std::round(q), 1e-9);
        EXPECT_LT(std::fabs(f.esc.w[i] - test::closedFormTruth(f.esc.t_meas).w[i]),
                  0.5 * p.esc.quantum + 6.0 * p.esc.sigma);
      }
    }
  }
  EXPECT_EQ(n_mocap, 199);  // 200 Hz over 1 s; the last is still in flight
  EXPECT_EQ(n_esc, 499);    // 500 Hz
}

// --- ESKF on the closed-form flight -------------------------------------------------------------

struct RunStats {
  Vec3 rms_p = Vec3::Zero(), rms_v = Vec3::Zero(), rms_th = Vec3::Zero();  // per axis, after t_settle
  double rms_rate = 0.0;                  // rad/s, |omega_est - omega_true| (filtered output), rms
  double nees_mean = 0.0;                 // 15-state NEES, mean over samples after t_settle
  double within_3sigma = 0.0;             // share of (sample, component) pairs with |e| < 3 sigma
  Vec3 bg_err = Vec3::Zero(), ba_err = Vec3::Zero();  // final bias errors (estimate - truth)
  double bg0 = 0.0, ba0 = 0.0;            // max |turn-on bias| (the error before estimation)
  double pos_rms = 0.0;                   // m, 3-D position rms after t_settle
  long gnss = 0, heading = 0, mocap = 0, dropped = 0;
};

Vec3 attitudeError(const Quat& q_est, const Quat& q_true) {
  Quat d = q_est.conjugate() * q_true;  // q_true = q_est (x) Exp(e)
  if (d.w() < 0.0) d.coeffs() = -d.coeffs();
  return 2.0 * d.vec();
}

RunStats flyClosedForm(const SensingParams& p, std::uint64_t seed, double duration, double t_settle) {
  auto pipe = std::make_unique<SensingPipeline>();
  pipe->reset(p, seed, test::closedFormTruth(0.0));
  RunStats r;
  r.bg0 = pipe->sensors().imu().gyroBias().cwiseAbs().maxCoeff();
  r.ba0 = pipe->sensors().imu().accelBias().cwiseAbs().maxCoeff();
  long n = 0, n_comp = 0, n_in = 0;
  const long steps = std::lround(duration / kDt);
  for (long k = 1; k <= steps; ++k) {
    const SensorTruth tr = test::closedFormTruth(static_cast<double>(k) * kDt);
    const EstimatedState& e = pipe->step(tr);
    if (tr.t < t_settle || k % 10 != 0) continue;
    Vec15 err;
    err.segment<3>(0) = tr.body.p_EB_E - e.body.p_EB_E;
    err.segment<3>(3) = tr.body.v_EB_E - e.body.v_EB_E;
    err.segment<3>(6) = attitudeError(e.body.q_EB, tr.body.q_EB);
    err.segment<3>(9) = pipe->sensors().imu().gyroBias() - e.gyro_bias;
    err.segment<3>(12) = pipe->sensors().imu().accelBias() - e.accel_bias;
    r.rms_p += err.segment<3>(0).cwiseAbs2();
    r.rms_v += err.segment<3>(3).cwiseAbs2();
    r.rms_th += err.segment<3>(6).cwiseAbs2();
    r.rms_rate += (e.body.omega_B - tr.body.omega_B).squaredNorm();
    const Mat15& P = pipe->eskf().covariance();
    r.nees_mean += err.dot(P.ldlt().solve(err));
    for (int i = 0; i < kEskfStates; ++i) {
      ++n_comp;
      n_in += std::fabs(err[i]) < 3.0 * std::sqrt(P(i, i));
    }
    ++n;
  }
  const double dn = static_cast<double>(n);
  r.rms_p = (r.rms_p / dn).cwiseSqrt();
  r.rms_v = (r.rms_v / dn).cwiseSqrt();
  r.rms_th = (r.rms_th / dn).cwiseSqrt();
  r.rms_rate = std::sqrt(r.rms_rate / dn);
  r.pos_rms = r.rms_p.norm();
  r.nees_mean /= dn;
  r.within_3sigma = static_cast<double>(n_in) / static_cast<double>(n_comp);
  r.bg_err = pipe->estimate().gyro_bias - pipe->sensors().imu().gyroBias();
  r.ba_err = pipe->estimate().accel_bias - pipe->sensors().imu().accelBias();
  const EskfOutput& o = pipe->eskf().output();
  r.gnss = o.fused_gnss;
  r.heading = o.fused_heading;
  r.mocap = o.fused_mocap;
  r.dropped = o.dropped;
  return r;
}

void print(const char* name, const RunStats& r) {
  std::printf(
      "[eskf %s] rms p [%.3g %.3g %.3g] m, v [%.3g %.3g %.3g] m/s, att [%.3g %.3g %.3g] mrad, rate %.3g rad/s;"
      " NEES %.2f (15), in 3 sigma %.4f; |bg err| %.3g rad/s (turn-on %.3g), |ba err| %.3g m/s^2 (turn-on %.3g);"
      " fused gnss %ld heading %ld mocap %ld dropped %ld\n",
      name, r.rms_p.x(), r.rms_p.y(), r.rms_p.z(), r.rms_v.x(), r.rms_v.y(), r.rms_v.z(), 1e3 * r.rms_th.x(),
      1e3 * r.rms_th.y(), 1e3 * r.rms_th.z(), r.rms_rate, r.nees_mean, r.within_3sigma,
      r.bg_err.cwiseAbs().maxCoeff(), r.bg0, r.ba_err.cwiseAbs().maxCoeff(), r.ba0, r.gnss, r.heading, r.mocap,
      r.dropped);
}

SensingParams profile(const char* name) {
  SensingParams p;
  p.profile = name;
  return p;
}

TEST(SensingEskf, RtkConvergesConsistentAndEstimatesBiases) {
  const RunStats r = flyClosedForm(profile("rtk"), 21, 60.0, 20.0);
  print("rtk", r);
  EXPECT_EQ(r.dropped, 0);
  EXPECT_EQ(r.gnss, 599);  // 10 Hz from 0.1 s; the one taken at 60 s is in flight
  EXPECT_LT(r.rms_p.head<2>().maxCoeff(), 0.01);  // below the 1 cm GNSS noise
  EXPECT_LT(r.rms_p.z(), 0.02);
  EXPECT_LT(r.rms_v.maxCoeff(), 0.02);
  EXPECT_LT(r.rms_th.maxCoeff(), 0.005);          // 0.3 deg
  EXPECT_GT(r.nees_mean, 0.5 * kEskfStates);
  EXPECT_LT(r.nees_mean, 2.0 * kEskfStates);
  EXPECT_GT(r.within_3sigma, 0.95);
  EXPECT_LT(r.bg_err.cwiseAbs().maxCoeff(), 0.2 * ImuParams{}.gyro_turn_on_bias);
  EXPECT_LT(r.ba_err.cwiseAbs().maxCoeff(), 0.2 * ImuParams{}.accel_turn_on_bias);
}

TEST(SensingEskf, MocapConvergesConsistentAndEstimatesBiases) {
  const RunStats r = flyClosedForm(profile("mocap"), 22, 60.0, 20.0);
  print("mocap", r);
  EXPECT_EQ(r.dropped, 0);
  EXPECT_LT(r.rms_p.maxCoeff(), 0.0005);
  EXPECT_LT(r.rms_th.maxCoeff(), 0.0017);
  EXPECT_GT(r.nees_mean, 0.5 * kEskfStates);
  EXPECT_LT(r.nees_mean, 2.0 * kEskfStates);
  EXPECT_GT(r.within_3sigma, 0.95);
  EXPECT_LT(r.bg_err.cwiseAbs().maxCoeff(), 0.2 * ImuParams{}.gyro_turn_on_bias);
  EXPECT_LT(r.ba_err.cwiseAbs().maxCoeff(), 0.2 * ImuParams{}.accel_turn_on_bias);
}

TEST(SensingEskf, DelayCompensationBeatsFusingDelayedSamplesAsCurrent) {
  SensingParams p = profile("rtk");
  const RunStats with = flyClosedForm(p, 23, 40.0, 20.0);
  p.estimator.delay_compensation = false;
  const RunStats naive = flyClosedForm(p, 23, 40.0, 20.0);
  print("rtk buffered", with);
  print("rtk naive", naive);
  // At 2 m/s a 30 ms delay is 6 cm: the naive filter lags by it, the buffered one does not.
  EXPECT_LT(with.pos_rms, 0.3 * naive.pos_rms);
  EXPECT_LT(with.nees_mean, naive.nees_mean);
}

TEST(SensingEskf, OutOfOrderLatenciesAreFusedAtTheirOwnTimes) {
  // Heading arrives 80 ms late, GNSS 30 ms: a heading sample is older than GNSS samples already
  // fused. Re-propagating from the oldest keeps both; the filter stays consistent.
  SensingParams p = profile("rtk");
  p.heading.latency = 0.08;
  const RunStats r = flyClosedForm(p, 24, 40.0, 20.0);
  print("rtk late heading", r);
  EXPECT_EQ(r.dropped, 0);
  EXPECT_LT(r.rms_p.head<2>().maxCoeff(), 0.01);
  EXPECT_LT(r.rms_th.z(), 0.005);
  EXPECT_LT(r.nees_mean, 2.0 * kEskfStates);
}

TEST(SensingEskf, ConvergesFromAWrongStart) {
  const SensingParams p = profile("rtk");
  SensorSuite suite;
  auto eskf = std::make_unique<Eskf>();
  suite.reset(p, 25, test::closedFormTruth(0.0));
  EskfInit init;
  init.body = test::closedFormTruth(0.0).body;
  init.body.p_EB_E += Vec3(0.1, -0.1, 0.1);  // 2 sigma of init_position_sigma
  init.body.q_EB = init.body.q_EB * Quat(Eigen::AngleAxisd(0.03, Vec3(1.0, 1.0, 1.0).normalized()));
  eskf->reset(p, init);
  double err_p = 0.0, err_th = 0.0;
  for (int k = 1; k <= 10000; ++k) {
    const SensorTruth tr = test::closedFormTruth(k * kDt);
    const EskfOutput& o = eskf->update(suite.sample(tr));
    err_p = (o.x.p_E - tr.body.p_EB_E).norm();
    err_th = attitudeError(o.x.q_EB, tr.body.q_EB).norm();
  }
  EXPECT_LT(err_p, 0.03);
  EXPECT_LT(err_th, 0.01);
}

// --- rate filters ------------------------------------------------------------------------------

TEST(SensingRates, LowPassPassesDcAndAttenuatesAboveCutoff) {
  EstimatorParams e;
  e.rate_lpf_cutoff = 90.0;
  auto gain = [&](double f) {
    RateFilter r;
    r.reset(e, 1000.0, Vec3::Zero());
    double peak = 0.0;
    for (int k = 0; k < 4000; ++k) {
      const double y = r.apply(Vec3::Constant(std::sin(2.0 * kPi * f * k * 1e-3))).x();
      if (k > 2000) peak = std::max(peak, std::fabs(y));
    }
    return peak;
  };
  EXPECT_NEAR(gain(5.0), 1.0, 0.01);
  EXPECT_NEAR(gain(90.0), std::sqrt(0.5), 0.03);  // -3 dB at the cutoff (Butterworth)
  EXPECT_LT(gain(300.0), 0.12);
}

TEST(SensingRates, DynamicNotchRemovesTheSawLine) {
  SensingParams p = profile("mocap");
  p.imu.vibration_saw_gyro = 0.05;  // rad/s line at the saw's 1P (300 rad/s = 47.7 Hz)
  auto run = [&](bool notch) {
    p.estimator.rate_notch = notch;
    SensingPipeline s;
    SensorTruth tr = stationaryTruth(0.0);
    tr.saw_speed = 300.0;
    s.reset(p, 31, tr);
    double sq = 0.0;
    int n = 0;
    for (int k = 1; k <= 4000; ++k) {
      tr.t = k * kDt;
      const EstimatedState& e = s.step(tr);
      if (k > 2000) {
        sq += e.body.omega_B.head<2>().squaredNorm();
        ++n;
      }
    }
    return std::sqrt(sq / n);
  };
  const double off = run(false), on = run(true);
  std::printf("[rates] saw line rms in the rate estimate: notch off %.3g, on %.3g rad/s\n", off, on);
  EXPECT_GT(off, 0.03);     // a 48 Hz line passes a 90 Hz low-pass
  EXPECT_LT(on, 0.2 * off); // the notch at the ESC-read saw speed takes it out
}

// --- ideal profile -----------------------------------------------------------------------------

TEST(SensingIdeal, EstimateIsTheTruthBitForBit) {
  SensingPipeline s;
  s.reset(profile("ideal"), 1, test::closedFormTruth(0.0));
  for (int k = 1; k <= 20000; k += 7) {
    const SensorTruth tr = test::closedFormTruth(k * kDt);
    const EstimatedState& e = s.step(tr);
    EXPECT_EQ(e.body.p_EB_E, tr.body.p_EB_E);
    EXPECT_EQ(e.body.v_EB_E, tr.body.v_EB_E);
    EXPECT_EQ(e.body.q_EB.coeffs(), tr.body.q_EB.coeffs());
    EXPECT_EQ(e.body.omega_B, tr.body.omega_B);
    EXPECT_EQ(e.w, tr.w);
    EXPECT_EQ(e.saw_speed, tr.saw_speed);
    EXPECT_EQ(e.gyro_bias, Vec3::Zero());
    EXPECT_EQ(e.covariance_diagonal, Vec15::Zero());
  }
}

// --- parameters --------------------------------------------------------------------------------

TEST(SensingParams, ProfileAndInFlightRulesNameKeyAndValue) {
  PlantParams p;
  std::vector<Problem> problems;
  ProblemList list;
  p.sensing.profile = "lidar";
  p.sensing.mocap.rate = 1000.0;
  p.sensing.mocap.latency = 0.09;
  p.check(list);
  ASSERT_EQ(list.items().size(), 2u);
  EXPECT_EQ(list.items()[0].key, "sensing.profile");
  EXPECT_EQ(list.items()[0].value, "\"lidar\"");
  EXPECT_EQ(list.items()[0].rule, "must be one of ideal, rtk, mocap");
  EXPECT_EQ(list.items()[1].key, "sensing.mocap.latency");
  EXPECT_EQ(list.items()[1].value, "0.09");
}

}  // namespace
