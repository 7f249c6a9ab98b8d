// The cascade's estimator slot (control/disturbance_estimator.hpp): the NFTSM laws with the null
// estimator are the `nftsm` controller, with the NDO estimator the `ndo_nftsm` one, and an
// injected estimator's estimates enter the command where eq 38 and eq 43-44 put them.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "amfce/control/ndo_estimator.hpp"
#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/model/airframe.hpp"
#include "flight_support.hpp"

using namespace amfce;

namespace {

using amfce::testing_support::trimSpeeds;

Config defaultConfig() {
  SetupRequest req;
  req.scenario = "hover";
  req.preset = "default";
  Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  return s.config;
}

/// A state that wanders around a hover at 2 m (step k of 1 ms): position, velocity, attitude and
/// rates all moving, so that every law term and every observer sees a signal.
RigidBodyState wanderingState(int k) {
  const double t = 1e-3 * k;
  RigidBodyState s;
  s.p_EB_E = Vec3(0.05 * std::sin(1.3 * t), -0.04 * std::sin(0.7 * t), -2.0 + 0.03 * std::sin(2.1 * t));
  s.v_EB_E = Vec3(0.065 * std::cos(1.3 * t), -0.028 * std::cos(0.7 * t), 0.063 * std::cos(2.1 * t));
  s.q_EB = quaternionFromEuler(Euler{0.02 * std::sin(3.0 * t), -0.015 * std::sin(2.5 * t), 0.1 * std::sin(0.5 * t)});
  s.omega_B = Vec3(0.06 * std::cos(3.0 * t), -0.0375 * std::cos(2.5 * t), 0.05 * std::cos(0.5 * t));
  return s;
}

/// Flies `ctl` over the wandering state with a contact at 0.8 s and a release at 1.6 s; calls
/// `each(k, out)` after every update.
template <class F>
void flyWandering(Controller& ctl, const RotorVec& w0, F each) {
  Reference ref;
  ref.p_E = Vec3(0.0, 0.0, -2.0);
  ctl.reset(wanderingState(0), w0);
  for (int k = 0; k < 2400; ++k) {
    if (k == 800) ctl.setMode(FlightMode::Cutting);
    if (k == 1600) ctl.setMode(FlightMode::FreeFlight);
    each(k, ctl.update(wanderingState(k), ref));
  }
}

/// Same bits in every field the simulator reads.
bool sameOutput(const ControlOutput& a, const ControlOutput& b) {
  bool same = a.w_cmd == b.w_cmd && a.demand.F_t == b.demand.F_t && a.demand.F_h == b.demand.F_h &&
              a.demand.U_B == b.demand.U_B && a.thrust_applied_B == b.thrust_applied_B && a.mode == b.mode &&
              a.att_ref.phi == b.att_ref.phi && a.att_ref.theta == b.att_ref.theta && a.att_ref.psi == b.att_ref.psi;
  for (int i = 0; i < kChannels; ++i) {
    same = same && a.d_hat[i] == b.d_hat[i] && a.channel[i].M == b.channel[i].M && a.channel[i].G == b.channel[i].G &&
           a.channel[i].T == b.channel[i].T && a.channel[i].v == b.channel[i].v;
  }
  return same;
}

/// Compares two controllers step by step over flyWandering; returns the number of steps that differ.
int differingSteps(Controller& a, Controller& b, const RotorVec& w0) {
  std::vector<ControlOutput> outs;
  flyWandering(a, w0, [&](int, const ControlOutput& o) { outs.push_back(o); });
  int differ = 0;
  flyWandering(b, w0, [&](int k, const ControlOutput& o) { differ += sameOutput(outs[static_cast<std::size_t>(k)], o) ? 0 : 1; });
  return differ;
}

/// A test estimator: constant, known estimates; counts the calls of each step.
class ConstantEstimator final : public DisturbanceEstimator {
 public:
  ConstantEstimator(const Vec3& torque, const Vec3& force) : torque_(torque), force_(force) {}
  void configure(const CascadeModel&, const ControllerParams&) override { ++configured; }
  void reset(const RigidBodyState&, const Euler&) override { ++resets; }
  void observe(const CascadeFrame&, const RigidBodyState&, bool) override { ++observed; }
  void beginSwitch(const CascadeFrame&, const RigidBodyState&, const SwitchHistory&) override { ++switches; }
  Vec3 force(const CascadeFrame&) const override { return force_; }
  void switchAttitude(const CascadeFrame&, const Vec3&) override { ++attitude_switches; }
  Vec3 torque(const CascadeFrame&) const override { return torque_; }
  Vec3 liveForce() const override { return 2.0 * force_; }
  void update(const ControlOutput& out, const CascadeFrame&, bool) override {
    ++updates;
    last_T_z = out.channel[kZ].T;
  }

  int configured = 0, resets = 0, observed = 0, switches = 0, attitude_switches = 0, updates = 0;
  double last_T_z = 0.0;

 private:
  Vec3 torque_, force_;
};

}  // namespace

