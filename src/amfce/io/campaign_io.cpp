#include "amfce/io/campaign_io.hpp"

#include <cmath>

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
  auto put = [&s](double x) {
    appendNumber(s, x);
    s += ',';
  };
  auto phase = [&put](const PhaseMetrics& p) {
    put(p.pos_rms_m);
    put(p.pos_max_m);
    put(p.att_rms_deg);
    put(p.att_max_deg);
  };
  for (const RunRow& r : rows) {
    const RunSample& a = r.sample;
    const RunMetrics& m = r.metrics;
    s += std::to_string(r.index);
    s += ',';
    put(a.mass_scale);
    for (int k = 0; k < 3; ++k) put(a.inertia_scale[k]);
    for (int k = 0; k < 3; ++k) put(a.com_shift[k]);
    put(a.branch_diameter);
    put(a.branch_lateral);
    put(a.branch_along);
    put(a.wood_constant_scale);
    put(a.cutting_power_scale);
    put(a.wind_speed);
    put(a.wind_direction);
    put(a.gust_speed);
    put(a.gust_start);
    put(a.gust_duration);
    put(a.position_noise);
    put(a.attitude_noise);
    put(a.rate_noise);
    s += runStatusName(m.status);
    s += r.success ? ",1," : ",0,";
    put(m.sim_time_s);
    phase(m.free_flight);
    phase(m.cutting);
    phase(m.recovery);
    phase(m.overall);
    s += m.cut.completed ? "1," : "0,";
    put(m.cut.t_contact_s);
    put(m.cut.t_release_s);
    put(m.cut.duration_s);
    put(m.cut.max_roll_pitch_dev_deg);
    put(m.cut.max_yaw_dev_deg);
    put(m.cut.max_pos_dev_m);
    put(m.cut.max_rotor_speed_ratio);
    put(m.recovery_time_s);
    put(m.recovery_band_m);
    put(m.saturation_fraction);
    put(m.effort_rms);
    put(m.max_rotor_speed);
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
    s += '\n';
  }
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
