// Cross-validation of the two physics engines (docs/engines.md): the native RK4 plant and
// MuJoCo, which integrates the rigid body and resolves the contacts while sharing the native
// rotor, saw and cutting models.
#ifdef AMFCE_WITH_MUJOCO

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "amfce/io/setup.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/mujoco/mujoco_engine.hpp"

#include <mujoco/mujoco.h>
#include "flight_support.hpp"

namespace amfce {
namespace {

using testing_support::Flight;
using testing_support::fly;

/// Free flight 20 m up, no branch, no ground: only the integrators differ.
PlantParams openLoopParams(double dt) {
  PlantParams p;
  p.branch.present = false;
  p.ground.enabled = false;
  p.integrator.dt = dt;
  return p;
}

/// Hover trim plus steps on every channel (roll, pitch, yaw, thrust, ducts), rad/s.
RotorVec openLoopCommand(double t, double w_h) {
  RotorVec w = RotorVec::Constant(w_h);
  w[4] = w[5] = 0.0;
  auto in = [&](double a, double b) { return t >= a && t < b ? 1.0 : 0.0; };
  const double roll = 6.0 * (in(0.5, 0.8) - in(0.8, 1.1));
  const double pitch = 6.0 * (in(1.5, 1.8) - in(1.8, 2.1));
  const double yaw = 60.0 * in(2.5, 3.5);
  const double lift = 40.0 * (in(3.0, 3.5) - in(3.5, 4.0));
  // Rotor k's share of U_x (+ for 3, 4), U_y (+ for 1, 4), yaw (+ for 1, 3): eq 14's signs.
  const double sx[4] = {-1, -1, 1, 1}, sy[4] = {1, -1, -1, 1}, sz[4] = {1, -1, 1, -1};
  for (int k = 0; k < 4; ++k) w[k] += roll * sx[k] + pitch * sy[k] + yaw * sz[k] + lift;
  w[4] = 800.0 * in(1.0, 4.0);
  w[5] = 600.0 * in(1.2, 4.0);
  return w;
}

struct OpenLoopDiff {
  double pos = 0.0, att = 0.0, rate = 0.0;  // m, rad, rad/s: largest difference over the run
  double travel = 0.0;                      // m, largest distance from the start (native)
  double v_max = 0.0, w_max = 0.0, wdot_max = 0.0;  // m/s, rad/s, rad/s^2: largest |v|, |omega|, |omega_dot| (native)
};

OpenLoopDiff openLoop(double dt) {
  const PlantParams p = openLoopParams(dt);
  Plant native(p);
  mj::MujocoEngine mujoco(p);
  RigidBodyState s0;
  s0.p_EB_E = Vec3(0.0, 0.0, -20.0);
  const double w_h = native.hoverSpeed();
  const RotorVec w0 = openLoopCommand(0.0, w_h);
  native.reset(s0, w0);
  mujoco.reset(s0, w0);
  OpenLoopDiff d;
  const int n = static_cast<int>(std::lround(5.0 / dt));
  Vec3 omega_prev = s0.omega_B;
  for (int i = 0; i < n; ++i) {
    PlantInput u;
    u.w_cmd = openLoopCommand(native.time(), w_h);
    u.saw_on = native.time() > 0.2;  // the blade's gyroscopic and reaction torques too
    EXPECT_EQ(native.step(u), PlantStatus::Ok);
    EXPECT_EQ(mujoco.step(u), PlantStatus::Ok);
    const RigidBodyState& a = native.state().body;
    const RigidBodyState& b = mujoco.state().body;
    d.pos = std::max(d.pos, (a.p_EB_E - b.p_EB_E).norm());
    d.att = std::max(d.att, a.q_EB.angularDistance(b.q_EB));
    d.rate = std::max(d.rate, (a.omega_B - b.omega_B).norm());
    d.travel = std::max(d.travel, (a.p_EB_E - s0.p_EB_E).norm());
    d.v_max = std::max(d.v_max, a.v_EB_E.norm());
    d.w_max = std::max(d.w_max, a.omega_B.norm());
    d.wdot_max = std::max(d.wdot_max, (a.omega_B - omega_prev).norm() / dt);
    omega_prev = a.omega_B;
    EXPECT_NEAR(native.state().saw_speed, mujoco.state().saw_speed, 1e-6);
    EXPECT_EQ(native.state().w, mujoco.state().w);  // the same exact rotor lag
  }
  return d;
}

TEST(Engines, OpenLoopAgreesAndConvergesWithTheStep) {
  const OpenLoopDiff d1 = openLoop(1e-3), d2 = openLoop(0.5e-3);
  std::printf("open loop 5 s, travel %.3f m, max |v| %.3f m/s |w| %.3f rad/s |w_dot| %.3f rad/s^2: dt 1 ms: "
              "|dp| %.3e m |datt| %.3e rad |dw| %.3e rad/s; dt 0.5 ms: %.3e m %.3e rad %.3e rad/s\n",
              d1.travel, d1.v_max, d1.w_max, d1.wdot_max, d1.pos, d1.att, d1.rate, d2.pos, d2.att, d2.rate);
  EXPECT_GT(d1.travel, 1.0);  // the steps move the vehicle: the comparison is not of a hover
  // Tolerances (docs/engines.md): both engines integrate the same equations, but MuJoCo holds
  // the applied wrench over each step h, evaluated at the step's start (the rotor speeds at its
  // middle). A held wrench acts on average h/2 late, so the two trajectories differ by about a
  // time shift of h/2: |dp| <= (h/2) max|v|, |datt| <= (h/2) max|omega|, |domega| <=
  // (h/2) max|omega_dot|, with 25 % for the accumulation over 5 s.
  const double h2 = 0.5e-3;
  EXPECT_LT(d1.pos, 1.25 * h2 * d1.v_max);
  EXPECT_LT(d1.att, 1.25 * h2 * d1.w_max);
  EXPECT_LT(d1.rate, 1.25 * h2 * d1.wdot_max);
  // Halving the step halves the difference (first order, ratio 0.5; 0.6 allows the
  // second-order part): the engines converge to one solution, so they differ by the integrator only.
  EXPECT_LT(d2.pos, 0.6 * d1.pos);
  EXPECT_LT(d2.att, 0.6 * d1.att);
  EXPECT_LT(d2.rate, 0.6 * d1.rate);
}

/// The cut scenario's true plant (its saw payload included).
PlantParams resolveCutTruth() {
  SetupRequest req;
  req.scenario = "cut_ideal";
  Setup s;
  EXPECT_TRUE(resolveSetup(req, s).empty());
  return s.config.truth();
}

/// Least-squares rotation centre of the body over log rows [i0, i1): the body point r_B whose
/// velocity across the feed, P (v + R (omega x r_B)), is smallest in the mean square (m, in B
/// from the CoM). Along the feed (x_E in the cut scenario) the tip follows the kerf bottom as
/// the cut advances, so only the across-feed motion tells the pivot.
Vec3 rotationCentre(const Flight& f, std::size_t i0, std::size_t i1) {
  const Mat3 P = Vec3(0.0, 1.0, 1.0).asDiagonal();
  Mat3 AtA = Mat3::Zero();
  Vec3 Atb = Vec3::Zero();
  for (std::size_t i = i0; i < i1; ++i) {
    const Euler e{f.at(i, "phi"), f.at(i, "theta"), f.at(i, "psi")};
    const Mat3 R = rotationFromEuler(e);
    const Vec3 v(f.at(i, "vx"), f.at(i, "vy"), f.at(i, "vz"));
    const Vec3 w(f.at(i, "p"), f.at(i, "q"), f.at(i, "r"));
    const Mat3 A = P * R * skew(w);  // P v_point = P v + P R (w x r) = P v + A r
    AtA += A.transpose() * A;
    Atb -= A.transpose() * (P * v);
  }
  return AtA.ldlt().solve(Atb);
}

struct EngineCase {
  const char* scenario;
  double pos_rms_rel, pos_rms_abs;  // free-flight position RMS: relative and absolute tolerance (-, m)
};

class ClosedLoop : public ::testing::TestWithParam<EngineCase> {};

TEST_P(ClosedLoop, BothEnginesCompleteWithAgreeingMetrics) {
  const EngineCase c = GetParam();
  const Flight a = fly(c.scenario, "ndo_nftsm", "default", 100.0, "native");
  const Flight b = fly(c.scenario, "ndo_nftsm", "default", 100.0, "mujoco");
  const RunMetrics &ma = a.metrics, &mb = b.metrics;
  std::printf("%s: free flight %.3f / %.3f mm rms, att max %.3f / %.3f deg\n", c.scenario,
              1e3 * ma.free_flight.pos_rms_m, 1e3 * mb.free_flight.pos_rms_m, ma.free_flight.att_max_deg,
              mb.free_flight.att_max_deg);
  ASSERT_EQ(ma.status, RunStatus::Completed) << ma.reason;
  ASSERT_EQ(mb.status, RunStatus::Completed) << mb.reason;
  // Free flight: the same controller on the same equations (the ground phases differ: MuJoCo's
  // contact settles the gear differently before take-off).
  EXPECT_NEAR(mb.free_flight.pos_rms_m, ma.free_flight.pos_rms_m,
              c.pos_rms_abs + c.pos_rms_rel * ma.free_flight.pos_rms_m);
  EXPECT_NEAR(mb.free_flight.att_max_deg, ma.free_flight.att_max_deg, 0.02 + 0.05 * ma.free_flight.att_max_deg);
  EXPECT_NEAR(mb.saturation_fraction, ma.saturation_fraction, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Engines, ClosedLoop,
                         ::testing::Values(EngineCase{"hover", 0.02, 1e-4}, EngineCase{"circle_ideal", 0.10, 1e-4},
                                           EngineCase{"cut_ideal", 0.10, 1e-4}),
                         [](const auto& i) { return std::string(i.param.scenario); });

TEST(Engines, CutThroughOnBothWithThePivotAtTheTip) {
  const Flight a = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "native");
  const Flight b = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "mujoco");
  const CutMetrics &ca = a.metrics.cut, &cb = b.metrics.cut;
  std::printf("cut native / mujoco: contact %.3f / %.3f s, duration %.3f / %.3f s, roll/pitch %.3f / %.3f deg, "
              "yaw %.3f / %.3f deg, recovery %.2f / %.2f s\n",
              ca.t_contact_s, cb.t_contact_s, ca.duration_s, cb.duration_s, ca.max_roll_pitch_dev_deg,
              cb.max_roll_pitch_dev_deg, ca.max_yaw_dev_deg, cb.max_yaw_dev_deg, a.metrics.recovery_time_s,
              b.metrics.recovery_time_s);
  ASSERT_TRUE(ca.completed);
  ASSERT_TRUE(cb.completed);
  // Contact: the same approach, found by MuJoCo's collision of the tip with the bark instead of
  // the native distance test: within 50 ms.
  EXPECT_NEAR(cb.t_contact_s, ca.t_contact_s, 0.05);
  // The cut: the same removal law (eq 28-29) fed by each engine's own contact force; within 10 %.
  EXPECT_NEAR(cb.duration_s, ca.duration_s, 0.1 * ca.duration_s);
  // The paper's bound on the attitude in the cut (1 deg) holds on the native engine; MuJoCo's
  // stiffer kerf walls give a larger roll swing of the same 1.2-1.7 Hz yaw-roll mode (measured
  // 1.09 deg against 0.86 deg, docs/engines.md): the engines agree within 0.3 deg.
  EXPECT_LT(ca.max_roll_pitch_dev_deg, 1.0);
  EXPECT_NEAR(cb.max_roll_pitch_dev_deg, ca.max_roll_pitch_dev_deg, 0.3);
  EXPECT_LT(cb.max_yaw_dev_deg, 1.0);
  // Back within 2 cm of the reference after the release (the paper's recovery), within 2 s.
  EXPECT_LT(a.metrics.recovery_time_s, 2.0);
  EXPECT_LT(b.metrics.recovery_time_s, 2.0);

