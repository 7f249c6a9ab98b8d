// Sensor models between the plant and the state estimator (docs/sensing.md).
//
// Every sensor owns an xoshiro256++ engine (NoiseSource, ziggurat normals) seeded at reset, so a (seed, truth sequence) pair gives
// the same samples on every run. Sampling allocates nothing: delayed samples wait in fixed-size
// rings. Each sample carries its measurement time (the truth it was taken from) and the time it
// becomes available to the estimator (measurement time + latency, on the caller's time grid).
#pragma once

#include <array>
#include <cstdint>

#include "amfce/core/math.hpp"
#include "amfce/model/airframe.hpp"
#include "amfce/model/sensing_params.hpp"
#include "amfce/model/state.hpp"
#include "amfce/sensing/gauss.hpp"

namespace amfce {

/// What the sensors see at time t (the plant's true state, SI units).
struct SensorTruth {
  double t = 0.0;                        // s
  RigidBodyState body{};                 // true rigid-body state
  Vec3 specific_force_B = Vec3::Zero();  // m/s^2, R_EB^T (a_E - g_E), g_E = (0, 0, +g) (NED)
  RotorVec w = RotorVec::Zero();         // rad/s, rotor speeds 1..6
  double saw_speed = 0.0;                // rad/s, blade speed
};

struct ImuSample {
  double t = 0.0;                // s, sample time
  double dt = 0.0;               // s, time since the previous sample
  Vec3 gyro_B = Vec3::Zero();    // rad/s, measured omega_B
  Vec3 accel_B = Vec3::Zero();   // m/s^2, measured specific force in B
};

struct GnssSample {
  double t_meas = 0.0, t_avail = 0.0;  // s
  Vec3 p_E = Vec3::Zero();             // m, antenna position in E
  Vec3 v_E = Vec3::Zero();             // m/s, antenna velocity in E
};

struct HeadingSample {
  double t_meas = 0.0, t_avail = 0.0;  // s
  double psi = 0.0;                    // rad, yaw of R_EB, wrapped to (-pi, pi]
};

struct MocapSample {
  double t_meas = 0.0, t_avail = 0.0;  // s
  Vec3 p_E = Vec3::Zero();             // m, CoM position in E
  Quat q_EB = Quat::Identity();        // measured attitude
};

struct EscSample {
  double t_meas = 0.0, t_avail = 0.0;  // s
  RotorVec w = RotorVec::Zero();       // rad/s, rotor speed readings
  double saw_speed = 0.0;              // rad/s
};

/// One call's worth of sensor output: the IMU sample, and each other sensor's sample when one
/// became available at this call (its flag set).
struct SensorFrame {
  double t = 0.0;
  ImuSample imu{};
  bool has_gnss = false, has_heading = false, has_mocap = false, has_esc = false;
  GnssSample gnss{};
  HeadingSample heading{};
  MocapSample mocap{};
  EscSample esc{};
};

namespace sensing_detail {

/// A fixed-capacity FIFO of samples waiting for their availability time.
template <class S, int N>
class DelayLine {
 public:
  void clear() { head_ = count_ = 0; }
  /// False (the sample is dropped) when full; the parameter rules keep rate * latency below N.
  bool push(const S& s) {
    if (count_ == N) return false;
    buf_[static_cast<std::size_t>((head_ + count_) % N)] = s;
    ++count_;
    return true;
  }
  /// The newest sample available at t (older available ones are skipped); false if none.
  bool pop(double t, S& out) {
    bool got = false;
    while (count_ > 0 && buf_[static_cast<std::size_t>(head_)].t_avail <= t + 1e-9) {
      out = buf_[static_cast<std::size_t>(head_)];
      head_ = (head_ + 1) % N;
      --count_;
      got = true;
    }
    return got;
  }

 private:
  std::array<S, N> buf_{};
  int head_ = 0, count_ = 0;
};

inline constexpr int kDelaySlots = 64;

/// Periodic trigger on the caller's time grid: fires at the first call at or after each
/// multiple of the period (never more than once per call).
class Schedule {
 public:
  void reset(double t0, double rate) {
    period_ = 1.0 / rate;
    next_ = t0 + period_;
  }
  bool due(double t) {
    if (t + 1e-9 < next_) return false;
    next_ += period_;
    if (next_ <= t) next_ = t + period_;  // the caller stepped slower than the sensor's rate
    return true;
  }

