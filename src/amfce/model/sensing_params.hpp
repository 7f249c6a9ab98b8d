// Parameters of the on-board sensors and of the state estimator (the `sensing` group of the
// parameter tree). Defaults are datasheet-class figures; docs/sensing.md names the source of each.
// The structs live in the model layer so the tree (PlantParams) can hold them; the sensing
// layer (src/amfce/sensing) uses them.
#pragma once

#include <string>

#include "amfce/core/math.hpp"
#include "amfce/core/reflect.hpp"

namespace amfce {

/// 6-axis MEMS IMU, sampled once per call of the sensor suite (the control rate).
/// Noise densities are continuous-time; a sample taken dt after the previous one has white-noise
/// standard deviation density / sqrt(dt). Bias random walk: b += density_rw * sqrt(dt) * N(0, 1).
struct ImuParams {
  double gyro_noise_density = 2.4435e-4;   // rad/s/sqrt(Hz), 0.014 deg/s/sqrt(Hz), BMI088 datasheet
  double gyro_bias_walk = 1.9393e-5;       // rad/s^2/sqrt(Hz), EuRoC ADIS16448 Allan-variance figure
  double gyro_turn_on_bias = 0.0087;       // rad/s, per-axis bound of the bias drawn at reset (0.5 deg/s)
  double accel_noise_density = 1.7168e-3;  // m/s^2/sqrt(Hz), 175 ug/sqrt(Hz), BMI088 datasheet
  double accel_bias_walk = 3.0e-3;         // m/s^3/sqrt(Hz), EuRoC ADIS16448 Allan-variance figure
  double accel_turn_on_bias = 0.1;         // m/s^2, per-axis bound of the bias drawn at reset (~10 mg)
  // 1P vibration lines (imbalance): amplitude at the reference speed, scaling with w^2.
  double vibration_rotor_accel = 0.0;      // m/s^2, each rotor's line on the accelerometer; 0: off
  double vibration_rotor_gyro = 0.0;       // rad/s, each rotor's line on the gyro; 0: off
  double vibration_rotor_speed = 1808.0;   // rad/s, reference rotor speed (hover)
  double vibration_saw_accel = 0.0;        // m/s^2, the saw's line on the accelerometer; 0: off
  double vibration_saw_gyro = 0.0;         // rad/s, the saw's line on the gyro; 0: off
  double vibration_saw_speed = 300.0;      // rad/s, reference blade speed (saw.speed_ref)