  // The rotation centre (Section 2.6): in free flight it is the CoM, 2 m behind the tip; in the
  // cut it moves to the tip in both engines. Measured: MuJoCo 0.1 cm from the tip, native
  // 19 cm beyond it along X_B (its compliant kerf lets the tip move across the feed; see
  // docs/engines.md). Bound: an eighth of the CoM-tip distance.
  Airframe af = makeAirframe(resolveCutTruth());
  for (const Flight* f : {&a, &b}) {
    std::size_t i0 = 0, i1 = 0, j0 = 0;
    const CutMetrics& c = f->metrics.cut;
    for (std::size_t i = 0; i < f->log.rows().size(); ++i) {
      const double t = f->at(i, "t");
      if (t < c.t_contact_s - 3.0) j0 = i;
      if (t < c.t_contact_s + 0.5) i0 = i;
      if (t < c.t_release_s - 0.2) i1 = i;
    }
    const Vec3 centre = rotationCentre(*f, i0, i1);
    const Vec3 free_centre = rotationCentre(*f, j0, j0 + 2000);
    std::printf("rotation centre in the cut (%s): (%.3f, %.3f, %.3f) m in B, tip (%.3f, %.3f, %.3f); "
                "before contact %.2f m from the tip\n",
                f == &a ? "native" : "mujoco", centre.x(), centre.y(), centre.z(), af.saw_tip_B.x(),
                af.saw_tip_B.y(), af.saw_tip_B.z(), (free_centre - af.saw_tip_B).norm());
    EXPECT_LT((centre - af.saw_tip_B).norm(), 0.125 * af.saw_tip_B.norm());
    EXPECT_GT((free_centre - af.saw_tip_B).norm(), 0.75 * af.saw_tip_B.norm());
  }
}

/// The saw tip in the kerf, from the log: its largest lateral slip (m, across the feed in the
/// blade's plane, from where it entered) and the largest lateral contact force (N) there.
struct KerfSlip {
  double slip = 0.0, force = 0.0;
};
KerfSlip kerfSlip(const Flight& f, const Vec3& tip_B, const Vec3& base_E) {
  KerfSlip k;
  bool in = false;
  Vec3 p0 = Vec3::Zero(), l = Vec3::Zero();
  for (std::size_t i = 0; i < f.log.rows().size(); ++i) {
    if (f.at(i, "contact") != 1.0) continue;
    const Euler e{f.at(i, "phi"), f.at(i, "theta"), f.at(i, "psi")};
    const Vec3 p_T = Vec3(f.at(i, "x"), f.at(i, "y"), f.at(i, "z")) + rotationFromEuler(e) * tip_B;
    if (!in) {
      in = true;
      p0 = p_T;
      const Vec3 n = Vec3(base_E.x() - p_T.x(), base_E.y() - p_T.y(), 0.0).normalized();  // the feed
      l = Vec3(-n.y(), n.x(), 0.0);
    }
    k.slip = std::max(k.slip, std::fabs((p_T - p0).dot(l)));
    k.force = std::max(k.force, std::fabs(Vec3(f.at(i, "Fc_x"), f.at(i, "Fc_y"), f.at(i, "Fc_z")).dot(l)));
  }
  return k;
}

// The physical kerf (contact.kerf_model: physical, docs/model.md): held only out of the blade's
// plane, friction in it. The cut goes through on both engines (MuJoCo: roof, floor and bottom
// contacts, the friction applied by the engine from their normal load) with the same removal
// time within 10 % and the same lateral tip motion (docs/engines.md).
TEST(Engines, CutThroughOnBothWithThePhysicalKerf) {
  const std::vector<std::string> sets = {"contact.kerf_model=physical"};
  const Flight a = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "native", sets);
  const Flight b = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "mujoco", sets);
  const CutMetrics &ca = a.metrics.cut, &cb = b.metrics.cut;
  const PlantParams truth = resolveCutTruth();
  const Airframe af = makeAirframe(truth);
  const Vec3 base(truth.branch.base.x(), truth.branch.base.y(), 0.0);
  const KerfSlip ka = kerfSlip(a, af.saw_tip_B, base), kb = kerfSlip(b, af.saw_tip_B, base);
  std::printf("physical kerf native / mujoco: duration %.3f / %.3f s, roll/pitch %.3f / %.3f deg, lateral slip "
              "%.2f / %.2f mm, lateral force %.2f / %.2f N\n",
              ca.duration_s, cb.duration_s, ca.max_roll_pitch_dev_deg, cb.max_roll_pitch_dev_deg, 1e3 * ka.slip,
              1e3 * kb.slip, ka.force, kb.force);
  ASSERT_TRUE(ca.completed) << a.metrics.reason;
  ASSERT_TRUE(cb.completed) << b.metrics.reason;
  EXPECT_NEAR(cb.duration_s, ca.duration_s, 0.1 * ca.duration_s);
  // Friction alone carries the lateral load, the same on both (measured 5.53 / 5.23 N at most);
  // the tip creeps in the friction's viscous band (measured 5.2 / 18.4 mm), bounded by the 3 cm
  // branch's radius plus 1 cm, well inside MuJoCo's slot boxes (5 cm each side).
  EXPECT_NEAR(kb.force, ka.force, 0.15 * ka.force);
  for (const KerfSlip* k : {&ka, &kb}) {
    EXPECT_GT(k->slip, 0.0);
    EXPECT_LT(k->slip, 0.5 * truth.branch.diameter + 0.01);
  }
}

