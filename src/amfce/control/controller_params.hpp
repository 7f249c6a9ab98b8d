// Parameters of the controllers (the `controller:` group of the parameter tree): the
// paper's (gains, Table 2 layout) and the two baselines' (pid, smc; docs/baselines.md).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "amfce/control/gains.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/core/text.hpp"

namespace amfce {

/// One attitude axis of the `pid` baseline (PX4-style cascade, docs/baselines.md): the Euler
/// error gives an Euler-rate setpoint qd_ref + sat(P e, rate_max), turned into a body-rate
/// setpoint; the body-rate PID gives alpha_cmd = alpha_ff + rate_P e_w + I / J
/// - rate_D (alpha_measured - alpha_ff), and the torque is J alpha_cmd (J' while cutting).
/// Defaults: matched to the default NFTSM gains (docs/baselines.md, "Tuning").
struct PidAttitudeGains {
  double P = 3.53;         // 1/s, attitude error -> rate setpoint
  double rate_P = 20.0;    // 1/s, body-rate error -> angular acceleration
  double rate_I = 15.0;    // 1/s^2, integral of the body-rate error (integrated as a torque, J rate_I e_w)
  double rate_D = 0.306;   // -, on the measured angular acceleration (minus the feedforward)
  double rate_max = 0.916; // rad/s, limit of the P term (the NFTSM channel's approach rate, docs/baselines.md)
  double i_max = 40.0;     // N m, limit of the integral torque (30 % of the axis' torque authority)

