// The controller registry: every controller the simulator can fly by name (`amfce run
// --controller NAME`, `compare`, `montecarlo`, `faults`), with a description and its own
// parameter group. The four built-in controllers register through it like any other; a user's
// controller registers from its own translation unit or library (docs/api.md, "Your own
// controller"):
//
//   AMFCE_REGISTER_CONTROLLER(my_pd, {
//       "my_pd", "PD attitude and position on the allocator",
//       {{"kp", 4.0, amfce::positive(), "1/s", "my tuning"}},
//       [](const amfce::ControllerContext& c) { return std::make_unique<MyPd>(c); }});
//
// Its parameters are then `controller.my_pd.kp` in every parameter file, `--set`, `amfce params`
// and each run's config.yaml, validated against the bound given here.
//
// Registration is meant for start-up (static initialisers, or main before the first run);
// lookups are safe from any thread. No I/O here.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// One parameter of a registered controller: a number with a rule, a unit and a source.
struct ControllerParamSpec {
  std::string key;           // leaf name under controller.<controller name>.
  double value = 0.0;        // default
  Bound bound = finite();    // rule every value must obey
  std::string unit;          // SI unit ("-" if none)
  std::string source;        // where the default comes from
};

/// Everything a factory may read: the common controller parameters (rates, tilt limit, feed
/// force, ...), the nominal vehicle, and the controller's own group.
struct ControllerContext {
  const ControllerParams& params;
  const PlantParams& plant;
  const ControllerParamTable& own;
};

using ControllerMaker = std::function<std::unique_ptr<Controller>(const ControllerContext&)>;

struct ControllerEntry {
  std::string name;         // [a-z0-9_]+, not a key of the controller group
  std::string description;  // one line for `amfce list`
  std::vector<ControllerParamSpec> params;
  ControllerMaker make;
};

/// Adds a controller. Throws std::invalid_argument (naming the name and the rule) when the name
/// is taken, empty, not [a-z0-9_]+, a key of the `controller` group, or a parameter is repeated
/// or its default breaks its own bound, or the factory is empty.
void registerController(ControllerEntry entry);

/// The entry of `name`, or nullptr. The pointer stays valid for the life of the program.
const ControllerEntry* findController(std::string_view name);

/// Names in registration order: the built-ins (ndo_nftsm, nftsm, pid, smc), then the others.
std::vector<std::string> registeredControllers();

/// The own-parameter groups of every registered controller that declared parameters, with
/// their defaults (what ControllerParams::own starts from).
ControllerOwnParams defaultOwnParams();

/// Registers at static initialisation (AMFCE_REGISTER_CONTROLLER).
struct ControllerRegistrar {
  explicit ControllerRegistrar(ControllerEntry entry) { registerController(std::move(entry)); }
};

}  // namespace amfce

/// Registers a controller when the translation unit is loaded. `id` names the registrar object
/// (any identifier unique in the file). In a static library an object file nobody references
/// is not linked: put the registering file into the executable, an OBJECT library, or link
/// the static library with $<LINK_LIBRARY:WHOLE_ARCHIVE,...> (CMake 3.24+).
#define AMFCE_REGISTER_CONTROLLER(id, ...) \
  static const ::amfce::ControllerRegistrar amfce_controller_registrar_##id { ::amfce::ControllerEntry __VA_ARGS__ }