  template <class V>
  void visit(V& v) {
    v.field("gyro_noise_density", gyro_noise_density, {nonNegative(), "rad/s/sqrt(Hz)", "BMI088 datasheet"});
    v.field("gyro_bias_walk", gyro_bias_walk, {nonNegative(), "rad/s^2/sqrt(Hz)", "EuRoC ADIS16448 Allan variance"});
    v.field("gyro_turn_on_bias", gyro_turn_on_bias, {closed(0.0, 0.2), "rad/s", "assumption (after start-up calibration)"});
    v.field("accel_noise_density", accel_noise_density, {nonNegative(), "m/s^2/sqrt(Hz)", "BMI088 datasheet"});
    v.field("accel_bias_walk", accel_bias_walk, {nonNegative(), "m/s^3/sqrt(Hz)", "EuRoC ADIS16448 Allan variance"});
    v.field("accel_turn_on_bias", accel_turn_on_bias, {closed(0.0, 2.0), "m/s^2", "assumption (after calibration)"});
    v.field("vibration_rotor_accel", vibration_rotor_accel, {closed(0.0, 50.0), "m/s^2", "default (off)"});
    v.field("vibration_rotor_gyro", vibration_rotor_gyro, {closed(0.0, 5.0), "rad/s", "default (off)"});
    v.field("vibration_rotor_speed", vibration_rotor_speed, {positive(), "rad/s", "default (hover)"});
    v.field("vibration_saw_accel", vibration_saw_accel, {closed(0.0, 50.0), "m/s^2", "default (off)"});
    v.field("vibration_saw_gyro", vibration_saw_gyro, {closed(0.0, 5.0), "rad/s", "default (off)"});
    v.field("vibration_saw_speed", vibration_saw_speed, {positive(), "rad/s", "default (saw.speed_ref)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// RTK-GNSS receiver: antenna position and velocity in E.
struct GnssParams {
  double rate = 10.0;                    // Hz
  double latency = 0.030;                // s, measurement time to availability
  double horizontal_sigma = 0.010;       // m, 1 sigma per horizontal axis (RTK fixed: 1 cm + 1 ppm)
  double baseline = 1000.0;              // m, distance to the base station (adds 1 ppm to horizontal_sigma)
  double vertical_sigma = 0.020;         // m, 1 sigma
  double velocity_sigma = 0.020;         // m/s, 1 sigma per axis
  Vec3 lever_arm_B{0.0, 0.0, 0.0};       // m, antenna phase centre relative to the CoM, in B

  double horizontalSigma() const { return horizontal_sigma + 1e-6 * baseline; }

  template <class V>
  void visit(V& v) {
    v.field("rate", rate, {closed(0.1, 100.0), "Hz", "u-blox ZED-F9P (<= 20 Hz RTK)"});
    v.field("latency", latency, {closed(0.0, 0.1), "s", "u-blox ZED-F9P class"});
    v.field("horizontal_sigma", horizontal_sigma, {nonNegative(), "m", "u-blox ZED-F9P (0.01 m + 1 ppm CEP)"});
    v.field("baseline", baseline, {closed(0.0, 50000.0), "m", "scenario"});
    v.field("vertical_sigma", vertical_sigma, {nonNegative(), "m", "u-blox ZED-F9P class"});
    v.field("velocity_sigma", velocity_sigma, {nonNegative(), "m/s", "u-blox ZED-F9P class"});
    v.field("lever_arm_B", lever_arm_B, {closed(-3.0, 3.0), "m", "assumption"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Heading source (dual-antenna GNSS moving baseline or a compass): yaw psi of R_EB.
struct HeadingParams {
  double rate = 10.0;       // Hz
  double latency = 0.030;   // s
  double sigma = 0.0070;    // rad, 1 sigma (0.4 deg, dual-antenna RTK at ~1 m baseline)

  template <class V>
  void visit(V& v) {
    v.field("rate", rate, {closed(0.1, 100.0), "Hz", "u-blox ZED-F9P moving base"});
    v.field("latency", latency, {closed(0.0, 0.1), "s", "u-blox ZED-F9P moving base"});
    v.field("sigma", sigma, {nonNegative(), "rad", "u-blox ZED-F9P moving base (0.4 deg, 1 m)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Motion capture (indoor): pose of the body frame (origin at the CoM) in E.
struct MocapParams {
  double rate = 200.0;             // Hz
  double latency = 0.005;          // s
  double position_sigma = 0.0005;  // m, 1 sigma per axis
  double attitude_sigma = 0.0017;  // rad, 1 sigma per axis (0.1 deg)

  template <class V>
  void visit(V& v) {
    v.field("rate", rate, {closed(1.0, 1000.0), "Hz", "Vicon / OptiTrack class"});
    v.field("latency", latency, {closed(0.0, 0.1), "s", "Vicon / OptiTrack class"});
    v.field("position_sigma", position_sigma, {nonNegative(), "m", "Vicon / OptiTrack class"});
    v.field("attitude_sigma", attitude_sigma, {nonNegative(), "rad", "Vicon / OptiTrack class"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// ESC speed telemetry of the six rotors and the saw (bidirectional DShot eRPM).
struct EscParams {
  double rate = 500.0;          // Hz
  double latency = 0.002;       // s
  double quantum = 1.5;         // rad/s, reading resolution (100 eRPM / 7 pole pairs); 0: none
  double sigma = 0.5;           // rad/s, 1 sigma white noise before quantisation

  template <class V>
  void visit(V& v) {
    v.field("rate", rate, {closed(1.0, 10000.0), "Hz", "bidirectional DShot class"});
    v.field("latency", latency, {closed(0.0, 0.1), "s", "bidirectional DShot class"});
    v.field("quantum", quantum, {closed(0.0, 100.0), "rad/s", "bidirectional DShot (100 eRPM, 7 pole pairs)"});
    v.field("sigma", sigma, {nonNegative(), "rad/s", "assumption"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Error-state Kalman filter and the inner-loop rate filters.
struct EstimatorParams {
  double gyro_noise = 2.4435e-4;         // rad/s/sqrt(Hz), process noise the filter assumes
  double accel_noise = 1.7168e-3;        // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 1.9393e-5;     // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 3.0e-3;       // m/s^3/sqrt(Hz)
  double init_position_sigma = 0.05;     // m, initial 1 sigma about the first estimate
  double init_velocity_sigma = 0.05;     // m/s
  double init_attitude_sigma = 0.02;     // rad (roll, pitch, yaw)
  double init_gyro_bias_sigma = 0.0087;  // rad/s
  double init_accel_bias_sigma = 0.1;    // m/s^2
  int covariance_decimation = 4;         // IMU samples per covariance propagation (1: every sample)
  bool delay_compensation = true;        // fuse delayed samples at their measurement time (false: as current)
  double rate_lpf_cutoff = 90.0;         // Hz, 2nd-order Butterworth low-pass of the body rates; 0: off
  bool rate_notch = false;               // dynamic notches at the rotor and saw lines (from the ESC readings)
  double notch_bandwidth = 20.0;         // Hz, -3 dB width of each notch
  double notch_min_frequency = 20.0;     // Hz, lines below this are not notched

  template <class V>
  void visit(V& v) {
    v.field("gyro_noise", gyro_noise, {positive(), "rad/s/sqrt(Hz)", "default (= imu)"});
    v.field("accel_noise", accel_noise, {positive(), "m/s^2/sqrt(Hz)", "default (= imu)"});
    v.field("gyro_bias_walk", gyro_bias_walk, {positive(), "rad/s^2/sqrt(Hz)", "default (= imu)"});
    v.field("accel_bias_walk", accel_bias_walk, {positive(), "m/s^3/sqrt(Hz)", "default (= imu)"});
    v.field("init_position_sigma", init_position_sigma, {positive(), "m", "default"});
    v.field("init_velocity_sigma", init_velocity_sigma, {positive(), "m/s", "default"});
    v.field("init_attitude_sigma", init_attitude_sigma, {open(0.0, 1.0), "rad", "default"});
    v.field("init_gyro_bias_sigma", init_gyro_bias_sigma, {positive(), "rad/s", "default (= imu bound)"});
    v.field("init_accel_bias_sigma", init_accel_bias_sigma, {positive(), "m/s^2", "default (= imu bound)"});
    v.field("covariance_decimation", covariance_decimation, {closed(1, 20), "-", "default (PX4 EKF2: 10 ms at 1 kHz)"});
    v.field("delay_compensation", delay_compensation, {});
    v.field("rate_lpf_cutoff", rate_lpf_cutoff, {closed(0.0, 1000.0), "Hz", "PX4 / Betaflight class"});
    v.field("rate_notch", rate_notch, {});
    v.field("notch_bandwidth", notch_bandwidth, {closed(1.0, 200.0), "Hz", "PX4 / Betaflight class"});
    v.field("notch_min_frequency", notch_min_frequency, {closed(1.0, 500.0), "Hz", "default"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Names of the sensor profiles: "ideal" (the estimate is the truth), "rtk" (IMU, RTK-GNSS,
/// heading, ESC), "mocap" (IMU, motion capture, ESC).
enum class SensingProfile { Ideal, Rtk, Mocap };
/// False when `name` is not a profile.
bool parseSensingProfile(const std::string& name, SensingProfile& out);

struct SensingParams {
  std::string profile = "ideal";
  ImuParams imu{};
  GnssParams gnss{};
  HeadingParams heading{};
  MocapParams mocap{};
  EscParams esc{};
  EstimatorParams estimator{};

  SensingProfile profileKind() const;

  template <class V>
  void visit(V& v) {
    v.field("profile", profile, {finite(), "", "ideal | rtk | mocap"});
    v.group("imu", imu);
    v.group("gnss", gnss);
    v.group("heading", heading);
    v.group("mocap", mocap);
    v.group("esc", esc);
    v.group("estimator", estimator);
  }
  void check(ProblemList& p, const std::string& prefix) const;
};

}  // namespace amfce
