#include <deque>
#include <mutex>
#include <stdexcept>

#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"
#include "amfce/sim/fault_spec.hpp"

namespace amfce {
namespace {

bool validName(const std::string& name) {
  if (name.empty()) return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

class Registry {
 public:
  Registry() {
    using namespace fault_kinds;
    for (FaultKind k : {rotorLoss(), rotorStuck(), sawJam(), branchBreak(), contactLoss(), gust(), sensorNoise(),
                        sensorBias(), estimateDelay(), droppedStep()})
      add(std::move(k));
  }

  void add(FaultKind k) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const std::string what = "fault type '" + k.name + "'";
    if (!validName(k.name)) throw std::invalid_argument(what + ": a name must be non-empty and of [a-z0-9_] only");
    for (const FaultKind& x : kinds_)
      if (x.name == k.name) throw std::invalid_argument(what + ": already registered");
    if (!k.severity) throw std::invalid_argument(what + ": the severity text is empty");
    for (std::size_t i = 0; i < k.fields.size(); ++i) {
      const std::string& key = k.fields[i].key;
      if (key == "type" || key == "at" || key == "after_contact" || !validName(key))
        throw std::invalid_argument(what + ", field '" + key + "': a key must be of [a-z0-9_] and not type, at or after_contact");
      for (std::size_t j = 0; j < i; ++j)
        if (k.fields[j].key == key) throw std::invalid_argument(what + ", field '" + key + "': declared twice");
    }
    kinds_.push_back(std::move(k));
  }

  const FaultKind* find(std::string_view name) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const FaultKind& k : kinds_)
      if (k.name == name) return &k;
    return nullptr;
  }

  std::vector<std::string> names() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> v;
    for (const FaultKind& k : kinds_) v.push_back(k.name);
    return v;
  }

 private:
  mutable std::mutex mutex_;
  std::deque<FaultKind> kinds_;  // a deque: entries never move (findFaultKind's pointers)
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerFaultKind(FaultKind kind) { registry().add(std::move(kind)); }
const FaultKind* findFaultKind(std::string_view name) { return registry().find(name); }
std::vector<std::string> faultTypeNames() { return registry().names(); }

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
