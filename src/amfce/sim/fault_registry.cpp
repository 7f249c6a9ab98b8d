#include <stdexcept>

#include "amfce/core/named_registry.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"
#include "amfce/sim/fault_spec.hpp"

namespace amfce {
namespace {

/// The built-ins, then the types registered by a user.
class Registry {
 public:
  Registry() {
    using namespace fault_kinds;
    for (FaultKind k : {rotorLoss(), rotorStuck(), sawJam(), branchBreak(), contactLoss(), gust(), sensorNoise(),
                        sensorBias(), estimateDelay(), droppedStep()})
      add(std::move(k));
  }

  void add(FaultKind k) {
    const std::string what = "fault type '" + k.name + "'";
    kinds_.add(std::move(k), what, [&what](const FaultKind& e) {
      if (!e.severity) throw std::invalid_argument(what + ": the severity text is empty");
      checkSpecFields(what, e.fields, {"type", "at", "after_contact"});
    });
  }

  const NamedRegistry<FaultKind>& kinds() const { return kinds_; }

 private:
  NamedRegistry<FaultKind> kinds_;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerFaultKind(FaultKind kind) { registry().add(std::move(kind)); }
const FaultKind* findFaultKind(std::string_view name) { return registry().kinds().find(name); }
std::vector<std::string> faultTypeNames() { return registry().kinds().names(); }

FaultSpec makeFault(const std::string& type) {
  const FaultKind* k = findFaultKind(type);
  if (k == nullptr) throw std::invalid_argument("fault type '" + type + "': not registered");
  FaultSpec f;
  f.type = type;
  if (k->defaults) k->defaults(f);
  return f;
}

bool faultActsOnCut(const std::string& type) {
  const FaultKind* k = findFaultKind(type);
  return k != nullptr && k->acts_on_cut;
}

std::string faultDurationText(const FaultSpec& f) {
  return f.duration > 0.0 ? " for " + formatNumber(f.duration) + " s" : "";
}

std::string faultSeverityText(const FaultSpec& f) {
  const FaultKind* k = findFaultKind(f.type);
  return k != nullptr ? k->severity(f) : "";
}

std::string faultTriggerText(const FaultSpec& f) {
  return f.after_contact ? "contact + " + formatNumber(f.start) + " s" : "t = " + formatNumber(f.start) + " s";
}

}  // namespace amfce
