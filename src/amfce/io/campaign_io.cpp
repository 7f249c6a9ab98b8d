#include "amfce/io/campaign_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cerrno>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "amfce/core/reflect.hpp"
#include "amfce/core/text.hpp"
#include "amfce/io/param_io.hpp"

namespace amfce {
namespace {

/// The ranges as a JSON object (one line per field).
class JsonFields {
 public:
  explicit JsonFields(std::string& out) : out_(out) {}
  void field(const char* name, double& v, const FieldInfo& = {}) { put(name, jsonNumber(v)); }
  void field(const char* name, Vec3& v, const FieldInfo& = {}) {
    std::string t(1, '[');
    t += jsonNumber(v.x());
    t += ", ";
    t += jsonNumber(v.y());
    t += ", ";
    t += jsonNumber(v.z());
    t += ']';
    put(name, t);
  }

 private:
  void put(const char* name, const std::string& value) {
    out_ += first_ ? "\n" : ",\n";
    first_ = false;
    out_ += "    " + jsonString(name) + ": " + value;
  }
  std::string& out_;
  bool first_ = true;
};

std::string percentilesJson(const Percentiles& p) {
  return "{\"n\": " + std::to_string(p.n) + ", \"p5\": " + jsonNumber(p.p5) + ", \"p50\": " + jsonNumber(p.p50) +
         ", \"p95\": " + jsonNumber(p.p95) + ", \"max\": " + jsonNumber(p.max) + "}";
}

// The plain numbers of a runs.csv row, in its column order, for the writer and the reader alike
// (templates over const and mutable rows): the sampled quantities after the index; a phase's four
// errors; the cut's and the run's figures between cut_through and control_steps.
template <class Sample>
auto sampleFields(Sample& a) {
  return std::array{&a.mass_scale,          &a.inertia_scale[0], &a.inertia_scale[1], &a.inertia_scale[2],
                    &a.com_shift[0],        &a.com_shift[1],     &a.com_shift[2],     &a.branch_diameter,
                    &a.branch_lateral,      &a.branch_along,     &a.wood_constant_scale, &a.cutting_power_scale,
                    &a.wind_speed,          &a.wind_direction,   &a.gust_speed,       &a.gust_start,
                    &a.gust_duration,       &a.position_noise,   &a.attitude_noise,   &a.rate_noise};
}
template <class Phase>
auto phaseFields(Phase& p) {
  return std::array{&p.pos_rms_m, &p.pos_max_m, &p.att_rms_deg, &p.att_max_deg};
}
template <class Metrics>
auto cutFields(Metrics& m) {
  return std::array{&m.cut.t_contact_s,         &m.cut.t_release_s,       &m.cut.duration_s,
                    &m.cut.max_roll_pitch_dev_deg, &m.cut.max_yaw_dev_deg, &m.cut.max_pos_dev_m,
                    &m.cut.max_rotor_speed_ratio, &m.recovery_time_s,    &m.recovery_band_m,
                    &m.saturation_fraction,     &m.effort_rms,            &m.max_rotor_speed};
}

void appendRunsCsvRow(std::string& s, const RunRow& r) {
  auto put = [&s](double x) {
    appendNumber(s, x);
    s += ',';
  };
  auto phase = [&put](const PhaseMetrics& p) {
    for (const double* x : phaseFields(p)) put(*x);
  };
  const RunMetrics& m = r.metrics;
  s += std::to_string(r.index);
  s += ',';
  for (const double* x : sampleFields(r.sample)) put(*x);
  s += runStatusName(m.status);
  s += r.success ? ",1," : ",0,";
  put(m.sim_time_s);
  phase(m.free_flight);
  phase(m.cutting);
  phase(m.recovery);
  phase(m.overall);
  s += m.cut.completed ? "1," : "0,";
  for (const double* x : cutFields(m)) put(*x);
  s += std::to_string(m.control_steps);
  s += ',';
  // Delays: empty when the event did not happen.
  if (m.detection.contact_delay_s >= 0.0) appendNumber(s, m.detection.contact_delay_s);
  s += ',';
  if (m.detection.release_delay_s >= 0.0) appendNumber(s, m.detection.release_delay_s);
  s += ',';
  s += std::to_string(m.detection.false_contacts);
  s += ',';
  s += std::to_string(m.detection.false_releases);
  s += ',';
  s += csvText(m.reason);
}

}  // namespace

std::string runsCsv(const std::vector<RunRow>& rows) {
  static const char* const header =
      "index,mass_scale,inertia_scale_x,inertia_scale_y,inertia_scale_z,com_shift_x,com_shift_y,com_shift_z,"
      "branch_diameter_delta,branch_lateral,branch_along,wood_constant_scale,cutting_power_scale,wind_speed,"
      "wind_direction,gust_speed,gust_start,gust_duration,position_noise,attitude_noise,rate_noise,"
      "status,success,sim_time_s,"
      "ff_pos_rms_m,ff_pos_max_m,ff_att_rms_deg,ff_att_max_deg,"
      "cut_pos_rms_m,cut_pos_max_m,cut_att_rms_deg,cut_att_max_deg,"
      "rec_pos_rms_m,rec_pos_max_m,rec_att_rms_deg,rec_att_max_deg,"
      "all_pos_rms_m,all_pos_max_m,all_att_rms_deg,all_att_max_deg,"
      "cut_through,t_contact_s,t_release_s,cut_duration_s,cut_roll_pitch_dev_deg,cut_yaw_dev_deg,cut_pos_dev_m,cut_rotor_speed_ratio,"
      "recovery_time_s,recovery_band_m,saturation_fraction,effort_rms,max_rotor_speed,control_steps,"
      "contact_delay_s,release_delay_s,false_contacts,false_releases,reason\n";
  std::string s = header;
  s.reserve(s.size() + rows.size() * 640);
  for (const RunRow& r : rows) {
    appendRunsCsvRow(s, r);
    s += '\n';
  }
  return s;
}

std::string runsCsvRow(const RunRow& row) {
  std::string s;
  appendRunsCsvRow(s, row);
  return s;
}

std::string summaryJson(const MonteCarloResult& r, const MonteCarloRanges& ranges, const std::string& preset,
                        const Provenance& made_by) {
  const MonteCarloSummary& S = r.summary;
  std::string s = "{\n";
  s += "  \"amfce\": " + provenanceJson(made_by) + ",\n";
  s += "  \"scenario\": " + jsonString(r.scenario) + ",\n";
  s += "  \"controller\": " + jsonString(r.controller) + ",\n";
  s += "  \"preset\": " + jsonString(preset) + ",\n";
  s += "  \"seed\": " + std::to_string(r.seed) + ",\n";
  s += "  \"runs_requested\": " + std::to_string(S.requested) + ",\n";
  s += "  \"runs_finished\": " + std::to_string(S.finished) + ",\n";
  s += "  \"interrupted\": " + std::string(S.interrupted ? "true" : "false") + ",\n";
  s += "  \"threads\": " + std::to_string(r.threads) + ",\n";
  s += "  \"wall_time_s\": " + jsonNumber(r.wall_time_s) + ",\n";
  s += "  \"mission_cuts\": " + std::string(S.cuts ? "true" : "false") + ",\n";
  s += "  \"success_definition\": " +
       jsonString(S.cuts ? "status completed and branch cut through" : "status completed") + ",\n";
  s += "  \"succeeded\": " + std::to_string(S.succeeded) + ",\n";
  s += "  \"success_rate\": " + jsonNumber(S.success_rate) + ",\n";
  s += "  \"status\": {\"completed\": " + std::to_string(S.completed) + ", \"crashed\": " + std::to_string(S.crashed) +
       ", \"diverged\": " + std::to_string(S.diverged) + ", \"failed\": " + std::to_string(S.failed) + "},\n";
  s += "  \"cut_through\": " + std::to_string(S.cut_through) + ",\n";
  s += "  \"percentiles\": {\n";
  s += "    \"free_flight_pos_rms_m\": " + percentilesJson(S.free_flight_pos_rms_m) + ",\n";
  s += "    \"cutting_roll_pitch_dev_deg\": " + percentilesJson(S.cutting_roll_pitch_dev_deg) + ",\n";
  s += "    \"recovery_time_s\": " + percentilesJson(S.recovery_time_s) + ",\n";
  s += "    \"cut_duration_s\": " + percentilesJson(S.cut_duration_s) + ",\n";
  s += "    \"cut_rotor_speed_ratio\": " + percentilesJson(S.cut_rotor_speed_ratio) + ",\n";
  s += "    \"contact_delay_s\": " + percentilesJson(S.contact_delay_s) + ",\n";
  s += "    \"release_delay_s\": " + percentilesJson(S.release_delay_s) + "\n";
  s += "  },\n";
  s += "  \"detection\": {\"runs_with_contact\": " + std::to_string(S.runs_with_contact) +
       ", \"contact_within_50ms\": " + std::to_string(S.contact_within_50ms) +
       ", \"runs_cut_through\": " + std::to_string(S.runs_released) +
       ", \"release_within_100ms\": " + std::to_string(S.release_within_100ms) +
       ", \"false_contacts\": " + std::to_string(S.false_contacts) +
       ", \"false_releases\": " + std::to_string(S.false_releases) + "},\n";
  s += "  \"ranges\": {";
  MonteCarloRanges copy = ranges;
  JsonFields jf(s);
  copy.visit(jf);
  s += "\n  }\n";
  s += "}\n";
  return s;
}

std::vector<std::string> resolveRanges(const std::vector<std::string>& files, const std::vector<std::string>& sets,
                                       MonteCarloRanges& ranges) {
  std::vector<std::string> errors;
  std::vector<Problem> problems;
  ranges = MonteCarloRanges{};
  for (const std::string& f : files) {
    problems.clear();
    loadYamlFile(f, ranges, problems);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, "--ranges " + f));
  }
  for (const std::string& s : sets) {
    problems.clear();
    applySet(s, ranges, problems);
    for (const Problem& p : problems) errors.push_back(formatProblem(p, "--range"));
  }
  if (!errors.empty()) return errors;
  problems.clear();
  validate(ranges, problems);
  for (const Problem& p : problems) errors.push_back(formatProblem(p, "--range"));
  return errors;
}

}  // namespace amfce

