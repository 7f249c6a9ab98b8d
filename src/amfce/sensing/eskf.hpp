// Error-state extended Kalman filter (ESKF) of position, velocity, attitude and the IMU biases,
// driven by the IMU, corrected by delayed GNSS position/velocity, heading and motion-capture
// pose (docs/sensing.md, "Estimator").
//
// Nominal state: p_EB_E, v_EB_E, q_EB, gyro bias b_g (rad/s), accelerometer bias b_a (m/s^2).
// Error state (15): dx = [dp, dv, dtheta, db_g, db_a], attitude error local to B:
// q_true = q_nom (x) Exp(dtheta), R_true = R_nom (I + [dtheta]x).
//
// Covariance: propagated over the accumulated IMU intervals every
// estimator.covariance_decimation samples (and before every fusion), as flight filters run their
// covariance slower than the IMU; the nominal state follows every sample.
//
// Delayed measurements: every call stores the IMU sample and the predicted state and covariance
// in a ring (kHistory entries). A measurement taken at t_meas is attached to the entry of that
// time; the filter then restarts from that entry and re-propagates to now, fusing every attached
// measurement (new and already fused ones) at its own time. The result equals a filter that
// had each measurement at its measurement time, whatever the arrival order.
#pragma once

#include <array>
#include <memory>

#include "amfce/core/math.hpp"
#include "amfce/model/sensing_params.hpp"
#include "amfce/model/state.hpp"
#include "amfce/sensing/sensors.hpp"

namespace amfce {

inline constexpr int kEskfStates = 15;
using Vec15 = Vec<kEskfStates>;
using Mat15 = Mat<kEskfStates, kEskfStates>;

struct NominalState {
  Vec3 p_E = Vec3::Zero();    // m
  Vec3 v_E = Vec3::Zero();    // m/s
  Quat q_EB = Quat::Identity();
  Vec3 b_g = Vec3::Zero();    // rad/s
  Vec3 b_a = Vec3::Zero();    // m/s^2
};

/// Initial estimate and its 1-sigma uncertainty (from EstimatorParams).
struct EskfInit {
  double t = 0.0;
  RigidBodyState body{};
  Vec3 gyro_bias = Vec3::Zero();
  Vec3 accel_bias = Vec3::Zero();
  double gravity = 9.81;  // m/s^2, g_E = (0, 0, +gravity)
};

/// Filter output at the time of the last IMU sample.
struct EskfOutput {
  double t = 0.0;
  NominalState x{};
  Vec3 omega_B = Vec3::Zero();   // rad/s, gyro minus the estimated bias (unfiltered)
  Vec15 P_diag = Vec15::Zero();  // covariance diagonal, units of the error state squared
  long fused_gnss = 0, fused_heading = 0, fused_mocap = 0, dropped = 0;  // measurement counters
};

class Eskf {
 public:
  static constexpr int kHistory = 128;  // IMU periods kept for delayed fusion (128 ms at 1 kHz)

  Eskf();
  /// Sensor parameters give the measurement noise and the antenna lever arm; `est` the process
  /// noise, the initial covariance and the delay handling.
  void reset(const SensingParams& p, const EskfInit& init);
  /// Predicts with frame.imu, then fuses the frame's GNSS, heading and mocap samples.
  const EskfOutput& update(const SensorFrame& frame);
  const EskfOutput& output() const { return out_; }
  const Mat15& covariance() const { return P_; }
  const NominalState& state() const { return x_; }

 private:
  struct Pending {
    bool gnss = false, heading = false, mocap = false;
    GnssSample g{};
    HeadingSample h{};
    MocapSample m{};
  };
  /// IMU intervals whose covariance propagation is pending (done every
  /// estimator.covariance_decimation samples, and before every fusion).
  struct CovAcc {
    double dt = 0.0;            // s
    Vec3 w_dt = Vec3::Zero();   // rad, integral of the bias-corrected rate
    Vec3 f_dt = Vec3::Zero();   // m/s, integral of the bias-corrected specific force
    int n = 0;                  // samples
  };
  struct Entry {
    double t = 0.0;
    ImuSample imu{};
    NominalState x{};  // after the prediction to t, before the fusions at t
    Mat15 P = Mat15::Zero();
    CovAcc acc{};      // P is at t - acc.dt
    Pending meas{};
  };
  using Ring = std::array<Entry, kHistory>;

  void predict(const ImuSample& imu_prev, const ImuSample& imu);
  void propagateCovariance();
  void fuseAt(const Entry& e);
  void fuseScalar(const Vec15& h, double innovation, double variance, Vec15& dx);
  void fuseUnit(int i, double innovation, double variance, Vec15& dx);  // h = e_i
  void inject(const Vec15& dx);
  /// Ring index of the entry nearest t_meas, or -1 when it is older than the history.
  int findEntry(double t_meas) const;
  Entry& entry(int age) { return (*ring_)[static_cast<std::size_t>((head_ - age + kHistory) % kHistory)]; }

  SensingParams p_{};
  std::unique_ptr<Ring> ring_;
  int head_ = 0;    // index of the newest entry
  int filled_ = 0;  // entries in use
  NominalState x_{};
  Mat15 P_ = Mat15::Zero();
  double gravity_ = 9.81;         // m/s^2
  Vec15 q_diag_ = Vec15::Zero();  // process noise densities squared, per error state
  CovAcc acc_{};
  int decimation_ = 1;
  ImuSample imu_last_{};
  EskfOutput out_{};
};

}  // namespace amfce
