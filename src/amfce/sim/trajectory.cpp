#include "amfce/sim/trajectory.hpp"

namespace amfce {

Quintic::Quintic(const Pva& s, const Pva& e, double T) : T_(T), end_(e) {
  if (!(T > 0.0)) {
    c_[0] = e.p;
    T_ = 0.0;
    return;
  }
  // Coefficients of p(t) = sum c_i t^i meeting position, velocity, acceleration at both ends.
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const double dp = e.p - s.p - s.v * T - 0.5 * s.a * T2;
  const double dv = e.v - s.v - s.a * T;
  const double da = e.a - s.a;
  c_[0] = s.p;
  c_[1] = s.v;
  c_[2] = 0.5 * s.a;
  c_[3] = (10.0 * dp - 4.0 * dv * T + 0.5 * da * T2) / T3;
  c_[4] = (-15.0 * dp + 7.0 * dv * T - da * T2) / T4;
  c_[5] = (6.0 * dp - 3.0 * dv * T + 0.5 * da * T2) / T5;
}

Pva Quintic::at(double t) const {
  if (T_ <= 0.0) return {c_[0], 0.0, 0.0};
  if (t >= T_) {
    // Past the end, continue with the end velocity (zero in every mission segment).
    return {end_.p + end_.v * (t - T_), end_.v, 0.0};
  }
  if (t < 0.0) t = 0.0;
  const double p = c_[0] + t * (c_[1] + t * (c_[2] + t * (c_[3] + t * (c_[4] + t * c_[5]))));
  const double v = c_[1] + t * (2.0 * c_[2] + t * (3.0 * c_[3] + t * (4.0 * c_[4] + t * 5.0 * c_[5])));
  const double a = 2.0 * c_[2] + t * (6.0 * c_[3] + t * (12.0 * c_[4] + t * 20.0 * c_[5]));
  return {p, v, a};
}

PoseQuintic::PoseQuintic(double t_start, const Vec3& p0, const Vec3& v0, const Vec3& a0, double psi0,
                         double psi_dot0, const Vec3& p1, double psi1, double T)
    : x({p0.x(), v0.x(), a0.x()}, {p1.x(), 0, 0}, T),
      y({p0.y(), v0.y(), a0.y()}, {p1.y(), 0, 0}, T),
      z({p0.z(), v0.z(), a0.z()}, {p1.z(), 0, 0}, T),
      psi({psi0, psi_dot0, 0.0}, {psi0 + wrapAngle(psi1 - psi0), 0, 0}, T),
      t0(t_start) {}

}  // namespace amfce
