// The baselines (issue: baselines, tuned fairly): `pid` and `smc` fly the built-in scenarios,
// their default gains are the documented tuning rule applied to the default NFTSM gains
// (docs/baselines.md), and every registered controller keeps the Controller contract.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "amfce/control/cascade_common.hpp"
#include "amfce/control/linear_smc.hpp"
#include "amfce/control/pid_cascade.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"
#include "flight_support.hpp"

using namespace amfce;
using amfce::testing_support::Flight;
using amfce::testing_support::fly;
using amfce::testing_support::hoverSteps;
using amfce::testing_support::StepResponse;

namespace {

using amfce::testing_support::trimSpeeds;

Config defaultConfig(const std::string& scenario = "hover") {
  SetupRequest req;
  req.scenario = scenario;
  req.preset = "default";
  Setup s;
  const auto errors = resolveSetup(req, s);
  EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0]);
  return s.config;
}

const std::vector<std::string> kBaselines{"pid", "smc"};

bool near(double value, double expected, double rel) { return std::fabs(value - expected) <= rel * std::fabs(expected); }

}  // namespace

// Each baseline flies the three built-in scenarios to the end; in `cut` the branch is cut through.
TEST(Baselines, CompleteHoverCircleAndCut) {
  for (const std::string& c : kBaselines) {
    for (const char* sc : {"hover", "circle_ideal", "cut_ideal"}) {
      const Flight f = fly(sc, c, "default", 100.0);
      EXPECT_EQ(f.metrics.status, RunStatus::Completed) << c << " " << sc << ": " << f.metrics.reason;
      if (std::string(sc) == "cut_ideal") {
        EXPECT_TRUE(f.metrics.cut.completed) << c;
        EXPECT_GT(f.metrics.cutting.samples, 300) << c;
      }
    }
  }
}

// hover: the 0.5 m steps in x, y, z and the 30 deg yaw step settle to within 1 cm of the
// reference 4 s after the step (until just before the next one), overshoot below 10 %.
TEST(Baselines, HoverStepsSettle) {
  for (const std::string& c : kBaselines) {
    const Flight f = fly("hover", c, "default", 1000.0);
    ASSERT_EQ(f.metrics.status, RunStatus::Completed) << c << ": " << f.metrics.reason;
    const std::vector<StepResponse> steps = hoverSteps(f);
    for (const StepResponse& s : steps) {
      EXPECT_LT(s.overshoot, 0.10) << c << " " << s.axis << " step at t = " << s.t;
      EXPECT_LT(s.max_pos, 0.01) << c << " " << s.axis << " step at t = " << s.t;
    }
    EXPECT_EQ(steps.size(), 4u) << c;
  }
}

