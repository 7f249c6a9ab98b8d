// Control allocation (eq 12-18, 31-33; errata M4-M7, M11): closed forms, round trips,
// saturation priorities and the cutting-mode map.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "amfce/model/allocation.hpp"

using namespace amfce;

namespace {

constexpr double kGamma = 0.5;     // eq 17 split used here; the paper only says gamma in (0, 1)
constexpr double kGravity = 9.81;  // m/s^2
namespace af = allocation_flag;

Airframe airframeWith(const Vec3& com_offset_B = Vec3::Zero(), double y_r = 1.54) {
  PlantParams p;
  p.vehicle.com_offset = com_offset_B;
  p.vehicle.y_r = y_r;
  return makeAirframe(p);
}

/// A CoM offset (m, in B) large enough to couple every axis.
const Vec3 kComOffset_B(0.06, -0.04, 0.08);

/// eq 32 as printed: [w1^2..w4^2] = 1/4 S diag(1/C_T, sqrt2/(d C_T), sqrt2/(d C_T), 1/C_M) [F_t U_x U_y U_cz].
Mat<4, 4> eq32(double C_T, double C_M, double d) {
  Mat<4, 4> S;
  S << 1, -1, 1, 1,  //
      1, -1, -1, -1,  //
      1, 1, -1, 1,    //
      1, 1, 1, -1;
  const double r2 = std::sqrt(2.0);
  const Vec<4> diag(1.0 / C_T, r2 / (d * C_T), r2 / (d * C_T), 1.0 / C_M);
  return 0.25 * S * diag.asDiagonal();
}

/// eq 33 as printed: [w5^2; w6^2] = C_Th/2 [1 1; 1 -1] diag(1, 1/y_r) [F_h; U_hz].
Mat<2, 2> eq33Printed(double C_Th, double y_r) {
  Mat<2, 2> S;
  S << 1, 1, 1, -1;
  return 0.5 * C_Th * S * Vec<2>(1.0, 1.0 / y_r).asDiagonal();
}

/// eq 33 corrected (M6): w5^2 = (y_r F_h + U_hz)/((y_l+y_r) C_Th), w6^2 = (y_l F_h - U_hz)/((y_l+y_r) C_Th).
Mat<2, 2> eq33M6(double C_Th, double y_l, double y_r) {
  Mat<2, 2> M;
  M << y_r, 1.0, y_l, -1.0;
  return M / ((y_l + y_r) * C_Th);
}

template <class A, class B>
double relErr(const A& a, const B& b) {
  return (a - b).norm() / b.norm();
}

bool inLimits(const RotorVec& w_sq, const Airframe& a) {
  for (int k = 0; k < kRotors; ++k) {
    if (w_sq[k] < a.speed_min[k] * a.speed_min[k] || w_sq[k] > a.speed_max[k] * a.speed_max[k]) return false;
  }
  return true;
}

/// Independent feasibility oracle: is there any W in the speed box with A W = x? A (5 x 6) has a
/// one-dimensional null space, so the solutions are W_p + lambda n; intersect that line with the box.
bool existsExactSolution(const Mat<5, kRotors>& A, const Vec<5>& x, const Airframe& a) {
  const Eigen::FullPivLU<Mat<5, 5>> lu(A.leftCols<5>());
  RotorVec W_p, n;
  W_p << lu.solve(x), 0.0;
  n << lu.solve(-A.col(5)), 1.0;
  double lo = -1e300, hi = 1e300;
  for (int k = 0; k < kRotors; ++k) {
    const double w_lo = a.speed_min[k] * a.speed_min[k], w_hi = a.speed_max[k] * a.speed_max[k];
    if (n[k] == 0.0) {
      if (W_p[k] < w_lo || W_p[k] > w_hi) return false;
      continue;
    }
    double l1 = (w_lo - W_p[k]) / n[k], l2 = (w_hi - W_p[k]) / n[k];
    if (l1 > l2) std::swap(l1, l2);
    lo = std::max(lo, l1);
    hi = std::min(hi, l2);
  }
  return lo <= hi;
}

/// Demand about O_C equivalent to a CoM demand (tau_C = tau_CoM - r_C x F, M11).
AllocationInput toContact(const AllocationInput& x_com, const Vec3& r_C_B) {
  AllocationInput x = x_com;
  x.U_B = x_com.U_B - r_C_B.cross(Vec3(x_com.F_h, 0.0, -x_com.F_t));
  return x;
}

}  // namespace

