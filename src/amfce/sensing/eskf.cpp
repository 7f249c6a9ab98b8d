#include "amfce/sensing/eskf.hpp"

#include <algorithm>
#include <cmath>

#include "amfce/sensing/rotation.hpp"

namespace amfce {

namespace {

constexpr double kMinVariance = 1e-12;  // floor of a measurement variance (a noiseless sensor)

/// Log of a unit quaternion: the rotation vector theta with q = Exp(theta).
Vec3 quatLog(Quat q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return (2.0 * std::atan2(s, q.w()) / s) * v;
}

}  // namespace

Eskf::Eskf() : ring_(std::make_unique<Ring>()) {}

void Eskf::reset(const SensingParams& p, const EskfInit& init) {
  p_ = p;
  gravity_ = init.gravity;
  const EstimatorParams& e = p.estimator;
  x_.p_E = init.body.p_EB_E;
  x_.v_E = init.body.v_EB_E;
  x_.q_EB = init.body.q_EB.normalized();
  x_.b_g = init.gyro_bias;
  x_.b_a = init.accel_bias;
  P_.setZero();
  const double s[5] = {e.init_position_sigma, e.init_velocity_sigma, e.init_attitude_sigma, e.init_gyro_bias_sigma,
                       e.init_accel_bias_sigma};
  const double q[5] = {0.0, e.accel_noise, e.gyro_noise, e.gyro_bias_walk, e.accel_bias_walk};
  for (int b = 0; b < 5; ++b) {
    for (int i = 0; i < 3; ++i) {
      P_(3 * b + i, 3 * b + i) = s[b] * s[b];
      q_diag_[3 * b + i] = q[b] * q[b];
    }
  }
  decimation_ = e.covariance_decimation;
  acc_ = CovAcc{};
  imu_last_ = ImuSample{};
  imu_last_.t = init.t;  // dt = 0 marks "no previous sample"
  head_ = 0;
  filled_ = 1;
  Entry& first = entry(0);
  first.t = init.t;
  first.imu = imu_last_;
  first.x = x_;
  first.P = P_;
  first.acc = acc_;
  first.meas = Pending{};
  out_ = EskfOutput{};
  out_.t = init.t;
  out_.x = x_;
  out_.omega_B = init.body.omega_B;
  out_.P_diag = P_.diagonal();
}

void Eskf::predict(const ImuSample& prev, const ImuSample& cur) {
  const double dt = cur.dt;
  if (!(dt > 0.0)) return;
  // Trapezoidal IMU average over the interval (the previous sample is missing after reset).
  const bool have_prev = prev.dt > 0.0;
  const Vec3 w = (have_prev ? 0.5 * (prev.gyro_B + cur.gyro_B) : cur.gyro_B) - x_.b_g;
  const Vec3 f = (have_prev ? 0.5 * (prev.accel_B + cur.accel_B) : cur.accel_B) - x_.b_a;
  const Mat3 R = x_.q_EB.toRotationMatrix();
  const Vec3 g_E(0.0, 0.0, gravity_);
  const Mat3 R_mid = R + R * skew(0.5 * dt * w);  // attitude at mid-interval, first order
  const Vec3 a_E = R_mid * f + g_E;
  x_.p_E += dt * x_.v_E + (0.5 * dt * dt) * a_E;
  x_.v_E += dt * a_E;
  x_.q_EB = (x_.q_EB * quatExp(dt * w)).normalized();
  acc_.dt += dt;
  acc_.w_dt += dt * w;
  acc_.f_dt += dt * f;
  if (++acc_.n >= decimation_) propagateCovariance();
}

void Eskf::propagateCovariance() {
  if (!(acc_.dt > 0.0)) return;
  // Over the pending interval: mean rate and specific force, the attitude at its end.
  const double dt = acc_.dt;
  const Vec3 w = acc_.w_dt / dt, f = acc_.f_dt / dt;
  const Mat3 R = x_.q_EB.toRotationMatrix();
  acc_ = CovAcc{};
  // P <- F P F^T + Q dt, with F = I + A dt written out by 3x3 blocks (error order p, v, th, bg, ba):
  //   dp' = dv;  dv' = -R [f]x dth - R dba;  dth' = -[w]x dth - dbg;  dbg' = 0;  dba' = 0.
  // M = F P is needed only in the rows p, v, th; P' = M F^T only in the upper block triangle
  // (the rest is its transpose): 18 3x3 products instead of two dense 15x15 ones.
  const Mat3 S = skew(dt * w);
  const Mat3 Phi = Mat3::Identity() - S + 0.5 * S * S;  // Exp(-w dt), third-order error
  const Mat3 PhiT = Phi.transpose();
  const Mat3 Fx = skew(f);
  const Mat3 Rt = R.transpose();
  auto blk = [this](int i, int j) { return P_.template block<3, 3>(3 * i, 3 * j); };
  std::array<Mat3, 5> M0, M1, M2;
  for (int j = 0; j < 5; ++j) M0[j] = blk(0, j) + dt * blk(1, j);
  for (int j = 1; j < 5; ++j) M1[j] = blk(1, j) - dt * (R * (Fx * blk(2, j) + blk(4, j)));
  for (int j = 2; j < 5; ++j) M2[j] = Phi * blk(2, j) - dt * blk(3, j);
  const Mat3 N00 = M0[0] + dt * M0[1];
  const Mat3 N01 = M0[1] - dt * ((M0[4] - M0[2] * Fx) * Rt);
  const Mat3 N02 = M0[2] * PhiT - dt * M0[3];
  const Mat3 N11 = M1[1] - dt * ((M1[4] - M1[2] * Fx) * Rt);
  const Mat3 N12 = M1[2] * PhiT - dt * M1[3];
  const Mat3 N22 = M2[2] * PhiT - dt * M2[3];
  auto put = [this](int i, int j, const Mat3& X) {
    P_.template block<3, 3>(3 * i, 3 * j) = X;
    P_.template block<3, 3>(3 * j, 3 * i) = X.transpose();
  };
  put(0, 0, 0.5 * (N00 + N00.transpose()));
  put(0, 1, N01);
  put(0, 2, N02);
  put(0, 3, M0[3]);
  put(0, 4, M0[4]);
  put(1, 1, 0.5 * (N11 + N11.transpose()));
  put(1, 2, N12);
  put(1, 3, M1[3]);
  put(1, 4, M1[4]);
  put(2, 2, 0.5 * (N22 + N22.transpose()));
  put(2, 3, M2[3]);
  put(2, 4, M2[4]);
  // Rows and columns b_g, b_a: unchanged but for the process noise.
  P_.diagonal() += dt * q_diag_;
}

void Eskf::fuseScalar(const Vec15& h, double innovation, double variance, Vec15& dx) {
  const Vec15 ph = P_ * h;
  const double s = h.dot(ph) + std::max(variance, kMinVariance);
  const Vec15 K = ph / s;
  dx += K * (innovation - h.dot(dx));
  P_.noalias() -= K * ph.transpose();
}

void Eskf::fuseUnit(int i, double innovation, double variance, Vec15& dx) {
  // h = e_i: P h is column i.
  const Vec15 ph = P_.col(i);
  const double s = ph[i] + std::max(variance, kMinVariance);
  const Vec15 K = ph / s;
  dx += K * (innovation - dx[i]);
  P_.noalias() -= K * ph.transpose();
}

void Eskf::inject(const Vec15& dx) {
  x_.p_E += dx.segment<3>(0);
  x_.v_E += dx.segment<3>(3);
  x_.q_EB = (x_.q_EB * quatExp(dx.segment<3>(6))).normalized();
  x_.b_g += dx.segment<3>(9);
  x_.b_a += dx.segment<3>(12);
  P_ = 0.5 * (P_ + P_.transpose());
}

void Eskf::fuseAt(const Entry& e) {
  const Pending& m = e.meas;
  if (!m.gnss && !m.heading && !m.mocap) return;
  propagateCovariance();
  const Mat3 R = x_.q_EB.toRotationMatrix();
  Vec15 dx = Vec15::Zero();
  Vec15 h;
  if (m.gnss) {
    const GnssParams& g = p_.gnss;
    const Vec3& l = g.lever_arm_B;
    const Vec3 w = e.imu.gyro_B - x_.b_g;
    const Vec3 wl = w.cross(l);
    const Vec3 p_pred = x_.p_E + R * l;
    const Vec3 v_pred = x_.v_E + R * wl;
    const Mat3 Hp_th = -R * skew(l);
    const Mat3 Hv_th = -R * skew(wl);
    const Mat3 Hv_bg = R * skew(l);
    const double sh = g.horizontalSigma();
    const double var_p[3] = {sh * sh, sh * sh, g.vertical_sigma * g.vertical_sigma};
    const bool at_com = l.isZero(0.0);
    for (int i = 0; i < 3; ++i) {
      if (at_com) {
        fuseUnit(i, m.g.p_E[i] - p_pred[i], var_p[i], dx);
        continue;
      }
      h.setZero();
      h[i] = 1.0;
      h.segment<3>(6) = Hp_th.row(i).transpose();
      fuseScalar(h, m.g.p_E[i] - p_pred[i], var_p[i], dx);
    }
    for (int i = 0; i < 3; ++i) {
      h.setZero();
      h[3 + i] = 1.0;
      h.segment<3>(6) = Hv_th.row(i).transpose();
      h.segment<3>(9) = Hv_bg.row(i).transpose();
      fuseScalar(h, m.g.v_E[i] - v_pred[i], g.velocity_sigma * g.velocity_sigma, dx);
    }
  }
  if (m.heading) {
    // psi = atan2(R10, R00); with R = R_nom (I + [dth]x): dR00 = R01 dth_z - R02 dth_y,
    // dR10 = R11 dth_z - R12 dth_y.
    const double n = R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0);
    if (n > 1e-6) {  // heading undefined near +-90 deg pitch
      h.setZero();
      h[7] = (R(1, 0) * R(0, 2) - R(0, 0) * R(1, 2)) / n;
      h[8] = (R(0, 0) * R(1, 1) - R(1, 0) * R(0, 1)) / n;
      const double psi = std::atan2(R(1, 0), R(0, 0));
      fuseScalar(h, wrapAngle(m.h.psi - psi), p_.heading.sigma * p_.heading.sigma, dx);
    }
  }
  if (m.mocap) {
    const MocapParams& c = p_.mocap;
    for (int i = 0; i < 3; ++i) fuseUnit(i, m.m.p_E[i] - x_.p_E[i], c.position_sigma * c.position_sigma, dx);
    const Vec3 r = quatLog(x_.q_EB.conjugate() * m.m.q_EB);  // residual in the local error
    for (int i = 0; i < 3; ++i) fuseUnit(6 + i, r[i], c.attitude_sigma * c.attitude_sigma, dx);
  }
  inject(dx);
}