// The default baseline gains are the tuning rule of docs/baselines.md applied to the default
// NFTSM gains (rounded to 3 significant digits): change one, change the other.
TEST(Baselines, DefaultGainsAreTheDocumentedMatch) {
  const ControllerParams p;
  const ChannelSet n = defaultGains();
  const std::array<const ChannelGains*, 6> ng{&n.roll, &n.pitch, &n.yaw, &n.x, &n.y, &n.z};
  const std::array<const SmcChannelGains*, 6> sg{&p.smc.roll, &p.smc.pitch, &p.smc.yaw, &p.smc.x, &p.smc.y, &p.smc.z};
  const char* names[] = {"roll", "pitch", "yaw", "x", "y", "z"};
  constexpr double kRound = 5e-3;  // 3 significant digits
  for (int i = 0; i < 6; ++i) {
    const SmcChannelGains m = matchedSmc(*ng[i]);
    EXPECT_TRUE(near(sg[i]->c, m.c, kRound)) << names[i] << " c " << sg[i]->c << " vs " << m.c;
    EXPECT_TRUE(near(sg[i]->k, m.k, kRound)) << names[i];
    EXPECT_TRUE(near(sg[i]->phi, m.phi, kRound)) << names[i] << " phi " << sg[i]->phi << " vs " << m.phi;
    EXPECT_TRUE(near(sg[i]->k_s, m.k_s, kRound)) << names[i] << " k_s " << sg[i]->k_s << " vs " << m.k_s;
    EXPECT_EQ(sg[i]->e1_max, ng[i]->e1_max) << names[i];
    // Inside the boundary layer: omega_n^2 = c K, 2 zeta omega_n = c + K (zeta >= 1 by construction).
    const LinearisedChannel l = linearisedNftsm(*ng[i]);
    const double K = m.k / m.phi + m.k_s;
    EXPECT_NEAR(std::sqrt(m.c * K), l.wn, 1e-9 * l.wn) << names[i];
    EXPECT_NEAR((m.c + K) / (2.0 * l.wn), std::max(l.zeta, 1.0), 1e-9) << names[i];
  }
  // PID: roll and pitch use PX4's rate D/P ratio (0.003 / 0.15 s), yaw none; x and y PX4's
  // velocity D/P ratio (0.2 / 1.8 s), z none.
  const double tau_rate = 0.003 / 0.15, tau_vel = 0.2 / 1.8;
  const std::array<const PidAttitudeGains*, 3> ag{&p.pid.roll, &p.pid.pitch, &p.pid.yaw};
  const std::array<double, 3> att_tau{tau_rate, tau_rate, 0.0};
  for (int i = 0; i < 3; ++i) {
    const MatchedPid m = matchedPid(*ng[i], att_tau[i]);
    EXPECT_TRUE(near(ag[i]->P, m.P, kRound)) << names[i] << " P " << ag[i]->P << " vs " << m.P;
    EXPECT_TRUE(near(ag[i]->rate_P, m.inner_P, kRound)) << names[i] << " rate_P " << ag[i]->rate_P << " vs " << m.inner_P;
    EXPECT_TRUE(near(ag[i]->rate_I, m.inner_I, kRound)) << names[i] << " rate_I " << ag[i]->rate_I << " vs " << m.inner_I;
    EXPECT_NEAR(ag[i]->rate_D, m.inner_D, kRound * std::max(m.inner_D, 0.1)) << names[i];
    EXPECT_TRUE(near(ag[i]->rate_max, m.limit, kRound)) << names[i] << " rate_max " << ag[i]->rate_max << " vs " << m.limit;
  }
  const std::array<const PidPositionGains*, 3> pg{&p.pid.x, &p.pid.y, &p.pid.z};
  const std::array<double, 3> pos_tau{tau_vel, tau_vel, 0.0};
  for (int i = 0; i < 3; ++i) {
    const MatchedPid m = matchedPid(*ng[3 + i], pos_tau[i]);
    EXPECT_TRUE(near(pg[i]->P, m.P, kRound)) << names[3 + i] << " P " << pg[i]->P << " vs " << m.P;
    EXPECT_TRUE(near(pg[i]->vel_P, m.inner_P, kRound)) << names[3 + i] << " vel_P " << pg[i]->vel_P << " vs " << m.inner_P;
    EXPECT_TRUE(near(pg[i]->vel_I, m.inner_I, kRound)) << names[3 + i] << " vel_I " << pg[i]->vel_I << " vs " << m.inner_I;
    EXPECT_NEAR(pg[i]->vel_D, m.inner_D, kRound * std::max(m.inner_D, 0.1)) << names[3 + i];
    EXPECT_TRUE(near(pg[i]->vel_max, m.limit, kRound)) << names[3 + i] << " vel_max " << pg[i]->vel_max << " vs " << m.limit;
  }
}

// The matched PID's lag-free closed loop: (s^2 + 2 zeta wn s + wn^2)(s + wn / 10), checked by
// evaluating its characteristic polynomial at the three designed poles.
TEST(Baselines, MatchedPidPlacesThePoles) {
  const ChannelSet n = defaultGains();
  for (const ChannelGains* g : {&n.roll, &n.pitch, &n.yaw, &n.x, &n.z}) {
    for (double tau : {0.0, 0.05}) {
      const MatchedPid m = matchedPid(*g, tau);
      const LinearisedChannel l = linearisedNftsm(*g);
      const double Kv = m.inner_P / (1.0 + m.inner_D), Ki = m.inner_I / (1.0 + m.inner_D), Kp = m.P;
      // p(s) = s^3 + Kv s^2 + (Kv Kp + Ki) s + Ki Kp
      auto poly = [&](std::complex<double> s) { return s * s * s + Kv * s * s + (Kv * Kp + Ki) * s + Ki * Kp; };
      const double wn = l.wn, z = l.zeta;
      const std::complex<double> root = z < 1.0 ? std::complex<double>(-z * wn, wn * std::sqrt(1.0 - z * z))
                                                : std::complex<double>(-wn * (z - std::sqrt(z * z - 1.0)), 0.0);
      EXPECT_LT(std::abs(poly(root)), 1e-9 * wn * wn * wn);
      EXPECT_LT(std::abs(poly(std::complex<double>(-wn / kPidIntegratorRatio, 0.0))), 1e-9 * wn * wn * wn);
    }
  }
}