// eq 13 and eq 32: the hover demand (F_t = m g, no torque) gives four equal main-rotor speeds
// sqrt(m g / 4 C_T) and the physical map (eq 18, M4) returns m g and zero torque.
TEST(Allocation, HoverGivesEqualSpeedsEq13Eq32) {
  const Airframe a = airframeWith();
  const Allocator alloc(a, kGamma, a.saw_tip_B);
  const double mg = a.mass * kGravity;  // N
  const AllocationResult r = alloc.allocate({mg, 0.0, Vec3::Zero()}, AllocationMode::FreeFlight);

  const double w_hover = hoverSpeed(a, kGravity);  // rad/s
  EXPECT_NEAR(w_hover, 1807.68, 0.01);
  EXPECT_NEAR(w_hover, std::sqrt(mg / (4.0 * a.rotors[0].thrust_coefficient)), 1e-12 * w_hover);
  for (int k = 0; k < kMainRotors; ++k) EXPECT_NEAR(r.w_cmd[k], w_hover, 1e-9 * w_hover) << "rotor " << k + 1;

  const AllocationInput x = alloc.wrenchOf(r.w_sq, AllocationMode::FreeFlight);
  EXPECT_NEAR(x.F_t, mg, 1e-9 * mg);
  EXPECT_LE(x.U_B.norm(), 1e-9 * mg * a.rotors[0].position_B.norm());
  // Same through the airframe's effectiveness matrix: F_B = (F_h, 0, -m g), tau_B = 0.
  const Vec<6> wrench = effectivenessMatrix(a) * r.w_sq;
  EXPECT_NEAR(-wrench[2], mg, 1e-9 * mg);
  EXPECT_LE(wrench.tail<3>().norm(), 1e-9 * mg * a.rotors[0].position_B.norm());

  // Ducts at their idle speed. If the idle thrust 2 C_Th speed_min^2 is above the demanded
  // F_h = 0 (M7), F_h is reported as the only sacrificed axis; otherwise nothing is.
  const double F_h_idle = 2.0 * a.rotors[4].thrust_coefficient * a.speed_min[4] * a.speed_min[4];  // N
  EXPECT_DOUBLE_EQ(r.w_cmd[4], a.speed_min[4]);
  EXPECT_DOUBLE_EQ(r.w_cmd[5], a.speed_min[5]);
  EXPECT_NEAR(x.F_h, F_h_idle, 1e-12);
  EXPECT_EQ(r.flags, F_h_idle > 0.0 ? af::kForward : 0);
  EXPECT_EQ(r.saturated, F_h_idle > 0.0);
  EXPECT_NEAR(r.saturation, F_h_idle / mg, 1e-9);
}

// eq 18 (M4) and eq 31 (M11): A * A^-1 = I in both modes, with and without a CoM offset, and
// random feasible demands come back through wrenchOf(allocate(x)) to rounding.
TEST(Allocation, RoundTripEq18Eq31) {
  std::mt19937 rng(20240611u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const Vec3& offset : {Vec3(Vec3::Zero()), kComOffset_B}) {
    const Airframe a = airframeWith(offset);
    const Allocator alloc(a, kGamma, a.saw_tip_B);
    const double mg = a.mass * kGravity;
    for (AllocationMode mode : {AllocationMode::FreeFlight, AllocationMode::Cutting}) {
      const Mat<5, 5> product = alloc.map(mode) * alloc.inverseMap(mode);
      EXPECT_LE((product - Mat<5, 5>::Identity()).cwiseAbs().maxCoeff(), 1e-12);

      int accepted = 0;
      double worst = 0.0;  // N or N m
      for (int i = 0; i < 4000; ++i) {
        AllocationInput x_com{mg * (1.0 + 0.5 * unit(rng)), 23.0 + 22.0 * unit(rng),
                              Vec3(60.0 * unit(rng), 60.0 * unit(rng), 8.0 * unit(rng))};
        const AllocationInput x = mode == AllocationMode::Cutting ? toContact(x_com, a.saw_tip_B) : x_com;
        const RotorVec W_lin = alloc.inverseMap(mode) * toVector(x);
        if (!inLimits(W_lin, a)) continue;  // keep the demands the eq 17 split meets directly
        ++accepted;
        const AllocationResult r = alloc.allocate(x, mode);
        EXPECT_FALSE(r.saturated);
        EXPECT_EQ(r.saturation, 0.0);
        EXPECT_EQ(r.flags, 0);
        EXPECT_LE(relErr(r.w_sq, W_lin), 1e-12);
        const Vec<5> back = toVector(alloc.wrenchOf(r.w_sq, mode));
        worst = std::max(worst, (back - toVector(x)).cwiseAbs().maxCoeff());
      }
      EXPECT_GT(accepted, 400);
      EXPECT_LE(worst, 1e-11) << "accepted " << accepted;
    }
  }
}

