// Physics of the plant (Sections 2.3-2.6): closed-form cases and invariants.
#include <gtest/gtest.h>

#include <random>

#include "amfce/model/plant.hpp"

using namespace amfce;

namespace {

PlantParams quietParams() {
  PlantParams p;
  p.ground.enabled = false;
  p.branch.present = false;
  p.rotors.speed_min = 0.0;
  p.ducts.speed_min = 0.0;
  return p;
}

RigidBodyState at(const Vec3& p_E, const Euler& e = {}) {
  RigidBodyState s;
  s.p_EB_E = p_E;
  s.q_EB = quaternionFromEuler(e);
  return s;
}

/// Constant torque in B for the pivot test.
struct ConstantTorque final : ExternalWrenchSource {
  Vec3 torque_B = Vec3::Zero();
  Vec3 force_E = Vec3::Zero();
  void wrench(double, const RigidBodyState&, Vec3& f_E, Vec3& t_B) const override {
    f_E = force_E;
    t_B = torque_B;
  }
};

}  // namespace

// eq 13: four main rotors at the hover speed sqrt(m g / 4 C_T) balance gravity exactly.
TEST(Plant, HoverEquilibriumHasZeroAcceleration) {
  Plant plant(quietParams());
  const double wh = plant.hoverSpeed();
  EXPECT_NEAR(wh, 1808.0, 1.0);  // errata M14
  RotorVec w;
  w << wh, wh, wh, wh, 0.0, 0.0;
  plant.reset(at({0, 0, -5}), w);
  PlantInput u;
  u.w_cmd = w;
  for (int i = 0; i < 1000; ++i) plant.step(u);
  const Wrench& tot = plant.forces().total;
  EXPECT_LT(tot.force_B.norm() / (plant.airframe().mass * 9.81), 1e-9);
  EXPECT_LT(tot.torque_B.norm(), 1e-9);
  EXPECT_LT((plant.state().body.p_EB_E - Vec3(0, 0, -5)).norm(), 1e-9);
  EXPECT_LT(plant.state().body.omega_B.norm(), 1e-12);
}

// eq 2 with no thrust: z(t) = z0 + g t^2 / 2 (RK4 is exact for a quadratic).
TEST(Plant, FreeFallFollowsClosedForm) {
  PlantParams p = quietParams();
  p.vehicle.drag_coefficient.setZero();
  Plant plant(p);
  plant.reset(at({1, 2, -100}), RotorVec::Zero());
  PlantInput u;
  for (int i = 0; i < 2000; ++i) plant.step(u);
  const double t = plant.time();
  EXPECT_NEAR(t, 2.0, 1e-12);
  EXPECT_NEAR(plant.state().body.p_EB_E.z(), -100.0 + 0.5 * 9.81 * t * t, 1e-9);
  EXPECT_NEAR(plant.state().body.v_EB_E.z(), 9.81 * t, 1e-9);
  EXPECT_NEAR(plant.state().body.p_EB_E.x(), 1.0, 1e-12);
}

// eq 7 torque-free (full Euler equation): kinetic energy and angular momentum in E are
// conserved. RK4 at 1 ms has local error ~ (|omega| dt)^5; with |omega| ~ 3 rad/s over
// 20 000 steps the drift bound is ~1e-9 relative; we assert 1e-8.
TEST(Plant, TorqueFreeTumblingConservesEnergyAndMomentum) {
  PlantParams p = quietParams();
  p.vehicle.inertia = Vec3(0.79, 5.79, 5.47);
  p.vehicle.inertia_products = Vec3(0.05, -0.1, 0.02);
  Plant plant(p);
  RigidBodyState s = at({0, 0, -10}, {0.3, -0.2, 1.0});
  s.omega_B = Vec3(2.0, 0.4, -1.5);  // near the unstable intermediate axis mix
  plant.reset(s, RotorVec::Zero());
  const Mat3& J = plant.airframe().inertia_B;
  auto energy = [&] { const Vec3& w = plant.state().body.omega_B; return 0.5 * w.dot(J * w); };
  auto momentum = [&] { return Vec3(plant.state().body.q_EB.toRotationMatrix() * J * plant.state().body.omega_B); };
  const double E0 = energy();
  const Vec3 H0 = momentum();
  PlantInput u;
  double max_qnorm_err = 0.0;
  for (int i = 0; i < 20000; ++i) {
    plant.step(u);
    max_qnorm_err = std::max(max_qnorm_err, std::fabs(plant.state().body.q_EB.norm() - 1.0));
  }
  EXPECT_LT(std::fabs(energy() - E0) / E0, 1e-8);
  EXPECT_LT((momentum() - H0).norm() / H0.norm(), 1e-8);
  EXPECT_LT(max_qnorm_err, 1e-14);
  // The motion must really be a tumble, not a trivial spin about a principal axis.
  EXPECT_GT((plant.state().body.omega_B - s.omega_B).norm(), 0.5);
}