// The linear SMC law: inside the boundary layer it is e_ddot = -c K e1 - (c + K) e2; outside,
// the switching part is k sign(s); the error clamp acts as the NFTSM's; finite for any input.
TEST(Baselines, LinearSmcLaw) {
  SmcChannelGains g;
  g.c = 2.0;
  g.k = 0.2;
  g.phi = 0.2;
  g.k_s = 1.0;
  g.e1_max = 0.75;
  const LinearSmc law(g);
  const double K = g.k / g.phi + g.k_s;
  EXPECT_NEAR(law.evaluate(0.01, -0.005), -g.c * K * 0.01 - (g.c + K) * -0.005, 1e-12);
  const double e1 = 0.5, e2 = 0.1, s = e2 + g.c * e1;  // s = 1.1 > phi
  EXPECT_NEAR(law.evaluate(e1, e2), -g.c * e2 - g.k - g.k_s * s, 1e-12);
  EXPECT_DOUBLE_EQ(law.evaluate(10.0, 0.0), law.evaluate(0.75, 0.0));
  for (double a : {1e300, -1e300, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_TRUE(std::isfinite(law.evaluate(a, 0.0)));
    EXPECT_TRUE(std::isfinite(law.evaluate(0.0, a)));
  }
}

namespace {

/// A deterministic pseudo-random number in [lo, hi) (no global state: same grid every run).
struct Lcg {
  std::uint64_t x = 0x9E3779B97F4A7C15ull;
  double operator()(double lo, double hi) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
  }
};

RigidBodyState hoverState(const Vec3& p) {
  RigidBodyState s;
  s.p_EB_E = p;
  return s;
}

bool allFinite(const ControlOutput& o) {
  bool ok = o.w_cmd.allFinite() && std::isfinite(o.demand.F_t) && std::isfinite(o.demand.F_h) && o.demand.U_B.allFinite();
  ok = ok && std::isfinite(o.att_ref.phi) && std::isfinite(o.att_ref.theta) && std::isfinite(o.att_ref.psi);
  for (int i = 0; i < kChannels; ++i) {
    ok = ok && std::isfinite(o.d_hat[i]) && std::isfinite(o.channel[i].M) && std::isfinite(o.channel[i].G) &&
         std::isfinite(o.channel[i].T) && std::isfinite(o.channel[i].v);
  }
  return ok;
}

}  // namespace

// Contract, for every registered controller: finite outputs and rotor commands within the
// rotor limits for a grid of states far from the reference, in both modes.
TEST(ControllerContract, FiniteOutputsWithinRotorLimits) {
  const Config cfg = defaultConfig();
  const Airframe a = makeAirframe(cfg.plant);
  const RotorVec w_trim = trimSpeeds(cfg);
  Reference ref;
  ref.p_E = Vec3(0.0, 0.0, -2.0);
  for (const std::string& name : controllerNames()) {
    auto ctl = makeController(name, cfg);
    ASSERT_TRUE(ctl != nullptr) << name;
    Lcg rnd;
    int checked = 0;
    for (int n = 0; n < 400; ++n) {
      RigidBodyState s;
      s.p_EB_E = ref.p_E + Vec3(rnd(-5, 5), rnd(-5, 5), rnd(-3, 3));
      s.v_EB_E = Vec3(rnd(-5, 5), rnd(-5, 5), rnd(-5, 5));
      const Euler e{rnd(-1.3, 1.3), rnd(-1.3, 1.3), rnd(-kPi, kPi)};
      s.q_EB = quaternionFromEuler(e);
      s.omega_B = Vec3(rnd(-5, 5), rnd(-5, 5), rnd(-5, 5));
      Reference r = ref;
      r.v_E = Vec3(rnd(-1, 1), rnd(-1, 1), rnd(-0.5, 0.5));
      r.a_E = Vec3(rnd(-1, 1), rnd(-1, 1), rnd(-0.5, 0.5));
      r.psi = rnd(-kPi, kPi);
      r.psi_dot = rnd(-0.5, 0.5);
      ctl->reset(hoverState(ref.p_E), w_trim);
      const FlightMode mode = n % 2 == 0 ? FlightMode::FreeFlight : FlightMode::Cutting;
      for (int k = 0; k < 5; ++k) {
        ctl->setMode(k == 0 ? FlightMode::FreeFlight : mode);
        const ControlOutput& o = ctl->update(k == 0 ? hoverState(ref.p_E) : s, r);
        ASSERT_TRUE(allFinite(o)) << name << " state " << n << " step " << k;
        for (int j = 0; j < kRotors; ++j) {
          EXPECT_GE(o.w_cmd[j], a.speed_min[j] - 1e-9) << name << " state " << n << " rotor " << j + 1;
          EXPECT_LE(o.w_cmd[j], a.speed_max[j] + 1e-9) << name << " state " << n << " rotor " << j + 1;
        }
        ++checked;
      }
    }
    EXPECT_EQ(checked, 2000) << name;
  }
}