// The null estimator in the NFTSM cascade is the registered `nftsm` controller and the
// `observer: false` form of `ndo_nftsm`, bit for bit through a contact and a release; the NDO
// estimator injected by hand is the registered `ndo_nftsm`, and the two differ (the comparison
// sees the estimates).
TEST(Cascade, EstimatorSlotGivesTheRegisteredControllers) {
  const Config cfg = defaultConfig();
  const RotorVec w0 = trimSpeeds(cfg);
  auto nftsm = makeController("nftsm", cfg);
  NdoNftsmController null_injected(cfg.controller, cfg.plant, std::make_unique<NullDisturbanceEstimator>(), "nftsm");
  ControllerParams no_observer = cfg.controller;
  no_observer.observer = false;
  NdoNftsmController by_flag(no_observer, cfg.plant);
  EXPECT_STREQ(nftsm->name(), "nftsm");
  EXPECT_STREQ(null_injected.name(), "nftsm");
  EXPECT_STREQ(by_flag.name(), "nftsm");
  EXPECT_EQ(differingSteps(*nftsm, null_injected, w0), 0);
  EXPECT_EQ(differingSteps(*nftsm, by_flag, w0), 0);

  auto ndo_nftsm = makeController("ndo_nftsm", cfg);
  NdoNftsmController ndo_injected(cfg.controller, cfg.plant, std::make_unique<NdoEstimator>(), "ndo_nftsm");
  EXPECT_STREQ(ndo_nftsm->name(), "ndo_nftsm");
  EXPECT_EQ(differingSteps(*ndo_nftsm, ndo_injected, w0), 0);
  // The observers see the wandering state's unmodelled motion: the two controllers part.
  EXPECT_GT(differingSteps(*ndo_nftsm, null_injected, w0), 2000);
}

// A constant estimate shows up where the laws put it: the torque command is lower by the attitude
// estimate (eq 38: U = G - d_hat + ...), the lift higher by the vertical force (eq 44 in mass form,
// level: F_t = m (g - a_z) + d_z), a force estimate along +N pitches the reference nose up (the
// position law asks for -d_x / m), and the log shows the estimates. The estimator is called once per
// step in each phase, and twice more around a switch.
TEST(Cascade, InjectedEstimatorShowsInTheCommand) {
  const Config cfg = defaultConfig();
  const RotorVec w0 = trimSpeeds(cfg);
  RigidBodyState s;
  s.p_EB_E = Vec3(0.0, 0.0, -2.0);
  Reference ref;
  ref.p_E = s.p_EB_E;
  NdoNftsmController without(cfg.controller, cfg.plant, std::make_unique<NullDisturbanceEstimator>(), "nftsm");
  without.reset(s, w0);
  const ControlOutput b = without.update(s, ref);
  for (int i = 0; i < kChannels; ++i) EXPECT_EQ(b.d_hat[i], 0.0);
  EXPECT_NEAR(b.att_ref.theta, 0.0, 1e-12);

  // Torque and vertical force.
  const Vec3 d_tau(0.3, -0.2, 0.1);  // N m
  const Vec3 d_Fz(0.0, 0.0, 5.0);    // N, E
  auto est = std::make_unique<ConstantEstimator>(d_tau, d_Fz);
  ConstantEstimator& e = *est;
  NdoNftsmController with(cfg.controller, cfg.plant, std::move(est), "test_constant");
  EXPECT_STREQ(with.name(), "test_constant");
  EXPECT_EQ(e.configured, 1);
  with.reset(s, w0);
  EXPECT_EQ(e.resets, 1);
  const ControlOutput a = with.update(s, ref);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.demand.U_B[i] - b.demand.U_B[i], -d_tau[i], 1e-12) << "axis " << i;
    EXPECT_EQ(a.d_hat[i], d_tau[i]);
    EXPECT_EQ(a.d_hat[kX + i], 2.0 * d_Fz[i]);  // the live force, logged
  }
  EXPECT_NEAR(a.demand.F_t - b.demand.F_t, d_Fz.z(), 1e-9);
  EXPECT_NEAR(a.att_ref.phi, b.att_ref.phi, 1e-12);
  EXPECT_NEAR(a.att_ref.theta, b.att_ref.theta, 1e-12);
  EXPECT_EQ(e.observed, 1);
  EXPECT_EQ(e.updates, 1);
  EXPECT_EQ(e.last_T_z, a.channel[kZ].T);  // the update sees this step's applied force

  with.setMode(FlightMode::Cutting);
  with.update(s, ref);
  with.update(s, ref);
  EXPECT_EQ(e.switches, 1);
  EXPECT_EQ(e.attitude_switches, 1);
  EXPECT_EQ(e.observed, 3);
  EXPECT_EQ(e.updates, 3);

  // A force along +N: the reference pitches nose up (theta > 0 accelerates towards -N), no roll.
  NdoNftsmController pushed(cfg.controller, cfg.plant,
                            std::make_unique<ConstantEstimator>(Vec3::Zero(), Vec3(2.0, 0.0, 0.0)), "test_constant");
  pushed.reset(s, w0);
  const ControlOutput c = pushed.update(s, ref);
  EXPECT_GT(c.att_ref.theta, b.att_ref.theta + 1e-9);
  EXPECT_NEAR(c.att_ref.phi, b.att_ref.phi, 1e-12);
  EXPECT_NEAR(c.demand.F_t, b.demand.F_t, 1e-9 * b.demand.F_t);
}

// reset() starts a run afresh: a controller that ended its last run while cutting flies the next
// one as a new controller does, bit for bit (every registered cascade).
TEST(Cascade, ResetForgetsARunThatEndedCutting) {
  const Config cfg = defaultConfig();
  const RotorVec w0 = trimSpeeds(cfg);
  for (const char* name : {"ndo_nftsm", "nftsm", "pid", "smc"}) {
    auto used = makeController(name, cfg);
    Reference ref;
    ref.p_E = Vec3(0.0, 0.0, -2.0);
    used->reset(wanderingState(0), w0);
    for (int k = 0; k < 1200; ++k) {
      if (k == 500) used->setMode(FlightMode::Cutting);
      used->update(wanderingState(k), ref);
    }
    EXPECT_EQ(used->update(wanderingState(1200), ref).mode, FlightMode::Cutting) << name;
    auto fresh = makeController(name, cfg);
    EXPECT_EQ(differingSteps(*fresh, *used, w0), 0) << name;
  }
}