// eq 6 (with M1: R_EB = (eq 1)^T, and M2: F_h along +X_B) for random attitudes and thrusts.
TEST(Plant, TranslationalAccelerationMatchesEq6) {
  PlantParams p = quietParams();
  Plant plant(p);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-0.6, 0.6), yaw(-3.1, 3.1), spd(300.0, 2400.0), dsp(0.0, 2500.0);
  const double m = p.vehicle.mass, g = p.environment.gravity;
  for (int trial = 0; trial < 50; ++trial) {
    const Euler e{ang(rng), ang(rng), yaw(rng)};
    RotorVec w;
    for (int k = 0; k < 4; ++k) w[k] = spd(rng);
    w[4] = dsp(rng);
    w[5] = dsp(rng);
    plant.reset(at({0, 0, -10}, e), w);
    PlantInput u;
    u.w_cmd = w;
    plant.step(u);
    const Vec3 acc = rotationFromEuler(e) * plant.forces().total.force_B / m;
    double f = 0.0;
    for (int k = 0; k < 4; ++k) f += p.rotors.thrust_coefficient * w[k] * w[k];
    const double fhl = p.ducts.thrust_coefficient * w[4] * w[4], fhr = p.ducts.thrust_coefficient * w[5] * w[5];
    const double cf = std::cos(e.phi), sf = std::sin(e.phi), ct = std::cos(e.theta), st = std::sin(e.theta);
    const double cp = std::cos(e.psi), sp = std::sin(e.psi);
    const Vec3 eq6((ct * cp * (fhl + fhr) - f * (cf * st * cp + sf * sp)) / m,
                   (ct * sp * (fhl + fhr) - f * (cf * st * sp - sf * cp)) / m,
                   g - (st * (fhl + fhr) + f * cf * ct) / m);
    EXPECT_LT((acc - eq6).norm(), 1e-10) << "trial " << trial;
  }
}

// eq 20-23 (M8): gyroscopic torque -omega x (J_k w_k s_k), hand-computed for each kind of part.
TEST(Plant, GyroscopicTorquesMatchEq23) {
  PlantParams p = quietParams();
  Plant plant(p);
  const double JR = p.rotors.spin_inertia, JH = p.ducts.spin_inertia, JC = p.saw.spin_inertia;
  RigidBodyState s = at({0, 0, -10});
  s.omega_B = Vec3(0.5, 0.3, -0.2);
  RotorVec w;
  w << 1000, 0, 0, 0, 2000, 0;
  plant.reset(s, w);
  plant.mutableState().saw_speed = 300.0;
  PlantInput u;
  u.w_cmd = w;
  plant.step(u);
  const ForceBreakdown& F = plant.forces();
  // eq 23: G_ax = J_R w_y (w1 - ...), G_ay = J_R w_x (-w1 + ...); rotor 1 spins about -Z_B.
  EXPECT_NEAR(F.gyro_rotors.torque_B.x(), JR * 0.3 * 1000, 1e-12);
  EXPECT_NEAR(F.gyro_rotors.torque_B.y(), -JR * 0.5 * 1000, 1e-12);
  EXPECT_NEAR(F.gyro_rotors.torque_B.z(), 0.0, 1e-12);
  // Ducts: G_ay = -J_H w_z (w5 - w6), G_az = J_H w_y (w5 - w6).
  EXPECT_NEAR(F.gyro_ducts.torque_B.x(), 0.0, 1e-12);
  EXPECT_NEAR(F.gyro_ducts.torque_B.y(), -JH * (-0.2) * 2000, 1e-12);
  EXPECT_NEAR(F.gyro_ducts.torque_B.z(), JH * 0.3 * 2000, 1e-12);
  // Saw (M8: Omega_c): G_ax = J_C w_y Omega_c, G_ay = -J_C w_x Omega_c.
  EXPECT_NEAR(F.gyro_saw.torque_B.x(), JC * 0.3 * 300, 1e-12);
  EXPECT_NEAR(F.gyro_saw.torque_B.y(), -JC * 0.5 * 300, 1e-12);
  // Magnitudes in numbers, so a sign slip in the axes cannot hide: 0.018, -0.03 N m.
  EXPECT_NEAR(F.gyro_rotors.torque_B.x(), 0.018, 1e-12);
  EXPECT_NEAR(F.gyro_rotors.torque_B.y(), -0.030, 1e-12);
}

