// Smooth references: quintic segments, continuous through acceleration.
#pragma once

#include "amfce/core/math.hpp"

namespace amfce {

/// Position, velocity and acceleration of a scalar reference.
struct Pva {
  double p = 0.0, v = 0.0, a = 0.0;
};

/// Quintic polynomial from (p0, v0, a0) at t = 0 to (p1, v1, a1) at t = T.
class Quintic {
 public:
  Quintic() = default;
  Quintic(const Pva& start, const Pva& end, double T);
  /// Evaluates at time t since the start; clamps outside [0, T] (constant-acceleration-free hold).
  Pva at(double t) const;
  double duration() const { return T_; }

 private:
  double c_[6] = {0, 0, 0, 0, 0, 0};
  double T_ = 0.0;
  Pva end_{};
};

/// Three axes plus yaw moving together on quintics of the same duration.
struct PoseQuintic {
  Quintic x, y, z, psi;
  double t0 = 0.0;
  PoseQuintic() = default;
  PoseQuintic(double t_start, const Vec3& p0, const Vec3& v0, const Vec3& a0, double psi0, double psi_dot0,
              const Vec3& p1, double psi1, double T);
};

/// The smoothstep velocity ramp s(x) = 3x^2 - 2x^3 over x in [0, 1]: its integral from 0, its
/// value and its derivative (a speed reached smoothly: continuous acceleration at both ends).
inline double rampPos(double x) { return x * x * x - 0.5 * x * x * x * x; }
inline double rampVel(double x) { return 3.0 * x * x - 2.0 * x * x * x; }
inline double rampAcc(double x) { return 6.0 * x - 6.0 * x * x; }

}  // namespace amfce
