// The small-rotation map of the sensing layer, shared by the sensor models and the filter.
#pragma once

#include <cmath>

#include "amfce/core/math.hpp"

namespace amfce {

/// Unit quaternion of the rotation vector theta (rad): exp(theta / 2); first order below 1e-12 rad.
inline Quat quatExp(const Vec3& theta) {
  const double a = theta.norm();
  if (a < 1e-12) return Quat(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  const Vec3 u = theta / a;
  const double s = std::sin(0.5 * a);
  return Quat(std::cos(0.5 * a), s * u.x(), s * u.y(), s * u.z());
}

}  // namespace amfce
