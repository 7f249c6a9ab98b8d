#include "amfce/io/scenario_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <type_traits>
#include <variant>

#include "amfce/io/param_io.hpp"

namespace amfce {
namespace {

using param_io_detail::readLeaf;

constexpr double kMaxDuration = kMaxScenarioTime;  // s, longest whole mission and latest fault start
constexpr const char* kMissing = "(missing)";  // the value shown for a required key that is absent

struct Ctx {
  std::vector<Problem>& problems;
  void add(const std::string& key, const std::string& value, const std::string& rule) {
    problems.push_back({key, value, rule});
  }
};

std::string closest(const std::string& word, const std::vector<std::string>& options) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& o : options) {
    const std::size_t d = editDistance(word, o);
    if (d < best_d) { best_d = d; best = o; }
  }
  return best_d <= std::max<std::size_t>(2, word.size() / 3) ? best : std::string();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

/// Reports every key of `map` not in `allowed` (with the closest allowed spelling), keys that
/// are not plain names, and keys given twice (yaml-cpp would silently use one of them).
void checkKeys(const YAML::Node& map, const std::string& prefix, const std::vector<std::string>& allowed, Ctx& c) {
  std::vector<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) {
      c.add(prefix + param_io_detail::nodeText(kv.first), param_io_detail::nodeText(kv.second),
            "keys must be plain names; allowed: " + joined(allowed));
      continue;
    }
    const std::string k = kv.first.Scalar();
    if (std::find(seen.begin(), seen.end(), k) != seen.end()) {
      c.add(prefix + k, param_io_detail::nodeText(kv.second), "duplicate key (given more than once in this map)");
      continue;
    }
    seen.push_back(k);
    if (std::find(allowed.begin(), allowed.end(), k) != allowed.end()) continue;
    const std::string near = closest(k, allowed);
    c.add(prefix + k, param_io_detail::nodeText(kv.second),
          near.empty() ? "unknown key; allowed: " + joined(allowed)
                       : "unknown key; did you mean '" + prefix + near + "'?");
  }
}

void readNumber(const YAML::Node& map, const char* name, const std::string& prefix, const Bound& b, double& out,
                Ctx& c) {
  const YAML::Node n = map[name];
  if (n) readLeaf(n, prefix + name, FieldInfo{b, "", ""}, out, c.problems);
}

void readVec(const YAML::Node& map, const char* name, const std::string& prefix, const Bound& b, Vec3& out, Ctx& c) {
  const YAML::Node n = map[name];
  if (n) readLeaf(n, prefix + name, FieldInfo{b, "", ""}, out, c.problems);
}

/// Reads each of a type's fields that `map` gives (sim/spec_field.hpp), reporting a required one
/// that is missing; every rule is the field's own.
template <class Spec>
void readFields(const YAML::Node& map, const std::string& prefix, const std::vector<SpecField<Spec>>& fields, Spec& spec,
                Ctx& c) {
  for (const SpecField<Spec>& f : fields) {
    const YAML::Node n = map[f.key];
    const std::string key = prefix + f.key;
    if (!n && !f.required.empty()) c.add(key, kMissing, f.required);
    const FieldInfo info{f.bound, f.unit, ""};
    std::visit(
        [&](const auto& target) {
          using T = std::decay_t<decltype(target)>;
          if constexpr (std::is_same_v<T, SpecChoice<Spec>>) {
            if (!n) return;
            const std::string v = n.IsScalar() ? n.Scalar() : param_io_detail::nodeText(n);
            for (std::size_t i = 0; i < target.names.size(); ++i)
              if (v == target.names[i]) {
                target.set(spec, static_cast<int>(i));
                return;
              }
            c.add(key, v, "must be one of: " + joined(target.names));
          } else if constexpr (std::is_same_v<T, SpecSlot>) {
            double& v = spec.extra[target.index];
            double value = f.degrees ? v * kDegPerRad : v;
            if (!n) return;
            readLeaf(n, key, info, value, c.problems);
            v = f.degrees ? value / kDegPerRad : value;
          } else if constexpr (std::is_same_v<T, std::uint64_t Spec::*>) {
            // Read as an int: the field's bound keeps it within [0, INT_MAX] (a seed).
            int x = static_cast<int>(spec.*target);
            if (!n) return;
            readLeaf(n, key, info, x, c.problems);
            spec.*target = static_cast<std::uint64_t>(x);
          } else if constexpr (std::is_same_v<T, double Spec::*> || std::is_same_v<T, Vec3 Spec::*>) {
            if (!f.degrees) {
              if (n) readLeaf(n, key, info, spec.*target, c.problems);
              return;
            }
            // Degrees in the file, radians in the spec (the default round-trips too).
            using Value = std::decay_t<decltype(spec.*target)>;
            Value deg = spec.*target * kDegPerRad;
            if (n) readLeaf(n, key, info, deg, c.problems);
            spec.*target = deg / kDegPerRad;
          } else {
            if (n) readLeaf(n, key, info, spec.*target, c.problems);
          }
        },
        f.target);
  }
}