 private:
  double period_ = 1.0, next_ = 0.0;
};

}  // namespace sensing_detail

/// 6-axis MEMS IMU: white noise (density / sqrt(dt)), bias random walk (stepped every 10
/// samples), turn-on bias uniform in +-bound per axis, optional 1P vibration lines of the rotors
/// and the saw.
class Imu {
 public:
  void reset(const ImuParams& p, std::uint64_t seed, double t0);
  const ImuSample& sample(const SensorTruth& truth);
  const Vec3& gyroBias() const { return b_g_; }   // rad/s, the true bias now
  const Vec3& accelBias() const { return b_a_; }  // m/s^2

 private:
  ImuParams p_{};
  NoiseSource noise_{};
  Vec3 b_g_ = Vec3::Zero(), b_a_ = Vec3::Zero();
  static constexpr int kBiasWalkSamples = 10;
  double t_prev_ = 0.0, dt_last_ = 1e-3;
  double walk_dt_ = 0.0;  // s, time since the last bias step
  int walk_n_ = 0;
  std::array<double, kRotors + 1> vib_phase_{};  // rad, rotation angle of each rotor and the saw
  ImuSample s_{};
  Vec3 gauss();
};

/// RTK-GNSS receiver: antenna position and velocity in E, white noise, fixed latency.
class Gnss {
 public:
  void reset(const GnssParams& p, std::uint64_t seed, double t0);
  /// Takes a measurement when one is due; true (and `out` set) when a sample becomes available.
  bool sample(const SensorTruth& truth, GnssSample& out);

 private:
  GnssParams p_{};
  NoiseSource noise_{};
  sensing_detail::Schedule sched_{};
  sensing_detail::DelayLine<GnssSample, sensing_detail::kDelaySlots> line_{};
};

class HeadingSensor {
 public:
  void reset(const HeadingParams& p, std::uint64_t seed, double t0);
  bool sample(const SensorTruth& truth, HeadingSample& out);

 private:
  HeadingParams p_{};
  NoiseSource noise_{};
  sensing_detail::Schedule sched_{};
  sensing_detail::DelayLine<HeadingSample, sensing_detail::kDelaySlots> line_{};
};

class Mocap {
 public:
  void reset(const MocapParams& p, std::uint64_t seed, double t0);
  bool sample(const SensorTruth& truth, MocapSample& out);

 private:
  MocapParams p_{};
  NoiseSource noise_{};
  sensing_detail::Schedule sched_{};
  sensing_detail::DelayLine<MocapSample, sensing_detail::kDelaySlots> line_{};
};

/// ESC telemetry: rotor and saw speeds with white noise, quantised to `quantum`.
class EscTelemetry {
 public:
  void reset(const EscParams& p, std::uint64_t seed, double t0);
  bool sample(const SensorTruth& truth, EscSample& out);

 private:
  EscParams p_{};
  NoiseSource noise_{};
  sensing_detail::Schedule sched_{};
  sensing_detail::DelayLine<EscSample, sensing_detail::kDelaySlots> line_{};
  double read(double w);
};

/// The sensors of a profile: IMU every call; GNSS + heading (rtk) or motion capture (mocap);
/// ESC telemetry in both. The ideal profile has no sensors (frames carry only the time).
class SensorSuite {
 public:
  void reset(const SensingParams& p, std::uint64_t seed, const SensorTruth& truth);
  const SensorFrame& sample(const SensorTruth& truth);
  const SensorFrame& frame() const { return f_; }
  const Imu& imu() const { return imu_; }
  SensingProfile profile() const { return profile_; }

 private:
  SensingProfile profile_ = SensingProfile::Ideal;
  Imu imu_{};
  Gnss gnss_{};
  HeadingSensor heading_{};
  Mocap mocap_{};
  EscTelemetry esc_{};
  SensorFrame f_{};
};

}  // namespace amfce
