#include "amfce/control/controller_registry.hpp"

#include <stdexcept>

#include "amfce/control/linear_smc.hpp"
#include "amfce/control/ndo_nftsm.hpp"
#include "amfce/control/pid_cascade.hpp"
#include "amfce/core/named_registry.hpp"

namespace amfce {

namespace {

// Leaf and group names of the `controller` group itself (gamma, gains, pid, ...): a controller
// may not take one as its name, or its group would shadow them.
struct TopLevelNames {
  std::vector<std::string> names;
  template <class X>
  void field(std::string_view name, X&, const FieldInfo& = {}) {
    names.emplace_back(name);
  }
  template <class G>
  void group(std::string_view name, G&) {
    names.emplace_back(name);
  }
};

// Set while the registry builds a ControllerParams of its own (to read the group's key names):
// that construction must not ask the registry for its defaults (it is the registry being built).
thread_local int g_building = 0;

class Registry {
 public:
  Registry() { registerBuiltins(); }

  void add(ControllerEntry e, bool builtin = false) {
    const std::string what = "controller '" + e.name + "'";
    entries_.add(std::move(e), what, [&what, builtin](const ControllerEntry& c) {
      if (!c.make) throw std::invalid_argument(what + ": the factory is empty");
      ++g_building;
      ControllerParams bare;  // without `own`: its groups are what is being built
      --g_building;
      TopLevelNames top;
      bare.visit(top);
      // The built-in baselines' groups are the typed `pid` and `smc` groups of their own names.
      for (const std::string& n : top.names)
        if (!builtin && n == c.name) throw std::invalid_argument(what + ": the name is a key of the controller group");
      for (std::size_t i = 0; i < c.params.size(); ++i) {
        const ControllerParamSpec& p = c.params[i];
        const std::string key = "controller." + c.name + "." + p.key;
        if (!isRegistrableName(p.key))
          throw std::invalid_argument(key + ": a parameter name must be non-empty and of [a-z0-9_] only");
        for (std::size_t j = 0; j < i; ++j)
          if (c.params[j].key == p.key) throw std::invalid_argument(key + ": declared twice");
        if (!p.bound.admits(p.value))
          throw std::invalid_argument(key + " = " + formatNumber(p.value) + ": the default " + p.bound.describe());
      }
    });
  }

  const ControllerEntry* find(std::string_view name) const { return entries_.find(name); }
  std::vector<std::string> names() const { return entries_.names(); }

  ControllerOwnParams defaults() const {
    ControllerOwnParams own;
    entries_.forEach([&own](const ControllerEntry& x) {
      if (x.params.empty()) return;
      ControllerParamTable t;
      for (const ControllerParamSpec& p : x.params)
        t.entries.push_back({p.key, p.value, FieldInfo{p.bound, p.unit.c_str(), p.source.c_str()}});
      own.groups.emplace_back(x.name, std::move(t));
    });
    return own;
  }

 private:
  // The built-ins, through the same checks as any other registration (the mutex is not held).
  void registerBuiltins();

  NamedRegistry<ControllerEntry> entries_;  // entries (and the strings tables point to) never move
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void Registry::registerBuiltins() {
  add({"ndo_nftsm", "NDO + NFTSM, the paper's (default)", {},
       [](const ControllerContext& c) { return std::make_unique<NdoNftsmController>(c.params, c.plant); }});
  add({"nftsm", "NFTSM without the observer", {}, [](const ControllerContext& c) {
         return std::make_unique<NdoNftsmController>(c.params, c.plant, std::make_unique<NullDisturbanceEstimator>(),
                                                     "nftsm");
       }});
  // Baselines, tuned to the default NFTSM gains' closed-loop bandwidth (docs/baselines.md).
  add({"pid", "cascaded PID in the style of PX4 (docs/baselines.md)", {},
       [](const ControllerContext& c) { return std::make_unique<PidCascadeController>(c.params, c.plant); }},
      true);
  add({"smc", "linear sliding mode with a boundary layer (docs/baselines.md)", {},
       [](const ControllerContext& c) { return std::make_unique<LinearSmcController>(c.params, c.plant); }},
      true);
}

void registerController(ControllerEntry entry) { registry().add(std::move(entry)); }

const ControllerEntry* findController(std::string_view name) { return registry().find(name); }

std::vector<std::string> registeredControllers() { return registry().names(); }

ControllerOwnParams defaultOwnParams() { return g_building > 0 ? ControllerOwnParams{} : registry().defaults(); }

}  // namespace amfce