  template <class V>
  void visit(V& v) {
    v.field("P", P, {nonNegative(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("rate_P", rate_P, {nonNegative(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("rate_I", rate_I, {nonNegative(), "1/s^2", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("rate_D", rate_D, {nonNegative(), "-", "D/P ratio of PX4's default rate gains (docs/baselines.md)"});
    v.field("rate_max", rate_max, {positive(), "rad/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("i_max", i_max, {nonNegative(), "N m", "assumption (docs/baselines.md)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// One position axis (E frame) of the `pid` baseline: velocity setpoint v_ref + sat(P e_p,
/// vel_max), velocity PID with acceleration feedforward, a = a_ref + vel_P e_v + I
/// - vel_D (a_measured - a_ref); the integrator has PX4's anti-windup (vertical: stops while
/// the lift is saturated in the error's direction; horizontal: tracking anti-windup on the
/// tilt limit; cascade: holds while the attitude lags by more than track_zone) and is held
/// while cutting.
struct PidPositionGains {
  double P = 0.96;        // 1/s, position error -> velocity setpoint
  double vel_P = 5.96;    // 1/s, velocity error -> acceleration
  double vel_I = 1.2;     // 1/s^2, integral of the velocity error
  double vel_D = 0.455;   // -, on the measured acceleration (minus the reference's)
  double vel_max = 0.413; // m/s, limit of the P term (the NFTSM channel's approach speed, docs/baselines.md)
  double i_max = 5.66;    // m/s^2, limit of the integral (horizontal: g tan(tilt_max); vertical: g)

  template <class V>
  void visit(V& v) {
    v.field("P", P, {nonNegative(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("vel_P", vel_P, {nonNegative(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("vel_I", vel_I, {nonNegative(), "1/s^2", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("vel_D", vel_D, {nonNegative(), "-", "D/P ratio of PX4's default velocity gains (docs/baselines.md)"});
    v.field("vel_max", vel_max, {positive(), "m/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("i_max", i_max, {nonNegative(), "m/s^2", "assumption (docs/baselines.md)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

inline PidAttitudeGains pidAttitude(double P, double rate_P, double rate_I, double rate_D, double rate_max,
                                    double i_max) {
  return {P, rate_P, rate_I, rate_D, rate_max, i_max};
}
inline PidPositionGains pidPosition(double P, double vel_P, double vel_I, double vel_D, double vel_max, double i_max) {
  return {P, vel_P, vel_I, vel_D, vel_max, i_max};
}

/// The own parameters of one registered controller (`controller.<name>.<key>`), in the order
/// its registration declared them (control/controller_registry.hpp). Numbers only.
struct ControllerParamTable {
  struct Entry {
    std::string key;
    double value = 0.0;
    FieldInfo info{};  // unit and source point into the registry, which outlives every table
  };
  std::vector<Entry> entries;

  /// The value of `key`; throws std::out_of_range naming it when the table has no such key.
  double get(std::string_view key) const {
    for (const Entry& e : entries)
      if (e.key == key) return e.value;
    throw std::out_of_range("controller parameter '" + std::string(key) + "': not declared by the controller's registration");
  }
  template <class V>
  void visit(V& v) {
    for (Entry& e : entries) v.field(e.key, e.value, e.info);
  }
  void check(ProblemList&, const std::string&) const {}
};

/// The own-parameter groups of the registered controllers that declared any (none of the
/// built-ins does: the baselines' gains are the `pid` and `smc` groups above).
struct ControllerOwnParams {
  std::vector<std::pair<std::string, ControllerParamTable>> groups;

  /// The table of controller `name`; an empty one if it declared no parameters.
  const ControllerParamTable& of(std::string_view name) const {
    static const ControllerParamTable kEmpty{};
    for (const auto& g : groups)
      if (g.first == name) return g.second;
    return kEmpty;
  }
  template <class V>
  void visit(V& v) {
    for (auto& g : groups) v.group(g.first, g.second);
  }
};

/// The registered controllers' groups with their defaults (defined with the registry).
ControllerOwnParams defaultOwnParams();

/// Gains of the `pid` baseline (the `controller.pid` group).
struct PidParams {
  PidAttitudeGains roll = pidAttitude(3.53, 20.0, 15.0, 0.306, 0.916, 40.0);
  PidAttitudeGains pitch = pidAttitude(2.11, 16.1, 8.51, 0.256, 0.333, 40.0);
  PidAttitudeGains yaw = pidAttitude(2.30, 11.7, 6.22, 0.0, 0.395, 12.0);
  PidPositionGains x = pidPosition(0.96, 5.96, 1.2, 0.455, 0.413, 5.66);
  PidPositionGains y = pidPosition(0.96, 5.96, 1.2, 0.455, 0.413, 5.66);
  PidPositionGains z = pidPosition(1.01, 4.35, 0.933, 0.0, 0.396, 9.81);
  double rate_d_cutoff = 188.5;  // rad/s, low-pass of the measured angular acceleration (30 Hz)
  double vel_d_cutoff = 31.4;    // rad/s, low-pass of the measured acceleration (5 Hz)
  double track_zone = 0.1;       // rad, the position integrators hold while the attitude lags its reference by more than this

  template <class V>
  void visit(V& v) {
    v.group("roll", roll);
    v.group("pitch", pitch);
    v.group("yaw", yaw);
    v.group("x", x);
    v.group("y", y);
    v.group("z", z);
    v.field("rate_d_cutoff", rate_d_cutoff, {positive(), "rad/s", "PX4 default (MC_DTERM_CUTOFF, 30 Hz)"});
    v.field("vel_d_cutoff", vel_d_cutoff, {positive(), "rad/s", "PX4 default (MPC_VELD_LP, 5 Hz)"});
    v.field("track_zone", track_zone, {positive(), "rad", "the NFTSM default's attitude delta (docs/baselines.md)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// One channel of the `smc` baseline, a classical linear sliding mode law (docs/baselines.md):
/// e1 = q - q_ref clamped to +-e1_max (as the NFTSM channel), e2 = e1_dot, s = e2 + c e1,
/// e2_dot_cmd = -c e2 - k sat(s / phi) - k_s s. Same cascade as `nftsm`, no observer.
struct SmcChannelGains {
  double c = 2.0;       // 1/s, surface slope
  double k = 0.2;       // u/s^2, switching gain (the NFTSM channel's k3)
  double phi = 0.2;     // u/s, boundary layer
  double k_s = 1.0;     // 1/s, proportional reaching gain
  double e1_max = 0.75; // u, error clamp (the NFTSM channel's e1_max)

  template <class V>
  void visit(V& v) {
    v.field("c", c, {positive(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("k", k, {nonNegative(), "u/s^2", "the NFTSM default's k3 (docs/baselines.md)"});
    v.field("phi", phi, {positive(), "u/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("k_s", k_s, {nonNegative(), "1/s", "matched to the NFTSM default (docs/baselines.md)"});
    v.field("e1_max", e1_max, {positive(), "u", "the NFTSM default's e1_max"});
  }
  void check(ProblemList&, const std::string&) const {}
};

inline SmcChannelGains smcChannel(double c, double k, double phi, double k_s, double e1_max) {
  return {c, k, phi, k_s, e1_max};
}

/// Gains of the `smc` baseline (the `controller.smc` group), Table 2 layout.
struct SmcParams {
  SmcChannelGains roll = smcChannel(7.40, 5.0, 0.744, 0.676, 0.7);
  SmcChannelGains pitch = smcChannel(9.33, 2.5, 0.938, 0.268, 0.75);
  SmcChannelGains yaw = smcChannel(7.64, 2.5, 0.768, 0.327, 0.8);
  SmcChannelGains x = smcChannel(2.0, 0.2, 0.201, 1.0, 0.75);
  SmcChannelGains y = smcChannel(2.0, 0.2, 0.201, 1.0, 0.7);
  SmcChannelGains z = smcChannel(2.12, 0.3, 0.213, 0.709, 0.8);
  bool torque_blend = true;  // bumpless torque at a mode switch (fades the offset out over switch_blend)

  template <class V>
  void visit(V& v) {
    v.group("roll", roll);
    v.group("pitch", pitch);
    v.group("yaw", yaw);
    v.group("x", x);
    v.group("y", y);
    v.group("z", z);
    v.field("torque_blend", torque_blend, {});
  }
  void check(ProblemList&, const std::string&) const {}
};

struct ControllerParams {
  // -, main-rotor share of U_z (eq 17). Table 1 gives 0.72 (the paper preset); the default is
  // 0.3 because the main rotors' yaw authority is only ~2.5 N m (C_M of Table 1) against
  // +-10 N m of the ducts at the cutting feed force (docs/control.md).
  double gamma = 0.3;
  // -, the same share while cutting; -1: gamma. The ducts then push the feed force and have a yaw
  // range of +-F_h y_l (+-13 N m at 8.6 N) against the main rotors' ~2.8 N m, each N m of which
  // swings the main rotors by ~+-330 rad/s: 0 keeps them off their limits (docs/control.md).
  double gamma_cut = -1.0;
  double rate_inner = 1000.0;         // Hz, attitude loop (must divide into the plant rate)
  double rate_outer = 500.0;          // Hz, position loop
  bool observer = true;               // NDO on (false: the `nftsm` controller)
  std::string observer_discretisation = "euler";  // euler | zoh (errata N4)
  double tilt_max = 0.5236;           // rad, roll/pitch reference limit (30 deg), also guards 1/cos
  double cut_pitch_max = 0.035;       // rad, pitch allowed while cutting to back off (C5)
  double feed_force = 6.0;            // N, duct push held against the kerf while cutting (not in the paper)
  double feed_force_max = 15.0;       // N, limit of the duct push while cutting (not in the paper)
  std::string feed_control = "position";  // position: the x_K law tracks the feed reference; force: feed_force plus velocity damping only
  double feed_damping = 2.0;          // 1/s, force feed: duct force m feed_damping (v_ref - v) along the heading
  // While cutting, the pitch reference: "zero" (eq 46, theta_des = 0) or "hold" (the free-flight
  // pitch reference at the contact): in a kerf that holds the blade's height, a pitch change moves
  // the CoM by l_s dtheta (2 m per rad: 3.5 cm per degree), which the altitude loop cannot undo.
  std::string cut_pitch = "zero";
  bool cut_hold = true;               // while cutting, hold the lift and roll of the contact instant (false: live altitude and lateral loops)
  double switch_blend = 0.3;          // s, outer-loop outputs blend into the new mode (bumpless)
  double switch_lookback = -1.0;      // s, a switch starts from the command and estimates this long before it; -1: auto
  double attitude_filter = 40.0;      // rad/s, 2nd-order prefilter of the attitude reference
  double attitude_demand_filter = 0.0;  // rad/s, first-order low-pass in front of the prefilter (0 = off)
  double observer_filter = 50.0;      // rad/s, first-order low-pass of the NDO's inputs v, G, T in free flight (0 = off: eq 36 as printed, the paper preset)
  double observer_filter_cut = 0.0;   // rad/s, the same while cutting (0 = off)
  double cut_observer_gain = 4.0;     // -, on the axes about O_C the attitude observers' cutting bandwidth in multiples of L_cut J / J' (docs/control.md)
  double cut_yaw_speed_limit = 1.0;   // -, while cutting the main rotors' yaw may drive them up to this fraction of speed_max and down to speed_min plus the same margin (docs/control.md)
  double side_force_deadband = 5.0;   // N, physical kerf with live loops: across the feed the cut uses the live estimate's change beyond this
  ChannelSet gains{};                 // Table 2 layout
  PidParams pid{};                    // the `pid` baseline (docs/baselines.md)
  SmcParams smc{};                    // the `smc` baseline (docs/baselines.md)
  ControllerOwnParams own = defaultOwnParams();  // registered controllers' own groups, controller.<name>.*

  template <class V>
  void visit(V& v) {
    v.field("gamma", gamma, {closed(0.0, 1.0), "-", "Table 1: 0.72 (paper preset); default 0.3"});
    v.field("gamma_cut", gamma_cut, {closed(-1.0, 1.0), "-", "assumption; -1: gamma (the paper's one share, eq 17)"});
    v.field("rate_inner", rate_inner, {closed(10.0, 100000.0), "Hz", "assumption"});
    v.field("rate_outer", rate_outer, {closed(1.0, 100000.0), "Hz", "assumption"});
    v.field("observer", observer, {});
    v.field("observer_discretisation", observer_discretisation, {});
    v.field("tilt_max", tilt_max, {open(0.0, 1.4), "rad", "assumption"});
    v.field("cut_pitch_max", cut_pitch_max, {closed(0.0, 0.5), "rad", "assumption"});
    v.field("feed_force", feed_force, {nonNegative(), "N", "assumption"});
    v.field("feed_force_max", feed_force_max, {nonNegative(), "N", "assumption"});
    v.field("feed_control", feed_control, {finite(), "", "position | force (docs/control.md, the cutting mode)"});
    v.field("feed_damping", feed_damping, {closed(0.0, 100.0), "1/s", "assumption"});
    v.field("cut_pitch", cut_pitch, {finite(), "", "zero | hold (docs/control.md, the cutting mode)"});
    v.field("cut_hold", cut_hold, {});
    v.field("switch_blend", switch_blend, {closed(0.0, 10.0), "s", "assumption"});
    v.field("switch_lookback", switch_lookback, {closed(-1.0, 0.25), "s", "default (-1 auto: 0 with a perfect contact sensor, 0.05 s with the detector)"});
    v.field("attitude_filter", attitude_filter, {closed(1.0, 1000.0), "rad/s", "assumption"});
    v.field("attitude_demand_filter", attitude_demand_filter, {closed(0.0, 1000.0), "rad/s", "assumption; 0 = off; docs/control.md"});
    v.field("observer_filter", observer_filter, {closed(0.0, 10000.0), "rad/s", "assumption; 0 = off (paper preset); docs/control.md"});
    v.field("observer_filter_cut", observer_filter_cut, {closed(0.0, 10000.0), "rad/s", "assumption; 0 = off; docs/control.md"});
    v.field("cut_observer_gain", cut_observer_gain, {closed(0.5, 8.0), "-", "assumption: 8 keeps the pitch loop's per-step gain below 1; docs/control.md"});
    v.field("cut_yaw_speed_limit", cut_yaw_speed_limit, {closed(0.6, 1.0), "-", "assumption: 1, the whole range; docs/control.md"});
    v.field("side_force_deadband", side_force_deadband, {closed(0.0, 1000.0), "N", "assumption: above the kerf's side friction; docs/control.md"});
    v.group("gains", gains);
    v.group("pid", pid);
    v.group("smc", smc);
    own.visit(v);
  }
  void check(ProblemList& p, const std::string& prefix) const {
    p.require(feed_force <= feed_force_max, prefix + "feed_force", feed_force, "must be <= " + prefix + "feed_force_max");
    p.require(rate_outer <= rate_inner, prefix + "rate_outer", rate_outer, "must be <= " + prefix + "rate_inner");
    p.require(gamma_cut == -1.0 || gamma_cut >= 0.0, prefix + "gamma_cut", gamma_cut, "must be -1 (gamma) or in [0, 1]");
    if (cut_pitch != "zero" && cut_pitch != "hold")
      p.add({prefix + "cut_pitch", quoted(cut_pitch), "must be one of: zero, hold"});
    if (feed_control != "position" && feed_control != "force")
      p.add({prefix + "feed_control", quoted(feed_control), "must be one of: position, force"});
    if (observer_discretisation != "euler" && observer_discretisation != "zoh")
      p.add({prefix + "observer_discretisation", observer_discretisation, "must be one of: euler, zoh"});
  }
};

}  // namespace amfce
