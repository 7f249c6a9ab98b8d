#include "amfce/model/allocation.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace amfce {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Closed interval of a scalar line parameter; empty when lo > hi.
struct Interval {
  double lo = -kInf;
  double hi = kInf;
  bool empty() const { return lo > hi; }
};

Interval intersect(const Interval& a, const Interval& b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }

/// The parameters u for which lo <= p + u d <= hi holds in every component.
template <int N>
Interval lineInBox(const Vec<N>& p, const Vec<N>& d, const Vec<N>& lo, const Vec<N>& hi) {
  Interval I;
  for (int k = 0; k < N; ++k) {
    if (d[k] > 0.0) {
      I.lo = std::max(I.lo, (lo[k] - p[k]) / d[k]);
      I.hi = std::min(I.hi, (hi[k] - p[k]) / d[k]);
    } else if (d[k] < 0.0) {
      I.lo = std::max(I.lo, (hi[k] - p[k]) / d[k]);
      I.hi = std::min(I.hi, (lo[k] - p[k]) / d[k]);
    } else if (p[k] < lo[k] || p[k] > hi[k]) {
      return {kInf, -kInf};
    }
  }
  return I;
}

/// Replaces a non-finite demand component by 0 and marks its axis as sacrificed.
void sanitise(double& v, std::uint8_t bit, std::uint8_t& flags) {
  if (!std::isfinite(v)) {
    v = 0.0;
    flags |= bit;
  }
}

}  // namespace

Allocator::Allocator(const Airframe& a, double gamma, const Vec3& contact_point_B)
    : Allocator(a, gamma, contact_point_B, gamma) {}

Allocator::Allocator(const Airframe& a, double gamma, const Vec3& contact_point_B, double gamma_cut)
    : gamma_(gamma), gamma_cut_(gamma_cut) {
  if (!std::isfinite(gamma) || gamma < 0.0 || gamma > 1.0)
    throw std::invalid_argument("Allocator: gamma must be in [0, 1] (eq 17)");
  if (!std::isfinite(gamma_cut) || gamma_cut < 0.0 || gamma_cut > 1.0)
    throw std::invalid_argument("Allocator: gamma_cut must be in [0, 1] (eq 17)");
  effectiveness_ = effectivenessMatrix(a);
  const Mat<6, kRotors>& E = effectiveness_;
  // Layout the block structure below relies on: no lateral force, main rotors give no F_h,
  // ducts give no lift (eq 11-14). Exact zeros by construction of the airframe.
  for (int k = 0; k < kRotors; ++k) {
    const bool main = k < kMainRotors;
    if (E(1, k) != 0.0 || (main && E(0, k) != 0.0) || (!main && E(2, k) != 0.0))
      throw std::invalid_argument("Allocator: main rotors must thrust along Z_B and ducts along X_B only");
  }

  // eq 18 with M4, rows [F_t, F_h, U_x, U_y, U_z]: lift is -F_z, forward thrust is F_x.
  map_free_.row(0) = -E.row(2);
  map_free_.row(1) = E.row(0);
  map_free_.bottomRows<3>() = E.bottomRows<3>();

  // eq 16 (with the CoM offset): [F_t; tau_B] from the main rotors; its inverse is eq 32 (M5).
  Mat<4, 4> main_map;
  main_map.row(0) = map_free_.block<1, kMainRotors>(0, 0);
  main_map.bottomRows<3>() = map_free_.block<3, kMainRotors>(2, 0);
  bool invertible = false;
  main_map.computeInverseWithCheck(main_inv_, invertible, 1e-30);
  if (!invertible || !main_inv_.allFinite())
    throw std::invalid_argument("Allocator: main-rotor map (eq 16) is singular");
  if ((main_inv_.col(0).array() <= 0.0).any())
    throw std::invalid_argument("Allocator: CoM outside the main-rotor square (no torque-free lift)");

  // eq 12 in terms of w^2: [F_h; U_hz] from the ducts; its inverse is eq 33 as corrected in M6.
  Mat<2, 2> duct_map;
  duct_map.row(0) = map_free_.block<1, kDucts>(1, kMainRotors);
  duct_map.row(1) = map_free_.block<1, kDucts>(4, kMainRotors);
  duct_map.computeInverseWithCheck(duct_inv_, invertible, 1e-30);
  if (!invertible || !duct_inv_.allFinite()) throw std::invalid_argument("Allocator: duct map (eq 12) is singular");
  duct_force_row_ = duct_map.row(0).transpose();
  duct_torque_B_ = E.block<3, kDucts>(3, kMainRotors);
  // Moving U_hz by 1 N m at fixed F_h changes the duct torque by this (z = 1; x: duct drag, M15);
  // the main rotors cancel it, which moves their w^2 along main_per_duct_yaw_.
  duct_torque_per_yaw_B_ = duct_torque_B_ * duct_inv_.col(1);
  main_per_duct_yaw_ = -main_inv_.rightCols<3>() * duct_torque_per_yaw_B_;

  if (!a.speed_min.allFinite() || !a.speed_max.allFinite() || (a.speed_min.array() < 0.0).any() ||
      (a.speed_min.array() > a.speed_max.array()).any())
    throw std::invalid_argument("Allocator: rotor speed limits must satisfy 0 <= speed_min <= speed_max");
  w_sq_min_ = a.speed_min.cwiseProduct(a.speed_min);
  w_sq_max_ = a.speed_max.cwiseProduct(a.speed_max);
  main_yaw_row_ = main_map.row(3);
  setCutYawSpeedLimit(1.0);

  inv_free_ = unsaturatedInverse(gamma_);
  inv_cut_com_ = unsaturatedInverse(gamma_cut_);
  setContactPoint(contact_point_B);
}