// eq 32 (M5) and eq 33 (M6): the numeric inverses equal the closed forms for zero CoM offset,
// eq 33 as printed gives D * eq33 = C_Th^2 I, and eq 18 with M4 is the physical map.
TEST(Allocation, ClosedFormsEq32Eq33) {
  const PlantParams p;
  const double C_T = p.rotors.thrust_coefficient, C_M = p.rotors.drag_coefficient;
  const double C_Th = p.ducts.thrust_coefficient, C_Mh = p.ducts.drag_coefficient;
  const double d = p.vehicle.arm_length, y_l = p.vehicle.y_l, y_r = p.vehicle.y_r;
  const Airframe a = airframeWith();
  const Allocator alloc(a, kGamma, a.saw_tip_B);

  // eq 32 (4 x 4) and corrected eq 33 (2 x 2).
  EXPECT_LE(relErr(alloc.mainRotorInverse(), eq32(C_T, C_M, d)), 1e-12);
  EXPECT_LE(relErr(alloc.ductInverse(), eq33M6(C_Th, y_l, y_r)), 1e-12);
  const Airframe a_asym = airframeWith(Vec3::Zero(), 1.30);  // y_r != y_l: M6 in general
  const Allocator alloc_asym(a_asym, kGamma, a_asym.saw_tip_B);
  EXPECT_LE(relErr(alloc_asym.ductInverse(), eq33M6(C_Th, y_l, 1.30)), 1e-12);

  // eq 33 as printed is wrong by C_Th^2 (M6): D * eq33 = C_Th^2 I, D = [C_Th C_Th; y_l C_Th -y_r C_Th].
  Mat<2, 2> D;
  D << C_Th, C_Th, y_l * C_Th, -y_r * C_Th;
  const Mat<2, 2> printed = eq33Printed(C_Th, y_r);
  EXPECT_LE(relErr(D * printed, Mat<2, 2>(C_Th * C_Th * Mat<2, 2>::Identity())), 1e-12);
  EXPECT_LE(relErr(printed, Mat<2, 2>(C_Th * C_Th * alloc.ductInverse())), 1e-12);
  EXPECT_GT(relErr(printed, alloc.ductInverse()), 0.999);  // off by 1/C_Th^2 = 6e10
  // Even rescaled, printed eq 33 only holds for y_l = y_r.
  EXPECT_GT(relErr(Mat<2, 2>(eq33Printed(C_Th, 1.30) / (C_Th * C_Th)), alloc_asym.ductInverse()), 0.05);

  // eq 18 with M4 (gamma removed from the U_z row), plus the ducts' drag torque about X_B (M15).
  const double C_F = std::sqrt(2.0) * d * C_T / 2.0;
  Mat<5, kRotors> A18;
  A18 << C_T, C_T, C_T, C_T, 0, 0,             //
      0, 0, 0, 0, C_Th, C_Th,                  //
      -C_F, -C_F, C_F, C_F, -C_Mh, C_Mh,       //
      C_F, -C_F, -C_F, C_F, 0, 0,              //
      C_M, -C_M, C_M, -C_M, C_Th * y_l, -C_Th * y_r;
  EXPECT_LE(relErr(alloc.physicalMap(), A18), 1e-12);

  // The unsaturated inverse is eq 32 fed with U_cz = gamma U_z (eq 17) and M6 fed with
  // U_hz = (1 - gamma) U_z; the main rotors also cancel the ducts' drag torque about X_B.
  const Mat<4, 4> P32 = eq32(C_T, C_M, d);
  const Mat<2, 2> P33 = eq33M6(C_Th, y_l, y_r);
  Mat<kRotors, 5> G = Mat<kRotors, 5>::Zero();
  G.block<4, 1>(0, 0) = P32.col(0);
  G.block<4, 2>(0, 2) = P32.middleCols<2>(1);
  G.block<2, 1>(4, 1) = P33.col(0);
  G.block<2, 1>(4, 4) = (1.0 - kGamma) * P33.col(1);
  const double duct_drag_per_Uz = -C_Mh * G(4, 4) + C_Mh * G(5, 4);  // N m about X_B per N m of U_z
  G.block<4, 1>(0, 4) = kGamma * P32.col(3) - duct_drag_per_Uz * P32.col(1);
  EXPECT_LE(relErr(alloc.inverseMap(AllocationMode::FreeFlight), G), 1e-12);
}

