// Faults of the cut: a saw jam (the cutting force multiplied), a branch that breaks off before
// the cut is through, and a blade out of the kerf for a while (the branch swings away). Each
// needs a cut segment in the mission.
#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"

namespace amfce::fault_kinds {
namespace {

constexpr Bound kShortDuration{0.0, 60.0, true, false};  // s

}  // namespace

FaultKind sawJam() {
  FaultKind k;
  k.name = "saw_jam";
  k.summary = "the cutting force multiplied by `scale` for a short time";
  k.fields = {{"scale", &FaultSpec::scale, {0.0, 1000.0, false, false}, "-"},
              {"duration", &FaultSpec::duration, kShortDuration, "s"}};
  k.defaults = [](FaultSpec& f) { f.duration = 0.2; };
  k.acts_on_cut = true;
  k.severity = [](const FaultSpec& f) { return "cutting force x" + formatNumber(f.scale) + faultDurationText(f); };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double, FaultEffects& fx) {
    if (on) fx.plant.cutting_force_scale *= f.scale;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double s : {20.0, 50.0, 100.0}) {
      FaultSpec f = base;
      f.scale = s;
      f.duration = 0.2;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

FaultKind branchBreak() {
  FaultKind k;
  k.name = "branch_break";
  k.summary = "the branch breaks off before the cut is through";
  k.acts_on_cut = true;
  k.severity = [](const FaultSpec&) { return std::string("branch breaks off"); };
  k.start = [](const FaultSpec&, FaultRun&, FaultStart& s) { s.break_branch = true; };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double at : {0.5, 1.5, 3.0}) {
      FaultSpec f = base;
      f.start = at;
      rows.push_back({base.type, f, 1.0});  // errors counted from contact + 1 s like every other row
    }
  };
  return k;
}

FaultKind contactLoss() {
  FaultKind k;
  k.name = "contact_loss";
  k.summary = "the blade out of the kerf for `duration` (the branch swings away)";
  k.fields = {{"duration", &FaultSpec::duration, kShortDuration, "s"}};
  k.defaults = [](FaultSpec& f) { f.duration = 0.5; };
  k.acts_on_cut = true;
  k.severity = [](const FaultSpec& f) { return "blade out of the kerf" + faultDurationText(f); };
  k.apply = [](const FaultSpec&, FaultRun&, bool on, double, FaultEffects& fx) {
    if (on) fx.plant.contact_lost = true;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double d : {0.1, 0.3, 1.0}) {
      FaultSpec f = base;
      f.duration = d;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

}  // namespace amfce::fault_kinds
