// Geometry of the AMFCE's spinning parts and effectors, derived once from PlantParams.
//
// Rotor numbering and spin (eq 14): X layout, 1 front-right, 2 rear-right, 3 rear-left,
// 4 front-left; rotors 1 and 3 spin about -Z_B (counter-clockwise seen from above), so
// their drag reaction on the body is +C_M w^2 about +Z_B. Rotors 5 (left) and 6 (right)
// are the front ducts pushing along +X_B at (0, -y_l, 0) and (0, +y_r, 0) (eq 11, M2).
#pragma once

#include <array>

#include "amfce/core/math.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

inline constexpr int kMainRotors = 4;
inline constexpr int kDucts = 2;
inline constexpr int kRotors = kMainRotors + kDucts;

using RotorVec = Vec<kRotors>;  // one entry per rotor, 1..6 as indices 0..5

/// One spinning effector: a rotor, a duct or the saw blade.
struct SpinningPart {
  Vec3 position_B = Vec3::Zero();    // m, from the CoM, in B
  Vec3 thrust_dir_B = Vec3::Zero();  // unit thrust direction in B (zero for the saw)
  Vec3 spin_axis_B = Vec3::UnitZ();  // unit vector: the part spins at +w about this axis relative to B
  double thrust_coefficient = 0.0;   // N s^2/rad^2
  double drag_coefficient = 0.0;     // N m s^2/rad^2
  double spin_inertia = 0.0;         // kg m^2 about the spin axis
};

/// Body-frame wrench about the CoM: force and torque expressed in B.
struct Wrench {
  Vec3 force_B = Vec3::Zero();   // N
  Vec3 torque_B = Vec3::Zero();  // N m, about the CoM
  Wrench& operator+=(const Wrench& o) {
    force_B += o.force_B;
    torque_B += o.torque_B;
    return *this;
  }
};

struct Airframe {
  double mass = 0.0;
  Mat3 inertia_B = Mat3::Identity();      // kg m^2 about the CoM
  Mat3 inertia_inv_B = Mat3::Identity();
  std::array<SpinningPart, kRotors> rotors{};
  SpinningPart saw{};                      // spin axis -Z_B (eq 23 signs), no thrust
  Vec3 saw_tip_B = Vec3::Zero();           // m, from the CoM
  Vec3 saw_hub_B = Vec3::Zero();           // m, from the CoM
  std::array<Vec3, 4> gear_B{};            // m, landing-gear points from the CoM
  RotorVec speed_min = RotorVec::Zero();   // rad/s
  RotorVec speed_max = RotorVec::Zero();   // rad/s
  RotorVec time_constant = RotorVec::Ones();  // s
};

/// Builds the airframe. Positions are geometric (Table 1, eq 11, eq 14) minus the CoM offset.
Airframe makeAirframe(const PlantParams& p);

/// Effectiveness of rotor k: wrench about the CoM per unit w_k^2 (thrust and drag torque).
/// The 6 x 6 matrix maps W = [w_1^2 .. w_6^2] to [F_B; tau_B] (eq 13-14, 11, 18 with M4).
Mat<6, kRotors> effectivenessMatrix(const Airframe& a);

}  // namespace amfce