// Saturation (M7, eq 12 and 17): all w^2 stay within limits; priorities roll/pitch > thrust > yaw;
// unmet duct yaw goes to the main rotors; saturation > 0 exactly when no exact solution exists.
TEST(Allocation, InfeasibleDemandsFollowPrioritiesM7) {
  const Airframe a = airframeWith();
  const Allocator alloc(a, kGamma, a.saw_tip_B);
  const double mg = a.mass * kGravity;
  const AllocationMode ff = AllocationMode::FreeFlight;

  // Huge roll/pitch torque, hover thrust: the roll/pitch direction is kept, the lift is sacrificed.
  {
    const AllocationInput x{mg, 10.0, Vec3(400.0, -250.0, 0.0)};
    const AllocationResult r = alloc.allocate(x, ff);
    EXPECT_TRUE(inLimits(r.w_sq, a));
    EXPECT_EQ(r.flags, af::kRollPitch | af::kThrust);
    const Vec3& U = r.achieved.U_B;
    EXPECT_LE(std::fabs(U.x() * x.U_B.y() - U.y() * x.U_B.x()), 1e-9 * U.head<2>().norm() * x.U_B.head<2>().norm());
    EXPECT_GT(U.head<2>().dot(x.U_B.head<2>()), 0.0);
    EXPECT_LT(U.head<2>().norm(), x.U_B.head<2>().norm());
    EXPECT_LT(r.achieved.F_t, mg);
    EXPECT_NEAR(U.z(), 0.0, 1e-9);
    EXPECT_NEAR(r.achieved.F_h, 10.0, 1e-9);
    EXPECT_GT(r.saturation, 0.0);
    EXPECT_LE(r.saturation, 1.0);
  }
  // Huge yaw, hover thrust: F_t, F_h, U_x and U_y are met exactly, only U_z is reduced.
  {
    const AllocationInput x{mg, 10.0, Vec3(5.0, -3.0, 100.0)};
    const AllocationResult r = alloc.allocate(x, ff);
    EXPECT_TRUE(inLimits(r.w_sq, a));
    EXPECT_EQ(r.flags, af::kYaw | af::kYawShareMoved);
    EXPECT_NEAR(r.achieved.F_t, mg, 1e-9 * mg);
    EXPECT_NEAR(r.achieved.F_h, 10.0, 1e-9);
    EXPECT_NEAR(r.achieved.U_B.x(), 5.0, 1e-9);
    EXPECT_NEAR(r.achieved.U_B.y(), -3.0, 1e-9);
    EXPECT_GT(r.achieved.U_B.z(), 0.0);
    EXPECT_LT(r.achieved.U_B.z(), 100.0);
    // The ducts give all the yaw they can at F_h = 10 N: one of them at a speed limit.
    const bool duct_at_limit = r.w_sq[4] == a.speed_max[4] * a.speed_max[4] || r.w_sq[5] == a.speed_min[5] * a.speed_min[5];
    EXPECT_TRUE(duct_at_limit);
    EXPECT_GT(r.saturation, 0.0);
  }
  // F_h = 0 with a yaw demand (M7): the ducts idle and the main rotors give the whole U_z, both
  // for ducts that may stop (F_h = 0 met) and for ducts with an idle speed (F_h sacrificed).
  for (const double duct_idle : {0.0, 100.0}) {  // rad/s
    PlantParams p;
    p.ducts.speed_min = duct_idle;
    const Airframe b = makeAirframe(p);
    const Allocator alloc_b(b, kGamma, b.saw_tip_B);
    const AllocationInput x{mg, 0.0, Vec3(0.0, 0.0, 1.0)};
    const AllocationResult r = alloc_b.allocate(x, ff);
    EXPECT_TRUE(inLimits(r.w_sq, b));
    EXPECT_DOUBLE_EQ(r.w_cmd[4], duct_idle);
    EXPECT_DOUBLE_EQ(r.w_cmd[5], duct_idle);
    EXPECT_EQ(r.flags, (duct_idle > 0.0 ? af::kForward : 0) | af::kYawShareMoved);
    EXPECT_EQ(r.saturation > 0.0, duct_idle > 0.0);
    EXPECT_NEAR(r.achieved.U_B.z(), 1.0, 1e-9);
    const Vec<6> main_wrench = effectivenessMatrix(b).leftCols<kMainRotors>() * r.w_sq.head<kMainRotors>();
    EXPECT_NEAR(main_wrench[5], 1.0, 1e-9);  // N m about Z_B from the main rotors alone
    EXPECT_NEAR(r.achieved.F_t, mg, 1e-9 * mg);
    EXPECT_NEAR(r.achieved.U_B.head<2>().norm(), 0.0, 1e-9);
  }
  // Non-finite demand components are dropped and reported; the command stays within limits.
  {
    const AllocationResult r = alloc.allocate({mg, 10.0, Vec3(std::nan(""), 0.0, 0.0)}, ff);
    EXPECT_TRUE(r.w_sq.allFinite());
    EXPECT_TRUE(inLimits(r.w_sq, a));
    EXPECT_TRUE(r.flags & af::kRollPitch);
  }
  // Random demands over a wide range, both modes, with and without a CoM offset:
  // saturation > 0 exactly when the oracle finds no exact solution in the speed box.
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const Vec3& offset : {Vec3(Vec3::Zero()), kComOffset_B}) {
    const Airframe b = airframeWith(offset);
    const Allocator alloc_b(b, kGamma, b.saw_tip_B);
    for (AllocationMode mode : {AllocationMode::FreeFlight, AllocationMode::Cutting}) {
      int feasible = 0, infeasible = 0;
      for (int i = 0; i < 4000; ++i) {
        const AllocationInput x_com{mg * (1.0 + unit(rng)), 27.0 + 33.0 * unit(rng),
                                    Vec3(150.0 * unit(rng), 150.0 * unit(rng), 25.0 * unit(rng))};
        const AllocationInput x = mode == AllocationMode::Cutting ? toContact(x_com, b.saw_tip_B) : x_com;
        const AllocationResult r = alloc_b.allocate(x, mode);
        ASSERT_TRUE(inLimits(r.w_sq, b));
        const bool exists = existsExactSolution(alloc_b.map(mode), toVector(x), b);
        EXPECT_EQ(r.saturation > 0.0, !exists) << "sample " << i;
        EXPECT_EQ(r.saturated, !exists);
        EXPECT_LE(r.saturation, 1.0);
        if (exists) {
          ++feasible;
          EXPECT_LE((toVector(r.achieved) - toVector(x)).cwiseAbs().maxCoeff(), 1e-9);
        } else {
          ++infeasible;
        }
      }
      EXPECT_GT(feasible, 100);
      EXPECT_GT(infeasible, 100);
    }
  }
}

