// Per-channel building blocks of the controller: gains, msat, NFTSM law, discrete NDO.
// Each test names the equation or claim it checks (paper Section 3, errata N3-6).
#include <gtest/gtest.h>

#include <string_view>
#include <utility>
#include <vector>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "amfce/control/gains.hpp"
#include "amfce/control/ndo.hpp"
#include "amfce/control/nftsm.hpp"
#include "amfce/core/math.hpp"

namespace amfce {
namespace {

constexpr double kDt = 1e-3;

const ControlChannel kChannels[] = {ControlChannel::roll, ControlChannel::pitch, ControlChannel::yaw,
                                    ControlChannel::x,    ControlChannel::y,     ControlChannel::z};
const char* const kNames[] = {"roll", "pitch", "yaw", "x", "y", "z"};

std::vector<ChannelGains> allGains() {
  std::vector<ChannelGains> v;
  for (auto c : kChannels) {
    v.push_back(paperChannelGains(c));
    v.push_back(defaultChannelGains(c));
  }
  return v;
}

// ---------------------------------------------------------------------------------------
// Gains: reflection keys, Table 2, conditions of errata N3.

struct KeyCollector {
  std::vector<std::string> keys;
  std::vector<Bound> bounds;
  std::vector<double> values;
  std::string prefix;
  void field(const char* name, double& value, const FieldInfo& info) {
    keys.push_back(prefix + name);
    bounds.push_back(info.bound);
    values.push_back(value);
  }
  template <class T>
  void group(const char* name, T& sub) {
    const std::string saved = prefix;
    prefix += std::string(name) + ".";
    sub.visit(*this);
    prefix = saved;
  }
};

TEST(Gains, VisitKeysAreExactlyTheTable2RowsPlusE1Max) {
  ChannelGains g;
  KeyCollector kc;
  g.visit(kc);
  // Table 2's rows, L split into the free-flight and the cutting bandwidth, plus e1_max.
  const std::vector<std::string> expect{"L", "L_cut", "k1", "k2", "k3", "k4", "mu", "eta", "lambda",
                                        "Delta", "delta", "alpha", "e1_max"};
  EXPECT_EQ(kc.keys, expect);

  ChannelSet s;
  KeyCollector ks;
  s.visit(ks);
  ASSERT_EQ(ks.keys.size(), 6u * expect.size());
  for (int c = 0; c < 6; ++c)
    for (std::size_t k = 0; k < expect.size(); ++k)
      EXPECT_EQ(ks.keys[c * expect.size() + k], std::string(kNames[c]) + "." + expect[k]);
}

TEST(Gains, BothPresetsSatisfyTheHardFieldBounds) {
  for (auto set : {paperGains(), defaultGains()}) {
    KeyCollector kc;
    set.visit(kc);
    ASSERT_EQ(kc.values.size(), kc.bounds.size());
    for (std::size_t i = 0; i < kc.values.size(); ++i)
      EXPECT_TRUE(kc.bounds[i].admits(kc.values[i])) << kc.keys[i] << " = " << kc.values[i];
    ProblemList p;
    set.check(p, "");
    EXPECT_TRUE(p.empty());
  }
}

// Table 2 as printed: columns phi theta psi x y z.
TEST(Gains, PaperGainsAreTable2AsPrinted) {
  const double L[] = {150, 125, 125, 75, 75, 75};
  const double k1[] = {20, 26, 35, 21, 24, 30};
  const double k2[] = {1.25, 1.25, 1.25, 1.5, 2.1, 1.8};
  const double k3[] = {5, 2.5, 2.5, 5, 2.5, 2.5};
  const double k4[] = {5, 2.5, 2.5, 5, 2.5, 2.5};
  const double mu[] = {0.15, 0.1, 0.12, 0.32, 0.2, 0.2};
  const double eta[] = {10, 10, 10, 4.2, 44, 3.5};
  const double lambda[] = {0.1, 0.1, 0.1, 1.1, 2.1, 1.2};
  const double Delta[] = {0.3, 0.3, 0.3, 0.5, 0.5, 0.5};
  const ChannelSet p = paperGains();
  const ChannelGains* col[] = {&p.roll, &p.pitch, &p.yaw, &p.x, &p.y, &p.z};
  for (int c = 0; c < 6; ++c) {
    SCOPED_TRACE(kNames[c]);
    EXPECT_EQ(col[c]->L, L[c]);
    EXPECT_EQ(col[c]->k1, k1[c]);
    EXPECT_EQ(col[c]->k2, k2[c]);
    EXPECT_EQ(col[c]->k3, k3[c]);
    EXPECT_EQ(col[c]->k4, k4[c]);
    EXPECT_EQ(col[c]->mu, mu[c]);
    EXPECT_EQ(col[c]->eta, eta[c]);
    EXPECT_EQ(col[c]->lambda, lambda[c]);
    EXPECT_EQ(col[c]->Delta, Delta[c]);
    EXPECT_EQ(col[c]->delta, 0.1);
    EXPECT_EQ(col[c]->alpha, 0.005);
  }
}

/// Every field of a channel's gains, in visit order, and the channel it belongs to.
std::pair<std::vector<double>, ControlChannel> fieldsOf(ChannelGains g) {
  struct Collect {
    std::vector<double> values;
    void field(std::string_view, double& x, const FieldInfo& = {}) { values.push_back(x); }
  } c;
  g.visit(c);
  return {c.values, g.channel};
}

TEST(Gains, DefaultsAreChannelSetDefaultsAndInClassValuesAreTheXChannel) {
  const ChannelSet d = defaultGains(), s{};
  const ChannelGains* a[] = {&d.roll, &d.pitch, &d.yaw, &d.x, &d.y, &d.z};
  const ChannelGains* b[] = {&s.roll, &s.pitch, &s.yaw, &s.x, &s.y, &s.z};
  const ChannelGains x = defaultChannelGains(ControlChannel::x), g{};
  for (int c = 0; c < 6; ++c) {
    EXPECT_EQ(fieldsOf(*a[c]), fieldsOf(*b[c])) << kNames[c];
    EXPECT_EQ(a[c]->channel, kChannels[c]) << kNames[c];
  }
  EXPECT_EQ(fieldsOf(x), fieldsOf(g));
}

// amfce params names each gain's source truthfully: Table 2's printed value, the default
// preset's change of it, or neither.
TEST(Gains, SourcesSayWhetherAValueIsTable2s) {
  EXPECT_STREQ(gainSource(ControlChannel::roll, 0, 150.0), "Table 2");
  EXPECT_STREQ(gainSource(ControlChannel::roll, 0, 40.0), "default, changed from Table 2's 150.0 (docs/control.md, the default gains)");
  EXPECT_STREQ(gainSource(ControlChannel::roll, 0, 41.0), "not Table 2 (150.0 there)");
  EXPECT_STREQ(gainSource(ControlChannel::y, 3, 2.1), "Table 2");
  EXPECT_STREQ(gainSource(ControlChannel::z, 1, 75.0), "Table 2's L (one bandwidth in the paper)");
}

// e1_max rule of gains.cpp: the largest multiple of 0.05 with eta k1 e1_max^(k1-1) <= 0.5.
TEST(Gains, DefaultE1MaxFollowsItsRule) {
  for (auto c : kChannels) {
    const ChannelGains g = defaultChannelGains(c);
    const auto slope = [&](double e) { return g.eta * g.k1 * std::pow(e, g.k1 - 1.0); };
    EXPECT_LE(slope(g.e1_max), 0.5) << kNames[static_cast<int>(c)];
    EXPECT_GT(slope(g.e1_max + 0.05), 0.5) << kNames[static_cast<int>(c)];
  }
}

// errata N3 conditions; Table 2 prints y.k2 = 2.1 > 2 (errata N6).
TEST(Gains, ConditionViolationsFlagPaperYk2AndPassDefaults) {
  const auto paper = gainConditionViolations(paperGains(), "", kDt);
  for (const auto& p : paper) std::printf("  paperGains violates: %s = %s: %s\n", p.key.c_str(), p.value.c_str(), p.rule.c_str());
  ASSERT_EQ(paper.size(), 1u);
  EXPECT_EQ(paper[0].key, "y.k2");
  EXPECT_EQ(paper[0].value, "2.1");
  EXPECT_TRUE(gainConditionViolations(defaultGains(), "controller.gains.", kDt).empty());

  // Each rule fires on its own, with the prefix.
  const ChannelGains ok = defaultChannelGains(ControlChannel::x);
  const auto only = [&](ChannelGains g, const std::string& key, double dt = kDt) {
    const auto v = gainConditionViolations(g, "x.", dt);
    ASSERT_EQ(v.size(), 1u) << key;
    EXPECT_EQ(v[0].key, "x." + key);
    EXPECT_FALSE(v[0].rule.empty());
  };
  ChannelGains g = ok;
  g.k2 = 1.0;
  only(g, "k2");
  g = ok;
  g.k1 = 1.02;
  only(g, "k1");
  g = ok;
  g.eta = 0.0;
  only(g, "eta");
  g = ok;
  g.mu = 0.0;
  only(g, "mu");
  g = ok;
  g.k4 = 0.0;
  only(g, "k4");
  g = ok;
  g.lambda = 0.0;
  only(g, "lambda");
  g = ok;
  g.L = 2.0 * ok.L_cut;
  only(g, "L", 1.0 / g.L);             // L dt = 1, L_cut dt = 0.5
  only(ok, "L_cut", 1.0 / ok.L_cut);   // L_cut dt = 1, L dt < 1
  g = ok;
  g.delta = g.Delta;
  only(g, "delta");
  g = ok;
  g.alpha = 1.0;
  only(g, "alpha");
  // dt = 10 ms: L dt = L_cut dt = 1.5, 1.25, 1.25 for the attitude columns, plus y.k2.
  EXPECT_EQ(gainConditionViolations(paperGains(), "", 0.01).size(), 7u);
}

// ---------------------------------------------------------------------------------------
// msat (errata N5).

struct MsatShape {
  double Delta, delta, alpha;
};
const MsatShape kShapes[] = {{0.3, 0.1, 0.005}, {0.5, 0.1, 0.005}, {1.0, 0.2, 0.5}, {2.0, 1e-3, 0.9}};

TEST(Msat, OddBoundedMonotoneContinuousAndLinearNearZero) {
  for (const auto& m : kShapes) {
    SCOPED_TRACE(m.Delta);
    const auto f = [&](double s) { return msat(s, m.Delta, m.delta, m.alpha); };
    // Odd and bounded by 1; monotone on a fine grid across [-2 Delta, 2 Delta].
    const int n = 200001;
    double prev = -2.0;
    for (int i = 0; i < n; ++i) {
      const double s = -2.0 * m.Delta + 4.0 * m.Delta * i / (n - 1);
      const double v = f(s);
      EXPECT_EQ(f(-s), -v);
      ASSERT_LE(std::fabs(v), 1.0);
      ASSERT_GE(v, prev) << s;
      prev = v;
    }
    // Continuous across the breakpoints delta and Delta (both signs): max jump < 1e-12.
    double jump = 0.0;
    for (double b : {m.delta, m.Delta, -m.delta, -m.Delta}) {
      const double lo = std::nextafter(b, -INFINITY), hi = std::nextafter(b, INFINITY);
      jump = std::max({jump, std::fabs(f(b) - f(lo)), std::fabs(f(hi) - f(b))});
    }
    EXPECT_LT(jump, 1e-12);
    // Saturated beyond Delta.
    EXPECT_EQ(f(m.Delta), 1.0);
    EXPECT_EQ(f(-10.0 * m.Delta), -1.0);
    // Linear for |s| <= delta: msat(s)/s = (delta/Delta)^alpha / delta.
    const double slope = std::pow(m.delta / m.Delta, m.alpha) / m.delta;
    for (double s : {1e-300, 1e-12, 1e-6, 0.01 * m.delta, 0.5 * m.delta, 0.999 * m.delta, -0.3 * m.delta})
      EXPECT_NEAR(f(s) / s, slope, 1e-13 * slope) << s;
    EXPECT_EQ(f(0.0), 0.0);
  }
}

TEST(Msat, SafeForDegenerateParametersAndExtremeInputs) {
  const double big = std::numeric_limits<double>::max(), den = std::numeric_limits<double>::denorm_min();
  const double vals[] = {0.0, den, -den, 1e-300, -1e-300, 0.2, -0.7, 1e300, -1e300, big, -big, INFINITY, -INFINITY, NAN};
  const double params[] = {0.0, den, 1e-300, 0.1, 0.3, 1.0, 1e300, -1.0, NAN, INFINITY};
  for (double s : vals)
    for (double D : params)
      for (double d : params)
        for (double a : {0.0, 0.005, 1.0, 2.0, -1.0, std::nan("")}) {
          const double m = msat(s, D, d, a);
          ASSERT_TRUE(std::isfinite(m)) << s << " " << D << " " << d << " " << a;
          ASSERT_LE(std::fabs(m), 1.0);
        }
}

// ---------------------------------------------------------------------------------------
// NFTSM law (errata N3).

TEST(Nftsm, MatchesThePrintedFormulasInsideTheClamp) {
  for (const auto& g : allGains()) {
    const Nftsm law(g);
    for (double e1 : {-0.6, -0.2, -1e-3, 0.0, 1e-4, 0.05, 0.3, 0.69})
      for (double e2 : {-3.0, -0.1, -1e-5, 0.0, 2e-6, 0.4, 2.5}) {
        const NftsmTerms t = law.evaluate(e1, e2);
        const double s = e1 + g.eta * sig(e1, g.k1) + g.mu * sig(e2, g.k2);
        const double N = sig(e2, 2.0 - g.k2) / (g.mu * g.k2) * (1.0 + g.eta * g.k1 * std::pow(std::fabs(e1), g.k1 - 1.0));
        const double R = g.k3 * msat(s, g.Delta, g.delta, g.alpha) + g.k4 * sig(s, g.lambda);
        const double tol = 1e-12;
        EXPECT_NEAR(t.s, s, tol * (1.0 + std::fabs(s)));
        if (std::isfinite(N)) {
          EXPECT_NEAR(t.N, N, tol * (1.0 + std::fabs(N)));
        }
        EXPECT_NEAR(t.R, R, tol * (1.0 + std::fabs(R)));
        EXPECT_EQ(t.e2_ddot_cmd, -t.N - t.R);
        const NftsmTerms u = nftsm(g, e1, e2);
        EXPECT_EQ(u.s, t.s);
        EXPECT_EQ(u.e2_ddot_cmd, t.e2_ddot_cmd);
      }
  }
}

// e1_max semantics (ChannelGains doc): the law sees clamp(e1); continuous in e1 across it.
TEST(Nftsm, ErrorClampIsContinuousAndBoundsTheCommand) {
  for (auto c : kChannels) {
    const ChannelGains g = defaultChannelGains(c);
    const Nftsm law(g);
    for (double e2 : {-1.0, 0.0, 0.5}) {
      const NftsmTerms at = law.evaluate(g.e1_max, e2);
      const NftsmTerms below = law.evaluate(std::nextafter(g.e1_max, 0.0), e2);
      const NftsmTerms far = law.evaluate(1e6, e2);
      EXPECT_NEAR(at.e2_ddot_cmd, below.e2_ddot_cmd, 1e-12 * (1.0 + std::fabs(at.e2_ddot_cmd)));
      EXPECT_EQ(far.e2_ddot_cmd, at.e2_ddot_cmd);
      EXPECT_EQ(law.evaluate(-1e6, -e2).e2_ddot_cmd, -at.e2_ddot_cmd);  // odd
    }
  }
  // The printed law without a clamp: eta |e1|^k1 for a 3 m x-error (errata N6: 4e10).
  const ChannelGains px = paperChannelGains(ControlChannel::x);
  EXPECT_GT(Nftsm(px).evaluate(3.0, 0.0).s, 4e10);
  EXPECT_LT(Nftsm(defaultChannelGains(ControlChannel::x)).evaluate(3.0, 0.0).s, 1.0);
}

// "MUST be NaN/Inf-free for every finite input": 0, +-1e-300, +-1e300, denormals, DBL_MAX.
TEST(Nftsm, NoNanOrInfOnAGridOfExtremeInputsWithBothGainSets) {
  const double den = std::numeric_limits<double>::denorm_min(), mn = std::numeric_limits<double>::min();
  const double big = std::numeric_limits<double>::max();
  const double v[] = {0.0,  -0.0,  den,   -den,  mn,    -mn,    1e-300, -1e-300, 1e-8, -1e-8, 0.5,
                      -0.5, 1.0,   -1.0,  7.0,   -7.0,  1e300,  -1e300, big,     -big, INFINITY, -INFINITY};
  int n = 0;
  for (const auto& g : allGains()) {
    const Nftsm law(g);
    for (double e1 : v)
      for (double e2 : v) {
        const NftsmTerms t = law.evaluate(e1, e2);
        for (double x : {t.s, t.N, t.R, t.e2_ddot_cmd}) {
          ASSERT_TRUE(std::isfinite(x)) << "k2=" << g.k2 << " e1=" << e1 << " e2=" << e2;
          ASSERT_LE(std::fabs(x), kNftsmCap);
        }
        ++n;
      }
  }
  EXPECT_EQ(n, 12 * 22 * 22);
  // Gains outside the conditions (k1 < 1, k2 > 2, lambda > 1 huge) stay finite too.
  ChannelGains g = defaultChannelGains(ControlChannel::x);
  g.k1 = 0.3;
  g.k2 = 2.5;
  g.lambda = 40.0;
  const Nftsm law(g);
  for (double e1 : v)
    for (double e2 : v) ASSERT_TRUE(std::isfinite(law.evaluate(e1, e2).e2_ddot_cmd)) << e1 << " " << e2;
}

// ---------------------------------------------------------------------------------------
// Observer (eq 36-37, errata N4).

// Eq 37 discretised: for constant d and an exact plant, d_hat_k - d = -p^k d with
// p = 1 - L dt (Euler) or exp(-L dt) (ZOH), whatever G and T are.
TEST(Ndo, ErrorDecaysAtRateLClosedFormEq37) {
  for (auto mode : {NdoDiscretisation::euler, NdoDiscretisation::zoh}) {
    for (double L : {75.0, 125.0, 150.0}) {
      const double M = 5.79, d = 3.7;
      Ndo ndo(L, kDt, mode);
      double v = 0.05;
      ndo.reset(M, v);
      EXPECT_EQ(ndo.estimate(M, v), 0.0);
      double worst = 0.0;
      int k = 0;
      // Compared while the error is above 1e-5 of its start (below, rounding of xi + L M v
      // dominates a relative measure).
      for (;; ++k) {
        const double p_k = mode == NdoDiscretisation::euler ? std::pow(1.0 - L * kDt, k) : std::exp(-L * k * kDt);
        if (p_k < 1e-5) break;
        const double d_hat = ndo.estimate(M, v);
        worst = std::max(worst, std::fabs((d_hat - d) - (-p_k * d)) / (p_k * d));
        const double G = 0.3 * std::sin(0.1 * k), T = -d_hat + 0.5 * std::cos(0.05 * k);
        ndo.update(M, v, G, T, kDt);
        v += kDt / M * (-G + T + d);  // exact plant: M v_dot = -G + T + d, T and G held
      }
      EXPECT_LT(worst, 1e-9) << "L = " << L;
      std::printf("  eq 37 closed form, %s L=%g: max relative error %.2e over %d steps\n",
                  mode == NdoDiscretisation::euler ? "Euler" : "ZOH  ", L, worst, k);
    }
  }
}

// errata N4: a first-order filter of bandwidth L. For d = A sin(w t), w << L, the steady
// error is A w / sqrt(w^2 + L^2) plus the step's half-sample delay A w dt.
TEST(Ndo, TracksASlowSinusoidWithinTheFirstOrderFilterBound) {
  for (auto mode : {NdoDiscretisation::euler, NdoDiscretisation::zoh}) {
    const double L = 75.0, M = 19.12, A = 4.0, w = 3.0;
    Ndo ndo(L, kDt, mode);
    double v = 0.0;
    ndo.reset(M, v);
    double worst = 0.0;
    for (int k = 0; k < 10000; ++k) {
      const double t = k * kDt;
      const double d_hat = ndo.estimate(M, v);
      if (t > 10.0 / L) worst = std::max(worst, std::fabs(d_hat - A * std::sin(w * t)));
      const double T = -d_hat, G = 0.0;
      const double d_mean = A * (std::cos(w * t) - std::cos(w * (t + kDt))) / (w * kDt);  // exact step mean
      ndo.update(M, v, G, T, kDt);
      v += kDt / M * (-G + T + d_mean);
    }
    const double bound = A * w / std::sqrt(w * w + L * L) + A * w * kDt + A * std::exp(-10.0);
    EXPECT_LT(worst, bound);
    EXPECT_GT(worst, 0.8 * A * w / std::sqrt(w * w + L * L));  // and the bound is not loose
    std::printf("  sinusoid w=%g L=%g: max |d_hat - d| = %.4f (bound %.4f, filter %.4f)\n", w, L, worst, bound,
                A * w / std::sqrt(w * w + L * L));
  }
}

TEST(Ndo, SetEstimateAndStepChangesAreBumpless) {
  Ndo ndo(125.0, kDt, NdoDiscretisation::zoh);
  ndo.reset(5.79, 0.3);
  for (int k = 0; k < 50; ++k) ndo.update(5.79, 0.3, 0.1, -1.0, kDt);
  const double before = ndo.estimate(5.79, 0.3);
  ndo.setEstimate(before, 9.4, 0.3);  // inertia changes at contact
  EXPECT_NEAR(ndo.estimate(9.4, 0.3), before, 1e-15 * ndo.gain() * 9.4 * 0.3);
  // A different dt recomputes the ZOH gain without moving the estimate (configure or update).
  Ndo a(125.0, kDt, NdoDiscretisation::zoh);
  a.reset(2.0, 1.0);
  a.update(2.0, 1.0, 0.0, 0.5, kDt);
  Ndo b = a;
  const double e = b.estimate(2.0, 1.0);
  b.configure(125.0, 2e-3, NdoDiscretisation::zoh);
  EXPECT_NEAR(b.estimate(2.0, 1.0), e, 1e-12);
  EXPECT_NEAR(b.pole(), std::exp(-125.0 * 2e-3), 1e-12);
  a.update(2.0, 1.0, 0.3, 0.5, 2e-3);  // dt changes inside update
  b.update(2.0, 1.0, 0.3, 0.5, 2e-3);
  EXPECT_NEAR(a.xi(), b.xi(), 1e-12);
  EXPECT_NEAR(a.pole(), std::exp(-125.0 * 2e-3), 1e-12);
  // ZOH stays a contraction where Euler would oscillate (L dt = 1.5).
  EXPECT_GT(Ndo(1500.0, kDt, NdoDiscretisation::zoh).pole(), 0.0);
  EXPECT_LT(Ndo(1500.0, kDt, NdoDiscretisation::euler).pole(), 0.0);
}

// ---------------------------------------------------------------------------------------
// Closed loop: NFTSM (+ NDO) on a disturbed double integrator x_ddot = u + d(t) at 1 ms.

/// Reaching-time bound (derived in the test below), from s0 > 0, e2(0) = 0, down to s_band,
/// for a residual |d - d_hat| <= D. Phases s_i -> s_{i+1} (halving): in each, R(s) - D >= rho_i,
/// e2 stays < 0 and |e2| >= ebar_i = (rho_i mu k2 / (2 F))^(1/(2-k2)), so
/// s_dot <= -mu k2 ebar_i^(k2-1) rho_i; plus 2 ebar_0 / rho_0 to build |e2| up from 0.
double reachTimeBound(const ChannelGains& g, double s0, double s_band, double D, double F) {
  const auto R = [&](double s) { return g.k3 * msat(s, g.Delta, g.delta, g.alpha) + g.k4 * sig(s, g.lambda); };
  double T = 0.0;
  bool first = true;
  for (double hi = s0; hi > s_band;) {
    const double lo = std::max(0.5 * hi, s_band);
    const double rho = R(lo) - D;
    if (!(rho > 0.0)) return INFINITY;
    const double ebar = std::pow(rho * g.mu * g.k2 / (2.0 * F), 1.0 / (2.0 - g.k2));
    if (first) T += 2.0 * ebar / rho;
    first = false;
    T += (hi - lo) / (g.mu * g.k2 * std::pow(ebar, g.k2 - 1.0) * rho);
    hi = lo;
  }
  return T;
}

struct LoopCase {
  ControlChannel channel;
  bool observer;
};

class DisturbedDoubleIntegrator : public ::testing::TestWithParam<LoopCase> {};

// Claim (errata N3): with e2_dot = -N - R + d_tilde, s_dot = mu k2 |e2|^(k2-1) (d_tilde - R(s)).
// If |d_tilde| <= D < R(s_band), s reaches |s| <= s_band in finite time T <= reachTimeBound,
// stays there, and then on the band e1_dot <= -(e1 / (2 mu))^(1/k2) for e1 > 2 s_band, so
// |e1| <= 2 s_band after a further (2 mu)^(1/k2) e1^(1-1/k2) / (1 - 1/k2).
// Observer off: D = sup|d| < k3. Observer on: D = sup|d_dot| (1 + L dt/2)/L + sup|d_dot| dt/2
// (Euler NDO as a sampled first-order filter, d(0) = 0), with sup|d| > k3.
TEST_P(DisturbedDoubleIntegrator, SlidingVariableReachesTheBandInFiniteTimeThenE1Vanishes) {
  const LoopCase lc = GetParam();
  const ChannelGains g = defaultChannelGains(lc.channel);
  // d(t) = a1 sin(3 t) + a2 sin(7 t): sup|d| = a1 + a2, sup|d_dot| = 3 a1 + 7 a2;
  // sup|d| = 1.2 k3 with the observer, 0.6 k3 without.
  const double a1 = (lc.observer ? 0.8 : 0.4) * g.k3, a2 = 0.5 * a1;
  const double sup_d = a1 + a2, sup_dd = 3.0 * a1 + 7.0 * a2;
  const double D = lc.observer ? sup_dd * (1.0 + g.L * kDt / 2.0) / g.L + sup_dd * kDt / 2.0 : sup_d;
  if (lc.observer) EXPECT_GT(sup_d, g.k3);  // the observer is needed
  else EXPECT_LT(sup_d, g.k3);
  const auto R = [&](double s) { return g.k3 * msat(s, g.Delta, g.delta, g.alpha) + g.k4 * sig(s, g.lambda); };
  // Band: the smallest of a few levels with R(s_band) >= 1.5 D (margin for the 1 ms sampling).
  double s_band = 0.0;
  for (double sb : {0.005, 0.01, 0.02, 0.05, 0.1, 0.2}) {
    if (R(sb) >= 1.5 * D) {
      s_band = sb;
      break;
    }
  }
  ASSERT_GT(s_band, 0.0);

  const double e10 = 0.5 * g.e1_max;  // inside the clamp, so the unclamped analysis applies
  const double s0 = e10 + g.eta * std::pow(e10, g.k1);
  const double F = 1.0 + g.eta * g.k1 * std::pow(e10, g.k1 - 1.0);  // max d s / d e1 on [0, e10]
  const double T_reach = reachTimeBound(g, s0, s_band, D, F);
  const double T_slide = std::pow(2.0 * g.mu, 1.0 / g.k2) * std::pow(e10, 1.0 - 1.0 / g.k2) / (1.0 - 1.0 / g.k2);
  ASSERT_TRUE(std::isfinite(T_reach));

  const Nftsm law(g);
  Ndo ndo(g.L, kDt, NdoDiscretisation::euler);
  double x = e10, v = 0.0;  // q_ref = 0: e1 = x, e2 = v
  ndo.reset(1.0, v);
  double t_reach = -1.0, s_after = 0.0, e1_after = 0.0, d_tilde = 0.0, e1_final = 0.0;
  const double T_end = T_reach + T_slide + 2.0;
  const int steps = static_cast<int>(T_end / kDt);
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    const NftsmTerms terms = law.evaluate(x, v);
    ASSERT_TRUE(std::isfinite(terms.e2_ddot_cmd));
    if (t_reach < 0.0 && std::fabs(terms.s) <= s_band) t_reach = t;
    if (t_reach >= 0.0) s_after = std::max(s_after, std::fabs(terms.s));
    if (t > T_reach + T_slide) e1_after = std::max(e1_after, std::fabs(x));
    const double d_hat = lc.observer ? ndo.estimate(1.0, v) : 0.0;
    const double u = terms.e2_ddot_cmd - d_hat;  // x_ddot_ref = 0, G = 0, M = 1
    // Exact mean of d over the step (the plant is integrated exactly for a held u).
    const double d_mean = a1 * (std::cos(3 * t) - std::cos(3 * (t + kDt))) / (3 * kDt) +
                          a2 * (std::cos(7 * t) - std::cos(7 * (t + kDt))) / (7 * kDt);
    d_tilde = std::max(d_tilde, std::fabs(d_mean - d_hat));
    if (lc.observer) ndo.update(1.0, v, 0.0, u, kDt);
    const double a = u + d_mean;
    x += v * kDt + 0.5 * a * kDt * kDt;
    v += a * kDt;
    e1_final = x;
  }
  EXPECT_LE(d_tilde, D);
  ASSERT_GE(t_reach, 0.0) << "s never reached the band";
  EXPECT_LT(t_reach, T_reach);
  EXPECT_LE(s_after, 1.05 * s_band);  // the band is invariant (5% for the sampling)
  EXPECT_LT(e1_after, 2.0 * s_band);
  std::printf(
      "  %-5s observer %-3s: sup|d|=%.1f sup|d-d_hat|=%.3f (bound %.3f) band |s|<=%.3f reached at %.3f s "
      "(bound %.3f s); after: max|s|=%.4f, max|e1| after %.2f s = %.2e (bound %.3f), final |e1|=%.2e\n",
      kNames[static_cast<int>(lc.channel)], lc.observer ? "on" : "off", sup_d, d_tilde, D, s_band, t_reach, T_reach,
      s_after, T_reach + T_slide, e1_after, 2.0 * s_band, std::fabs(e1_final));
}

INSTANTIATE_TEST_SUITE_P(Channels, DisturbedDoubleIntegrator,
                         ::testing::Values(LoopCase{ControlChannel::x, true}, LoopCase{ControlChannel::x, false},
                                           LoopCase{ControlChannel::roll, true},
                                           LoopCase{ControlChannel::roll, false},
                                           LoopCase{ControlChannel::z, true}, LoopCase{ControlChannel::z, false}));

}  // namespace
}  // namespace amfce