// Contract, bumpless mode switches: at the hover trim (the vehicle at rest on its reference, as
// it is at contact and release), the rotor command changes between the step before and the
// step after setMode by less than X on every rotor, into and out of cutting, except the ducts out
// of cutting, which drop the feed force at once and command their free-flight trim. The state is held
// fixed, as if the kerf held it: the release comes 50 ms after the contact, before an observer
// or integrator has learnt the reaction force a frozen state implies (ndo_nftsm drops its
// contact estimates at release by design, docs/control.md; after 1 s frozen that is a
// 3.4 rad/s step, which is the contact force, not the switch).
//
// X, derived: a thrust step dF on one main rotor left uncorrected for one time constant 1/wn
// of the attitude loop turns the body by about dF c / (2 J wn^2) (c the rotor's lever arm,
// arm_length / sqrt 2). Requiring less than the hover attitude bound, 0.1 deg, on the most
// sensitive axis (roll: J_x = 0.79 kg m^2, wn = 7.4 rad/s) gives dF_max = 2 J wn^2 0.1 deg / c
// (0.156 N); X is the speed change that changes the rotor's thrust by dF_max from its present
// speed w: sqrt(w^2 + dF_max / C) - w (3.0 rad/s for a main rotor at hover).
TEST(ControllerContract, ModeSwitchIsBumplessAtTrim) {
  const Config cfg = defaultConfig();
  const Airframe a = makeAirframe(cfg.plant);
  const LinearisedChannel roll = linearisedNftsm(cfg.controller.gains.roll);
  const double c = cfg.plant.vehicle.arm_length / std::sqrt(2.0);
  const double dF_max = 2.0 * a.inertia_B(0, 0) * roll.wn * roll.wn * (0.1 / kDegPerRad) / c;
  EXPECT_NEAR(dF_max, 0.156, 0.005);
  auto bound = [&](int k, double w) {
    const double C = a.rotors[k].thrust_coefficient;
    return std::sqrt(w * w + dF_max / C) - w;
  };
  const RotorVec w_trim = trimSpeeds(cfg);
  EXPECT_NEAR(bound(0, w_trim[0]), 3.0, 0.1);
  const RigidBodyState s = hoverState(Vec3(0.0, 0.0, -2.0));
  Reference ref;
  ref.p_E = s.p_EB_E;
  for (const std::string& name : controllerNames()) {
    auto ctl = makeController(name, cfg);
    ASSERT_TRUE(ctl != nullptr) << name;
    ctl->reset(s, w_trim);
    RotorVec last = w_trim;
    double worst_ratio = 0.0;
    auto run = [&](FlightMode mode, int steps, bool check_first) {
      for (int k = 0; k < steps; ++k) {
        ctl->setMode(mode);
        const RotorVec w = ctl->update(s, ref).w_cmd;
        if (check_first && k == 0) {
          for (int j = 0; j < kRotors; ++j) {
            if (mode == FlightMode::FreeFlight && j >= kMainRotors) {
              // Out of cutting the ducts drop the feed force at once (nothing resists it any
              // more, OuterStage::beginSwitch): back to the free-flight command at trim.
              EXPECT_LT(std::fabs(w[j] - w_trim[j]), bound(j, w_trim[j])) << name << " out of cutting, duct " << j + 1
                                                                          << ": " << last[j] << " -> " << w[j];
              continue;
            }
            const double dw = std::fabs(w[j] - last[j]);
            const double X = bound(j, std::min(w[j], last[j]));
            worst_ratio = std::max(worst_ratio, dw / X);
            EXPECT_LT(dw, X) << name << (mode == FlightMode::Cutting ? " into" : " out of") << " cutting, rotor "
                             << j + 1 << ": " << last[j] << " -> " << w[j] << " rad/s";
          }
        }
        last = w;
      }
    };
    run(FlightMode::FreeFlight, 2000, false);  // settle on the trim (2 s)
    run(FlightMode::Cutting, 50, true);        // into cutting, 50 ms
    run(FlightMode::FreeFlight, 10, true);     // out of cutting
    RecordProperty(name + "_switch_ratio", std::to_string(worst_ratio));
  }
}