// eq 31 (M11): in cutting mode the torque about O_C is tau_CoM - r_C x F; the printed pitch row
// (-l C_T, -(l + sqrt2 d) C_T, -(l + sqrt2 d) C_T, -l C_T) holds for zero CoM offset with
// l = x_c - d/sqrt2, and its inverse is eq 32 with U_y replaced by U_y + x_c F_t.
TEST(Allocation, CuttingMapAboutContactPointEq31) {
  // Physics, with a CoM offset and a contact point off every axis.
  {
    const Airframe a = airframeWith(kComOffset_B);
    const Vec3 r_C_B(2.0, 0.05, 0.10);  // m
    const Allocator alloc(a, kGamma, r_C_B);
    const Mat<6, kRotors> E = effectivenessMatrix(a);
    std::mt19937 rng(31u);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int i = 0; i < 100; ++i) {
      RotorVec W;
      for (int k = 0; k < kRotors; ++k) W[k] = a.speed_max[k] * a.speed_max[k] * unit(rng);
      const Vec<6> wrench = E * W;
      const Vec3 F_B = wrench.head<3>(), tau_com_B = wrench.tail<3>();
      const AllocationInput x = alloc.wrenchOf(W, AllocationMode::Cutting);
      const double scale = tau_com_B.norm() + r_C_B.norm() * F_B.norm();  // N m
      EXPECT_LE((x.U_B - (tau_com_B - r_C_B.cross(F_B))).norm(), 1e-12 * scale);
      // Directly from the rotor geometry: sum (p_k - r_C) x f_k - C_M,k s_k, per w_k^2.
      Vec3 tau_C_B = Vec3::Zero();
      for (int k = 0; k < kRotors; ++k) {
        const SpinningPart& rk = a.rotors[k];
        tau_C_B += W[k] * ((rk.position_B - r_C_B).cross(rk.thrust_coefficient * rk.thrust_dir_B) -
                           rk.drag_coefficient * rk.spin_axis_B);
      }
      EXPECT_LE((x.U_B - tau_C_B).norm(), 1e-12 * scale);
      EXPECT_NEAR(x.F_t, -F_B.z(), 1e-12 * F_B.norm());
      EXPECT_NEAR(x.F_h, F_B.x(), 1e-12 * F_B.norm());
    }
  }
  // eq 31 as printed, zero CoM offset, contact point at the saw tip (on the X_B-Z_B plane).
  const PlantParams p;
  const double C_T = p.rotors.thrust_coefficient, C_M = p.rotors.drag_coefficient, d = p.vehicle.arm_length;
  const Airframe a = airframeWith();
  const Allocator alloc(a, kGamma, a.saw_tip_B);
  const double x_c = a.saw_tip_B.x(), z_c = a.saw_tip_B.z();  // m
  const double l = x_c - d / std::sqrt(2.0);                   // m, rotors 1-4 line to O_C
  EXPECT_NEAR(l, 1.0313, 1e-4);
  const double C_F = std::sqrt(2.0) * d * C_T / 2.0, a2 = l + std::sqrt(2.0) * d;
  Mat<4, 4> A31;
  A31 << C_T, C_T, C_T, C_T,                 //
      -C_F, -C_F, C_F, C_F,                  //
      -l * C_T, -a2 * C_T, -a2 * C_T, -l * C_T,  //
      C_M, -C_M, C_M, -C_M;
  Mat<4, 4> A_cut;
  A_cut.row(0) = alloc.cuttingMap().block<1, 4>(0, 0);
  A_cut.bottomRows<3>() = alloc.cuttingMap().block<3, 4>(2, 0);
  EXPECT_LE(relErr(A_cut, A31), 1e-12);

  // M11: inverse(eq 31) = eq 32 applied to [F_t, U_x, U_y + x_c F_t, U_cz].
  Mat<4, 4> K = Mat<4, 4>::Identity();
  K(2, 0) = x_c;
  const Mat<4, 4> P32 = eq32(C_T, C_M, d);
  EXPECT_LE(relErr(Mat<4, 4>(A31.inverse()), Mat<4, 4>(P32 * K)), 1e-12);

  // The allocator in cutting mode: U_z = 0 keeps the ducts equal (no M15 drag), so the main
  // rotors follow eq 32 with U_y + x_c F_t + z_c F_h (z_c F_h: the duct thrust's lever about O_C).
  const double mg = a.mass * kGravity;
  const AllocationInput x{mg, 12.0, Vec3(4.0, -x_c * mg - z_c * 12.0 + 6.0, 0.0)};
  const AllocationResult r = alloc.allocate(x, AllocationMode::Cutting);
  EXPECT_FALSE(r.saturated);
  const Vec<4> expected = P32 * Vec<4>(mg, 4.0, 6.0, 0.0);
  EXPECT_LE(relErr(r.w_sq.head<4>(), expected), 1e-12);
  EXPECT_LE((toVector(r.achieved) - toVector(x)).cwiseAbs().maxCoeff(), 1e-9);
}

