// Test support: a state estimate with the error of a navigation filter (EKF) rather than truth
// plus white noise. Position, velocity and attitude errors are first-order Gauss-Markov
// processes (a given standard deviation and correlation time) smoothed by a first-order
// low-pass at `smoothing` (an EKF propagates them through the IMU integration, so they vary
// slowly and have no white component); the body rates carry white gyro noise passed through
// the gyro's first-order low-pass. The levels are
// those an EKF on GNSS/RTK, IMU and barometer delivers to a flight controller: position 1-2 cm,
// velocity 1-3 cm/s, attitude 0.1-0.3 deg, gyro 0.003-0.005 rad/s per 1 kHz sample after an
// ~80 Hz low-pass.
#pragma once

#include <cmath>
#include <random>

#include "amfce/sim/simulation.hpp"

namespace amfce::testing_support {

struct EstimateErrorLevels {
  double position = 0.015;       // m, std per E axis
  double position_tau = 2.0;     // s, correlation time
  double velocity = 0.02;        // m/s, std per E axis
  double velocity_tau = 0.3;     // s
  double attitude = 0.2 / 57.29577951308232;  // rad, std per body axis (small rotation)
  double attitude_tau = 1.0;     // s
  double gyro = 0.005;           // rad/s, std per body axis of the filtered gyro noise (per sample)
  double gyro_cutoff = 2.0 * 3.141592653589793 * 80.0;  // rad/s, gyro low-pass
  double smoothing = 2.0 * 3.141592653589793 * 2.0;     // rad/s, low-pass of the position, velocity, attitude errors
  double dt = 1e-3;              // s, one estimate per control step
  unsigned long seed = 1;
};

class EstimateErrorEstimator final : public StateEstimator {
 public:
  explicit EstimateErrorEstimator(const EstimateErrorLevels& l) : l_(l), rng_(l.seed) {
    ap_ = std::exp(-l.dt / l.position_tau);
    av_ = std::exp(-l.dt / l.velocity_tau);
    aa_ = std::exp(-l.dt / l.attitude_tau);
    ag_ = std::exp(-l.dt * l.gyro_cutoff);
    // Driving noise of each process so that its stationary std is the level asked for.
    // Gauss-Markov (pole 1/tau) through the smoothing low-pass (pole b): the output variance
    // is sigma^2 b / (1/tau + b), so the process is scaled up by the inverse.
    as_ = std::exp(-l.dt * l.smoothing);
    const auto gm = [&](double sigma, double a, double tau) {
      return sigma * std::sqrt((1.0 / tau + l.smoothing) / l.smoothing) * std::sqrt(1.0 - a * a);
    };
    bp_ = gm(l.position, ap_, l.position_tau);
    bv_ = gm(l.velocity, av_, l.velocity_tau);
    ba_ = gm(l.attitude, aa_, l.attitude_tau);
    bg_ = l.gyro * std::sqrt(1.0 - ag_ * ag_);  // output std l.gyro after the low-pass
  }

  void reset(const RigidBodyState& truth) override {
    // Start in the stationary distribution (the filter has converged before take-off).
    for (int k = 0; k < 3; ++k) {
      gp_[k] = l_.position * n_(rng_);
      gv_[k] = l_.velocity * n_(rng_);
      ga_[k] = l_.attitude * n_(rng_);
      ep_[k] = gp_[k], ev_[k] = gv_[k], ea_[k] = ga_[k];
      eg_[k] = l_.gyro * n_(rng_);
    }
    s_ = truth;
  }

  const RigidBodyState& estimate(double, const RigidBodyState& truth) override {
    for (int k = 0; k < 3; ++k) {
      gp_[k] = ap_ * gp_[k] + bp_ * n_(rng_);
      gv_[k] = av_ * gv_[k] + bv_ * n_(rng_);
      ga_[k] = aa_ * ga_[k] + ba_ * n_(rng_);
      ep_[k] = as_ * ep_[k] + (1.0 - as_) * gp_[k];
      ev_[k] = as_ * ev_[k] + (1.0 - as_) * gv_[k];
      ea_[k] = as_ * ea_[k] + (1.0 - as_) * ga_[k];
      eg_[k] = ag_ * eg_[k] + bg_ * n_(rng_);
    }
    s_ = truth;
    s_.p_EB_E += ep_;
    s_.v_EB_E += ev_;
    s_.q_EB = (truth.q_EB * Quat(1.0, 0.5 * ea_.x(), 0.5 * ea_.y(), 0.5 * ea_.z())).normalized();
    s_.omega_B += eg_;
    return s_;
  }

 private:
  EstimateErrorLevels l_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  double ap_, av_, aa_, ag_, as_, bp_, bv_, ba_, bg_;
  Vec3 gp_ = Vec3::Zero(), gv_ = Vec3::Zero(), ga_ = Vec3::Zero();
  Vec3 ep_ = Vec3::Zero(), ev_ = Vec3::Zero(), ea_ = Vec3::Zero(), eg_ = Vec3::Zero();
  RigidBodyState s_{};
};

}  // namespace amfce::testing_support