void Allocator::setCutYawSpeedLimit(double fraction) {
  if (!std::isfinite(fraction) || fraction <= 0.0 || fraction > 1.0)
    throw std::invalid_argument("Allocator: the cutting yaw speed limit must be in (0, 1]");
  cut_yaw_limit_ = fraction;
  for (int k = 0; k < kMainRotors; ++k) {
    const double lo = std::sqrt(w_sq_min_[k]), hi = std::sqrt(w_sq_max_[k]);  // rad/s
    const double margin = std::min((1.0 - fraction) * hi, 0.5 * (hi - lo));    // rad/s, at each end
    cut_yaw_lo_[k] = (lo + margin) * (lo + margin);
    cut_yaw_hi_[k] = (hi - margin) * (hi - margin);
  }
}

Vec<4> Allocator::limitCutYaw(const Vec<4>& main_w_sq, std::uint8_t& flags) const {
  // main_w_sq = base + f yaw with yaw the main rotors' own U_cz along their yaw pattern (eq 32)
  // and f = 1. The smallest reduction of f in [0, 1] such that a rotor the yaw drives outwards
  // stays inside the band [cut_yaw_lo_, cut_yaw_hi_] or, if thrust, roll and pitch alone (base)
  // already leave it, no further out than base; a rotor the yaw drives inwards does not leave
  // the band, or its place at f = 1 if that is outside, as f falls (so every rotor stays within
  // its limits where it was within them at f = 1).
  const double U_cz = main_yaw_row_ * main_w_sq;  // N m
  const Vec<4> yaw = U_cz * main_inv_.col(3);
  const Vec<4> base = main_w_sq - yaw;
  double f_hi = 1.0, f_lo = 0.0;
  for (int k = 0; k < kMainRotors; ++k) {
    const double hi = cut_yaw_hi_[k], lo = cut_yaw_lo_[k];
    if (yaw[k] > 0.0) {
      f_hi = std::min(f_hi, (std::max(hi, base[k]) - base[k]) / yaw[k]);
      f_lo = std::max(f_lo, (std::min(lo, main_w_sq[k]) - base[k]) / yaw[k]);
    } else if (yaw[k] < 0.0) {
      f_hi = std::min(f_hi, (std::min(lo, base[k]) - base[k]) / yaw[k]);
      f_lo = std::max(f_lo, (std::max(hi, main_w_sq[k]) - base[k]) / yaw[k]);
    }
  }
  const double f = std::max(f_hi, f_lo);  // f_lo <= 1: f = 1 meets every inward bound
  if (!(f < 1.0)) return main_w_sq;
  flags |= allocation_flag::kYaw;
  return base + f * yaw;
}