// The physical kerf: the vehicle pivots about O_C in pitch only, so the cutting map's roll and
// yaw rows stay the torques about the CoM, its pitch row is eq 31's, and the unsaturated inverse
// still inverts the map; a demand round-trips through allocate() in cutting mode.
TEST(Allocation, CuttingMapPivotsOnlyAboutTheGivenAxes) {
  const Airframe a = airframeWith(kComOffset_B);
  const Vec3 r_C_B(2.0, 0.05, 0.10);  // m
  Allocator pitch_only(a, kGamma, r_C_B);
  pitch_only.setContactPoint(r_C_B, Vec3(0.0, 1.0, 0.0));
  const Allocator all_axes(a, kGamma, r_C_B);
  const Mat<5, kRotors>& M = pitch_only.cuttingMap();
  EXPECT_LE(relErr(Mat<1, kRotors>(M.row(2)), Mat<1, kRotors>(pitch_only.physicalMap().row(2))), 1e-15);  // U_x
  EXPECT_LE(relErr(Mat<1, kRotors>(M.row(4)), Mat<1, kRotors>(pitch_only.physicalMap().row(4))), 1e-15);  // U_z
  EXPECT_LE(relErr(Mat<1, kRotors>(M.row(3)), Mat<1, kRotors>(all_axes.cuttingMap().row(3))), 1e-15);     // U_y about O_C
  const Mat<5, 5> I = M * pitch_only.inverseMap(AllocationMode::Cutting);
  EXPECT_LE((I - Mat<5, 5>::Identity()).norm(), 1e-10);
  AllocationInput demand{190.0, 8.0, Vec3(0.4, -380.0, -1.5)};  // N, N, N m (pitch about O_C)
  const AllocationResult r = pitch_only.allocate(demand, AllocationMode::Cutting);
  ASSERT_FALSE(r.saturated);
  const AllocationInput back = pitch_only.wrenchOf(r.w_sq, AllocationMode::Cutting);
  EXPECT_NEAR(back.F_t, demand.F_t, 1e-9);
  EXPECT_NEAR(back.F_h, demand.F_h, 1e-9);
  EXPECT_LE((back.U_B - demand.U_B).norm(), 1e-8);
  EXPECT_THROW(pitch_only.setContactPoint(r_C_B, Vec3(0.0, 0.5, 0.0)), std::invalid_argument);
}

