#include "amfce/sensing/sensors.hpp"

#include <cmath>

#include "amfce/sensing/rotation.hpp"

namespace amfce {

namespace {

/// Splits one seed into independent per-sensor streams (splitmix64 of seed + stream index).
std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Vec3 gauss3(NoiseSource& n) {
  const double a = n.normal(), b = n.normal(), c = n.normal();
  return Vec3(a, b, c);
}

}  // namespace

// --- IMU ---------------------------------------------------------------------------------------

Vec3 Imu::gauss() { return gauss3(noise_); }

void Imu::reset(const ImuParams& p, std::uint64_t seed, double t0) {
  p_ = p;
  noise_.seed(seed);
  for (int i = 0; i < 3; ++i) b_g_[i] = p.gyro_turn_on_bias * noise_.symmetric();
  for (int i = 0; i < 3; ++i) b_a_[i] = p.accel_turn_on_bias * noise_.symmetric();
  t_prev_ = t0;
  dt_last_ = 1e-3;
  walk_dt_ = 0.0;
  walk_n_ = 0;
  for (double& ph : vib_phase_) ph = kPi * noise_.symmetric();  // each line starts at a random angle
  s_ = ImuSample{};
  s_.t = t0;
}

const ImuSample& Imu::sample(const SensorTruth& truth) {
  double dt = truth.t - t_prev_;
  if (!(dt > 1e-9)) dt = dt_last_;  // repeated time: the noise keeps the last period's level
  dt_last_ = dt;
  t_prev_ = truth.t;
  const double sq = std::sqrt(dt);
  // The biases walk in steps of kBiasWalkSamples samples (10 ms at 1 kHz: the same statistics at
  // those times as a walk at every sample, a tenth of the Gaussian draws), then the sample reads them.
  walk_dt_ += dt;
  if (++walk_n_ >= kBiasWalkSamples) {
    const double sw = std::sqrt(walk_dt_);
    b_g_ += p_.gyro_bias_walk * sw * gauss();
    b_a_ += p_.accel_bias_walk * sw * gauss();
    walk_dt_ = 0.0;
    walk_n_ = 0;
  }
  s_.t = truth.t;
  s_.dt = dt;
  s_.gyro_B = truth.body.omega_B + b_g_ + (p_.gyro_noise_density / sq) * gauss();
  s_.accel_B = truth.specific_force_B + b_a_ + (p_.accel_noise_density / sq) * gauss();
  const bool rotor_vib = p_.vibration_rotor_accel > 0.0 || p_.vibration_rotor_gyro > 0.0;
  const bool saw_vib = p_.vibration_saw_accel > 0.0 || p_.vibration_saw_gyro > 0.0;
  if (rotor_vib || saw_vib) {
    // 1P lines: a vector of fixed amplitude turning with each part in its rotor plane (main
    // rotors and saw spin about Z_B: X-Y plane; the ducts spin about X_B: Y-Z plane).
    for (int k = 0; k <= kRotors; ++k) {
      const double w = k < kRotors ? truth.w[k] : truth.saw_speed;
      double& ph = vib_phase_[static_cast<std::size_t>(k)];
      ph = std::fmod(ph + w * dt, 2.0 * kPi);
      const double c = std::cos(ph), s = std::sin(ph);
      const Vec3 dir = (k >= kMainRotors && k < kRotors) ? Vec3(0.0, c, s) : Vec3(c, s, 0.0);
      const double rel = w / (k < kRotors ? p_.vibration_rotor_speed : p_.vibration_saw_speed);
      const double scale = rel * rel;  // imbalance force ~ w^2
      const double aa = scale * (k < kRotors ? p_.vibration_rotor_accel : p_.vibration_saw_accel);
      const double ag = scale * (k < kRotors ? p_.vibration_rotor_gyro : p_.vibration_saw_gyro);
      s_.accel_B += aa * dir;
      s_.gyro_B += ag * dir;
    }
  }
  return s_;
}

// --- GNSS --------------------------------------------------------------------------------------

void Gnss::reset(const GnssParams& p, std::uint64_t seed, double t0) {
  p_ = p;
  noise_.seed(seed);
  sched_.reset(t0, p.rate);
  line_.clear();
}

bool Gnss::sample(const SensorTruth& truth, GnssSample& out) {
  if (sched_.due(truth.t)) {
    const Mat3 R = truth.body.q_EB.toRotationMatrix();
    const Vec3& l = p_.lever_arm_B;
    GnssSample g;
    g.t_meas = truth.t;
    g.t_avail = truth.t + p_.latency;
    const Vec3 n = gauss3(noise_);
    const double sh = p_.horizontalSigma();
    g.p_E = truth.body.p_EB_E + R * l + Vec3(sh * n.x(), sh * n.y(), p_.vertical_sigma * n.z());
    g.v_E = truth.body.v_EB_E + R * truth.body.omega_B.cross(l) + p_.velocity_sigma * gauss3(noise_);
    line_.push(g);
  }
  return line_.pop(truth.t, out);
}

// --- heading -----------------------------------------------------------------------------------

void HeadingSensor::reset(const HeadingParams& p, std::uint64_t seed, double t0) {
  p_ = p;
  noise_.seed(seed);
  sched_.reset(t0, p.rate);
  line_.clear();
}

bool HeadingSensor::sample(const SensorTruth& truth, HeadingSample& out) {
  if (sched_.due(truth.t)) {
    const Mat3 R = truth.body.q_EB.toRotationMatrix();
    HeadingSample h;
    h.t_meas = truth.t;
    h.t_avail = truth.t + p_.latency;
    h.psi = wrapAngle(std::atan2(R(1, 0), R(0, 0)) + p_.sigma * noise_.normal());
    line_.push(h);
  }
  return line_.pop(truth.t, out);
}

// --- motion capture ----------------------------------------------------------------------------

void Mocap::reset(const MocapParams& p, std::uint64_t seed, double t0) {
  p_ = p;
  noise_.seed(seed);
  sched_.reset(t0, p.rate);
  line_.clear();
}

bool Mocap::sample(const SensorTruth& truth, MocapSample& out) {
  if (sched_.due(truth.t)) {
    MocapSample m;
    m.t_meas = truth.t;
    m.t_avail = truth.t + p_.latency;
    m.p_E = truth.body.p_EB_E + p_.position_sigma * gauss3(noise_);
    m.q_EB = (truth.body.q_EB * quatExp(p_.attitude_sigma * gauss3(noise_))).normalized();
    line_.push(m);
  }
  return line_.pop(truth.t, out);
}

// --- ESC telemetry -----------------------------------------------------------------------------

void EscTelemetry::reset(const EscParams& p, std::uint64_t seed, double t0) {
  p_ = p;
  noise_.seed(seed);
  sched_.reset(t0, p.rate);
  line_.clear();
}

double EscTelemetry::read(double w) {
  double r = w + p_.sigma * noise_.normal();
  if (p_.quantum > 0.0) r = p_.quantum * std::round(r / p_.quantum);
  return r;
}

bool EscTelemetry::sample(const SensorTruth& truth, EscSample& out) {
  if (sched_.due(truth.t)) {
    EscSample e;
    e.t_meas = truth.t;
    e.t_avail = truth.t + p_.latency;
    for (int k = 0; k < kRotors; ++k) e.w[k] = read(truth.w[k]);
    e.saw_speed = read(truth.saw_speed);
    line_.push(e);
  }
  return line_.pop(truth.t, out);
}

// --- suite -------------------------------------------------------------------------------------

void SensorSuite::reset(const SensingParams& p, std::uint64_t seed, const SensorTruth& truth) {
  profile_ = p.profileKind();
  const double t0 = truth.t;
  imu_.reset(p.imu, streamSeed(seed, 0), t0);
  gnss_.reset(p.gnss, streamSeed(seed, 1), t0);
  heading_.reset(p.heading, streamSeed(seed, 2), t0);
  mocap_.reset(p.mocap, streamSeed(seed, 3), t0);
  esc_.reset(p.esc, streamSeed(seed, 4), t0);
  f_ = SensorFrame{};
  f_.t = t0;
}

const SensorFrame& SensorSuite::sample(const SensorTruth& truth) {
  f_.t = truth.t;
  f_.has_gnss = f_.has_heading = f_.has_mocap = f_.has_esc = false;
  if (profile_ == SensingProfile::Ideal) return f_;
  f_.imu = imu_.sample(truth);
  if (profile_ == SensingProfile::Rtk) {
    f_.has_gnss = gnss_.sample(truth, f_.gnss);
    f_.has_heading = heading_.sample(truth, f_.heading);
  } else {
    f_.has_mocap = mocap_.sample(truth, f_.mocap);
  }
  f_.has_esc = esc_.sample(truth, f_.esc);
  return f_;
}

}  // namespace amfce
