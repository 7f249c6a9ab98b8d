// Control steps skipped: the previous command is held for `steps` control periods.
#include "amfce/sim/fault_kinds/builtin.hpp"

namespace amfce::fault_kinds {

FaultKind droppedStep() {
  FaultKind k;
  k.name = "dropped_step";
  k.summary = "`steps` consecutive control steps skipped (the previous command held)";
  k.fields = {{"steps", &FaultSpec::steps, closed(1.0, 100000.0), "-"}};
  k.severity = [](const FaultSpec& f) { return std::to_string(f.steps) + " step" + (f.steps == 1 ? "" : "s"); };
  k.start = [](const FaultSpec& f, FaultRun& run, FaultStart&) { run.count = f.steps; };
  k.apply = [](const FaultSpec&, FaultRun& run, bool, double, FaultEffects& fx) {
    if (run.count > 0) {
      fx.drop_step = true;
      --run.count;
    }
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (int n : {5, 20, 50}) {
      FaultSpec f = base;
      f.steps = n;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

}  // namespace amfce::fault_kinds