// gamma_cut: while cutting the ducts push the feed force and can take the yaw with their lever
// y_l; with gamma_cut = 0 they take all of it (the main rotors' yaw pattern stays zero), while
// free flight keeps gamma's split.
TEST(Allocation, CuttingYawShareFollowsGammaCut) {
  const Airframe a = airframeWith();
  const Allocator alloc(a, 0.3, a.saw_tip_B, 0.0);
  EXPECT_EQ(alloc.gamma(), 0.3);
  EXPECT_EQ(alloc.gammaCut(), 0.0);
  const AllocationInput demand{192.0, 8.0, Vec3(0.0, -390.0, 3.0)};  // N, N, N m
  const AllocationResult cut = alloc.allocate(demand, AllocationMode::Cutting);
  ASSERT_FALSE(cut.saturated);
  const RotorVec& W = cut.w_sq;
  // The main rotors' yaw pattern w1^2 - w2^2 + w3^2 - w4^2 (eq 14) carries none of U_z.
  EXPECT_NEAR(W[0] - W[1] + W[2] - W[3], 0.0, 1e-6 * W.head<4>().sum());
  const AllocationInput back = alloc.wrenchOf(W, AllocationMode::Cutting);
  EXPECT_NEAR(back.U_B.z(), 3.0, 1e-9);
  // Free flight: the ducts' preferred share is (1 - gamma) U_z, the rest on the main rotors.
  const AllocationResult ff = alloc.allocate(AllocationInput{192.0, 8.0, Vec3(0.0, 0.0, 3.0)}, AllocationMode::FreeFlight);
  ASSERT_FALSE(ff.saturated);
  EXPECT_GT(std::fabs(ff.w_sq[0] - ff.w_sq[1] + ff.w_sq[2] - ff.w_sq[3]), 1e3);
  EXPECT_THROW(Allocator(a, 0.3, a.saw_tip_B, 1.5), std::invalid_argument);
}

// cut_yaw_speed_limit: while cutting, the main rotors' yaw pattern may take no rotor above
// fraction * speed_max (nor nearer speed_min than the same margin); thrust, roll and pitch keep
// the whole range and are met exactly, the yaw is what gives. Free flight is untouched.
TEST(Allocation, CuttingYawSpeedLimitKeepsTheMainRotorsYawInsideItsBand) {
  const Airframe a = airframeWith();
  Allocator full(a, 0.3, a.saw_tip_B, 0.0);
  full.setContactPoint(a.saw_tip_B, Vec3(0.0, 1.0, 0.0));  // the physical kerf: only pitch about O_C
  Allocator limited = full;
  limited.setCutYawSpeedLimit(0.9);
  EXPECT_EQ(limited.cutYawSpeedLimit(), 0.9);
  // At contact the ducts barely push (F_h 0.5 N): nearly all of U_z falls to the main rotors.
  const AllocationInput demand{190.0, 0.5, Vec3(0.0, -385.0, 4.0)};  // N, N, N m (pitch about O_C)
  const AllocationResult r_full = full.allocate(demand, AllocationMode::Cutting);
  const AllocationResult r_lim = limited.allocate(demand, AllocationMode::Cutting);
  const double w_max = a.speed_max[0];
  ASSERT_GT(r_full.w_cmd.head<4>().maxCoeff(), 0.9 * w_max);  // the case the limit is for
  EXPECT_LE(r_lim.w_cmd.head<4>().maxCoeff(), 0.9 * w_max + 1e-9);
  EXPECT_NEAR(r_lim.w_cmd.head<4>().maxCoeff(), 0.9 * w_max, 1e-6);  // the band is used to its edge
  EXPECT_GE(r_lim.w_cmd.head<4>().minCoeff(), a.speed_min[0] + 0.1 * w_max - 1e-9);
  EXPECT_TRUE(r_lim.flags & af::kYaw);
  const AllocationInput b_full = full.wrenchOf(r_full.w_sq, AllocationMode::Cutting);
  const AllocationInput b_lim = limited.wrenchOf(r_lim.w_sq, AllocationMode::Cutting);
  EXPECT_NEAR(b_lim.F_t, b_full.F_t, 1e-9);
  EXPECT_NEAR(b_lim.F_h, b_full.F_h, 1e-9);
  EXPECT_NEAR(b_lim.U_B.x(), b_full.U_B.x(), 1e-9);
  EXPECT_NEAR(b_lim.U_B.y(), b_full.U_B.y(), 1e-8);
  EXPECT_GT(b_lim.U_B.z(), 0.0);                   // less yaw, the same way
  EXPECT_LT(b_lim.U_B.z(), b_full.U_B.z() - 0.1);  // N m
  // A demand whose yaw fits in the band is allocated bit for bit as without the limit.
  const AllocationInput small{190.0, 0.5, Vec3(0.0, -385.0, 0.3)};
  EXPECT_EQ(limited.allocate(small, AllocationMode::Cutting).w_sq, full.allocate(small, AllocationMode::Cutting).w_sq);
  // Free flight keeps the whole range.
  const AllocationInput ff{190.0, 0.0, Vec3(0.0, 0.0, 4.0)};
  EXPECT_EQ(limited.allocate(ff, AllocationMode::FreeFlight).w_sq, full.allocate(ff, AllocationMode::FreeFlight).w_sq);
  for (const double bad : {0.0, -0.5, 1.5, std::nan("")}) EXPECT_THROW(limited.setCutYawSpeedLimit(bad), std::invalid_argument);
}

