// Control allocation: demanded lift, forward thrust and torques -> squared rotor speeds.
//
// The demand is the paper's 5-vector x = [F_t, F_h, U_x, U_y, U_z] (eq 18 left-hand side):
//   F_t  N    total main-rotor lift, along -Z_B (eq 13)
//   F_h  N    total front-duct thrust, along +X_B (eq 12, M2)
//   U_B  N m  torque in B; about the CoM in free flight, about the contact point O_C while
//             cutting (eq 30-31, M11).
// The rotor command is W = [w_1^2 .. w_6^2] (rad^2/s^2), rotor numbering as in airframe.hpp.
//
// Physical map (eq 18 corrected per M4): x = A W with A built from effectivenessMatrix, so a
// CoM offset and the ducts' small drag torque about X_B (M15) are honoured. The split of
// U_z between main rotors and ducts (eq 17, gamma) is an allocation policy, not part of A.
//
// Unsaturated inverse: ducts by eq 33 as corrected in M6, main rotors by eq 32 (M5) fed with
// U_cz = gamma U_z plus the torque the ducts put on the body (yaw share, drag about X_B).
// Both block inverses are computed numerically from A once, in the constructor.
//
// Saturation (M7): every w_k^2 ends in [speed_min_k^2, speed_max_k^2]. Priorities:
//   1. F_h is kept as far as the ducts allow (it depends on the ducts only).
//   2. The duct yaw share U_hz = (1 - gamma) U_z is moved as little as possible so that
//      ducts and main rotors together meet the demand exactly; yaw the ducts cannot give
//      (e.g. F_h = 0, M7) is handed to the main rotors and vice versa. If some U_hz gives an
//      exact solution, one is found (the solution set is one line, searched exactly).
//   3. Otherwise the main rotors follow roll/pitch > thrust > yaw: the roll/pitch pattern is
//      scaled down until it fits, the thrust is shifted into the remaining range, and the
//      largest fraction of the yaw pattern that fits is added.
// In cutting mode the torque about O_C is first moved to the CoM (tau_CoM = tau_C + r_C x F,
// M11) and the priorities act on the CoM torques; a sacrificed thrust then shifts the pitch
// torque about O_C by x_c dF_t.
//
// allocate() does not allocate memory: fixed-size Eigen types only, no inverse per call.
#pragma once

#include <cstdint>

#include "amfce/core/math.hpp"
#include "amfce/model/airframe.hpp"

namespace amfce {

/// Paper-style demand or output (eq 18 left-hand side, eq 31 in cutting mode).
struct AllocationInput {
  double F_t = 0.0;          // N, main-rotor lift along -Z_B
  double F_h = 0.0;          // N, duct thrust along +X_B
  Vec3 U_B = Vec3::Zero();   // N m, (U_x, U_y, U_z) in B, about the CoM (free flight) or O_C (cutting)
};

/// [F_t, F_h, U_x, U_y, U_z], the row order of eq 18.
inline Vec<5> toVector(const AllocationInput& x) {
  Vec<5> v;
  v << x.F_t, x.F_h, x.U_B;
  return v;
}

inline AllocationInput toAllocationInput(const Vec<5>& v) { return {v[0], v[1], v.tail<3>()}; }

enum class AllocationMode {
  FreeFlight,  // U_B about the CoM (eq 18, 32, 33)
  Cutting,     // U_B about the contact point O_C (eq 31, M11)
};

/// Bits of AllocationResult::flags.
namespace allocation_flag {
inline constexpr std::uint8_t kRollPitch = 1u << 0;  // roll/pitch pattern scaled down (sacrificed)
inline constexpr std::uint8_t kThrust = 1u << 1;     // F_t shifted (sacrificed)
inline constexpr std::uint8_t kYaw = 1u << 2;        // U_z reduced (sacrificed)
inline constexpr std::uint8_t kForward = 1u << 3;    // F_h outside the ducts' range (sacrificed)
inline constexpr std::uint8_t kSacrificed = kRollPitch | kThrust | kYaw | kForward;
/// Information, not a sacrifice: the duct yaw share differs from (1 - gamma) U_z (eq 17);
/// the difference went to (or came from) the main rotors.
inline constexpr std::uint8_t kYawShareMoved = 1u << 4;
}  // namespace allocation_flag

struct AllocationResult {
  RotorVec w_sq = RotorVec::Zero();   // rad^2/s^2, commanded w_k^2, within [speed_min^2, speed_max^2]
  RotorVec w_cmd = RotorVec::Zero();  // rad/s, sqrt(w_sq)
  AllocationInput achieved{};         // physical output of w_sq, in the same mode as the demand
  bool saturated = false;             // some demanded component was not met (flags & kSacrificed)
  double saturation = 0.0;            // [0, 1]: |x_demand - x_achieved| / |x_demand|; 0 when feasible
  std::uint8_t flags = 0;             // allocation_flag bits
};

class Allocator {
 public:
  /// gamma: main-rotor share of U_z (eq 17), in [0, 1]. contact_point_B: O_C from the CoM in B, m.
  /// Throws std::invalid_argument if the airframe does not have the layout the allocator assumes
  /// (main rotors thrust along Z_B only, ducts along X_B only) or the maps are singular.
  Allocator(const Airframe& airframe, double gamma, const Vec3& contact_point_B);
  /// The same with a share of its own while cutting (gamma_cut, in [0, 1]): the ducts push the
  /// feed force then, which gives them a yaw range of +-F_h y_l (docs/control.md).
  Allocator(const Airframe& airframe, double gamma, const Vec3& contact_point_B, double gamma_cut);