// eq 24-25 (M9): a saw spinning up reacts on the body with +(J_C beta_dot + T_0) about +Z_B.
TEST(Plant, SawReactionTorqueMatchesEq25) {
  PlantParams p = quietParams();
  Plant plant(p);
  plant.reset(at({0, 0, -10}), RotorVec::Zero());
  PlantInput u;
  u.saw_on = true;
  plant.step(u);
  const ForceBreakdown& F = plant.forces();
  // At rest the motor gives its full torque T_max; T_0(0) = 0, so J_C beta_dot = T_max.
  EXPECT_NEAR(F.saw_motor_torque, p.saw.torque_max, 1e-12);
  EXPECT_NEAR(F.saw_reaction.torque_B.z(), p.saw.torque_max, 1e-12);
  EXPECT_NEAR(F.saw_reaction.torque_B.head<2>().norm(), 0.0, 1e-15);
  // Spin-up to the reference and a steady state where the reaction is T_0 alone.
  for (int i = 0; i < 10000; ++i) plant.step(u);
  EXPECT_NEAR(plant.state().saw_speed, p.saw.speed_ref, 0.5);
  EXPECT_NEAR(plant.forces().saw_reaction.torque_B.z(), p.saw.no_load_torque, 1e-3);
}

// Section 2.6, eq 30 (M11): with the tip held, a torque turns the body about the tip with the
// parallel-axis inertia J + m(|r|^2 I - r r^T), not about the CoM.
TEST(Plant, HeldTipPivotsWithParallelAxisInertia) {
  PlantParams p = quietParams();
  p.environment.gravity = 1e-9;
  p.vehicle.drag_coefficient.setZero();
  p.saw.tip_position = Vec3(2.0, 0.0, 0.0);
  p.branch.present = true;
  for (int axis : {1, 2}) {
    Plant plant(p);
    plant.reset(at({0, 0, -5}), RotorVec::Zero());
    CutState& cs = plant.mutableState().cut;
    cs.phase = ContactPhase::InKerf;
    cs.entry_point_E = plant.sawTipE();
    cs.feed_dir_E = Vec3::UnitX();
    ConstantTorque tq;
    tq.torque_B[axis] = 5.0;  // N m
    plant.setExternalWrench(&tq);
    PlantInput u;
    double w_a = 0.0, t_a = 0.0;
    double max_tip = 0.0;
    for (int i = 0; i < 600; ++i) {
      plant.step(u);
      max_tip = std::max(max_tip, (plant.sawTipE() - cs.entry_point_E).norm());
      if (i == 199) { w_a = plant.state().body.omega_B[axis]; t_a = plant.time(); }
    }
    const double alpha = (plant.state().body.omega_B[axis] - w_a) / (plant.time() - t_a);
    const Vec3 r = p.saw.tip_position;
    const Mat3 Jp = parallelAxis(plant.airframe().inertia_B, p.vehicle.mass, r);
    const double expected = 5.0 / Jp(axis, axis);
    const double free_body = 5.0 / plant.airframe().inertia_B(axis, axis);
    EXPECT_NEAR(alpha / expected, 1.0, 0.02) << "axis " << axis << " free-body would be " << free_body;
    EXPECT_LT(max_tip, 2e-3);
  }
}

