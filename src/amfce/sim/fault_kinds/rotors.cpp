// Rotor faults: a loss of effectiveness (thrust and drag torque x (1 - loss)) and a stopped rotor.
#include <cmath>

#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"

namespace amfce::fault_kinds {
namespace {

// Built when a kind is (not at static initialisation: a registration from another file's static
// initialiser may come first).
SpecField<FaultSpec> rotorField() {
  return {"rotor", &FaultSpec::rotor, closed(1.0, 6.0), "-", false, "required; 1..4 main rotors, 5..6 front ducts"};
}
SpecField<FaultSpec> durationField() { return {"duration", &FaultSpec::duration, closed(0.0, kMaxScenarioTime), "s"}; }

std::string pct(double x) { return formatNumber(std::round(1000.0 * x) / 10.0) + " %"; }

}  // namespace

FaultKind rotorLoss() {
  FaultKind k;
  k.name = "rotor_loss";
  k.summary = "one rotor loses a share of its thrust and drag torque";
  k.fields = {rotorField(),
              {"loss", &FaultSpec::loss, {0.0, 1.0, true, false}, "-", false,
               "required; share of thrust and drag torque lost, in (0, 1]"},
              durationField()};
  k.severity = [](const FaultSpec& f) {
    return "rotor " + std::to_string(f.rotor) + " loses " + pct(f.loss) + faultDurationText(f);
  };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double, FaultEffects& fx) {
    if (on) fx.plant.effectiveness[f.rotor - 1] *= 1.0 - f.loss;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double loss : {0.15, 0.30, 0.50}) {
      FaultSpec f = base;
      f.rotor = 1;
      f.loss = loss;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

FaultKind rotorStuck() {
  FaultKind k;
  k.name = "rotor_stuck";
  k.summary = "one rotor's speed forced to 0 (motor stopped)";
  k.fields = {rotorField(), durationField()};
  k.severity = [](const FaultSpec& f) {
    const std::string dur = faultDurationText(f);
    return "rotor " + std::to_string(f.rotor) + " stopped" + (dur.empty() ? " for good" : dur);
  };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double, FaultEffects& fx) {
    if (on) fx.plant.stuck[static_cast<std::size_t>(f.rotor - 1)] = true;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double d : {0.2, 1.0, 0.0}) {
      FaultSpec f = base;
      f.rotor = 5;  // a front duct
      f.duration = d;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

}  // namespace amfce::fault_kinds