// The band over many cutting demands, unsaturated or not: every rotor stays within its limits
// and, against the same demand without the limit, thrust, roll and pitch come out the same, the
// yaw only smaller; no rotor ends beyond the band further than it was without the limit, and one
// that the yaw drives outwards ends inside the band or no further out than thrust, roll and
// pitch alone put it.
TEST(Allocation, CuttingYawSpeedLimitNeverPushesARotorOutOfItsRange) {
  const Airframe a = airframeWith();
  Allocator full(a, 0.3, a.saw_tip_B, 0.0);
  full.setContactPoint(a.saw_tip_B, Vec3(0.0, 1.0, 0.0));
  Allocator limited = full;
  limited.setCutYawSpeedLimit(0.9);
  const RotorVec lo = a.speed_min.cwiseProduct(a.speed_min), hi = a.speed_max.cwiseProduct(a.speed_max);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int limited_cases = 0, beyond_band = 0;
  for (int n = 0; n < 4000; ++n) {
    const AllocationInput d{190.0 + 45.0 * U(rng), 5.0 + 5.0 * U(rng),
                            Vec3(40.0 * U(rng), -385.0 + 90.0 * U(rng), 6.0 * U(rng))};
    const AllocationResult rf = full.allocate(d, AllocationMode::Cutting);
    const AllocationResult rl = limited.allocate(d, AllocationMode::Cutting);
    ASSERT_TRUE(((rl.w_sq - lo).array() >= -1e-6).all() && ((hi - rl.w_sq).array() >= -1e-6).all()) << n;
    const AllocationInput bf = full.wrenchOf(rf.w_sq, AllocationMode::Cutting);
    const AllocationInput bl = limited.wrenchOf(rl.w_sq, AllocationMode::Cutting);
    ASSERT_NEAR(bl.F_t, bf.F_t, 1e-7) << n;
    ASSERT_NEAR(bl.F_h, bf.F_h, 1e-9) << n;
    ASSERT_NEAR(bl.U_B.x(), bf.U_B.x(), 1e-7) << n;
    ASSERT_NEAR(bl.U_B.y(), bf.U_B.y(), 1e-6) << n;
    ASSERT_LE(std::fabs(bl.U_B.z()), std::fabs(bf.U_B.z()) + 1e-9) << n;
    ASSERT_GE(bl.U_B.z() * bf.U_B.z(), -1e-12) << n;  // the same sense
    if (rl.w_sq != rf.w_sq) ++limited_cases;
    for (int k = 0; k < 4; ++k) {
      const double w = std::sqrt(rl.w_sq[k]), w_full = std::sqrt(rf.w_sq[k]);
      const double band_hi = 0.9 * a.speed_max[k], band_lo = a.speed_min[k] + 0.1 * a.speed_max[k];
      ASSERT_LE(w, std::max(band_hi, w_full) + 1e-6) << n << " rotor " << k;
      ASSERT_GE(w, std::min(band_lo, w_full) - 1e-6) << n << " rotor " << k;
      if (w > band_hi + 1e-6) ++beyond_band;
    }
  }
  EXPECT_GT(limited_cases, 400);  // the sample reaches the band often
  EXPECT_GT(beyond_band, 0);      // and thrust, roll and pitch alone beyond it sometimes
}