namespace {

/// Passes every call on and records the main-rotor command step at each mode switch.
class SwitchRecorder final : public Controller {
 public:
  explicit SwitchRecorder(Controller& c) : c_(c) {}
  const char* name() const override { return c_.name(); }
  void reset(const RigidBodyState& s, const RotorVec& w) override {
    c_.reset(s, w);
    last_ = w;
  }
  void setMode(FlightMode mode) override {
    if (mode != mode_) pending_ = true;
    mode_ = mode;
    c_.setMode(mode);
  }
  const ControlOutput& update(const RigidBodyState& s, const Reference& r) override {
    const ControlOutput& o = c_.update(s, r);
    if (pending_) {
      pending_ = false;
      if (mode_ == FlightMode::Cutting) {
        contact_step = o.w_cmd - last_;
        contact_before = last_;
      }
    }
    last_ = o.w_cmd;
    return o;
  }
  RotorVec contact_step = RotorVec::Zero();    // rad/s, w_cmd(contact step) - w_cmd(step before)
  RotorVec contact_before = RotorVec::Zero();  // rad/s

 private:
  Controller& c_;
  FlightMode mode_ = FlightMode::FreeFlight;
  bool pending_ = false;
  RotorVec last_ = RotorVec::Zero();
};

}  // namespace

// Contract in closed loop: at the real contact of the cut scenario (the vehicle not at trim,
// the attitude loop busy), the main-rotor command steps by less than X (as above) on every
// main rotor. `nftsm` does not keep it: without an observer to re-initialise, the inertia change
// J -> J' steps the torque command by (J' - J) q_ddot_cmd (~680 rad/s measured); it is the
// paper's controller with the observer off and is left as it is (docs/baselines.md). The
// release is not checked: there the kerf forces vanish at once, and the controllers that had
// learnt them (observer estimates, integrals) drop them on purpose (docs/control.md).
TEST(ControllerContract, ContactSwitchIsBumplessInTheCut) {
  const Config cfg = defaultConfig("cut_ideal");
  const Airframe a = makeAirframe(cfg.plant);
  const LinearisedChannel roll = linearisedNftsm(cfg.controller.gains.roll);
  const double dF_max =
      2.0 * a.inertia_B(0, 0) * roll.wn * roll.wn * (0.1 / kDegPerRad) / (cfg.plant.vehicle.arm_length / std::sqrt(2.0));
  for (const std::string& name : controllerNames()) {
    SetupRequest req;
    req.scenario = "cut_ideal";
    req.preset = "default";
    amfce::Setup s;
    ASSERT_TRUE(resolveSetup(req, s).empty());
    auto ctl = makeController(name, s.config);
    ASSERT_TRUE(ctl != nullptr) << name;
    SwitchRecorder rec(*ctl);
    Simulation sim(s.config, s.config.truth(), s.scenario.mission, rec);
    const RunMetrics m = sim.run();
    ASSERT_TRUE(m.cut.completed) << name;
    double worst = 0.0;
    bool within = true;
    for (int j = 0; j < kMainRotors; ++j) {
      const double w = rec.contact_before[j], dw = std::fabs(rec.contact_step[j]);
      const double X = std::sqrt(w * w + dF_max / a.rotors[j].thrust_coefficient) - w;
      worst = std::max(worst, dw);
      within = within && dw < X;
    }
    RecordProperty(name + "_contact_step_rad_s", std::to_string(worst));
    if (name == "nftsm") {
      std::cout << "[ known    ] nftsm: main-rotor command step at contact " << worst << " rad/s (not bumpless)\n";
      continue;
    }
    EXPECT_TRUE(within) << name << ": main-rotor command step at contact " << worst << " rad/s";
  }
}