// contact.kerf_model: universal_joint is the kerf as it was: the physical law's parameters do
// not reach it, the flight is the same bit for bit.
TEST(Engines, UniversalJointKerfIgnoresTheFrictionParameters) {
  const Flight a = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "native", {"contact.kerf_model=universal_joint"});
  const Flight b = fly("cut_ideal", "ndo_nftsm", "default", 1000.0, "native",
                       {"contact.kerf_model=universal_joint", "contact.kerf_friction=0.9", "contact.kerf_slip_speed=1"});
  ASSERT_TRUE(a.metrics.cut.completed);
  EXPECT_EQ(a.metrics.cut.duration_s, b.metrics.cut.duration_s);
  EXPECT_EQ(a.metrics.cut.max_roll_pitch_dev_deg, b.metrics.cut.max_roll_pitch_dev_deg);
  EXPECT_EQ(a.metrics.cut.max_pos_dev_m, b.metrics.cut.max_pos_dev_m);
  ASSERT_EQ(a.log.rows().size(), b.log.rows().size());
  std::size_t differing = 0;  // bit for bit (NaN columns included)
  for (std::size_t i = 0; i < a.log.rows().size(); ++i)
    differing += std::memcmp(a.log.rows()[i].data(), b.log.rows()[i].data(), sizeof(a.log.rows()[i])) != 0;
  EXPECT_EQ(differing, 0u);
}

