// The log's schema: one table (sim/log_columns.hpp) makes the CSV header, docs/log.md and the
// log.schema.json written beside every log.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <string>

#include "amfce/io/log_schema.hpp"
#include "amfce/sim/log_columns.hpp"

namespace amfce {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

// docs/log.md is what `amfce log-schema` prints; regenerate it with
// `build/amfce log-schema > docs/log.md` after changing a column.
TEST(LogSchema, DocsMatchTheTable) {
  const std::string doc = readFile(std::string(AMFCE_SOURCE_DIR) + "/docs/log.md");
  ASSERT_FALSE(doc.empty()) << "docs/log.md missing";
  EXPECT_EQ(doc, logSchemaMarkdown()) << "docs/log.md is stale: build/amfce log-schema > docs/log.md";
}

// The JSON schema lists every column in the CSV's order with its unit and frame, and decodes each
// enumerated column's values; the columns the code writes as codes are enumerated.
TEST(LogSchema, JsonNamesEveryColumnInOrderAndDecodesTheEnumerations) {
  const YAML::Node s = YAML::Load(logSchemaJson());  // JSON is YAML
  ASSERT_TRUE(s["columns"].IsSequence());
  ASSERT_EQ(s["columns"].size(), static_cast<std::size_t>(kLogColumns));
  const auto& names = logColumns();
  for (int i = 0; i < kLogColumns; ++i) {
    const YAML::Node c = s["columns"][i];
    EXPECT_EQ(c["name"].as<std::string>(), names[i]) << i;
    EXPECT_FALSE(c["unit"].as<std::string>().empty()) << names[i];
    const std::string frame = c["frame"].as<std::string>();
    EXPECT_TRUE(s["frames"][frame].IsDefined()) << names[i] << ": frame " << frame << " not described";
  }
  auto values = [&](const char* name) { return s["columns"][logColumnIndex(name)]["values"]; };
  EXPECT_EQ(values("mode")["1"].as<std::string>(), "cutting");
  EXPECT_EQ(values("contact")["0.5"].as<std::string>(), "touching");
  EXPECT_EQ(values("phase")["3"].as<std::string>(), "cutting");
  EXPECT_EQ(values("phase")["6"].as<std::string>(), "done");
  EXPECT_EQ(values("saw_on")["0"].as<std::string>(), "off");
  EXPECT_FALSE(values("x").IsDefined());
  // The phase names are the mission's own (missionPhaseName, sim/mission.cpp).
  for (int p = 0; p <= static_cast<int>(MissionPhase::Done); ++p) {
    const std::string n = missionPhaseName(static_cast<MissionPhase>(p));
    EXPECT_EQ(values("phase")[std::to_string(p)].as<std::string>(), n) << p;
  }
}

}  // namespace amfce