/// The allowed keys of a map entry with a `type`: the common ones, then the type's fields.
template <class Spec>
std::vector<std::string> allowedKeys(std::vector<std::string> common, const std::vector<SpecField<Spec>>& fields) {
  for (const SpecField<Spec>& f : fields) common.push_back(f.key);
  return common;
}

void parseSegment(const YAML::Node& n, const std::string& prefix, Segment& s, Ctx& c) {
  const std::vector<std::string> types = segmentKindNames();
  if (!n.IsMap()) {
    c.add(prefix.substr(0, prefix.size() - 1), param_io_detail::nodeText(n),
          "each mission entry must be a map with a 'type'");
    return;
  }
  const YAML::Node tn = n["type"];
  if (!tn) {
    c.add(prefix + "type", kMissing, "required; one of: " + joined(types));
    return;
  }
  if (!tn.IsScalar()) {
    c.add(prefix + "type", param_io_detail::nodeText(tn), "expected a segment type name: " + joined(types));
    return;
  }
  const SegmentKind* kind = findSegmentKind(tn.Scalar());
  if (kind == nullptr) {
    const std::string near = closest(tn.Scalar(), types);
    c.add(prefix + "type", tn.Scalar(),
          near.empty() ? "must be one of: " + joined(types) : "unknown segment type; did you mean '" + near + "'?");
    return;
  }
  s = makeSegment(kind->name);
  checkKeys(n, prefix, allowedKeys({"type"}, kind->fields), c);
  readFields(n, prefix, kind->fields, s, c);
}

/// One entry of `faults:`. Time trigger `at` (s from the start) or `after_contact` (s after the
/// saw's first contact), exactly one; per type its severity keys (docs/scenarios.md).
void parseFault(const YAML::Node& n, const std::string& prefix, bool mission_cuts, FaultSpec& f, Ctx& c) {
  const std::vector<std::string> types = faultTypeNames();
  if (!n.IsMap()) {
    c.add(prefix.substr(0, prefix.size() - 1), param_io_detail::nodeText(n),
          "each faults entry must be a map with a 'type'");
    return;
  }
  const YAML::Node tn = n["type"];
  if (!tn) {
    c.add(prefix + "type", kMissing, "required; one of: " + joined(types));
    return;
  }
  if (!tn.IsScalar() || findFaultKind(tn.Scalar()) == nullptr) {
    const std::string v = tn.IsScalar() ? tn.Scalar() : param_io_detail::nodeText(tn);
    const std::string near = tn.IsScalar() ? closest(v, types) : std::string();
    c.add(prefix + "type", v,
          near.empty() ? "must be one of: " + joined(types) : "unknown fault type; did you mean '" + near + "'?");
    return;
  }
  f = makeFault(tn.Scalar());
  const FaultKind& kind = *findFaultKind(f.type);
  checkKeys(n, prefix, allowedKeys({"type", "at", "after_contact"}, kind.fields), c);
  // Trigger.
  const YAML::Node at = n["at"], ac = n["after_contact"];
  if (!at && !ac) {
    c.add(prefix + "at", kMissing, "required: the start, as at (s from t = 0) or after_contact (s after the first contact)");
  } else if (at && ac) {
    c.add(prefix + "after_contact", param_io_detail::nodeText(ac),
          "give either at or after_contact, not both (at = " + param_io_detail::nodeText(at) + ")");
  } else if (at) {
    readNumber(n, "at", prefix, closed(0.0, kMaxDuration), f.start, c);
  } else {
    f.after_contact = true;
    readNumber(n, "after_contact", prefix, closed(0.0, 3600.0), f.start, c);
    if (!mission_cuts)
      c.add(prefix + "after_contact", param_io_detail::nodeText(ac),
            "needs a cut segment in the mission (the trigger counts from the saw's first contact)");
  }
  if (kind.acts_on_cut && !mission_cuts)
    c.add(prefix + "type", tn.Scalar(), "acts on the cut: needs a cut segment in the mission");
  // Severity.
  readFields(n, prefix, kind.fields, f, c);
}

}  // namespace

