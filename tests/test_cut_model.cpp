// The cut unit (model/cut_model.hpp) and the split of the plant's forces (model/plant_model.hpp):
// closed-form cases and invariants.
#include <gtest/gtest.h>

#include <random>

#include "amfce/model/plant.hpp"
#include "amfce/model/plant_model.hpp"

using namespace amfce;

namespace {

/// Area of a circular segment of radius rho at depth c (m^2), closed form.
double segment(double rho, double c) {
  const double a = rho - c;
  return rho * rho * std::acos(a / rho) - a * std::sqrt(2.0 * rho * c - c * c);
}

struct Unit {
  PlantParams p;
  Airframe af = makeAirframe(p);
  CutModel cut{p, af};
};

/// A cut state with a kerf entered at the bark on the -x side of the default branch, at z.
CutState kerfAt(const PlantParams& p, double z) {
  CutState cs;
  cs.phase = ContactPhase::InKerf;
  cs.feed_dir_E = Vec3::UnitX();
  cs.entry_point_E = Vec3(p.branch.base.x() - 0.5 * p.branch.diameter, p.branch.base.y(), z);
  cs.z_cut = z;
  return cs;
}

}  // namespace

// eq 29's geometry: the depth from the removed area inverts the circular-segment area.
TEST(CutModel, DepthFromAreaInvertsTheSegmentArea) {
  const Unit u;
  const double rho = 0.5 * u.p.branch.diameter;
  for (double c = 0.001; c < 2.0 * rho; c += 0.00137) {
    EXPECT_NEAR(u.cut.depthFromArea(segment(rho, c), 0.0), c, 1e-9) << c;
    EXPECT_NEAR(u.cut.depthFromArea(segment(rho, c), 2.0 * rho), c, 1e-9) << c;
  }
}

// eq 28: the power the blade takes fades out linearly between 50 % and 10 % of speed_ref.
TEST(CutModel, SpeedRatioFadesBetweenTenAndFiftyPercentOfTheReference) {
  const Unit u;
  const double ref = u.p.saw.speed_ref;
  EXPECT_EQ(u.cut.speedRatio(0.0), 0.0);
  EXPECT_EQ(u.cut.speedRatio(0.1 * ref), 0.0);
  EXPECT_NEAR(u.cut.speedRatio(0.3 * ref), 0.5, 1e-12);
  EXPECT_EQ(u.cut.speedRatio(0.5 * ref), 1.0);
  EXPECT_EQ(u.cut.speedRatio(ref), 1.0);
  // The cutting force is P_c / v at the rim with the blade engaged, nothing without.
  CutState cs;
  cs.engaged = true;
  cs.feed_ratio = 0.5;
  const SawTorques st = u.cut.sawTorques(ref, true, cs, 1.0);
  EXPECT_NEAR(st.P_c, 0.5 * u.p.saw.cutting_power, 1e-12);
  EXPECT_NEAR(st.F_x * ref * u.p.saw.blade_radius, st.P_c, 1e-12);
  cs.engaged = false;
  EXPECT_EQ(u.cut.sawTorques(ref, true, cs, 1.0).F_x, 0.0);
}

// Section 2.6, the universal-joint law: across the feed the kerf holds the tip both ways; along
// it the kerf bottom only pushes back, and only when the tip is beyond it.
TEST(CutModel, KerfHoldIsBilateralAcrossAndUnilateralAlongTheFeed) {
  const Unit u;
  const KerfHold& k = u.cut.kerfHold();
  const Vec3 n = Vec3::UnitX(), still = Vec3::Zero();
  const Vec3 across(0.0, 1e-3, -2e-3);
  EXPECT_NEAR((k.universalJointE(across, still, n) + k.stiffness * across).norm(), 0.0, 1e-12);
  EXPECT_NEAR((k.universalJointE(-across, still, n) - k.stiffness * across).norm(), 0.0, 1e-12);
  EXPECT_EQ(k.universalJointE(Vec3(-1e-3, 0, 0), still, n).norm(), 0.0);  // behind the bottom: free
  EXPECT_NEAR(k.universalJointE(Vec3(1e-3, 0, 0), still, n).x(), -k.stiffness * 1e-3, 1e-12);
  // Pulling away fast from beyond the bottom: the bottom never pulls.
  EXPECT_EQ(k.universalJointE(Vec3(1e-4, 0, 0), Vec3(-10.0, 0, 0), n).norm(), 0.0);
}

