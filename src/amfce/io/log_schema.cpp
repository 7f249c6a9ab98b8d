#include "amfce/io/log_schema.hpp"

#include <iterator>
#include <utility>
#include <vector>

#include "amfce/core/text.hpp"
#include "amfce/sim/log_columns.hpp"

namespace amfce {
namespace {

constexpr const char* kFrames[][2] = {
    {"E", "earth frame, North-East-Down, origin on the ground (z < 0 is above it)"},
    {"B", "body frame, Forward-Right-Down, origin at the CoM"},
    {"-", "a scalar, an Euler angle (ZYX: yaw psi, pitch theta, roll phi of R_EB) or an observer channel"},
};

/// "0 none, 0.5 touching" -> {{"0", "none"}, {"0.5", "touching"}}.
std::vector<std::pair<std::string, std::string>> enumValues(const char* values) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string all = values;
  std::size_t at = 0;
  while (at < all.size()) {
    std::size_t end = all.find(',', at);
    if (end == std::string::npos) end = all.size();
    const std::string v = trim(all.substr(at, end - at));
    const std::size_t sp = v.find(' ');
    if (sp != std::string::npos) out.emplace_back(v.substr(0, sp), trim(v.substr(sp + 1)));
    at = end + 1;
  }
  return out;
}

std::string mdCell(const char* s) {
  std::string out;
  for (const char* p = s; *p; ++p) out += *p == '|' ? std::string("\\|") : std::string(1, *p);
  return out;
}

}  // namespace

std::string logSchemaMarkdown() {
  std::string s =
      "# log.csv\n\n"
      "<!-- Generated from the column table in src/amfce/sim/log_columns.hpp by `amfce log-schema`\n"
      "     (`build/amfce log-schema > docs/log.md`); LogSchema.DocsMatchTheTable fails when they differ. -->\n\n"
      "`amfce run` writes one row per log period (`--log-rate`, default 100 rows per second) of the\n"
      "quantities below, in this order, SI units throughout (angles in rad, rates in rad/s). Beside it,\n"
      "`log.schema.json` says the same for other tools: each column's name, unit, frame, meaning and,\n"
      "for an enumerated column, what each value means.\n\n"
      "Frames:\n\n";
  for (const auto& f : kFrames) s += std::string("- `") + f[0] + "`: " + f[1] + "\n";
  s += "\n| # | column | unit | frame | meaning | values |\n|---|---|---|---|---|---|\n";
  int k = 0;
  for (const LogColumn& c : kLogTable) {
    std::string values;
    for (const auto& [v, name] : enumValues(c.values)) values += (values.empty() ? "" : ", ") + ("`" + v + "` " + name);
    s += "| " + std::to_string(k++) + " | `" + c.name + "` | " + mdCell(c.unit) + " | " + c.frame + " | " +
         mdCell(c.meaning) + " | " + values + " |\n";
  }
  return s;
}

std::string logSchemaJson() {
  std::string s = "{\n  \"format\": \"amfce log.csv\",\n  \"version\": 1,\n  \"frames\": {\n";
  for (std::size_t i = 0; i < std::size(kFrames); ++i)
    s += std::string("    ") + jsonString(kFrames[i][0]) + ": " + jsonString(kFrames[i][1]) +
         (i + 1 < std::size(kFrames) ? ",\n" : "\n");
  s += "  },\n  \"columns\": [\n";
  for (std::size_t i = 0; i < std::size(kLogTable); ++i) {
    const LogColumn& c = kLogTable[i];
    s += "    {\"name\": " + jsonString(c.name) + ", \"unit\": " + jsonString(c.unit) + ", \"frame\": " +
         jsonString(c.frame) + ", \"meaning\": " + jsonString(c.meaning);
    const auto values = enumValues(c.values);
    if (!values.empty()) {
      s += ", \"values\": {";
      for (std::size_t j = 0; j < values.size(); ++j)
        s += (j ? ", " : "") + jsonString(values[j].first) + ": " + jsonString(values[j].second);
      s += "}";
    }
    s += i + 1 < std::size(kLogTable) ? "},\n" : "}\n";
  }
  s += "  ]\n}\n";
  return s;
}

}  // namespace amfce