TEST(Engines, TheCutThroughCrownFallsAwayInMuJoCo) {
  SetupRequest req;
  req.scenario = "cut_ideal";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  auto ctl = makeController("ndo_nftsm", s.config);
  const PlantParams truth = s.config.truth();
  auto owned = std::make_unique<mj::MujocoEngine>(truth);
  const mj::MujocoEngine& eng = *owned;
  Simulation sim(s.config, truth, s.scenario.mission, *ctl, std::move(owned));
  const RunMetrics m = sim.run();
  ASSERT_TRUE(m.cut.completed) << m.reason;
  // At the mission's end (15 s after the release) the crown has fallen off the stump: its CoM is
  // below half its standing height and its axis has turned past 30 deg from the vertical
  // (measured: 0.33 m up, leaning on the 2.1 m stump at 49 deg).
  const mjModel* mm = eng.model();
  const mjData* md = eng.data();
  const int crown = mj_name2id(mm, mjOBJ_BODY, mj::kCrownBody);
  ASSERT_GE(crown, 0);
  const double axis_z = md->xmat[9 * crown + 8];  // z_W component of the crown's axis
  const double z_com = md->xipos[3 * crown + 2];
  const double cut_height = -eng.state().cut.z_cut;
  const double standing = cut_height + 0.5 * (truth.branch.height - cut_height);
  std::printf("crown at the end: axis tilt %.1f deg, CoM %.3f m up (standing %.3f m)\n",
              std::acos(std::min(1.0, std::fabs(axis_z))) * kDegPerRad, z_com, standing);
  EXPECT_LT(std::fabs(axis_z), std::cos(30.0 / kDegPerRad));
  EXPECT_LT(z_com, 0.5 * standing);
  // and it never touched the vehicle, which completed its recovery and landing.
  EXPECT_EQ(m.status, RunStatus::Completed);
}

