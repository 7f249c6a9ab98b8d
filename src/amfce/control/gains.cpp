#include "amfce/control/gains.hpp"

#include <array>
#include <string>
#include <utility>

namespace amfce {

namespace {

ChannelGains make(double L, double k1, double k2, double k3, double k4, double mu, double eta, double lambda,
                  double Delta, double delta, double alpha, double e1_max) {
  ChannelGains g;
  g.L = L;
  g.L_cut = L;  // the paper has one bandwidth for both modes
  g.k1 = k1;
  g.k2 = k2;
  g.k3 = k3;
  g.k4 = k4;
  g.mu = mu;
  g.eta = eta;
  g.lambda = lambda;
  g.Delta = Delta;
  g.delta = delta;
  g.alpha = alpha;
  g.e1_max = e1_max;
  return g;
}

// The paper has no error clamp; 1e3 u never binds in a flight (1 km, 1000 rad) and only
// keeps the printed law finite. Large steps with the printed k1 fail (errata N6; measured:
// x 3 m step diverges, pitch/yaw 1 rad steps stall, y never converges, z stalls 2 cm short).
constexpr double kPaperE1Max = 1e3;

}  // namespace

ChannelGains paperColumn(ControlChannel c);

ChannelGains paperChannelGains(ControlChannel c) {
  ChannelGains g = paperColumn(c);
  g.channel = c;
  return g;
}

ChannelGains paperColumn(ControlChannel c) {
  //                               L    k1    k2    k3   k4   mu    eta  lambda Delta delta alpha
  switch (c) {
    case ControlChannel::roll:  return make(150, 20, 1.25, 5.0, 5.0, 0.15, 10.0, 0.1, 0.3, 0.1, 0.005, kPaperE1Max);
    case ControlChannel::pitch: return make(125, 26, 1.25, 2.5, 2.5, 0.10, 10.0, 0.1, 0.3, 0.1, 0.005, kPaperE1Max);
    case ControlChannel::yaw:   return make(125, 35, 1.25, 2.5, 2.5, 0.12, 10.0, 0.1, 0.3, 0.1, 0.005, kPaperE1Max);
    case ControlChannel::x:     return make(75, 21, 1.5, 5.0, 5.0, 0.32, 4.2, 1.1, 0.5, 0.1, 0.005, kPaperE1Max);
    case ControlChannel::y:     return make(75, 24, 2.1, 2.5, 2.5, 0.20, 44.0, 2.1, 0.5, 0.1, 0.005, kPaperE1Max);
    case ControlChannel::z:     return make(75, 30, 1.8, 2.5, 2.5, 0.20, 3.5, 1.2, 0.5, 0.1, 0.005, kPaperE1Max);
  }
  return ChannelGains{};
}

ChannelGains defaultChannelGains(ControlChannel c) {
  // Changes from Table 2, tuned on the vehicle (docs/control.md, "The default gains"), each
  // for a reason measured on the closed loop:
  // - k2 -> 1.05 and lambda -> 1 in every channel. With the rotor lag T_r = 0.064 s in the
  //   loop, the printed fractional powers (sig^(2-k2)(e2) with k2 = 1.25..1.8, sig^0.1(s))
  //   have unbounded gain at zero error and the cascade limit-cycles: with Table 2's shapes
  //   the cut scenario goes unstable 2 s into the approach (pitch +-0.15 rad at 3 Hz).
  //   k2 = 1.05 keeps 1 < k2 < 2 (the law stays a nonsingular terminal sliding mode) while the
  //   equivalent term is almost linear in e2 near zero.
  // - x, y, z: k3, k4, mu lowered so the outer loop (omega_n ~ 2 rad/s, critically damped:
  //   msat's linear slope ~9.9/Delta.. gives K = 9.9 k3 + k4 ~ 4 s^-2, 1/mu + K mu ~ 4 s^-1)
  //   stays below the attitude loop (Table 2's attitude gains give ~5-7 rad/s). With Table 2's
  //   x column (K ~ 55 s^-2) the outer loop is faster than the inner one.
  // - e1_max everywhere: the largest multiple of 0.05 with eta k1 e1_max^(k1-1) <= 0.5, i.e.
  //   the printed surface is used up to where its power term starts to dominate.
  // - L: five times the channel's linearised natural frequency (roll 7.4, pitch and yaw 5.2,
  //   x, y 2.0, z 2.1 rad/s; docs/baselines.md), rounded: roll 40, pitch 30, yaw 25, x y z 10 1/s.
  //   Table 2's 75-150 1/s pass the sensor noise through the velocity feedthrough c M v with
  //   a gain 10-40 times the law's own rate gain: with 0.0025 rad/s of rate noise the yaw
  //   estimate alone carried 1.7 N m of white torque against ~2 N m of free-flight yaw
  //   authority (docs/control.md, "Sensor noise"). L_cut keeps Table 2's L: in the cut the
  //   kerf forces are large and fast, and the ducts' feed thrust gives yaw authority.
  ChannelGains g = paperChannelGains(c);
  g.k2 = 1.05;
  g.lambda = 1.0;
  switch (c) {
    case ControlChannel::roll:
      g.e1_max = 0.7;  // rad
      g.L = 40.0;
      break;
    case ControlChannel::pitch:
      g.e1_max = 0.75;  // rad
      g.L = 30.0;
      break;
    case ControlChannel::yaw:
      g.e1_max = 0.8;  // rad
      g.L = 25.0;
      break;
    case ControlChannel::x:
    case ControlChannel::y:
      g.L = 10.0;
      g.k3 = 0.2;
      g.k4 = 2.0;
      g.mu = 0.5;
      g.e1_max = c == ControlChannel::x ? 0.75 : 0.7;  // m
      break;
    case ControlChannel::z:
      g.L = 10.0;
      g.k3 = 0.3;
      g.k4 = 1.5;
      g.mu = 0.5;
      g.e1_max = 0.8;  // m
      break;
  }
  return g;
}

namespace {

std::array<double, 12> fieldValues(const ChannelGains& g) {
  return {g.L, g.L_cut, g.k1, g.k2, g.k3, g.k4, g.mu, g.eta, g.lambda, g.Delta, g.delta, g.alpha};
}

}  // namespace

const char* gainSource(ControlChannel channel, int field, double value) {
  struct Labels {
    std::array<double, 12> table2{}, tuned{};
    std::array<std::string, 12> changed, other;
  };
  static const std::array<Labels, 6> labels = [] {
    std::array<Labels, 6> all;
    for (int c = 0; c < 6; ++c) {
      const auto ch = static_cast<ControlChannel>(c);
      Labels& l = all[static_cast<std::size_t>(c)];
      l.table2 = fieldValues(paperColumn(ch));
      l.tuned = fieldValues(defaultChannelGains(ch));
      for (std::size_t f = 0; f < 12; ++f) {
        const std::string printed = formatNumber(l.table2[f]);
        l.changed[f] = "default, changed from Table 2's " + printed + " (docs/control.md, the default gains)";
        l.other[f] = "not Table 2 (" + printed + " there)";
      }
    }
    return all;
  }();
  if (field < 0 || field >= 12) return "";
  const Labels& l = labels[static_cast<std::size_t>(channel)];
  const auto f = static_cast<std::size_t>(field);
  if (value == l.table2[f]) return f == 1 ? "Table 2's L (one bandwidth in the paper)" : f >= 9 ? "Table 2 (msat, errata N5)" : "Table 2";
  if (value == l.tuned[f]) return l.changed[f].c_str();
  return l.other[f].c_str();
}

void ChannelSet::check(ProblemList& p, const std::string& prefix) const {
  roll.check(p, prefix + "roll.");
  pitch.check(p, prefix + "pitch.");
  yaw.check(p, prefix + "yaw.");
  x.check(p, prefix + "x.");
  y.check(p, prefix + "y.");
  z.check(p, prefix + "z.");
}

ChannelSet paperGains() {
  ChannelSet s;
  s.roll = paperChannelGains(ControlChannel::roll);
  s.pitch = paperChannelGains(ControlChannel::pitch);
  s.yaw = paperChannelGains(ControlChannel::yaw);
  s.x = paperChannelGains(ControlChannel::x);
  s.y = paperChannelGains(ControlChannel::y);
  s.z = paperChannelGains(ControlChannel::z);
  return s;
}

ChannelSet defaultGains() { return ChannelSet{}; }

std::vector<Problem> gainConditionViolations(const ChannelGains& g, const std::string& prefix, double dt) {
  ProblemList p;
  p.require(g.k2 > 1.0 && g.k2 < 2.0, prefix + "k2", g.k2,
            "must be in (1, 2): finite-time convergence and no singularity of sig^(2-k2)(e2) at e2 = 0");
  p.require(g.k1 > g.k2, prefix + "k1", g.k1, "must be > k2 = " + formatNumber(g.k2));
  p.require(g.eta > 0.0, prefix + "eta", g.eta, "must be > 0");
  p.require(g.mu > 0.0, prefix + "mu", g.mu, "must be > 0");
  p.require(g.k4 > 0.0, prefix + "k4", g.k4, "must be > 0");
  p.require(g.lambda > 0.0, prefix + "lambda", g.lambda, "must be > 0");
  p.require(g.L * dt < 1.0, prefix + "L", g.L,
            "L dt must be < 1 (dt = " + formatNumber(dt) + " s): explicit Euler observer, non-oscillatory");
  p.require(g.L_cut * dt < 1.0, prefix + "L_cut", g.L_cut,
            "L_cut dt must be < 1 (dt = " + formatNumber(dt) + " s): explicit Euler observer, non-oscillatory");
  p.require(g.delta > 0.0, prefix + "delta", g.delta, "must be > 0");
  p.require(g.delta < g.Delta, prefix + "delta", g.delta, "must be < Delta = " + formatNumber(g.Delta));
  p.require(g.alpha > 0.0 && g.alpha < 1.0, prefix + "alpha", g.alpha, "must be in (0, 1)");
  return p.items();
}

std::vector<Problem> gainConditionViolations(const ChannelSet& g, const std::string& prefix, double dt) {
  std::vector<Problem> all;
  const std::pair<const char*, const ChannelGains*> channels[] = {
      {"roll.", &g.roll}, {"pitch.", &g.pitch}, {"yaw.", &g.yaw}, {"x.", &g.x}, {"y.", &g.y}, {"z.", &g.z}};
  for (const auto& [name, gains] : channels) {
    auto v = gainConditionViolations(*gains, prefix + name, dt);
    all.insert(all.end(), v.begin(), v.end());
  }
  return all;
}

}  // namespace amfce
