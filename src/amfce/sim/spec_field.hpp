// A field of a segment type or a fault type, as data: the key a scenario file gives it, the
// member of the spec that holds it, its rule and unit, and whether it is required. Each type
// declares its own fields (sim/segments/*.cpp, sim/fault_kinds/*.cpp); the scenario loader
// (io/scenario_io.cpp) reads every type's keys from that table with no code specific to a type.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "amfce/core/math.hpp"
#include "amfce/core/named_registry.hpp"
#include "amfce/core/reflect.hpp"

namespace amfce {

/// s, the longest segment, whole mission and fault start a scenario may give (a day and more is a typo).
inline constexpr double kMaxScenarioTime = 1e5;

/// Numbers of a type of one's own that no member of the spec carries: each spec has
/// `std::array<double, kSpecSlots> extra`, a field with target SpecSlot{i} reads its number into
/// extra[i] (in the field's unit, radians for a degrees field), and the type's runner or effect
/// reads it there. The built-in types use none.
inline constexpr std::size_t kSpecSlots = 8;
struct SpecSlot {
  std::size_t index = 0;  // < kSpecSlots
};

/// A field that takes one of a few names (e.g. a cut's `approach: aim | creep`), kept in the
/// spec as whatever `set` writes.
template <class Spec>
struct SpecChoice {
  std::vector<std::string> names;
  void (*set)(Spec&, int index) = nullptr;  // index into `names`
};

template <class Spec>
struct SpecField {
  using Target = std::variant<double Spec::*, int Spec::*, std::uint64_t Spec::*, bool Spec::*, Vec3 Spec::*,
                              SpecChoice<Spec>, SpecSlot>;
  SpecField(std::string key_, Target target_, Bound bound_ = {}, const char* unit_ = "", bool degrees_ = false,
            std::string required_ = {})
      : key(std::move(key_)),
        target(std::move(target_)),
        bound(bound_),
        unit(unit_),
        degrees(degrees_),
        required(std::move(required_)) {}

  std::string key;      // as in a scenario file
  Target target;        // where the value goes
  Bound bound{};        // the rule (numbers, integers and each component of a vector; in the file's unit)
  const char* unit = "";  // SI unit of the file's value ("deg" for the degree fields below)
  /// The file gives degrees, the spec holds radians (a number or a vector). The value is always
  /// converted, given or not (the spec's default round-trips through degrees).
  bool degrees = false;
  /// Empty: optional (the spec's value stays). Otherwise the rule the problem states when the key
  /// is missing, e.g. "required; a goto needs [x, y, z] in m (NED)".
  std::string required;
};

/// Throws std::invalid_argument ("<what>, field '<key>': <rule>") when a field's key is not
/// registrable ([a-z0-9_]+), is one of the `reserved` keys every entry has, or is given twice.
template <class Spec>
void checkSpecFields(const std::string& what, const std::vector<SpecField<Spec>>& fields,
                     const std::vector<std::string>& reserved) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string& key = fields[i].key;
    bool taken = !isRegistrableName(key);
    for (const std::string& r : reserved) taken = taken || key == r;
    if (taken) {
      std::string list;
      for (const std::string& r : reserved) list += (list.empty() ? "" : ", ") + r;
      throw std::invalid_argument(what + ", field '" + key + "': a key must be of [a-z0-9_] and not one of: " + list);
    }
    for (std::size_t j = 0; j < i; ++j)
      if (fields[j].key == key) throw std::invalid_argument(what + ", field '" + key + "': declared twice");
    if (const SpecSlot* slot = std::get_if<SpecSlot>(&fields[i].target)) {
      if (slot->index >= kSpecSlots)
        throw std::invalid_argument(what + ", field '" + key + "': slot " + std::to_string(slot->index) +
                                    " is not below " + std::to_string(kSpecSlots));
      for (std::size_t j = 0; j < i; ++j)
        if (const SpecSlot* other = std::get_if<SpecSlot>(&fields[j].target); other && other->index == slot->index)
          throw std::invalid_argument(what + ", field '" + key + "': slot " + std::to_string(slot->index) +
                                      " is field '" + fields[j].key + "''s already");
    }
  }
}

}  // namespace amfce