TEST(Engines, ExportedMjcfCompilesInMuJoCosOwnCompiler) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("amfce_mjcf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string xml = (dir / "amfce.xml").string(), mjb = (dir / "amfce.mjb").string();
  const std::string cmd = std::string(AMFCE_BINARY) + " export-mjcf --scenario cut > " + xml;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  // mujoco-compile (libmujoco-samples, installed by scripts/deps.sh) reads the file as
  // mujoco-simulate does and writes the binary model.
  const std::string compile = "mujoco-compile " + xml + " " + mjb + " > /dev/null";
  EXPECT_EQ(std::system(compile.c_str()), 0);
  EXPECT_GT(fs::file_size(mjb), 1000u);
  fs::remove_all(dir);
}

// The exported MJCF flies in a plain MuJoCo (as simulate would run it), on its own actuators: the
// hover_thrust it lists holds the vehicle still for 2 s, and a yaw command through the rotors'
// drag turns it as the native effectiveness (airframe.cpp) says.
TEST(Engines, ExportedMjcfHoversOnItsOwnActuators) {
  namespace fs = std::filesystem;
  PlantParams p;
  p.branch.present = false;
  const fs::path xml = fs::temp_directory_path() / ("amfce_act_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(xml) << mj::buildMjcf(p);
  char err[512] = "";
  mjModel* m = mj_loadXML(xml.c_str(), nullptr, err, sizeof err);
  fs::remove(xml);
  ASSERT_NE(m, nullptr) << err;
  mjData* d = mj_makeData(m);
  ASSERT_EQ(m->nu, 7);
  const int hover = mj_name2id(m, mjOBJ_NUMERIC, "hover_thrust");
  ASSERT_GE(hover, 0);
  ASSERT_EQ(m->numeric_size[hover], 4);
  double total = 0.0;
  for (int k = 0; k < 4; ++k) {
    const char* const names[4] = {"rotor1", "rotor2", "rotor3", "rotor4"};
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, names[k]);
    ASSERT_EQ(a, k);
    d->ctrl[a] = m->numeric_data[m->numeric_adr[hover] + k];
    total += d->ctrl[a];
  }
  const int body = mj_name2id(m, mjOBJ_BODY, "amfce");
  ASSERT_GE(body, 0);
  EXPECT_NEAR(total, m->body_subtreemass[body] * -m->opt.gravity[2], 1e-9);
  const double z0 = d->qpos[2];
  const int steps = static_cast<int>(std::lround(2.0 / m->opt.timestep));
  for (int i = 0; i < steps; ++i) mj_step(m, d);
  EXPECT_NEAR(d->qpos[2], z0, 1e-6);  // m: held still
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(d->qvel[i], 0.0, 1e-6) << i;

  // +1 N on rotors 1 and 3, -1 N on 2 and 4: no net thrust, a yaw torque of the rotors' drag.
  for (int k = 0; k < 4; ++k) d->ctrl[k] += (k % 2 == 0 ? 1.0 : -1.0);
  const Airframe af = makeAirframe(p);
  const Mat<6, kRotors> E = effectivenessMatrix(af);
  double tau_z = 0.0;  // N m about Z_B
  for (int k = 0; k < 4; ++k) tau_z += E(5, k) / af.rotors[k].thrust_coefficient * (k % 2 == 0 ? 1.0 : -1.0);
  mj_forward(m, d);
  // qacc's angular part is in the body frame for a free joint: about Z_B, J_z w_dot = tau_z.
  EXPECT_NEAR(d->qacc[5] * af.inertia_B(2, 2), tau_z, 1e-6 * std::fabs(tau_z) + 1e-9);
  EXPECT_GT(std::fabs(tau_z), 0.05);
  mj_deleteData(d);
  mj_deleteModel(m);
}

