#include "amfce/viz/replay.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "amfce/core/text.hpp"
#include "amfce/model/airframe.hpp"
#include "amfce/mujoco/mjcf.hpp"
#include "amfce/sim/log_columns.hpp"

namespace amfce::viz {
namespace {

/// A log parsed into columns (column-major), kept to at most max_rate rows per second.
struct Columns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;  // values[c][row]
};

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i)
    if (i == line.size() || line[i] == ',') {
      out.push_back(line.substr(start, i - start));
      start = i + 1;
    }
  return out;
}

bool parseNumber(std::string_view f, double& x) {
  if (f == "nan" || f == "-nan") {
    x = std::nan("");
    return true;
  }
  if (f == "inf" || f == "-inf") {
    x = f[0] == '-' ? -HUGE_VAL : HUGE_VAL;
    return true;
  }
  const char* end = f.data() + f.size();
  const auto r = std::from_chars(f.data(), end, x);
  return r.ec == std::errc() && r.ptr == end;
}

bool parseLog(const ReplayRun& run, double max_rate, Columns& c, std::string& error) {
  std::string_view text(run.log_csv);
  std::size_t pos = 0;
  long line_no = 0;
  auto nextLine = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t e = text.find('\n', pos);
    if (e == std::string_view::npos) e = text.size();
    line = text.substr(pos, e - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = e + 1;
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!nextLine(line) || line.empty()) {
    error = "error: " + run.source + ": is empty: a log.csv starts with its header line";
    return false;
  }
  for (const auto f : splitFields(line)) c.names.emplace_back(f);
  for (const std::string& need : replayRequiredColumns()) {
    bool found = false;
    for (const auto& n : c.names) found = found || n == need;
    if (!found) {
      error = "error: " + run.source + ": column '" + need + "' is missing: the replay needs " +
              std::to_string(replayRequiredColumns().size()) + " columns of amfce's log (amfce log-schema)";
      return false;
    }
  }
  const std::size_t t_col =
      static_cast<std::size_t>(std::find(c.names.begin(), c.names.end(), "t") - c.names.begin());
  c.values.assign(c.names.size(), {});
  double t_last = -HUGE_VAL;
  std::vector<double> row(c.names.size());
  while (nextLine(line)) {
    if (line.empty()) continue;
    const auto fields = splitFields(line);
    if (fields.size() != c.names.size()) {
      error = "error: " + run.source + ": line " + std::to_string(line_no) + " has " + std::to_string(fields.size()) +
              " fields: the header has " + std::to_string(c.names.size());
      return false;
    }
    for (std::size_t k = 0; k < fields.size(); ++k)
      if (!parseNumber(fields[k], row[k])) {
        error = "error: " + run.source + ": line " + std::to_string(line_no) + ", column '" + c.names[k] + "' = \"" +
                std::string(fields[k].substr(0, 40)) + "\": must be a number";
        return false;
      }
    if (!std::isfinite(row[t_col]) || row[t_col] < t_last - 1e-12) {
      error = "error: " + run.source + ": line " + std::to_string(line_no) + ", column 't' = " + jsonNumber(row[t_col]) +
              ": times must be finite and increasing";
      return false;
    }
    t_last = row[t_col];
    for (std::size_t k = 0; k < row.size(); ++k) c.values[k].push_back(row[k]);
  }
  // A log denser than max_rate keeps every n-th row (n from its median period, so that at most
  // max_rate rows per second are kept) and its last.
  const std::vector<double>& t = c.values[t_col];
  if (t.size() > 2) {
    std::vector<double> dt(t.size() - 1);
    for (std::size_t i = 1; i < t.size(); ++i) dt[i - 1] = t[i] - t[i - 1];
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    const double period = dt[dt.size() / 2];
    const long stride =
        period > 0.0 ? std::max(1L, static_cast<long>(std::ceil(1.0 / (max_rate * period) - 1e-9))) : 1L;
    if (stride > 1)
      for (auto& col : c.values) {
        std::size_t kept = 0;
        for (std::size_t i = 0; i < col.size(); ++i)
          if (i % static_cast<std::size_t>(stride) == 0 || i + 1 == col.size()) col[kept++] = col[i];
        col.resize(kept);
      }
  }
  if (c.values[t_col].size() < 2) {
    error = "error: " + run.source + ": has " + std::to_string(c.values[t_col].size()) +
            " rows: the replay needs at least 2";
    return false;
  }
  return true;
}

