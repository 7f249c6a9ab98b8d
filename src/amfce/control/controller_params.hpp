// Parameters of the controllers (the `controller:` group of the parameter tree).
#pragma once

#include <string>

#include "amfce/control/gains.hpp"
#include "amfce/core/reflect.hpp"

namespace amfce {

struct ControllerParams {
  // -, main-rotor share of U_z (eq 17). Table 1 gives 0.72 (the paper preset); the default is
  // 0.3 because the main rotors' yaw authority is only ~2.5 N m (C_M of Table 1) against
  // +-10 N m of the ducts at the cutting feed force (docs/control.md).
  double gamma = 0.3;
  double rate_inner = 1000.0;         // Hz, attitude loop (must divide into the plant rate)
  double rate_outer = 500.0;          // Hz, position loop
  bool observer = true;               // NDO on (false: the `nftsm` controller)
  std::string observer_discretisation = "euler";  // euler | zoh (PAPER_NOTES 4)
  double tilt_max = 0.5236;           // rad, roll/pitch reference limit (30 deg), also guards 1/cos
  double cut_pitch_max = 0.035;       // rad, pitch allowed while cutting to back off (C5)
  double feed_force = 6.0;            // N, duct push held against the kerf while cutting (not in the paper)
  double feed_force_max = 15.0;       // N, limit of the duct push while cutting (not in the paper)
  double switch_blend = 0.3;          // s, outer-loop outputs blend into the new mode (bumpless)
  double attitude_filter = 40.0;      // rad/s, 2nd-order prefilter of the attitude reference
  ChannelSet gains{};                 // Table 2 layout

  template <class V>
  void visit(V& v) {
    v.field("gamma", gamma, {closed(0.0, 1.0), "-", "Table 1: 0.72 (paper preset); default 0.3"});
    v.field("rate_inner", rate_inner, {closed(10.0, 100000.0), "Hz", "assumption"});
    v.field("rate_outer", rate_outer, {closed(1.0, 100000.0), "Hz", "assumption"});
    v.field("observer", observer, {});
    v.field("observer_discretisation", observer_discretisation, {});
    v.field("tilt_max", tilt_max, {open(0.0, 1.4), "rad", "assumption"});
    v.field("cut_pitch_max", cut_pitch_max, {closed(0.0, 0.5), "rad", "assumption"});
    v.field("feed_force", feed_force, {nonNegative(), "N", "assumption"});
    v.field("feed_force_max", feed_force_max, {nonNegative(), "N", "assumption"});
    v.field("switch_blend", switch_blend, {closed(0.0, 10.0), "s", "assumption"});
    v.field("attitude_filter", attitude_filter, {closed(1.0, 1000.0), "rad/s", "assumption"});
    v.group("gains", gains);
  }
  void check(ProblemList& p, const std::string& prefix) const {
    p.require(feed_force <= feed_force_max, prefix + "feed_force", feed_force, "must be <= " + prefix + "feed_force_max");
    p.require(rate_outer <= rate_inner, prefix + "rate_outer", rate_outer, "must be <= " + prefix + "rate_inner");
    if (observer_discretisation != "euler" && observer_discretisation != "zoh")
      p.add({prefix + "observer_discretisation", observer_discretisation, "must be one of: euler, zoh"});
  }
};

}  // namespace amfce
