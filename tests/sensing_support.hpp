// A closed-form flight for the sensing tests: 5 s stationary, 10 s yaw turn in place at
// 0.3 rad/s, then a level circle of radius 5 m whose angular rate ramps to 0.4 rad/s over 5 s
// (2 m/s, 0.8 m/s^2 centripetal), heading along the tangent. Position, velocity, acceleration,
// attitude and body rates are exact, so the specific force is exact too.
#pragma once

#include <cmath>

#include "amfce/sensing/sensors.hpp"

namespace amfce::test {

inline SensorTruth closedFormTruth(double t, double g = 9.81) {
  const Vec3 p0(0.0, 0.0, -2.0);
  constexpr double t_turn = 5.0, t_circle = 15.0, yaw_rate = 0.3;
  constexpr double radius = 5.0, rate = 0.4, ramp = 5.0;
  SensorTruth s;
  s.t = t;
  Vec3 p = p0, v = Vec3::Zero(), a = Vec3::Zero();
  double psi = 0.0, psi_dot = 0.0;
  if (t >= t_turn && t < t_circle) {
    psi = yaw_rate * (t - t_turn);
    psi_dot = yaw_rate;
  } else if (t >= t_circle) {
    const double tau = t - t_circle, alpha = rate / ramp;
    double th = 0.0, thd = 0.0, thdd = 0.0;
    if (tau < ramp) {
      th = 0.5 * alpha * tau * tau;
      thd = alpha * tau;
      thdd = alpha;
    } else {
      th = 0.5 * rate * ramp + rate * (tau - ramp);
      thd = rate;
    }
    const Vec3 c = p0 - Vec3(radius, 0.0, 0.0);
    const Vec3 radial(std::cos(th), std::sin(th), 0.0), tangent(-std::sin(th), std::cos(th), 0.0);
    p = c + radius * radial;
    v = radius * thd * tangent;
    a = radius * thdd * tangent - radius * thd * thd * radial;
    psi = yaw_rate * (t_circle - t_turn) + th;
    psi_dot = thd;
  }
  s.body.p_EB_E = p;
  s.body.v_EB_E = v;
  s.body.q_EB = Quat(Eigen::AngleAxisd(psi, Vec3::UnitZ()));
  s.body.omega_B = Vec3(0.0, 0.0, psi_dot);
  s.specific_force_B = s.body.q_EB.conjugate() * (a - Vec3(0.0, 0.0, g));
  s.w = RotorVec::Constant(1808.0);
  s.w[4] = s.w[5] = 0.0;
  s.saw_speed = 300.0;
  return s;
}

}  // namespace amfce::test