const char* geomType(int t) {
  switch (t) {
    case mjGEOM_PLANE: return "plane";
    case mjGEOM_SPHERE: return "sphere";
    case mjGEOM_CAPSULE: return "capsule";
    case mjGEOM_ELLIPSOID: return "ellipsoid";
    case mjGEOM_CYLINDER: return "cylinder";
    case mjGEOM_BOX: return "box";
    default: return "other";
  }
}

void appendArray(std::string& s, const double* v, int n, int significant = 7) {
  s += '[';
  for (int i = 0; i < n; ++i) {
    if (i) s += ',';
    s += jsonNumber(v[i], significant);
  }
  s += ']';
}

/// The geoms of the run's MJCF (MuJoCo's compiled model: the same geometry a MuJoCo viewer
/// shows), with the parts that spin and the saw's points.
std::string geometryJson(const PlantParams& p) {
  mjModel* m = mj::compileMjcf(mj::buildMjcf(p));
  std::unique_ptr<mjModel, void (*)(mjModel*)> own(m, mj_deleteModel);
  const int vehicle = mj_name2id(m, mjOBJ_BODY, mj::kVehicleBody);
  const int crown = mj_name2id(m, mjOBJ_BODY, mj::kCrownBody);
  const int kerf = mj_name2id(m, mjOBJ_BODY, mj::kKerfBody);
  std::string s = "\"geoms\":[";
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    const char* body = b == 0 ? "world" : b == vehicle ? "vehicle" : b == crown ? "crown" : b == kerf ? "kerf" : "other";
    // MuJoCo's colour rule: a geom's own rgba unless it is the default and a material is set.
    const float* rgba = m->geom_rgba + 4 * g;
    const bool default_rgba = rgba[0] == 0.5f && rgba[1] == 0.5f && rgba[2] == 0.5f && rgba[3] == 1.0f;
    const int mat = m->geom_matid[g];
    if (mat >= 0 && default_rgba) rgba = m->mat_rgba + 4 * mat;
    double c[4] = {rgba[0], rgba[1], rgba[2], rgba[3]};
    // A textured material (the ground's checker): its first texel's colour, tinted by the rgba.
    if (mat >= 0 && default_rgba && m->mat_texid[mat] >= 0) {
      const unsigned char* texel = m->tex_rgb + m->tex_adr[m->mat_texid[mat]];
      for (int k = 0; k < 3; ++k) c[k] *= texel[k] / 255.0;
    }
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (g) s += ',';
    s += "{\"name\":" + jsonString(name != nullptr ? name : "") + ",\"body\":\"" + body + "\",\"type\":\"" +
         geomType(m->geom_type[g]) + "\",\"size\":";
    appendArray(s, m->geom_size + 3 * g, 3);
    s += ",\"pos\":";
    appendArray(s, m->geom_pos + 3 * g, 3);
    s += ",\"quat\":";
    appendArray(s, m->geom_quat + 4 * g, 4);
    s += ",\"rgba\":";
    appendArray(s, c, 4, 4);
    s += '}';
  }
  s += "]";
  // The spinning parts: geom, the log column of its speed, and the sense of its spin about the
  // geom's own z axis (+1 or -1: the part spins at +w about its spin axis, airframe.hpp).
  const Airframe af = makeAirframe(p);
  s += ",\"spin\":[";
  auto spinner = [&](const std::string& geom, const std::string& column, const Vec3& axis_B, bool first) {
    const int g = mj_name2id(m, mjOBJ_GEOM, geom.c_str());
    if (g < 0) return;
    const mjtNum* q = m->geom_quat + 4 * g;
    const Vec3 z_B = Quat(q[0], q[1], q[2], q[3]).toRotationMatrix().col(2);
    if (!first) s += ',';
    s += "{\"geom\":" + jsonString(geom) + ",\"column\":" + jsonString(column) + ",\"sign\":" +
         (axis_B.dot(z_B) >= 0.0 ? "1" : "-1") + "}";
  };
  for (int k = 0; k < kRotors; ++k) {
    std::string geom = k < kMainRotors ? "rotor" : "duct", column = "w";
    geom += std::to_string(k + 1);
    column += std::to_string(k + 1);
    spinner(geom, column, af.rotors[k].spin_axis_B, k == 0);
  }
  spinner("blade", "saw_speed", af.saw.spin_axis_B, false);
  s += "],\"saw\":{\"tip_B\":";
  appendArray(s, af.saw_tip_B.data(), 3);
  s += ",\"hub_B\":";
  appendArray(s, af.saw_hub_B.data(), 3);
  s += ",\"radius\":" + jsonNumber(p.saw.blade_radius) + ",\"kerf\":" + jsonNumber(p.saw.kerf) + "}";
  return s;
}

