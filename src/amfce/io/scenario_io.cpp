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
      checkKeys(n, prefix,
                {"type", "approach", "approach_duration", "standoff", "creep_speed", "search_distance", "retries", "sweep_step",
                 "backoff_distance", "feed_factor", "timeout", "stop_duration", "ramp"},
                c);
      readNumber(n, "approach_duration", prefix, open(0.0, 600.0), s.approach_duration, c);
      readNumber(n, "standoff", prefix, closed(0.0, 2.0), s.standoff, c);
      if (const YAML::Node a = n["approach"]) {
        const std::string v = a.IsScalar() ? a.Scalar() : param_io_detail::nodeText(a);
        if (v == "aim") s.approach = ApproachKind::Aim;
        else if (v == "creep") s.approach = ApproachKind::Creep;
        else c.add(prefix + "approach", v, "must be one of: aim, creep");
      }
      readNumber(n, "creep_speed", prefix, closed(0.001, 1.0), s.creep_speed, c);
      readNumber(n, "search_distance", prefix, closed(0.01, 5.0), s.search_distance, c);
      if (n["retries"]) readLeaf(n["retries"], prefix + "retries", FieldInfo{closed(0.0, 20.0), "", ""}, s.retries, c.problems);
      readNumber(n, "backoff_distance", prefix, closed(0.0, 2.0), s.backoff_distance, c);
      readNumber(n, "sweep_step", prefix, closed(0.0, 1.0), s.sweep_step, c);
      readNumber(n, "feed_factor", prefix, closed(0.1, 2.0), s.feed_factor, c);
      readNumber(n, "timeout", prefix, open(0.0, 3600.0), s.timeout, c);
      readNumber(n, "stop_duration", prefix, open(0.0, 60.0), s.stop_duration, c);
      readNumber(n, "ramp", prefix, open(0.0, 60.0), s.ramp, c);
      s.duration = 0.0;  // not used: the cut ends on the release event (or its timeout)
      break;
  }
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
  if (!tn.IsScalar() || !faultTypeFromName(tn.Scalar(), f.type)) {
    const std::string v = tn.IsScalar() ? tn.Scalar() : param_io_detail::nodeText(tn);
    const std::string near = tn.IsScalar() ? closest(v, types) : std::string();
    c.add(prefix + "type", v,
          near.empty() ? "must be one of: " + joined(types) : "unknown fault type; did you mean '" + near + "'?");
    return;
  }
  std::vector<std::string> keys{"type", "at", "after_contact"};
  auto allow = [&keys](std::initializer_list<const char*> more) {
    for (const char* k : more) keys.push_back(k);
  };
  const Bound dur = closed(0.0, kMaxDuration), short_dur{0.0, 60.0, true, false};
  switch (f.type) {
    case FaultType::RotorLoss: allow({"rotor", "loss", "duration"}); break;
    case FaultType::RotorStuck: allow({"rotor", "duration"}); break;
    case FaultType::SawJam: allow({"scale", "duration"}); break;
    case FaultType::BranchBreak: break;
    case FaultType::ContactLoss: allow({"duration"}); break;
    case FaultType::Gust: allow({"speed", "direction_deg", "duration"}); break;
    case FaultType::SensorNoise: allow({"position", "attitude_deg", "rate", "seed", "duration"}); break;
    case FaultType::SensorBias: allow({"position", "attitude_deg", "rate", "duration"}); break;
    case FaultType::EstimateDelay: allow({"delay", "duration"}); break;
    case FaultType::DroppedStep: allow({"steps"}); break;
  }
  checkKeys(n, prefix, keys, c);
  // Trigger.
  const YAML::Node at = n["at"], ac = n["after_contact"];
  if (!at && !ac) {
    c.add(prefix + "at", kMissing, "required: the start, as at (s from t = 0) or after_contact (s after the first contact)");
  } else if (at && ac) {
    c.add(prefix + "after_contact", param_io_detail::nodeText(ac),
          "give either at or after_contact, not both (at = " + param_io_detail::nodeText(at) + ")");
  } else if (at) {
    readNumber(n, "at", prefix, dur, f.start, c);
  } else {
    f.after_contact = true;
    readNumber(n, "after_contact", prefix, closed(0.0, 3600.0), f.start, c);
    if (!mission_cuts)
      c.add(prefix + "after_contact", param_io_detail::nodeText(ac),
            "needs a cut segment in the mission (the trigger counts from the saw's first contact)");
  }
  if (faultActsOnCut(f.type) && !mission_cuts)
    c.add(prefix + "type", tn.Scalar(), "acts on the cut: needs a cut segment in the mission");
  // Severity.
  auto readRotor = [&] {
    if (!n["rotor"]) {
      c.add(prefix + "rotor", kMissing, "required; 1..4 main rotors, 5..6 front ducts");
      return;
    }
    readLeaf(n["rotor"], prefix + "rotor", FieldInfo{closed(1.0, 6.0), "", ""}, f.rotor, c.problems);
  };
  double deg = 0.0;
  Vec3 vdeg = Vec3::Zero();
  switch (f.type) {
    case FaultType::RotorLoss:
      readRotor();
      if (!n["loss"]) c.add(prefix + "loss", kMissing, "required; share of thrust and drag torque lost, in (0, 1]");
      readNumber(n, "loss", prefix, {0.0, 1.0, true, false}, f.loss, c);
      readNumber(n, "duration", prefix, dur, f.duration, c);
      break;
    case FaultType::RotorStuck:
      readRotor();
      readNumber(n, "duration", prefix, dur, f.duration, c);
      break;
    case FaultType::SawJam:
      f.duration = 0.2;
      readNumber(n, "scale", prefix, {0.0, 1000.0, false, false}, f.scale, c);
      readNumber(n, "duration", prefix, short_dur, f.duration, c);
      break;
    case FaultType::BranchBreak: break;
    case FaultType::ContactLoss:
      f.duration = 0.5;
      readNumber(n, "duration", prefix, short_dur, f.duration, c);
      break;
    case FaultType::Gust:
      f.duration = 1.0;
      deg = f.direction * kDegPerRad;
      readNumber(n, "speed", prefix, {0.0, 30.0, true, false}, f.speed, c);
      readNumber(n, "direction_deg", prefix, closed(-360.0, 360.0), deg, c);
      readNumber(n, "duration", prefix, short_dur, f.duration, c);
      f.direction = deg / kDegPerRad;
      break;
    case FaultType::SensorNoise: {
      deg = 0.0;
      int seed = 1;
      readNumber(n, "position", prefix, closed(0.0, 1.0), f.noise_position, c);
      readNumber(n, "attitude_deg", prefix, closed(0.0, 10.0), deg, c);
      readNumber(n, "rate", prefix, closed(0.0, 10.0), f.noise_rate, c);
      if (n["seed"]) readLeaf(n["seed"], prefix + "seed", FieldInfo{closed(0.0, 2147483647.0), "", ""}, seed, c.problems);
      readNumber(n, "duration", prefix, dur, f.duration, c);
      f.noise_attitude = deg / kDegPerRad;
      f.seed = static_cast<std::uint64_t>(seed);
      break;
    }
    case FaultType::SensorBias:
      readVec(n, "position", prefix, closed(-10.0, 10.0), f.bias_position, c);
      readVec(n, "attitude_deg", prefix, closed(-30.0, 30.0), vdeg, c);
      readVec(n, "rate", prefix, closed(-10.0, 10.0), f.bias_rate, c);
      readNumber(n, "duration", prefix, dur, f.duration, c);
      f.bias_attitude = vdeg / kDegPerRad;
      break;
    case FaultType::EstimateDelay:
      if (!n["delay"]) c.add(prefix + "delay", kMissing, "required; the estimate's lag in s, in (0, 0.5]");
      readNumber(n, "delay", prefix, {0.0, kMaxEstimateDelay, true, false}, f.delay, c);
      readNumber(n, "duration", prefix, dur, f.duration, c);
      break;
    case FaultType::DroppedStep:
      if (n["steps"]) readLeaf(n["steps"], prefix + "steps", FieldInfo{closed(1.0, 100000.0), "", ""}, f.steps, c.problems);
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
    bool cuts = false;
    for (const Segment& sg : out.scenario.mission.segments) cuts = cuts || sg.type == SegmentType::Cut;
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