Mat<kRotors, 5> Allocator::unsaturatedInverse(double gamma) const {
  // Unsaturated allocation, torques about the CoM: ducts by M6 with U_hz = (1 - gamma) U_z
  // (eq 17), main rotors by eq 32 with the torque the ducts produce taken off the demand.
  Mat<kRotors, 5> inv = Mat<kRotors, 5>::Zero();
  inv.block<kDucts, 1>(kMainRotors, 1) = duct_inv_.col(0);
  inv.block<kDucts, 1>(kMainRotors, 4) = (1.0 - gamma) * duct_inv_.col(1);
  Mat<4, 5> main_demand = Mat<4, 5>::Zero();  // [F_t; tau_B] for the main rotors, per unit of x
  main_demand(0, 0) = 1.0;
  main_demand.block<3, 3>(1, 2).setIdentity();
  main_demand.bottomRows<3>() -= duct_torque_B_ * inv.bottomRows<kDucts>();
  inv.topRows<kMainRotors>() = main_inv_ * main_demand;
  return inv;
}

void Allocator::setContactPoint(const Vec3& contact_point_B, const Vec3& pivot_axes) {
  if (!contact_point_B.allFinite()) throw std::invalid_argument("Allocator: contact point must be finite");
  for (int i = 0; i < 3; ++i)
    if (pivot_axes[i] != 0.0 && pivot_axes[i] != 1.0)
      throw std::invalid_argument("Allocator: pivot axes must be 0 (about the CoM) or 1 (about O_C)");
  contact_point_B_ = contact_point_B;
  pivot_axes_ = pivot_axes;
  // eq 31 (M11): torque about O_C per w^2 is tau_CoM - r_C x F, on the axes that pivot about O_C.
  map_cut_ = map_free_;
  map_cut_.bottomRows<3>() =
      effectiveness_.bottomRows<3>() - pivot_axes_.asDiagonal() * skew(contact_point_B_) * effectiveness_.topRows<3>();
  // x_CoM = T x_C, with U_CoM = U_C + r_C x (F_h, 0, -F_t) on those axes:
  // U_x += -y_c F_t, U_y += x_c F_t + z_c F_h (M11: U_y + x_c F_t), U_z += -y_c F_h.
  const Vec3& r = contact_point_B_;
  Mat<5, 5> T = Mat<5, 5>::Identity();
  T(2, 0) = -r.y() * pivot_axes_.x();
  T(3, 0) = r.x() * pivot_axes_.y();
  T(3, 1) = r.z() * pivot_axes_.y();
  T(4, 1) = -r.y() * pivot_axes_.z();
  inv_cut_ = inv_cut_com_ * T;
}

AllocationInput Allocator::wrenchOf(const RotorVec& w_sq, AllocationMode mode) const {
  return toAllocationInput(map(mode) * w_sq);
}