/// The run's schema entries, by column name (the program's own table; a column it does not
/// know gets empty fields).
std::string schemaJson(const std::vector<std::string>& names) {
  std::string s = "[";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const int k = logColumnIndex(names[i].c_str());
    if (i) s += ',';
    if (k < 0) {
      s += "{\"unit\":\"\",\"frame\":\"\",\"meaning\":\"\",\"values\":\"\"}";
      continue;
    }
    const LogColumn& c = kLogTable[k];
    s += "{\"unit\":" + jsonString(c.unit) + ",\"frame\":" + jsonString(c.frame) + ",\"meaning\":" + jsonString(c.meaning) +
         ",\"values\":" + jsonString(c.values) + "}";
  }
  return s + "]";
}

/// The text safe inside <script type="application/json">: every '<', '>' and '&' written as a JSON
/// escape (\u003c ...; they occur only inside strings), so that no "</script>" or "<!--" in a
/// name or a metric can end the element or change how the HTML parser reads it.
void appendScriptSafe(std::string& out, const std::string& json) {
  out.reserve(out.size() + json.size());
  for (const char c : json) {
    if (c == '<')
      out += "\\u003c";
    else if (c == '>')
      out += "\\u003e";
    else if (c == '&')
      out += "\\u0026";
    else
      out += c;
  }
}

}  // namespace

const std::vector<std::string>& replayRequiredColumns() {
  static const std::vector<std::string> cols = {
      "t", "x", "y", "z", "phi", "theta", "psi", "x_ref", "y_ref", "z_ref", "w1", "w2", "w3", "w4", "w5", "w6",
      "saw_speed", "contact", "cut_progress", "cut_depth", "phase", "mode"};
  return cols;
}

std::string buildReplayHtml(const std::vector<ReplayRun>& runs, const ReplayOptions& opt, std::string& error) {
  error.clear();
  if (runs.empty()) {
    error = "error: view: no run to show";
    return {};
  }
  if (!(opt.max_rate >= 1.0 && opt.max_rate <= 10000.0)) {
    error = "error: --max-rate: key 'max_rate' = " + jsonNumber(opt.max_rate) + ": must be in [1, 10000] Hz";
    return {};
  }
  std::string data = "{\"format\":\"amfce replay\",\"version\":1,\"source\":" + jsonString(opt.title) +
                     ",\"made_by\":" + jsonString(opt.made_by) + ",\"runs\":[";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const ReplayRun& run = runs[r];
    Columns c;
    if (!parseLog(run, opt.max_rate, c, error)) return {};
    std::string geometry;
    try {
      geometry = geometryJson(run.params);
    } catch (const std::exception& e) {
      error = "error: " + run.source + ": the run's model: " + e.what();
      return {};
    }
    if (r) data += ',';
    // metrics.json as a string: the page parses it (and says so if it cannot), so that a file
    // that is not JSON cannot break the page's own data.
    data += "{\"name\":" + jsonString(run.name) + ",\"metrics_text\":" + jsonString(run.metrics_json) + "," +
            geometry + ",\"columns\":[";
    for (std::size_t k = 0; k < c.names.size(); ++k) {
      if (k) data += ',';
      data += jsonString(c.names[k]);
    }
    data += "],\"column_schema\":" + schemaJson(c.names) + ",\"data\":[";
    for (std::size_t k = 0; k < c.values.size(); ++k) {
      if (k) data += ',';
      data += '[';
      const int digits = c.names[k] == "t" ? 10 : 7;  // times to 0.1 ms over a day
      for (std::size_t i = 0; i < c.values[k].size(); ++i) {
        if (i) data += ',';
        data += jsonNumber(c.values[k][i], digits);
      }
      data += ']';
    }
    data += "]}";
  }
  data += "]}";

  const std::string_view tpl = replayTemplate();
  static constexpr std::string_view kMark = "/*@DATA@*/";
  const std::size_t at = tpl.find(kMark);
  if (at == std::string_view::npos) throw std::logic_error("the bundled replay template has no data mark");
  std::string html;
  html.reserve(tpl.size() + data.size() + 64);
  html.append(tpl.substr(0, at));
  appendScriptSafe(html, data);
  html.append(tpl.substr(at + kMark.size()));
  return html;
}

}  // namespace amfce::viz
