#include "amfce/io/scenario_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "amfce/io/param_io.hpp"

namespace amfce {
namespace {

using param_io_detail::readLeaf;

constexpr double kMaxDuration = 1e5;  // s, longest segment and longest whole mission (a day and more is a typo)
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

bool segmentType(const std::string& s, SegmentType& t) {
  for (SegmentType x : {SegmentType::Takeoff, SegmentType::Hold, SegmentType::Goto, SegmentType::Step,
                        SegmentType::Circle, SegmentType::Saw, SegmentType::Cut, SegmentType::Land}) {
    if (s == segmentTypeName(x)) { t = x; return true; }
  }
  return false;
}

void parseSegment(const YAML::Node& n, const std::string& prefix, Segment& s, Ctx& c) {
  if (!n.IsMap()) {
    c.add(prefix.substr(0, prefix.size() - 1), param_io_detail::nodeText(n),
          "each mission entry must be a map with a 'type'");
    return;
  }
  const YAML::Node tn = n["type"];
  if (!tn) {
    c.add(prefix + "type", kMissing, "required; one of: takeoff, hold, goto, step, circle, saw, cut, land");
    return;
  }
  if (!tn.IsScalar()) {
    c.add(prefix + "type", param_io_detail::nodeText(tn),
          "expected a segment type name: takeoff, hold, goto, step, circle, saw, cut, land");
    return;
  }
  const std::vector<std::string> types{"takeoff", "hold", "goto", "step", "circle", "saw", "cut", "land"};
  if (!segmentType(tn.Scalar(), s.type)) {
    const std::string near = closest(tn.Scalar(), types);
    c.add(prefix + "type", tn.Scalar(),
          near.empty() ? "must be one of: " + joined(types) : "unknown segment type; did you mean '" + near + "'?");
    return;
  }
  const Bound dur = closed(0.0, kMaxDuration), pos_dur{0.0, kMaxDuration, true, false};
  double yaw_deg = s.yaw * kDegPerRad;
  switch (s.type) {
    case SegmentType::Takeoff:
      checkKeys(n, prefix, {"type", "altitude", "duration"}, c);
      readNumber(n, "altitude", prefix, open(0.0, 1000.0), s.altitude, c);
      readNumber(n, "duration", prefix, pos_dur, s.duration, c);
      break;
    case SegmentType::Hold:
      checkKeys(n, prefix, {"type", "duration"}, c);
      readNumber(n, "duration", prefix, dur, s.duration, c);
      break;
    case SegmentType::Land:
      checkKeys(n, prefix, {"type", "duration"}, c);
      readNumber(n, "duration", prefix, pos_dur, s.duration, c);
      break;
    case SegmentType::Goto:
      checkKeys(n, prefix, {"type", "position", "yaw_deg", "duration"}, c);
      if (!n["position"]) c.add(prefix + "position", kMissing, "required; a goto needs [x, y, z] in m (NED)");
      readVec(n, "position", prefix, closed(-1e4, 1e4), s.position, c);
      readNumber(n, "yaw_deg", prefix, closed(-360.0, 360.0), yaw_deg, c);
      readNumber(n, "duration", prefix, pos_dur, s.duration, c);
      s.yaw = yaw_deg / kDegPerRad;
      break;
    case SegmentType::Step:
      yaw_deg = 0.0;
      checkKeys(n, prefix, {"type", "offset", "yaw_deg", "duration"}, c);
      readVec(n, "offset", prefix, closed(-100.0, 100.0), s.offset, c);
      readNumber(n, "yaw_deg", prefix, closed(-180.0, 180.0), yaw_deg, c);
      readNumber(n, "duration", prefix, dur, s.duration, c);
      s.yaw = yaw_deg / kDegPerRad;
      break;
    case SegmentType::Circle:
      checkKeys(n, prefix, {"type", "center", "radius", "speed", "laps", "ramp"}, c);
      readVec(n, "center", prefix, closed(-1e4, 1e4), s.center, c);
      readNumber(n, "radius", prefix, open(0.0, 1000.0), s.radius, c);
      readNumber(n, "speed", prefix, open(0.0, 20.0), s.speed, c);
      readNumber(n, "laps", prefix, open(0.0, 100.0), s.laps, c);
      readNumber(n, "ramp", prefix, open(0.0, 600.0), s.ramp, c);
      s.duration = 0.0;  // not used: the circle's length follows from laps, radius, speed and ramp
      break;
    case SegmentType::Saw: {
      checkKeys(n, prefix, {"type", "on"}, c);
      const YAML::Node on = n["on"];
      if (!on) c.add(prefix + "on", kMissing, "required; true or false");
      else readLeaf(on, prefix + "on", FieldInfo{}, s.saw_on, c.problems);
      s.duration = 0.0;
      break;
    }
    case SegmentType::Cut:
      checkKeys(n, prefix, {"type", "approach_duration", "feed_factor", "timeout", "stop_duration", "ramp"}, c);
      readNumber(n, "approach_duration", prefix, open(0.0, 600.0), s.approach_duration, c);
      readNumber(n, "feed_factor", prefix, closed(0.1, 2.0), s.feed_factor, c);
      readNumber(n, "timeout", prefix, open(0.0, 3600.0), s.timeout, c);
      readNumber(n, "stop_duration", prefix, open(0.0, 60.0), s.stop_duration, c);
      readNumber(n, "ramp", prefix, open(0.0, 60.0), s.ramp, c);
      s.duration = 0.0;  // not used: the cut ends on the release event (or its timeout)
      break;
  }
}

}  // namespace

void parseScenario(const YAML::Node& root, const std::string& source, ScenarioFile& out, std::vector<Problem>& problems) {
  Ctx c{problems};
  const std::size_t before = problems.size();
  if (!root.IsMap()) {
    c.add("", source, "a scenario file must be a map with 'mission' (and optionally name, description, start, params)");
    return;
  }
  checkKeys(root, "", {"name", "description", "start", "params", "mission"}, c);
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