Vec<4> Allocator::prioritiseMainRotors(const Vec<4>& demand, std::uint8_t& flags) const {
  const Vec<4> lo = w_sq_min_.head<kMainRotors>();
  const Vec<4> hi = w_sq_max_.head<kMainRotors>();
  const Vec<4> lift = main_inv_.col(0);  // w^2 per N of torque-free lift, all > 0

  // (1) Roll/pitch pattern alone (eq 32, U_x and U_y columns). It fits with some lift t iff
  // (lo_k - s v_k)/lift_k <= (hi_j - s v_j)/lift_j for every pair; for equal rotors this is
  // "spread <= range". Scale it by the largest s in [0, 1] that satisfies every pair.
  Vec<4> v = demand[1] * main_inv_.col(1) + demand[2] * main_inv_.col(2);
  double s = 1.0;
  for (int j = 0; j < kMainRotors; ++j) {
    for (int k = 0; k < kMainRotors; ++k) {
      const double slope = v[j] / lift[j] - v[k] / lift[k];
      const double room = hi[j] / lift[j] - lo[k] / lift[k];
      if (slope > 0.0 && s * slope > room) s = std::max(0.0, room / slope);
    }
  }
  if (s < 1.0) flags |= allocation_flag::kRollPitch;
  v *= s;

  // (2) Lift: shift F_t into the range the scaled pattern leaves.
  double t_lo = -kInf, t_hi = kInf;  // N
  for (int k = 0; k < kMainRotors; ++k) {
    t_lo = std::max(t_lo, (lo[k] - v[k]) / lift[k]);
    t_hi = std::min(t_hi, (hi[k] - v[k]) / lift[k]);
  }
  const double t = t_lo > t_hi ? 0.5 * (t_lo + t_hi) : clamp(demand[0], t_lo, t_hi);
  if (t != demand[0]) flags |= allocation_flag::kThrust;
  const Vec<4> w_sq = v + t * lift;

  // (3) Largest fraction f in [0, 1] of the yaw pattern (eq 32, U_cz column) that still fits.
  const Vec<4> yaw = demand[3] * main_inv_.col(3);
  double f = 1.0;
  for (int k = 0; k < kMainRotors; ++k) {
    if (yaw[k] > 0.0) f = std::min(f, (hi[k] - w_sq[k]) / yaw[k]);
    if (yaw[k] < 0.0) f = std::min(f, (lo[k] - w_sq[k]) / yaw[k]);
  }
  f = std::max(f, 0.0);
  if (f < 1.0) flags |= allocation_flag::kYaw;
  return w_sq + f * yaw;
}