// The hybrid state: the bark without the blade running is Touching; with it the tip enters a
// new kerf at the bark, pointing at the axis; pulled back it leaves; an old kerf is entered
// again only at its height.
TEST(CutModel, KerfEntryNeedsTheRunningBladeAndOneKerfPerBranch) {
  const Unit u;
  const PlantParams& p = u.p;
  const double ref = p.saw.speed_ref, rho_b = 0.5 * p.branch.diameter;
  const Vec3 p_T(p.branch.base.x() - 0.9 * rho_b, p.branch.base.y() + 0.1 * rho_b, -1.5);
  CutState cs;
  EXPECT_EQ(u.cut.updatePhase(cs, p_T, u.cut.radial(p_T), 0.2 * ref, true, 1.0), CutEvent::None);
  EXPECT_EQ(cs.phase, ContactPhase::Touching);
  EXPECT_EQ(u.cut.updatePhase(cs, p_T, u.cut.radial(p_T), ref, true, 2.0), CutEvent::EnteredKerf);
  EXPECT_EQ(cs.phase, ContactPhase::InKerf);
  EXPECT_EQ(cs.t_contact, 2.0);
  EXPECT_NEAR((cs.entry_point_E - Vec3(p.branch.base.x(), p.branch.base.y(), -1.5)).norm(), rho_b, 1e-12);
  EXPECT_NEAR(cs.feed_dir_E.dot((Vec3(p.branch.base.x(), p.branch.base.y(), -1.5) - p_T).normalized()), 1.0, 1e-12);
  const Vec3 out = cs.entry_point_E - (p.contact.release_distance + 1e-3) * cs.feed_dir_E;
  EXPECT_EQ(u.cut.updatePhase(cs, out, u.cut.radial(out), ref, false, 3.0), CutEvent::LeftKerf);
  EXPECT_EQ(cs.phase, ContactPhase::None);
  cs.cut_area = 1e-5;
  cs.depth = 0.004;
  const Vec3 lower = p_T - Vec3(0, 0, 0.05);
  EXPECT_EQ(u.cut.updatePhase(cs, lower, u.cut.radial(lower), ref, true, 4.0), CutEvent::None);
  EXPECT_EQ(cs.phase, ContactPhase::Touching);  // a started cut is bark elsewhere
  EXPECT_EQ(u.cut.updatePhase(cs, p_T, u.cut.radial(p_T), ref, true, 5.0), CutEvent::EnteredKerf);
  EXPECT_EQ(cs.depth, 0.004);  // the old kerf, kept
  EXPECT_EQ(cs.t_contact, 2.0);
}

// eq 28-29 implicit: the kerf bottom's advance never passes the tip, and the feed ratio is the
// spring force after the advance over engage_force, in [0, 1].
TEST(CutModel, ImplicitAdvanceNeverPassesTheTip) {
  const Unit u;
  const PlantParams& p = u.p;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> depth(0.0, p.branch.diameter), e(0.0, 2e-3), area(0.0, 1e-6);
  for (int i = 0; i < 2000; ++i) {
    const double c = depth(rng), e_f = e(rng), dA_max = area(rng);
    const double r = u.cut.feedRatioImplicit(c, e_f, dA_max);
    ASSERT_GE(r, 0.0);
    ASSERT_LE(r, 1.0);
    const double chord = std::max(2.0 * std::sqrt(c * (p.branch.diameter - c)), p.saw.kerf);
    const double dc = r * dA_max / chord;
    EXPECT_LE(dc, e_f * (1.0 + 1e-12));
    if (r < 1.0) {
      EXPECT_NEAR(r, p.contact.stiffness * (e_f - dc) / p.contact.engage_force, 1e-9);
    }
  }
}

// The cut is through when the removed area reaches the cross-section: released, not broken.
TEST(CutModel, AdvanceReleasesAtTheFullCrossSection) {
  const Unit u;
  const double rho = 0.5 * u.p.branch.diameter, total = kPi * rho * rho;
  CutState cs = kerfAt(u.p, -1.0);
  EXPECT_FALSE(u.cut.advance(cs, 0.5, 0.5 * total, 1.0));
  EXPECT_TRUE(cs.engaged);
  EXPECT_NEAR(cs.depth, rho, 1e-9);  // half the disc: the depth is the radius
  EXPECT_TRUE(u.cut.advance(cs, 1.0, 0.6 * total, 2.0));
  EXPECT_TRUE(cs.branch_cut);
  EXPECT_FALSE(cs.broken);
  EXPECT_FALSE(cs.engaged);
  EXPECT_EQ(cs.phase, ContactPhase::None);
  EXPECT_EQ(cs.depth, u.p.branch.diameter);
  EXPECT_EQ(cs.t_release, 2.0);
  EXPECT_FALSE(u.cut.breakOff(cs, Vec3::Zero(), 3.0));  // nothing left to break
}

