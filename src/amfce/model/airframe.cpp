#include "amfce/model/airframe.hpp"

namespace amfce {

Airframe makeAirframe(const PlantParams& p) {
  Airframe a;
  const VehicleParams& v = p.vehicle;
  a.mass = v.mass;
  a.inertia_B << v.inertia.x(), -v.inertia_products.x(), -v.inertia_products.y(),  //
      -v.inertia_products.x(), v.inertia.y(), -v.inertia_products.z(),              //
      -v.inertia_products.y(), -v.inertia_products.z(), v.inertia.z();
  a.inertia_inv_B = a.inertia_B.inverse();

  const double c = v.arm_length / std::sqrt(2.0);  // m, |x| = |y| of each main rotor (45 deg arms)
  const Vec3& o = v.com_offset;
  // eq 14: U_cx coefficients (-,-,+,+) -> y_k (+,+,-,-); U_cy (+,-,-,+) -> x_k (+,-,-,+);
  // U_cz = C_M (w1^2 - w2^2 + w3^2 - w4^2) -> reaction +Z_B for rotors 1, 3, so they spin about -Z_B.
  const std::array<Vec3, 4> main_pos{Vec3(c, c, 0), Vec3(-c, c, 0), Vec3(-c, -c, 0), Vec3(c, -c, 0)};
  const std::array<double, 4> main_spin{-1.0, 1.0, -1.0, 1.0};  // spin axis = spin * Z_B
  for (int k = 0; k < kMainRotors; ++k) {
    SpinningPart& r = a.rotors[k];
    r.position_B = main_pos[k] - o;
    r.thrust_dir_B = -Vec3::UnitZ();
    r.spin_axis_B = main_spin[k] * Vec3::UnitZ();
    r.thrust_coefficient = p.rotors.thrust_coefficient;
    r.drag_coefficient = p.rotors.drag_coefficient;
    r.spin_inertia = p.rotors.spin_inertia;
    a.speed_min[k] = p.rotors.speed_min;
    a.speed_max[k] = p.rotors.speed_max;
    a.time_constant[k] = p.rotors.time_constant;
  }
  // eq 11: ducts at (0, -y_l, 0) and (0, +y_r, 0), thrust +X_B; counter-rotating (eq 23: w5 - w6).
  const std::array<Vec3, 2> duct_pos{Vec3(0, -v.y_l, 0), Vec3(0, v.y_r, 0)};
  const std::array<double, 2> duct_spin{1.0, -1.0};  // spin axis = spin * X_B
  for (int j = 0; j < kDucts; ++j) {
    SpinningPart& r = a.rotors[kMainRotors + j];
    r.position_B = duct_pos[j] - o;
    r.thrust_dir_B = Vec3::UnitX();
    r.spin_axis_B = duct_spin[j] * Vec3::UnitX();
    r.thrust_coefficient = p.ducts.thrust_coefficient;
    r.drag_coefficient = p.ducts.drag_coefficient;
    r.spin_inertia = p.ducts.spin_inertia;
    a.speed_min[kMainRotors + j] = p.ducts.speed_min;
    a.speed_max[kMainRotors + j] = p.ducts.speed_max;
    a.time_constant[kMainRotors + j] = p.ducts.time_constant;
  }
  // Saw blade: horizontal disc spinning about -Z_B (eq 23: G_x = J_C q W_c, G_y = -J_C p W_c;
  // eq 25: reaction +(J_C beta_dot + T_0) about +Z_B).
  a.saw_tip_B = p.saw.tip_position - o;
  a.saw_hub_B = a.saw_tip_B - p.saw.blade_radius * Vec3::UnitX();
  a.saw.position_B = a.saw_hub_B;
  a.saw.spin_axis_B = -Vec3::UnitZ();
  a.saw.spin_inertia = p.saw.spin_inertia;

  const Vec3& g = v.gear_half_extent;
  a.gear_B = {Vec3(g.x(), g.y(), g.z()) - o, Vec3(-g.x(), g.y(), g.z()) - o, Vec3(-g.x(), -g.y(), g.z()) - o,
              Vec3(g.x(), -g.y(), g.z()) - o};
  return a;
}

Mat<6, kRotors> effectivenessMatrix(const Airframe& a) {
  Mat<6, kRotors> E;
  for (int k = 0; k < kRotors; ++k) {
    const SpinningPart& r = a.rotors[k];
    const Vec3 f = r.thrust_coefficient * r.thrust_dir_B;
    // Torque per w^2: lever arm of the thrust, plus the drag reaction -C_M s (opposes the spin).
    const Vec3 t = r.position_B.cross(f) - r.drag_coefficient * r.spin_axis_B;
    E.block<3, 1>(0, k) = f;
    E.block<3, 1>(3, k) = t;
  }
  return E;
}

}  // namespace amfce