AllocationResult Allocator::allocate(const AllocationInput& demand_in, AllocationMode mode) const {
  AllocationResult out;
  std::uint8_t flags = 0;
  AllocationInput demand = demand_in;
  sanitise(demand.F_t, allocation_flag::kThrust, flags);
  sanitise(demand.F_h, allocation_flag::kForward, flags);
  sanitise(demand.U_B.x(), allocation_flag::kRollPitch, flags);
  sanitise(demand.U_B.y(), allocation_flag::kRollPitch, flags);
  sanitise(demand.U_B.z(), allocation_flag::kYaw, flags);

  const Vec<2> duct_lo = w_sq_min_.tail<kDucts>(), duct_hi = w_sq_max_.tail<kDucts>();
  const Vec<4> main_lo = w_sq_min_.head<kMainRotors>(), main_hi = w_sq_max_.head<kMainRotors>();

  // 1. Forward thrust (eq 12): only the ducts give F_h; keep it as far as their range allows.
  const double F_h = clamp(demand.F_h, duct_force_row_.dot(duct_lo), duct_force_row_.dot(duct_hi));  // N
  if (F_h != demand.F_h) flags |= allocation_flag::kForward;

  // 2. Torque demand about the CoM, N m in B (cutting: tau_CoM = tau_C + r_C x F, M11).
  Vec3 U_com_B = demand.U_B;
  if (mode == AllocationMode::Cutting)
    U_com_B += pivot_axes_.cwiseProduct(contact_point_B_.cross(Vec3(F_h, 0.0, -demand.F_t)));

  // 3. Every exact solution lies on one line, parametrised by the duct yaw share u = U_hz (N m):
  // ducts w^2 = duct_w_sq0 + u duct_inv_.col(1) (M6), main w^2 = main_w_sq0 + u main_per_duct_yaw_.
  const Vec<2> duct_w_sq0 = F_h * duct_inv_.col(0);
  Interval duct_yaw = lineInBox<2>(duct_w_sq0, duct_inv_.col(1), duct_lo, duct_hi);
  if (duct_yaw.empty()) duct_yaw.lo = duct_yaw.hi = 0.5 * (duct_yaw.lo + duct_yaw.hi);  // F_h at a limit: rounding
  Vec<4> main_demand0;  // [F_t (N); tau_B (N m)] left for the main rotors when u = 0
  main_demand0 << demand.F_t, U_com_B - duct_torque_B_ * duct_w_sq0;
  const Vec<4> main_w_sq0 = main_inv_ * main_demand0;
  const Interval main_yaw = lineInBox<4>(main_w_sq0, main_per_duct_yaw_, main_lo, main_hi);
  const Interval exact = intersect(duct_yaw, main_yaw);

  const double g = mode == AllocationMode::Cutting ? gamma_cut_ : gamma_;
  const double u_pref = (1.0 - g) * U_com_B.z();  // eq 17: U_hz = (1 - gamma) U_z
  double u = 0.0;
  Vec<4> main_w_sq;
  if (!exact.empty()) {
    // Feasible: the share closest to eq 17 (the unmet duct share goes to the main rotors, M7).
    u = clamp(u_pref, exact.lo, exact.hi);
    main_w_sq = main_w_sq0 + u * main_per_duct_yaw_;
  } else {
    // Infeasible. If only the yaw split is at fault, the ducts give as much yaw as they can
    // towards the main rotors' feasible range; if the main rotors fail for every split, the
    // ducts take as much of U_z as they can. The main rotors then apply their priorities.
    if (!main_yaw.empty())
      u = main_yaw.hi < duct_yaw.lo ? duct_yaw.lo : duct_yaw.hi;
    else
      u = clamp(U_com_B.z(), duct_yaw.lo, duct_yaw.hi);
    Vec<4> main_demand = main_demand0;
    main_demand.tail<3>() -= u * duct_torque_per_yaw_B_;
    main_w_sq = prioritiseMainRotors(main_demand, flags);
  }
  if (u != u_pref) flags |= allocation_flag::kYawShareMoved;
  if (mode == AllocationMode::Cutting && cut_yaw_limit_ < 1.0) main_w_sq = limitCutYaw(main_w_sq, flags);

  // Rounding only: the line search fits. (Main rotors and ducts clamped apart, the same
  // element-wise operations as on the joined vector, without building it first.)
  const Vec<2> duct_w_sq = duct_w_sq0 + u * duct_inv_.col(1);
  out.w_sq.head<kMainRotors>() = main_w_sq.cwiseMax(main_lo).cwiseMin(main_hi);
  out.w_sq.tail<kDucts>() = duct_w_sq.cwiseMax(duct_lo).cwiseMin(duct_hi);
  out.w_cmd = out.w_sq.cwiseSqrt();
  out.achieved = wrenchOf(out.w_sq, mode);
  out.flags = flags;
  out.saturated = (flags & allocation_flag::kSacrificed) != 0;
  if (out.saturated) {
    const Vec<5> x_demand = toVector(demand);
    const double miss = (x_demand - toVector(out.achieved)).norm();
    const double scale = x_demand.norm();
    const double rel = scale > 0.0 ? miss / scale : 1.0;
    // Strictly positive whenever something was sacrificed, even if the miss rounds to 0.
    out.saturation = clamp(rel, std::numeric_limits<double>::min(), 1.0);
  }
  return out;
}

double hoverSpeed(const Airframe& a, double gravity) {
  double lift_per_w_sq = 0.0;  // N s^2/rad^2, sum of the main rotors' C_T
  for (int k = 0; k < kMainRotors; ++k) lift_per_w_sq += a.rotors[k].thrust_coefficient;
  return std::sqrt(a.mass * gravity / lift_per_w_sq);
}

}  // namespace amfce
