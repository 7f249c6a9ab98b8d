#include "amfce/sensing/pipeline.hpp"

namespace amfce {

// --- rate filter -------------------------------------------------------------------------------

void RateFilter::reset(const EstimatorParams& p, double sample_rate, const Vec3& omega0) {
  p_ = p;
  fs_ = sample_rate;
  lpf_.setCoeffs(BiquadCoeffs::lowPass(p.rate_lpf_cutoff, fs_));
  lpf_.reset(omega0);
  notch_on_.fill(false);
  for (auto& n : notch_) {
    n.setCoeffs(BiquadCoeffs{});
    n.reset(omega0);
  }
}

void RateFilter::setLines(const RotorVec& w, double saw_speed) {
  if (!p_.rate_notch) return;
  for (int k = 0; k < kLines; ++k) {
    const double f = aliasedFrequency((k < kRotors ? w[k] : saw_speed) / (2.0 * kPi), fs_);
    const bool on = f >= p_.notch_min_frequency && f + 0.5 * p_.notch_bandwidth < 0.5 * fs_;
    const auto i = static_cast<std::size_t>(k);
    notch_on_[i] = on;
    if (on) notch_[i].setCoeffs(BiquadCoeffs::notch(f, p_.notch_bandwidth, fs_));
  }
}

Vec3 RateFilter::apply(const Vec3& omega) {
  Vec3 x = omega;
  if (p_.rate_notch) {
    for (std::size_t i = 0; i < notch_.size(); ++i) {
      // An idle notch keeps running on the signal so it has no transient when it turns on.
      const Vec3 y = notch_[i].apply(x);
      if (notch_on_[i]) x = y;
    }
  }
  return lpf_.apply(x);
}

// --- pipeline ----------------------------------------------------------------------------------

void SensingPipeline::reset(const SensingParams& p, std::uint64_t seed, const SensorTruth& truth, double gravity) {
  profile_ = p.profileKind();
  est_params_ = p.estimator;
  sensors_.reset(p, seed, truth);
  EskfInit init;
  init.t = truth.t;
  init.body = truth.body;  // the start pose is known (the vehicle stands on its pad)
  init.gravity = gravity;
  eskf_.reset(p, init);
  rates_ready_ = false;
  est_ = EstimatedState{};
  est_.t = truth.t;
  est_.body = truth.body;
  est_.omega_unfiltered_B = truth.body.omega_B;
  est_.specific_force_B = truth.specific_force_B;
  est_.w = truth.w;
  est_.saw_speed = truth.saw_speed;
  est_.esc_time = truth.t;
  if (profile_ != SensingProfile::Ideal) est_.covariance_diagonal = eskf_.output().P_diag;
}

const EstimatedState& SensingPipeline::step(const SensorTruth& truth) {
  if (profile_ == SensingProfile::Ideal) {
    est_.t = truth.t;
    est_.body = truth.body;
    est_.omega_unfiltered_B = truth.body.omega_B;
    est_.specific_force_B = truth.specific_force_B;
    est_.w = truth.w;
    est_.saw_speed = truth.saw_speed;
    est_.esc_time = truth.t;
    return est_;
  }
  const SensorFrame& f = sensors_.sample(truth);
  const EskfOutput& o = eskf_.update(f);
  if (!rates_ready_) {  // the sample rate is known from the first IMU period
    rates_.reset(est_params_, 1.0 / f.imu.dt, o.omega_B);
    rates_.setLines(est_.w, est_.saw_speed);
    rates_ready_ = true;
  }
  if (f.has_esc) {
    est_.w = f.esc.w;
    est_.saw_speed = f.esc.saw_speed;
    est_.esc_time = f.esc.t_meas;
    rates_.setLines(est_.w, est_.saw_speed);
  }
  est_.t = o.t;
  est_.body.p_EB_E = o.x.p_E;
  est_.body.v_EB_E = o.x.v_E;
  est_.body.q_EB = o.x.q_EB;
  est_.omega_unfiltered_B = o.omega_B;
  est_.body.omega_B = rates_.apply(o.omega_B);
  est_.gyro_bias = o.x.b_g;
  est_.accel_bias = o.x.b_a;
  est_.specific_force_B = f.imu.accel_B - o.x.b_a;
  est_.covariance_diagonal = o.P_diag;
  return est_;
}

}  // namespace amfce