namespace amfce {

std::string digest64(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string withoutVersionLine(const std::string& text) {
  if (text.empty() || text[0] != '#') return text;
  const std::size_t nl = text.find('\n');
  return nl == std::string::npos ? std::string() : text.substr(nl + 1);
}

namespace {

/// The fields of one runs.csv line (a quoted last field, the reason, unquoted).
bool splitCsv(const std::string& line, std::vector<std::string>& f) {
  f.clear();
  std::size_t i = 0;
  for (;;) {
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      for (;;) {
        if (i >= line.size()) return false;
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      f.push_back(field);
      if (i == line.size()) return true;
      if (line[i] != ',') return false;
      ++i;
      continue;
    }
    const std::size_t c = line.find(',', i);
    f.push_back(line.substr(i, c == std::string::npos ? std::string::npos : c - i));
    if (c == std::string::npos) return true;
    i = c + 1;
  }
}

bool toDouble(const std::string& t, double& x) {
  if (t == "nan") return x = std::nan(""), true;
  if (t == "inf") return x = HUGE_VAL, true;
  if (t == "-inf") return x = -HUGE_VAL, true;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
}

template <class I>
bool toInt(const std::string& t, I& x) {
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
}

constexpr int kRecordCounts = 8;  // phase samples x4, contacts, true contacts, missed contact, recovered

}  // namespace

std::string runRecordLine(const RunRow& row) {
  const RunMetrics& m = row.metrics;
  std::string rest = std::to_string(m.overall.samples) + ' ' + std::to_string(m.free_flight.samples) + ' ' +
                     std::to_string(m.cutting.samples) + ' ' + std::to_string(m.recovery.samples) + ' ' +
                     std::to_string(m.detection.contacts) + ' ' + std::to_string(m.detection.true_contacts) + ' ' +
                     (m.detection.missed_contact ? "1 " : "0 ") + (m.recovered ? "1 " : "0 ") + runsCsvRow(row);
  return digest64(rest) + ' ' + rest + '\n';
}

std::string parseRunRecord(const std::string& line, RunRow& row) {
  if (line.size() < 18 || line[16] != ' ') return "no checksum";
  const std::string rest = line.substr(17);
  if (digest64(rest) != line.substr(0, 16)) return "checksum mismatch";
  std::size_t at = 0;
  long counts[kRecordCounts];
  for (long& c : counts) {
    const std::size_t sp = rest.find(' ', at);
    if (sp == std::string::npos || !toInt(rest.substr(at, sp - at), c)) return "bad counts";
    at = sp + 1;
  }
  const std::string csv = rest.substr(at);
  std::vector<std::string> f;
  if (!splitCsv(csv, f) || f.size() != 59) return "not a runs.csv row (" + std::to_string(f.size()) + " fields)";
  RunRow r;
  RunSample& a = r.sample;
  RunMetrics& m = r.metrics;
  std::size_t k = 0;
  bool ok = toInt(f[k++], r.index);
  auto num = [&](double& x) { ok = ok && toDouble(f[k++], x); };
  auto phase = [&](PhaseMetrics& p) {
    for (double* x : phaseFields(p)) num(*x);
  };
  for (double* x : sampleFields(a)) num(*x);
  const std::string& st = f[k++];
  bool known = false;
  for (RunStatus s : {RunStatus::Completed, RunStatus::Crashed, RunStatus::Diverged, RunStatus::Failed})
    if (st == runStatusName(s)) m.status = s, known = true;
  ok = ok && known && (f[k] == "0" || f[k] == "1");
  r.success = f[k++] == "1";
  num(m.sim_time_s);
  phase(m.free_flight);
  phase(m.cutting);
  phase(m.recovery);
  phase(m.overall);
  ok = ok && (f[k] == "0" || f[k] == "1");
  m.cut.completed = f[k++] == "1";
  for (double* x : cutFields(m)) num(*x);
  ok = ok && toInt(f[k++], m.control_steps);
  if (f[k].empty()) ++k; else num(m.detection.contact_delay_s);
  if (f[k].empty()) ++k; else num(m.detection.release_delay_s);
  ok = ok && toInt(f[k++], m.detection.false_contacts);
  ok = ok && toInt(f[k++], m.detection.false_releases);
  m.reason = f[k++];
  if (!ok) return "a field of the runs.csv row does not parse";
  m.overall.samples = counts[0];
  m.free_flight.samples = counts[1];
  m.cutting.samples = counts[2];
  m.recovery.samples = counts[3];
  m.detection.contacts = static_cast<int>(counts[4]);
  m.detection.true_contacts = static_cast<int>(counts[5]);
  m.detection.missed_contact = counts[6] != 0;
  m.recovered = counts[7] != 0;
  if (runsCsvRow(r) != csv) return "its runs.csv row does not read back to the same text";
  row = std::move(r);
  return "";
}

RunRecords parseRunRecords(const std::string& text) {
  RunRecords out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    RunRow row;
    if (nl == std::string::npos || !parseRunRecord(text.substr(at, nl - at), row).empty()) break;
    out.rows.push_back(std::move(row));
    at = nl + 1;
  }
  out.valid_bytes = at;
  for (std::size_t i = at; i < text.size(); i = text.find('\n', i) == std::string::npos ? text.size() : text.find('\n', i) + 1)
    ++out.dropped_lines;
  return out;
}

std::string campaignYaml(const CampaignInfo& c) {
  std::string s = "# amfce campaign: what makes directories parts of one campaign (the first block) and which part\n";
  s += "scenario: " + jsonString(c.scenario) + "\n";
  s += "scenario_source: " + jsonString(c.scenario_source) + "\n";
  s += "controller: " + jsonString(c.controller) + "\n";
  s += "preset: " + jsonString(c.preset) + "\n";
  s += "engine: " + jsonString(c.engine) + "\n";
  s += "seed: " + std::to_string(c.seed) + "\n";
  s += "runs: " + std::to_string(c.runs) + "\n";
  s += "shards: " + std::to_string(c.shards) + "\n";
  s += "mission_cuts: " + std::string(c.mission_cuts ? "true" : "false") + "\n";
  s += "version: " + jsonString(c.made_by.version) + "\n";
  s += "commit: " + jsonString(c.made_by.commit) + "\n";
  s += "build_type: " + jsonString(c.made_by.build_type) + "\n";
  s += "config_digest: " + jsonString(c.config_digest) + "\n";
  s += "ranges_digest: " + jsonString(c.ranges_digest) + "\n";
  s += "# this part\n";
  s += "shard: " + std::to_string(c.shard) + "\n";
  s += "# informational\n";
  s += "threads: " + std::to_string(c.threads) + "\n";
  s += "wall_time_s: " + jsonNumber(c.wall_time_s) + "\n";
  s += "host: " + jsonString(c.host) + "\n";
  s += "merged_shards: " + std::to_string(c.merged_shards) + "\n";
  return s;
}

namespace {

/// Parses `text` into the map `n`: "" or why not (not YAML, or not a map of keys).
std::string loadYamlMap(const std::string& text, YAML::Node& n) {
  try {
    n = YAML::Load(text);
  } catch (const std::exception& e) {
    return std::string("not YAML: ") + e.what();
  }
  return n.IsMap() ? "" : "not a map of keys";
}

}  // namespace

std::string parseCampaignYaml(const std::string& text, CampaignInfo& c) {
  YAML::Node n;
  if (std::string error = loadYamlMap(text, n); !error.empty()) return error;
  std::string missing;
  auto get = [&](const char* key, auto& v) {
    if (!missing.empty()) return;
    const YAML::Node x = n[key];
    if (!x || !x.IsScalar()) {
      missing = key;
      return;
    }
    try {
      v = x.as<std::remove_reference_t<decltype(v)>>();
    } catch (const std::exception&) {
      missing = key;
    }
  };
  CampaignInfo r;
  get("scenario", r.scenario);
  get("scenario_source", r.scenario_source);
  get("controller", r.controller);
  get("preset", r.preset);
  get("engine", r.engine);
  get("seed", r.seed);
  get("runs", r.runs);
  get("shards", r.shards);
  get("mission_cuts", r.mission_cuts);
  get("version", r.made_by.version);
  get("commit", r.made_by.commit);
  get("build_type", r.made_by.build_type);
  get("config_digest", r.config_digest);
  get("ranges_digest", r.ranges_digest);
  get("shard", r.shard);
  get("threads", r.threads);
  get("wall_time_s", r.wall_time_s);
  get("host", r.host);
  get("merged_shards", r.merged_shards);
  if (!missing.empty()) return "key '" + missing + "' is missing or not a value of its kind";
  if (r.runs < 1 || r.shards < 1 || r.shard < 0 || r.shard >= r.shards)
    return "key 'shard' = " + std::to_string(r.shard) + "/" + std::to_string(r.shards) + " of " +
           std::to_string(r.runs) + " runs: must be 0 <= shard < shards and runs >= 1";
  c = r;
  return "";
}

std::string campaignDifference(const CampaignInfo& a, const CampaignInfo& b) {
  auto str = [](const char* k, const std::string& x, const std::string& y) {
    return x == y ? std::string() : std::string(k) + " " + jsonString(x) + " vs " + jsonString(y);
  };
  auto num = [](const char* k, long long x, long long y) {
    return x == y ? std::string() : std::string(k) + " " + std::to_string(x) + " vs " + std::to_string(y);
  };
  for (const std::string& d :
       {str("scenario", a.scenario, b.scenario), str("scenario_source", a.scenario_source, b.scenario_source),
        str("controller", a.controller, b.controller), str("preset", a.preset, b.preset),
        str("engine", a.engine, b.engine),
        a.seed == b.seed ? std::string() : "seed " + std::to_string(a.seed) + " vs " + std::to_string(b.seed),
        num("runs", a.runs, b.runs), num("shards", a.shards, b.shards),
        num("mission_cuts", a.mission_cuts, b.mission_cuts), str("version", a.made_by.version, b.made_by.version),
        str("commit", a.made_by.commit, b.made_by.commit), str("build_type", a.made_by.build_type, b.made_by.build_type),
        str("config.yaml (parameters)", a.config_digest, b.config_digest),
        str("ranges.yaml (sampling ranges)", a.ranges_digest, b.ranges_digest)})
    if (!d.empty()) return d;
  return "";
}

namespace {
std::string gridText(const std::vector<std::string>& grid) {
  std::string t = "[";
  for (std::size_t k = 0; k < grid.size(); ++k) t += (k ? ", " : "") + jsonString(grid[k]);
  return t + "]";
}
}  // namespace

std::string sweepYaml(const SweepInfo& s) {
  std::string t = "# amfce sweep: what makes directories shards of one sweep (the first block) and which shard\n";
  t += "grid: " + gridText(s.grid) + "\n";
  t += "points: " + std::to_string(s.points) + "\n";
  t += "runs: " + std::to_string(s.runs) + "\n";
  t += "shards: " + std::to_string(s.shards) + "\n";
  t += "# this part\n";
  t += "shard: " + std::to_string(s.shard) + "\n";
  t += "# informational\n";
  t += "merged_shards: " + std::to_string(s.merged_shards) + "\n";
  return t;
}

std::string parseSweepYaml(const std::string& text, SweepInfo& s) {
  YAML::Node n;
  if (std::string error = loadYamlMap(text, n); !error.empty()) return error;
  SweepInfo r;
  try {
    const YAML::Node g = n["grid"];
    if (!g || !g.IsSequence() || g.size() == 0) return "key 'grid' is missing or not a list of KEY=V1,V2,...";
    for (const YAML::Node& a : g) r.grid.push_back(a.as<std::string>());
  } catch (const std::exception&) {
    return "key 'grid' is missing or not a list of KEY=V1,V2,...";
  }
  for (const auto& [key, v] : {std::pair<const char*, long*>{"points", &r.points}, {"runs", &r.runs}, {"shards", &r.shards},
                               {"shard", &r.shard}, {"merged_shards", &r.merged_shards}}) {
    const YAML::Node x = n[key];
    try {
      if (!x || !x.IsScalar()) throw std::runtime_error(key);
      *v = x.as<long>();
    } catch (const std::exception&) {
      return std::string("key '") + key + "' is missing or not a whole number";
    }
  }
  if (r.points < 1 || r.runs < 1 || r.shards < 1 || r.shard < 0 || r.shard >= r.shards)
    return "key 'shard' = " + std::to_string(r.shard) + "/" + std::to_string(r.shards) + " of " + std::to_string(r.points) +
           " points of " + std::to_string(r.runs) + " runs: must be 0 <= shard < shards, points >= 1 and runs >= 1";
  s = r;
  return "";
}

std::string sweepDifference(const SweepInfo& a, const SweepInfo& b) {
  if (a.grid != b.grid) return "grid " + gridText(a.grid) + " vs " + gridText(b.grid);
  auto num = [](const char* k, long x, long y) {
    return x == y ? std::string() : std::string(k) + " " + std::to_string(x) + " vs " + std::to_string(y);
  };
  for (const std::string& d : {num("points", a.points, b.points), num("runs", a.runs, b.runs), num("shards", a.shards, b.shards)})
    if (!d.empty()) return d;
  return "";
}

RecordAppender::~RecordAppender() { close(); }

void RecordAppender::close() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
  fd_ = -1;
}

std::string RecordAppender::open(const std::string& path, std::size_t keep_bytes) {
  close();
  path_ = path;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot open " + path + ": " + std::strerror(errno);
  struct stat st {};
  if (::fstat(fd, &st) == 0 && static_cast<std::size_t>(st.st_size) > keep_bytes &&
      ::ftruncate(fd, static_cast<off_t>(keep_bytes)) != 0) {
    const int err = errno;
    ::close(fd);
    return "cannot cut back " + path + ": " + std::strerror(err);
  }
  fd_ = fd;
  return "";
}

std::string RecordAppender::append(const std::string& line) {
  if (fd_ < 0) return "cannot write " + path_ + ": not open";
  const char* p = line.data();
  std::size_t n = line.size();
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return "cannot write " + path_ + ": " + std::strerror(errno);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  // Synced at most once a second: a kill loses nothing written (the kernel has it), a lost node
  // at most the last second's runs, and a campaign of short missions is not bound by the disk.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_sync_ >= std::chrono::seconds(1)) {
    last_sync_ = now;
    if (::fdatasync(fd_) != 0) return "cannot write " + path_ + ": " + std::strerror(errno);
  }
  return "";
}

}  // namespace amfce
