// Core mathematics shared by every layer: fixed-size types, frames, rotations.
//
// Frames (docs/notation.md): E earth, North-East-Down; B body, Forward-Right-Down,
// origin at the centre of mass; K yaw frame (eq 39); C contact frame (Section 2.6).
// R_EB maps a vector expressed in B into E (v_E = R_EB v_B). The paper's eq 1 matrix
// R_E^B is the transpose, R_BE (errata M1).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace amfce {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int R, int C>
using Mat = Eigen::Matrix<double, R, C>;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;

/// Skew-symmetric matrix: skew(a) b = a x b (eq 22).
inline Mat3 skew(const Vec3& a) {
  Mat3 S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

/// sig^p(x) = |x|^p sign(x); safe at x = 0 for every p > 0 (returns 0).
inline double sig(double x, double p) {
  if (x == 0.0) return 0.0;
  return std::copysign(std::pow(std::fabs(x), p), x);
}

inline double sign(double x) { return (x > 0.0) - (x < 0.0); }

inline double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/// Euler angles (roll phi, pitch theta, yaw psi), Z-Y-X convention of eq 1.
struct Euler {
  double phi = 0.0;
  double theta = 0.0;
  double psi = 0.0;
};

/// R_EB from Z-Y-X Euler angles: R_EB = Rz(psi) Ry(theta) Rx(phi) = (eq 1)^T.
inline Mat3 rotationFromEuler(const Euler& e) {
  const double cf = std::cos(e.phi), sf = std::sin(e.phi);
  const double ct = std::cos(e.theta), st = std::sin(e.theta);
  const double cp = std::cos(e.psi), sp = std::sin(e.psi);
  Mat3 R;
  R << ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp,  //
      ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp,   //
      -st, sf * ct, cf * ct;
  return R;
}

inline Quat quaternionFromEuler(const Euler& e) {
  return Quat(Eigen::AngleAxisd(e.psi, Vec3::UnitZ()) * Eigen::AngleAxisd(e.theta, Vec3::UnitY()) *
              Eigen::AngleAxisd(e.phi, Vec3::UnitX()));
}

/// Z-Y-X Euler angles of R_EB; theta is kept in [-pi/2, pi/2] (asin argument clamped).
inline Euler eulerFromRotation(const Mat3& R_EB) {
  Euler e;
  e.theta = std::asin(clamp(-R_EB(2, 0), -1.0, 1.0));
  e.phi = std::atan2(R_EB(2, 1), R_EB(2, 2));
  e.psi = std::atan2(R_EB(1, 0), R_EB(0, 0));
  return e;
}

inline Euler eulerFromQuaternion(const Quat& q_EB) { return eulerFromRotation(q_EB.toRotationMatrix()); }

/// Euler-rate matrix of eq 8: Theta_dot = W(phi, theta) omega_B.
/// cos(theta) is floored so the matrix stays finite near +-90 deg pitch.
inline Mat3 eulerRateMatrix(const Euler& e) {
  const double cf = std::cos(e.phi), sf = std::sin(e.phi);
  double ct = std::cos(e.theta);
  if (std::fabs(ct) < 1e-6) ct = std::copysign(1e-6, ct == 0.0 ? 1.0 : ct);
  const double tt = std::sin(e.theta) / ct;
  Mat3 W;
  W << 1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct;
  return W;
}

/// Wraps an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// wrapAngle without the fmod call when a + pi is already in [0, 2 pi): fmod returns its
/// argument unchanged there, so the result is identical (bit for bit).
inline double wrapAngleFast(double a) {
  double x = a + kPi;
  if (!(x >= 0.0 && x < 2.0 * kPi)) x = std::fmod(x, 2.0 * kPi);
  if (x <= 0.0) x += 2.0 * kPi;
  return x - kPi;
}

/// Parallel-axis inertia about a point at r (from the CoM): J + m (|r|^2 I - r r^T) (eq 30, M11).
inline Mat3 parallelAxis(const Mat3& J_com, double mass, const Vec3& r) {
  return J_com + mass * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
}

}  // namespace amfce