void parseScenario(const YAML::Node& root, const std::string& source, ScenarioFile& out, std::vector<Problem>& problems) {
  Ctx c{problems};
  const std::size_t before = problems.size();
  if (!root.IsMap()) {
    c.add("", source, "a scenario file must be a map with 'mission' (and optionally name, description, start, params)");
    return;
  }
  checkKeys(root, "", {"name", "description", "start", "params", "mission", "faults"}, c);
  if (root["name"]) {
    readLeaf(root["name"], "name", FieldInfo{}, out.scenario.name, problems);
    // The name becomes the default output directory results/NAME: a plain name, no path.
    const std::string& nm = out.scenario.name;
    const bool plain = std::all_of(nm.begin(), nm.end(), [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
    });
    if (!plain || nm == "." || nm == "..")
      c.add("name", param_io_detail::nodeText(root["name"]),
            "must be a plain name (letters, digits, '_', '-', '.'): it names the output directory results/NAME");
  }
  if (root["description"]) readLeaf(root["description"], "description", FieldInfo{}, out.scenario.description, problems);
  if (const YAML::Node st = root["start"]) {
    if (!st.IsMap()) {
      c.add("start", param_io_detail::nodeText(st), "must be a map with position and yaw_deg");
    } else {
      checkKeys(st, "start.", {"position", "yaw_deg"}, c);
      readVec(st, "position", "start.", closed(-1e4, 1e4), out.scenario.mission.start_position, c);
      double yaw_deg = out.scenario.mission.start_yaw * kDegPerRad;
      readNumber(st, "yaw_deg", "start.", closed(-360.0, 360.0), yaw_deg, c);
      out.scenario.mission.start_yaw = yaw_deg / kDegPerRad;
    }
  }
  if (const YAML::Node p = root["params"]) {
    if (!p.IsMap() && !p.IsNull()) c.add("params", param_io_detail::nodeText(p), "must be a map of parameter overrides");
    else out.params = p;
  }
  const YAML::Node m = root["mission"];
  if (!m) {
    c.add("mission", kMissing, "required; a non-empty list of segments");
    return;
  }
  if (!m.IsSequence() || m.size() == 0) {
    c.add("mission", param_io_detail::nodeText(m), "must be a non-empty list of segments");
    return;
  }
  if (m.size() > 10000) {
    c.add("mission", std::to_string(m.size()) + " segments", "must have at most 10000 segments");
    return;
  }
  out.scenario.mission.segments.clear();
  for (std::size_t i = 0; i < m.size(); ++i) {
    Segment s;
    parseSegment(m[i], "mission[" + std::to_string(i) + "].", s, c);
    out.scenario.mission.segments.push_back(s);
  }
  out.scenario.faults.clear();
  if (const YAML::Node fl = root["faults"]) {
    const bool cuts = missionCuts(out.scenario.mission);
    if (fl.IsNull()) {
      // `faults:` with nothing under it: none
    } else if (!fl.IsSequence()) {
      c.add("faults", param_io_detail::nodeText(fl), "must be a list of faults (each a map with a 'type')");
    } else if (fl.size() > static_cast<std::size_t>(kMaxFaults)) {
      c.add("faults", std::to_string(fl.size()) + " faults", "must have at most " + std::to_string(kMaxFaults) + " faults");
    } else {
      for (std::size_t i = 0; i < fl.size(); ++i) {
        FaultSpec f;
        parseFault(fl[i], "faults[" + std::to_string(i) + "].", cuts, f, c);
        out.scenario.faults.push_back(f);
      }
    }
  }
  if (problems.size() != before) return;
  // The whole mission too: many long segments (or a circle at a crawl) would run for days of
  // simulated time and fill memory with log rows (a 64-column row every 10 ms).
  const double planned = Mission(out.scenario.mission, PlantParams{}).plannedDuration();
  if (!std::isfinite(planned) || planned > kMaxDuration)
    c.add("mission", formatNumber(planned) + " s planned",
          "the whole mission must be at most " + formatNumber(kMaxDuration) + " s");
}

void loadScenarioFile(const std::string& path, ScenarioFile& out, std::vector<Problem>& problems) {
  const std::size_t before = problems.size();
  const YAML::Node root = readYamlFile(path, problems);
  if (problems.size() != before) return;
  if (!root || root.IsNull()) {
    problems.push_back({"", path, "the scenario file is empty"});
    return;
  }
  try {
    parseScenario(root, path, out, problems);
  } catch (const YAML::Exception& e) {
    problems.push_back({"", path, std::string("malformed scenario: ") + e.what()});
  }
}

}  // namespace amfce
