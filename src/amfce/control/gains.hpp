// Gains of one NDO + NFTSM channel (Table 2 rows) and the two presets.
//
// Units: u is the channel's unit (rad for roll/pitch/yaw, m for x/y/z); the law
// computes an acceleration in u/s^2 (errata N3), the observer a force or torque.
#pragma once

#include <string>
#include <vector>

#include "amfce/core/reflect.hpp"

namespace amfce {

/// The six controlled channels, in Table 2's column order (phi, theta, psi, x, y, z).
enum class ControlChannel { roll, pitch, yaw, x, y, z };

/// The source of gain `field` (0 L, 1 L_cut, 2 k1 ... 11 alpha, the order of ChannelGains::visit)
/// of `channel` at `value`: "Table 2" (or Table 2's L for L_cut, the msat note for Delta, delta,
/// alpha) when it is the printed value, "default, changed from Table 2's X (docs/control.md)"
/// when it is the default preset's tuning, "not Table 2 (X there)" otherwise. Static strings.
const char* gainSource(ControlChannel channel, int field, double value);

/// One channel: observer bandwidth L, NFTSM surface/reaching gains, msat shape, error clamp.
///
/// e1_max (not in the paper, errata N6): the law clamps e1 = q - q_ref to
/// [-e1_max, e1_max] and then evaluates s, N and R exactly as printed at the clamped
/// error. The command is therefore continuous in (e1, e2), and far from the reference
/// the channel approaches at a bounded speed (below ((e1_max + eta e1_max^k1)/mu)^(1/k2),
/// where N and R balance) instead of meeting eta |e1|^k1 = 4e10.
/// In-class values are the default x channel (a generic, well-conditioned channel).
struct ChannelGains {
  double L = 10.0;        // 1/s, observer bandwidth (free flight)
  double L_cut = 75.0;    // 1/s, observer bandwidth while cutting (then bounded by the contact inertia, docs/control.md)
  double k1 = 21.0;       // -, exponent of the e1 power term
  double k2 = 1.05;       // -, exponent of the e2 term (1 < k2 < 2)
  double k3 = 0.2;        // u/s^2, msat reaching gain (> sup |d - d_hat| / M)
  double k4 = 2.0;        // u/s^2, power reaching gain
  double mu = 0.5;        // u (s/u)^k2, weight of sig^k2(e2)
  double eta = 4.2;       // u^(1-k1), weight of sig^k1(e1)
  double lambda = 1.0;    // -, power reaching exponent
  double Delta = 0.5;     // u, msat saturates at |s| >= Delta
  double delta = 0.1;     // u, msat is linear for |s| <= delta
  double alpha = 0.005;   // -, fal exponent between delta and Delta
  double e1_max = 0.75;   // u, error clamp inside the law

  ControlChannel channel = ControlChannel::x;  // which Table 2 column the sources compare with (not a parameter)

  template <class V>
  void visit(V& v) {
    // Each source says whether the value is Table 2's, the default preset's change of it, or
    // another value (gainSource).
    auto src = [this](int field, double value) { return gainSource(channel, field, value); };
    v.field("L", L, {positive(), "1/s", src(0, L)});
    v.field("L_cut", L_cut, {positive(), "1/s", src(1, L_cut)});
    v.field("k1", k1, {positive(), "-", src(2, k1)});
    v.field("k2", k2, {positive(), "-", src(3, k2)});
    v.field("k3", k3, {nonNegative(), "u/s^2", src(4, k3)});
    v.field("k4", k4, {nonNegative(), "u/s^2", src(5, k4)});
    v.field("mu", mu, {positive(), "u (s/u)^k2", src(6, mu)});
    v.field("eta", eta, {nonNegative(), "u^(1-k1)", src(7, eta)});
    v.field("lambda", lambda, {positive(), "-", src(8, lambda)});
    v.field("Delta", Delta, {positive(), "u", src(9, Delta)});
    v.field("delta", delta, {positive(), "u", src(10, delta)});
    v.field("alpha", alpha, {closed(0.0, 1.0), "-", src(11, alpha)});
    v.field("e1_max", e1_max, {positive(), "u", "assumption (errata N6)"});
  }
  /// No hard cross-field rule: the section-3 conditions (1 < k2 < 2, ...) are reported by
  /// gainConditionViolations() as warnings, so the paper preset still loads.
  void check(ProblemList&, const std::string&) const {}
};

/// Table 2 column, exactly as printed (e1_max is not in the paper: see paperChannelGains).
ChannelGains paperChannelGains(ControlChannel c);
/// The tuned starting point; differs from Table 2 only where gains.cpp says why.
ChannelGains defaultChannelGains(ControlChannel c);

struct ChannelSet {
  ChannelGains roll = defaultChannelGains(ControlChannel::roll);
  ChannelGains pitch = defaultChannelGains(ControlChannel::pitch);
  ChannelGains yaw = defaultChannelGains(ControlChannel::yaw);
  ChannelGains x = defaultChannelGains(ControlChannel::x);
  ChannelGains y = defaultChannelGains(ControlChannel::y);
  ChannelGains z = defaultChannelGains(ControlChannel::z);

  template <class V>
  void visit(V& v) {
    v.group("roll", roll);
    v.group("pitch", pitch);
    v.group("yaw", yaw);
    v.group("x", x);
    v.group("y", y);
    v.group("z", z);
  }
  void check(ProblemList& p, const std::string& prefix) const;
};

/// Table 2 exactly as printed (columns phi theta psi x y z). Violates 1 < k2 < 2 for y.
ChannelSet paperGains();
/// Tuned defaults (= ChannelSet{}).
ChannelSet defaultGains();

/// The conditions of errata N3 that can be checked without the plant:
/// 1 < k2 < 2, k1 > k2, eta > 0, mu > 0, k4 > 0, lambda > 0, L dt < 1, 0 < delta < Delta,
/// 0 < alpha < 1. Each violation names prefix + key, the value and the rule.
/// (k3 > sup |d - d_hat| / M needs the disturbance and is not checked here.)
std::vector<Problem> gainConditionViolations(const ChannelGains& g, const std::string& prefix, double dt);
/// All six channels, keys "prefix" + "roll.k2" etc.
std::vector<Problem> gainConditionViolations(const ChannelSet& g, const std::string& prefix, double dt);

}  // namespace amfce