// contact.contact_point rim in MuJoCo: the contact sphere follows the blade's rim point nearest the
// branch, so a branch 2.5 cm beside the aim line (more than its 1.5 cm radius) is met on the first
// creep as on the native engine, where the tip alone passes beside it and finds it only on the
// search's next line. Perfect contact sensor and truth sensing, so only the geometry differs.
TEST(Engines, MuJoCoBladeRimMeetsABranchBesideTheTip) {
  auto fly = [](const std::string& engine, const std::string& point) {
    SetupRequest req;
    req.scenario = std::string(AMFCE_SOURCE_DIR) + "/scenarios/cut.yaml";
    req.sets = {"sensing.profile=ideal", "detection.method=ideal", "contact.kerf_model=universal_joint",
                "contact.contact_point=" + point};
    amfce::Setup s;
    EXPECT_TRUE(resolveSetup(req, s).empty());
    auto ctl = makeController("ndo_nftsm", s.config);
    PlantParams truth = s.config.truth();
    truth.branch.base.y() += 0.025;  // the mission aims at the nominal branch
    std::unique_ptr<Engine> eng;
    if (engine == "mujoco") eng = std::make_unique<mj::MujocoEngine>(truth);
    Simulation sim(s.config, truth, s.scenario.mission, *ctl, std::move(eng));
    return sim.run();
  };
  const RunMetrics mr = fly("mujoco", "rim"), mt = fly("mujoco", "tip"), nr = fly("native", "rim");
  ASSERT_EQ(mr.status, RunStatus::Completed) << mr.reason;
  EXPECT_TRUE(mr.cut.completed);
  ASSERT_TRUE(nr.cut.completed);
  EXPECT_LT(mr.cut.t_contact_s, 31.0);
  EXPECT_NEAR(mr.cut.t_contact_s, nr.cut.t_contact_s, 0.1);
  EXPECT_GT(mt.cut.t_contact_s, mr.cut.t_contact_s + 3.0);
}

}  // namespace
}  // namespace amfce

#endif  // AMFCE_WITH_MUJOCO