// Motor lag (Table 1, T_r): a speed step reaches 63.2 % at t = T_r (exact discretisation).
TEST(Plant, MotorLagReaches63PercentAtTimeConstant) {
  PlantParams p = quietParams();
  Plant plant(p);
  RotorVec w0 = RotorVec::Constant(1000.0);
  plant.reset(at({0, 0, -50}), w0);
  PlantInput u;
  u.w_cmd = RotorVec::Constant(2000.0);
  const int n = static_cast<int>(std::lround(p.rotors.time_constant / p.integrator.dt));
  for (int i = 0; i < n; ++i) plant.step(u);
  const double frac = (plant.state().w[0] - 1000.0) / 1000.0;
  EXPECT_NEAR(frac, 1.0 - std::exp(-1.0), 1e-12);
  EXPECT_NEAR(frac, 0.632, 5e-4);
  // Speed limits: a command beyond w_max is held at w_max.
  u.w_cmd = RotorVec::Constant(1e5);
  for (int i = 0; i < 2000; ++i) plant.step(u);
  EXPECT_NEAR(plant.state().w[0], p.rotors.speed_max, 1e-6);
}

// eq 26-29 (M10): F_x = P_c / v while cutting; the default 3 cm branch takes 4 +- 1 s,
// releases, and the contact force drops to zero.
TEST(Plant, CuttingForceCutTimeAndRelease) {
  PlantParams p = quietParams();
  p.branch.present = true;
  p.environment.gravity = 1e-9;
  Plant plant(p);
  // Tip 1 cm in front of the bark, facing the branch; saw at speed.
  const Vec3 tip_B = plant.airframe().saw_tip_B;
  const Vec3 bark(p.branch.base.x() - 0.5 * p.branch.diameter, p.branch.base.y(), -2.0);
  plant.reset(at(bark - tip_B - Vec3(0.01, 0, 0)), RotorVec::Zero());
  plant.mutableState().saw_speed = p.saw.speed_ref;
  ConstantTorque push;
  push.force_E = Vec3(8.0, 0, 0);  // N, feed force
  plant.setExternalWrench(&push);
  PlantInput u;
  u.saw_on = true;
  double max_err = 0.0, max_contact = 0.0;
  for (int i = 0; i < 8000 && !plant.state().cut.branch_cut; ++i) {
    plant.step(u);
    const ForceBreakdown& F = plant.forces();
    if (F.cutting_force > 0.0) {
      const double v = plant.state().saw_speed * p.saw.blade_radius;
      max_err = std::max(max_err, std::fabs(F.cutting_force * v - F.cutting_power) / F.cutting_power);
    }
    max_contact = std::max(max_contact, F.contact_force_E.norm());
  }
  const CutState& cs = plant.state().cut;
  ASSERT_TRUE(cs.branch_cut);
  const double duration = cs.t_release - cs.t_contact;
  EXPECT_NEAR(duration, 4.0, 1.0);
  EXPECT_LT(max_err, 0.02);  // F_x v = P_c (eq 28), up to the blade slowing within a step
  EXPECT_GT(max_contact, 5.0);
  plant.step(u);
  plant.step(u);
  EXPECT_EQ(plant.forces().contact_force_E.norm(), 0.0);
  EXPECT_EQ(plant.forces().cutting_force, 0.0);
}