// The force split: what a co-simulating engine applies plus gravity, ground and tip contact is
// the whole wrench derivative() integrates, at states on the ground and with the tip in a kerf.
TEST(PlantModel, AppliedAndGravityContactTermsMakeTheWholeWrench) {
  PlantParams p;
  p.environment.wind = Vec3(1.0, -2.0, 0.5);
  const PlantModel m(p);
  PlantData d(m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  PlantInput u;
  u.saw_on = true;
  u.w_cmd = RotorVec::Constant(m.hoverSpeed());
  for (int i = 0; i < 50; ++i) {
    d.x.body.p_EB_E = Vec3(p.branch.base.x() - 2.0, 0.0, 0.2 * U(rng));  // on and above the ground
    d.x.body.v_EB_E = Vec3(U(rng), U(rng), U(rng));
    d.x.body.q_EB = quaternionFromEuler({0.2 * U(rng), 0.2 * U(rng), 0.2 * U(rng)});
    d.x.body.omega_B = Vec3(U(rng), U(rng), U(rng));
    d.x.saw_speed = p.saw.speed_ref * (1.0 + 0.1 * U(rng));
    d.x.w = RotorVec::Constant(m.hoverSpeed() * (1.0 + 0.1 * U(rng)));
    d.x.cut = kerfAt(p, m.sawTipE(d.x.body).z());
    d.x.cut.entry_point_E = m.sawTipE(d.x.body) - Vec3(0.001, 0.0005, 0.0);
    d.x.cut.engaged = i % 2 == 0;
    d.x.cut.feed_ratio = 0.7;
    d.w_start = d.x.w;
    RotorStage rs;
    rotorStage(m, d, u.w_cmd, m.decay_none, rs);
    const StageBody b(pack(d.x));
    AppliedTerms a;
    GravityContactTerms g, none;
    appliedTerms(m, d, b, 0.0, rs, u, a);
    gravityContactTerms(m, d, b, g);
    ASSERT_TRUE(g.contact_on);
    const Wrench whole = totalWrench(rs, a, g), applied = totalWrench(rs, a, none);
    const Vec3 rest_F = g.gravity.force_B + g.contact.force_B + g.ground.force_B;
    const Vec3 rest_T = g.contact.torque_B + g.ground.torque_B;
    const double scale_F = applied.force_B.norm() + rest_F.norm(), scale_T = applied.torque_B.norm() + rest_T.norm();
    EXPECT_GT(g.ground.force_B.norm(), 0.0);
    EXPECT_NEAR((whole.force_B - applied.force_B - rest_F).norm(), 0.0, 1e-12 * scale_F);
    EXPECT_NEAR((whole.torque_B - applied.torque_B - rest_T).norm(), 0.0, 1e-12 * scale_T);
    // derivative() integrates the whole wrench: eq 2 and the saw's eq 24.
    ForceBreakdown F;
    const PlantX dx = derivative(m, d, pack(d.x), 0.0, rs, u, &F);
    const Vec3 accel = b.R_EB * whole.force_B / m.airframe.mass;
    EXPECT_NEAR((dx.segment<3>(StateIndex::v_E) - accel).norm(), 0.0, 1e-12 * (1.0 + accel.norm()));
    EXPECT_EQ(dx[StateIndex::saw_speed], a.saw.acc);
    EXPECT_EQ(F.total.force_B, whole.force_B);
    // The co-simulated substep applies the sources without gravity and contacts, and books none.
    d.forces = ForceBreakdown{};
    const Wrench cosim = beginAppliedSubstep(m, d, u, true);
    EXPECT_EQ(d.forces.gravity.force_B.norm() + d.forces.contact.force_B.norm() + d.forces.ground.force_B.norm(), 0.0);
    EXPECT_EQ(d.forces.total.force_B, applied.force_B);
    EXPECT_TRUE(cosim.force_B.allFinite());
  }
}

// The physical kerf (docs/model.md "The physical kerf"): out of the blade's plane (e_z) and along
// the feed it is the universal joint; in the plane across the feed it has no spring at all, only
// friction mu N tanh(v_l / v_s) with N the roof/floor and bottom loads.
TEST(CutModel, PhysicalKerfHoldsOutOfPlaneAndOnlyRubsInIt) {
  PlantParams p;
  p.contact.kerf_model = "physical";
  const Airframe af = makeAirframe(p);
  const CutModel cut(p, af);
  const KerfHold& k = cut.kerfHold();
  ASSERT_TRUE(k.physical);
  const Vec3 n = Vec3::UnitX(), l = Vec3::UnitY(), still = Vec3::Zero();
  // Out of plane and along the feed: the universal joint's stiffness, both ways vertically.
  for (const Vec3& e : {Vec3(0, 0, 2e-3), Vec3(0, 0, -2e-3), Vec3(1e-3, 0, 0), Vec3(-1e-3, 0, 0), Vec3(1e-3, 0, -5e-4)})
    EXPECT_NEAR((k.physicalE(e, still, n) - k.universalJointE(e, still, n)).norm(), 0.0, 1e-12);
  // Across the feed in the plane: no spring, whatever the offset.
  EXPECT_EQ(k.physicalE(Vec3(0, 0.01, 0), still, n).norm(), 0.0);
  EXPECT_EQ(k.physicalE(Vec3(1e-3, 0.01, 0), still, n).dot(l), 0.0);
  // Sliding sideways far above the slip speed under a 20 N floor and 10 N bottom load: mu N.
  const Vec3 e(5e-4, 0.0, -1e-3);  // 10 N bottom, 20 N floor
  const double N = k.stiffness * 5e-4 + k.stiffness * 1e-3;
  const Vec3 F = k.physicalE(e, Vec3(0, 100 * k.slip_speed, 0), n);
  EXPECT_NEAR(F.dot(l), -p.contact.kerf_friction * N, 1e-9 * N);
  EXPECT_NEAR(k.physicalE(e, Vec3(0, -100 * k.slip_speed, 0), n).dot(l), p.contact.kerf_friction * N, 1e-9 * N);
  // In the viscous band: the closed form, tanh.
  EXPECT_NEAR(k.physicalE(e, Vec3(0, 0.5 * k.slip_speed, 0), n).dot(l), -p.contact.kerf_friction * N * std::tanh(0.5), 1e-12 * N);
  // No load, no friction: the tip behind the bottom and centred in the slot slides freely.
  EXPECT_EQ(k.physicalE(Vec3(-1e-3, 0, 0), Vec3(0, 1.0, 0), n).norm(), 0.0);
  // Along the feed there is no friction: sliding along it under load, only the bottom's spring-damper.
  const Vec3 G = k.physicalE(e, Vec3(0.01, 0, 0), n);
  EXPECT_EQ(G.y(), 0.0);
  EXPECT_NEAR(G.x(), -(k.stiffness * 5e-4 + k.damping * 0.01), 1e-12);
}

// A point mass of the tip's effective mass (1.28 kg) pressed into the floor (10 N) and the
// bottom (5 N) and pushed sideways, RK4 at the plant's 1 ms: below mu N it creeps at the viscous
// band's terminal speed v_s atanh(F / (mu N)), never faster than v_s; above mu N it slides,
// accelerating at (F - mu N) / m.
TEST(CutModel, PhysicalKerfSticksBelowMuNAndSlidesAboveIt) {
  PlantParams p;
  p.contact.kerf_model = "physical";
  const Airframe af = makeAirframe(p);
  const CutModel cut(p, af);
  const KerfHold& k = cut.kerfHold();
  const double m = 1.28, h = 1e-3, mu = p.contact.kerf_friction, vs = k.slip_speed;
  const double F_down = 10.0, F_feed = 5.0, N = F_down + F_feed;
  const Vec3 n = Vec3::UnitX();
  auto run = [&](double F_lat, double T, double& v_end, double& y_end) {
    const Vec3 F_ext(F_feed, F_lat, -F_down);  // pushes along the feed, sideways and onto the floor
    Vec3 e(F_feed / k.stiffness, 0.0, -F_down / k.stiffness), v = Vec3::Zero();  // settled on the loads
    auto acc = [&](const Vec3& ee, const Vec3& vv) -> Vec3 { return (k.physicalE(ee, vv, n) + F_ext) / m; };
    for (int i = 0; i < static_cast<int>(std::lround(T / h)); ++i) {
      const Vec3 a1 = acc(e, v), v1 = v;
      const Vec3 a2 = acc(e + 0.5 * h * v1, v + 0.5 * h * a1), v2 = v + 0.5 * h * a1;
      const Vec3 a3 = acc(e + 0.5 * h * v2, v + 0.5 * h * a2), v3 = v + 0.5 * h * a2;
      const Vec3 a4 = acc(e + h * v3, v + h * a3), v4 = v + h * a3;
      e += (h / 6.0) * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
      v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
      // Out of the plane and along the feed the tip stays where its loads put it.
      EXPECT_NEAR(e.z(), -F_down / k.stiffness, 1e-6);
      EXPECT_NEAR(e.x(), F_feed / k.stiffness, 1e-6);
    }
    v_end = v.y();
    y_end = e.y();
  };
  double v = 0.0, y = 0.0;
  run(0.5 * mu * N, 2.0, v, y);  // below mu N: the creep of the regularisation, no more
  EXPECT_NEAR(v, vs * std::atanh(0.5), 1e-4 * vs);
  EXPECT_LT(v, vs);
  EXPECT_LT(y, 2.0 * vs);  // 2 s below v_s
  run(2.0 * mu * N, 1.0, v, y);  // above: slides, (F - mu N) / m, less the band's first v_s
  const double a = (2.0 * mu * N - mu * N) / m;
  EXPECT_NEAR(v, a * 1.0, 0.02 * a);
  EXPECT_GT(y, 0.45 * a);
}

// contact.kerf_model picks the law: by default the universal joint, bit for bit.
TEST(CutModel, KerfModelSelectsTheLaw) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  PlantParams p;
  const Airframe af = makeAirframe(p);
  const CutModel uj(p, af);
  EXPECT_EQ(p.contact.kerf_model, "universal_joint");
  EXPECT_FALSE(uj.kerfHold().physical);
  p.contact.kerf_model = "physical";
  const CutModel ph(p, af);
  const CutState cs = kerfAt(p, -2.0);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p_T = cs.entry_point_E + 2e-3 * Vec3(U(rng), U(rng), U(rng));
    const Vec3 v_T(U(rng), U(rng), U(rng));
    const Vec3 e = p_T - uj.anchorE(cs);
    const Vec3 a = uj.kerfForceE(cs, p_T, v_T), b = uj.kerfHold().universalJointE(e, v_T, cs.feed_dir_E);
    for (int j = 0; j < 3; ++j) EXPECT_EQ(a[j], b[j]);
    const Vec3 c = ph.kerfForceE(cs, p_T, v_T), d = ph.kerfHold().physicalE(e, v_T, cs.feed_dir_E);
    for (int j = 0; j < 3; ++j) EXPECT_EQ(c[j], d[j]);
  }
}