int Eskf::findEntry(double t_meas) const {
  auto at = [&](int age) -> const Entry& {
    return (*ring_)[static_cast<std::size_t>((head_ - age + kHistory) % kHistory)];
  };
  for (int age = 0; age < filled_; ++age) {
    const double t = at(age).t;
    if (t <= t_meas + 1e-9) {
      // Between entries: take the nearer one.
      if (age > 0 && at(age - 1).t - t_meas < t_meas - t) return age - 1;
      const double period = at(age).imu.dt > 0.0 ? at(age).imu.dt : 1e-3;
      if (age == filled_ - 1 && t_meas < t - 0.5 * period) return -1;
      return age;
    }
  }
  return -1;  // older than the history
}

const EskfOutput& Eskf::update(const SensorFrame& frame) {
  const ImuSample& imu = frame.imu;
  if (imu.dt > 0.0 && imu.t > entry(0).t) {
    predict(imu_last_, imu);
    imu_last_ = imu;
    head_ = (head_ + 1) % kHistory;
    filled_ = std::min(filled_ + 1, kHistory);
    Entry& e = entry(0);
    e.t = imu.t;
    e.imu = imu;
    e.x = x_;
    e.P = P_;
    e.acc = acc_;
    e.meas = Pending{};
  }
  // Attach this frame's measurements to the entries of their measurement times.
  const bool comp = p_.estimator.delay_compensation;
  int oldest = -1;
  auto attach = [&](double t_meas) -> Pending* {
    const int age = comp ? findEntry(t_meas) : 0;
    if (age < 0) {
      ++out_.dropped;
      return nullptr;
    }
    oldest = std::max(oldest, age);
    return &entry(age).meas;
  };
  if (frame.has_gnss) {
    if (Pending* m = attach(frame.gnss.t_meas)) {
      m->gnss = true;
      m->g = frame.gnss;
      ++out_.fused_gnss;
    }
  }
  if (frame.has_heading) {
    if (Pending* m = attach(frame.heading.t_meas)) {
      m->heading = true;
      m->h = frame.heading;
      ++out_.fused_heading;
    }
  }
  if (frame.has_mocap) {
    if (Pending* m = attach(frame.mocap.t_meas)) {
      m->mocap = true;
      m->m = frame.mocap;
      ++out_.fused_mocap;
    }
  }
  if (oldest >= 0) {
    // Restart at the oldest touched entry and re-propagate to now, fusing at each entry.
    const Entry& start = entry(oldest);
    x_ = start.x;
    P_ = start.P;
    acc_ = start.acc;
    fuseAt(start);
    for (int age = oldest - 1; age >= 0; --age) {
      Entry& e = entry(age);
      predict(entry(age + 1).imu, e.imu);
      e.x = x_;
      e.P = P_;
      e.acc = acc_;
      fuseAt(e);
    }
  }
  out_.t = entry(0).t;
  out_.x = x_;
  out_.omega_B = imu_last_.gyro_B - x_.b_g;
  out_.P_diag = P_.diagonal();
  return out_;
}

}  // namespace amfce