// Spin-up reaction (beyond eq 14): a rotor accelerating at w_dot about s pushes the body with
// -J_R w_dot s. Rotor 1 spins about -Z_B, so speeding it up yaws the body about +Z_B, the same
// sign as its drag reaction (eq 14).
TEST(Plant, SpinUpReactionOfARotor) {
  PlantParams p = quietParams();
  Plant plant(p);
  RotorVec w0 = RotorVec::Zero(), cmd = RotorVec::Zero();
  w0[0] = 1000.0;
  cmd[0] = 2000.0;
  plant.reset(at({0, 0, -10}), w0);
  PlantInput u;
  u.w_cmd = cmd;
  plant.step(u);
  const double w_dot = (2000.0 - 1000.0) / p.rotors.time_constant;  // rad/s^2 at the step start
  EXPECT_NEAR(plant.forces().spin_up.torque_B.z(), p.rotors.spin_inertia * w_dot, 1e-9);
  EXPECT_NEAR(plant.forces().spin_up.torque_B.head<2>().norm(), 0.0, 1e-15);
  EXPECT_GT(plant.forces().main_rotors.torque_B.z(), 0.0);
}

// The bark (saw stopped) pushes back along its outward normal only, and never pulls.
TEST(Plant, BarkContactIsUnilateral) {
  PlantParams p = quietParams();
  p.branch.present = true;
  p.environment.gravity = 1e-9;
  Plant plant(p);
  const Vec3 tip_B = plant.airframe().saw_tip_B;
  const Vec3 bark(p.branch.base.x() - 0.5 * p.branch.diameter, p.branch.base.y(), -2.0);
  RigidBodyState s = at(bark - tip_B + Vec3(0.001, 0, 0));  // tip 1 mm into the bark
  s.v_EB_E = Vec3(0.0, 0.0, 0.0);
  plant.reset(s, RotorVec::Zero());
  PlantInput u;  // saw off
  plant.step(u);
  ASSERT_EQ(plant.state().cut.phase, ContactPhase::Touching);
  plant.step(u);
  const Vec3 F = plant.forces().contact_force_E;
  EXPECT_LT(F.x(), -0.5 * p.contact.stiffness * 0.001);  // pushes the vehicle back, ~k * 1 mm
  EXPECT_NEAR(F.y(), 0.0, 1e-9);
  EXPECT_NEAR(F.z(), 0.0, 1e-9);
  EXPECT_EQ(plant.forces().cutting_force, 0.0);  // no cut with the saw stopped
  // Moved clear of the bark: no force at all.
  RigidBodyState away = s;
  away.p_EB_E.x() -= 0.01;
  plant.reset(away, RotorVec::Zero());
  plant.step(u);
  plant.step(u);
  EXPECT_EQ(plant.forces().contact_force_E.norm(), 0.0);
}

// The kerf releases the tip when it is pulled back out of the bark by contact.release_distance.
TEST(Plant, PullingBackOutOfTheKerfReleasesTheTip) {
  PlantParams p = quietParams();
  p.branch.present = true;
  p.environment.gravity = 1e-9;
  Plant plant(p);
  const Vec3 tip_B = plant.airframe().saw_tip_B;
  const Vec3 bark(p.branch.base.x() - 0.5 * p.branch.diameter, p.branch.base.y(), -2.0);
  plant.reset(at(bark - tip_B + Vec3(0.0005, 0, 0)), RotorVec::Zero());
  plant.mutableState().saw_speed = p.saw.speed_ref;
  PlantInput u;
  u.saw_on = true;
  plant.step(u);
  ASSERT_EQ(plant.state().cut.phase, ContactPhase::InKerf);
  ConstantTorque pull;
  pull.force_E = Vec3(-20.0, 0, 0);  // N, backwards
  plant.setExternalWrench(&pull);
  int steps = 0;
  while (plant.state().cut.phase == ContactPhase::InKerf && steps < 3000) {
    plant.step(u);
    ++steps;
  }
  EXPECT_EQ(plant.state().cut.phase, ContactPhase::None);
  const double behind = (plant.sawTipE() - plant.state().cut.entry_point_E).dot(plant.state().cut.feed_dir_E);
  EXPECT_LT(behind, -p.contact.release_distance);
  EXPECT_GT(behind, -p.contact.release_distance - 0.002);  // released as soon as it was out
  EXPECT_FALSE(plant.state().cut.branch_cut);
}
