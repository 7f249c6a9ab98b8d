#include "amfce/model/params.hpp"

#include <cstdio>

#include <Eigen/Eigenvalues>

namespace amfce {

void VehicleParams::check(ProblemList& p, const std::string& pre) const {
  // A physical inertia tensor satisfies the triangle inequalities J_i + J_j >= J_k.
  const Vec3& J = inertia;
  p.require(J.x() + J.y() >= J.z(), pre + "inertia", J.z(), "J_z must be <= J_x + J_y (triangle inequality)");
  p.require(J.y() + J.z() >= J.x(), pre + "inertia", J.x(), "J_x must be <= J_y + J_z (triangle inequality)");
  p.require(J.x() + J.z() >= J.y(), pre + "inertia", J.y(), "J_y must be <= J_x + J_z (triangle inequality)");
  Mat3 Jm;
  Jm << J.x(), -inertia_products.x(), -inertia_products.y(), -inertia_products.x(), J.y(), -inertia_products.z(),
      -inertia_products.y(), -inertia_products.z(), J.z();
  Eigen::SelfAdjointEigenSolver<Mat3> es(Jm);
  p.require(es.eigenvalues().minCoeff() > 0.0, pre + "inertia_products", inertia_products.norm(),
            "the inertia tensor must be positive definite");
}

void RotorParams::check(ProblemList& p, const std::string& pre) const {
  p.require(speed_min < speed_max, pre + "speed_min", speed_min, "must be < " + pre + "speed_max");
}

void SawParams::check(ProblemList& p, const std::string& pre) const {
  p.require(tip_position.x() > blade_radius, pre + "tip_position", tip_position.x(),
            "tip x must exceed saw.blade_radius (the blade is in front of the CoM)");
  p.require(speed_ref * torque_max > cutting_power + no_load_torque * speed_ref, pre + "cutting_power", cutting_power,
            "P_c + P_0 must be < saw.speed_ref * saw.torque_max (the motor's power, eq 29)");
}

namespace {
constexpr double kMaxThrustToWeight = 20.0;  // -, the most the main rotors may lift per unit weight
}  // namespace

void PlantParams::check(ProblemList& p) const {
  vehicle.check(p, "vehicle.");
  rotors.check(p, "rotors.");
  ducts.check(p, "ducts.");
  saw.check(p, "saw.");
  contact.check(p, "contact.");
  sensing.check(p, "sensing.");
  // Hover must be possible: 4 C_T w_max^2 > m g. Named as the mass (the key a user changes), with
  // the limit the rotors give.
  const double max_lift = 4.0 * rotors.thrust_coefficient * rotors.speed_max * rotors.speed_max;  // N
  if (!(max_lift > vehicle.mass * environment.gravity)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "must be below what the main rotors lift at full speed, 4 rotors.thrust_coefficient "
                  "rotors.speed_max^2 / environment.gravity = %.4g kg (the vehicle must be able to hover)",
                  max_lift / environment.gravity);
    p.require(false, "vehicle.mass", vehicle.mass, buf);
  } else if (vehicle.mass > 0.0 && max_lift > kMaxThrustToWeight * vehicle.mass * environment.gravity) {
    // And not absurdly light: a body the rotors accelerate at more than 20 g is no multirotor
    // (2-5 for lifting vehicles, about 10 for racing ones), and its dynamics are faster than the
    // fixed 1 kHz control and integration steps (1e-300 kg diverged at t = 0).
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "must be at least 1/%g of what the main rotors lift at full speed, %.4g kg (a thrust-to-weight "
                  "ratio of at most %g)",
                  kMaxThrustToWeight, max_lift / environment.gravity / kMaxThrustToWeight, kMaxThrustToWeight);
    p.require(false, "vehicle.mass", vehicle.mass, buf);
  }
}

}  // namespace amfce