// contact_loss: the branch swings away (loseContact) and back. It meets the spinning blade where
// the tip is now: a tip that moved on past the old kerf bottom re-enters with the bottom at the
// tip and the wood in between counted as cut (no spring pressed into the wood at once), a tip
// behind the bottom keeps the old kerf; the flag clears at the re-entry.
TEST(CutModel, BranchSwingingBackMeetsTheBladeWhereTheTipIs) {
  const Unit u;
  const PlantParams& p = u.p;
  const double ref = p.saw.speed_ref, rho_b = 0.5 * p.branch.diameter;
  CutState cs = kerfAt(p, -1.5);
  cs.depth = 0.006;
  cs.cut_area = segment(rho_b, cs.depth);
  CutModel::loseContact(cs);
  EXPECT_TRUE(cs.branch_away);
  EXPECT_EQ(cs.phase, ContactPhase::None);
  const Vec3 tip = cs.entry_point_E + 0.009 * cs.feed_dir_E;  // 3 mm past the old bottom
  EXPECT_EQ(u.cut.updatePhase(cs, tip, u.cut.radial(tip), ref, true, 2.0), CutEvent::EnteredKerf);
  EXPECT_NEAR(cs.depth, 0.009, 1e-12);
  EXPECT_NEAR(cs.cut_area, segment(rho_b, 0.009), 1e-15);
  EXPECT_FALSE(cs.branch_away);
  EXPECT_LT(u.cut.kerfForceE(cs, tip, Vec3::Zero()).norm(), 1e-9);  // the bottom at the tip: no push

  CutState back = kerfAt(p, -1.5);
  back.depth = 0.006;
  back.cut_area = segment(rho_b, back.depth);
  CutModel::loseContact(back);
  const Vec3 behind = back.entry_point_E + 0.004 * back.feed_dir_E;
  EXPECT_EQ(u.cut.updatePhase(back, behind, u.cut.radial(behind), ref, true, 2.0), CutEvent::EnteredKerf);
  EXPECT_EQ(back.depth, 0.006);  // the old kerf, kept
  EXPECT_FALSE(back.branch_away);
}