  /// Moves the contact point (m, from the CoM, in B) and recomputes the cutting matrices.
  /// pivot_axes: per B axis, 1 if the cutting torque about it is taken about O_C (the vehicle
  /// pivots there, eq 30-31), 0 if about the CoM (a kerf that leaves the rotation free).
  void setContactPoint(const Vec3& contact_point_B, const Vec3& pivot_axes = Vec3::Ones());

  /// While cutting, the main rotors' yaw pattern (eq 32, U_cz column) may drive no rotor above
  /// `fraction` (in (0, 1]) of speed_max, nor nearer speed_min than the same margin
  /// (1 - fraction) speed_max (the band; it shrinks to the middle of the range once the margin
  /// reaches half of it); a rotor that thrust, roll and pitch alone put outside the band is not
  /// driven further out by the yaw. Thrust, roll and pitch keep the whole range; the yaw is
  /// reduced (allocation_flag::kYaw) and the part the main rotors give up is not moved to the
  /// ducts. 1 (the default): the whole range.
  void setCutYawSpeedLimit(double fraction);
  double cutYawSpeedLimit() const { return cut_yaw_limit_; }

  /// Squared speeds for a demand (see the file comment for the priorities). No heap, no throw.
  AllocationResult allocate(const AllocationInput& demand, AllocationMode mode) const;

  /// The 5-vector produced by given squared speeds (physical map, M4; eq 31 rows in cutting mode).
  AllocationInput wrenchOf(const RotorVec& w_sq, AllocationMode mode) const;

  /// 5 x 6 physical map, torques about the CoM (eq 18 with M4).
  const Mat<5, kRotors>& physicalMap() const { return map_free_; }
  /// 5 x 6 map with torques about O_C (eq 31; pitch row C_T (x_k - x_c) for the main rotors).
  const Mat<5, kRotors>& cuttingMap() const { return map_cut_; }
  const Mat<5, kRotors>& map(AllocationMode mode) const {
    return mode == AllocationMode::Cutting ? map_cut_ : map_free_;
  }
  /// 6 x 5 unsaturated allocation for this gamma: map(mode) * inverseMap(mode) = I.
  const Mat<kRotors, 5>& inverseMap(AllocationMode mode) const {
    return mode == AllocationMode::Cutting ? inv_cut_ : inv_free_;
  }
  /// Main rotors: [w_1^2..w_4^2] = mainRotorInverse() [F_t; U_x; U_y; U_cz] (eq 32, U_cz about the CoM).
  const Mat<4, 4>& mainRotorInverse() const { return main_inv_; }
  /// Ducts: [w_5^2; w_6^2] = ductInverse() [F_h; U_hz] (eq 33 corrected per M6).
  const Mat<2, 2>& ductInverse() const { return duct_inv_; }

  double gamma() const { return gamma_; }
  double gammaCut() const { return gamma_cut_; }
  const Vec3& contactPoint_B() const { return contact_point_B_; }
  const Vec3& pivotAxes() const { return pivot_axes_; }

 private:
  /// The cutting mode's yaw band (setCutYawSpeedLimit) on the main rotors' squared speeds.
  Vec<4> limitCutYaw(const Vec<4>& main_w_sq, std::uint8_t& flags) const;
  /// Main-rotor priorities roll/pitch > thrust > yaw for the demand [F_t; tau_B] (N, N m, CoM).
  Vec<4> prioritiseMainRotors(const Vec<4>& demand, std::uint8_t& flags) const;

  /// 6 x 5 unsaturated allocation with torques about the CoM for the main-rotor share gamma.
  Mat<kRotors, 5> unsaturatedInverse(double gamma) const;

  double gamma_;
  double gamma_cut_;                     // -, the main-rotor share of U_z while cutting
  Vec3 contact_point_B_ = Vec3::Zero();  // m, O_C from the CoM, in B
  Vec3 pivot_axes_ = Vec3::Ones();        // 1: cutting torque about O_C on that B axis, 0: about the CoM
  Mat<6, kRotors> effectiveness_;        // [F_B; tau_B about the CoM] per w_k^2
  Mat<5, kRotors> map_free_;             // eq 18 / M4
  Mat<5, kRotors> map_cut_;              // eq 31
  Mat<kRotors, 5> inv_free_;
  Mat<kRotors, 5> inv_cut_com_;   // the cutting share gamma_cut, torques about the CoM
  Mat<kRotors, 5> inv_cut_;
  Mat<4, 4> main_inv_;                   // eq 32: [F_t; tau_B] -> main w^2
  Mat<2, 2> duct_inv_;                   // eq 33 / M6: [F_h; tau_z] -> duct w^2
  Mat<3, 2> duct_torque_B_;              // N m per duct w^2, about the CoM
  Vec3 duct_torque_per_yaw_B_;           // duct torque per unit duct yaw share U_hz (z = 1)
  Vec<4> main_per_duct_yaw_;             // main w^2 change per unit U_hz at fixed total demand
  Vec<2> duct_force_row_;                // N per duct w^2 along +X_B
  RotorVec w_sq_min_;                    // rad^2/s^2
  RotorVec w_sq_max_;                    // rad^2/s^2
  Mat<1, 4> main_yaw_row_;               // N m of U_cz per main w^2 (eq 16, row 4)
  double cut_yaw_limit_ = 1.0;           // -, setCutYawSpeedLimit
  Vec<4> cut_yaw_lo_, cut_yaw_hi_;       // rad^2/s^2, the main rotors' yaw band while cutting
};

/// Main-rotor speed at hover, rad/s: sqrt(m g / sum_k C_T,k) (eq 13). With a CoM offset the four
/// hover speeds differ and this is their root mean square.
double hoverSpeed(const Airframe& airframe, double gravity);

}  // namespace amfce
