// `amfce view`: the replay page's content (the log's rows and the model's geometry inside it,
// nothing fetched from elsewhere), the decimation of a dense log, a compare's logs, and bad
// input. The page in a real browser: tests/replay_browser_test.py.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <regex>

#include "cli_support.hpp"

#if AMFCE_WITH_MUJOCO

namespace amfce {
namespace {

using namespace testing_support;

/// The JSON of the page's data element.
YAML::Node pageData(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"amfce-data\">";
  const std::size_t a = html.find(open);
  EXPECT_NE(a, std::string::npos);
  const std::size_t b = html.find("</script>", a);
  std::string json = html.substr(a + open.size(), b - a - open.size());
  for (std::size_t i = json.find("<\\/"); i != std::string::npos; i = json.find("<\\/", i)) json.replace(i, 3, "</");
  return YAML::Load(json);
}

std::vector<std::vector<std::string>> csvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  for (const std::string& l : lines(text)) {
    std::vector<std::string> f;
    std::size_t s = 0;
    for (std::size_t i = 0; i <= l.size(); ++i)
      if (i == l.size() || l[i] == ',') {
        f.push_back(l.substr(s, i - s));
        s = i + 1;
      }
    rows.push_back(f);
  }
  return rows;
}

class ViewCli : public ::testing::Test {
 protected:
  Scratch s{"amfce_view_"};
  void writeScenario() {
    std::ofstream(s.work / "short.yaml") << kShortScenario;
  }
};

TEST_F(ViewCli, PageHoldsEveryLogRowAndTheModelsGeometryAndNothingFromOutside) {
  writeScenario();
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "r", "--quiet"}).code, 0);
  const RunResult v = runAmfce(s, {"view", "r"});
  ASSERT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("r/replay.html"), std::string::npos) << v.out;
  const std::string html = readAll(s.work / "r" / "replay.html");
  // Self-contained: no script, style sheet or image from a file or an address.
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(<script[^>]*\bsrc\s*=)")));
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(<link[^>]*\bhref\s*=)")));
  EXPECT_EQ(html.find("sourceMappingURL"), std::string::npos);
  EXPECT_NE(html.find("THREE"), std::string::npos);   // three.js inlined
  EXPECT_NE(html.find("Dygraph"), std::string::npos);  // dygraphs inlined

  const YAML::Node d = pageData(html);
  ASSERT_EQ(d["runs"].size(), 1u);
  const YAML::Node run = d["runs"][0];
  EXPECT_EQ(run["name"].as<std::string>(), "r");
  EXPECT_EQ(YAML::Load(run["metrics_text"].as<std::string>())["status"].as<std::string>(), "completed");
  const auto rows = csvRows(readAll(s.work / "r" / "log.csv"));
  ASSERT_GT(rows.size(), 300u);
  ASSERT_EQ(run["columns"].size(), rows[0].size());
  for (std::size_t c = 0; c < rows[0].size(); ++c) {
    ASSERT_EQ(run["columns"][c].as<std::string>(), rows[0][c]);
    const YAML::Node col = run["data"][c];
    ASSERT_EQ(col.size(), rows.size() - 1) << rows[0][c];
    for (std::size_t i = 1; i < rows.size(); i += 37) {
      const double want = std::stod(rows[i][c]), got = col[i - 1].as<double>();
      EXPECT_NEAR(got, want, 1e-6 * std::max(1.0, std::fabs(want))) << rows[0][c] << " row " << i;
    }
  }
  // The geometry is the MJCF's: the frame and the rotor discs on the vehicle, their sizes as
  // export-mjcf writes them; the rotors spin with their speed columns.
  std::map<std::string, YAML::Node> geoms;
  for (const auto& g : run["geoms"]) geoms.emplace(g["name"].as<std::string>(), static_cast<const YAML::Node&>(g));
  ASSERT_TRUE(geoms.count("frame") && geoms.count("rotor1") && geoms.count("duct6") && geoms.count("blade"));
  EXPECT_EQ(geoms["frame"]["body"].as<std::string>(), "vehicle");
  EXPECT_EQ(geoms["rotor1"]["type"].as<std::string>(), "cylinder");
  EXPECT_DOUBLE_EQ(geoms["rotor1"]["size"][0].as<double>(), 0.36);
  EXPECT_DOUBLE_EQ(geoms["frame"]["size"][0].as<double>(), 0.3);
  EXPECT_EQ(geoms["ground"]["body"].as<std::string>(), "world");
  std::set<std::string> spin_columns;
  for (const auto& sp : run["spin"]) spin_columns.insert(sp["column"].as<std::string>());
  EXPECT_EQ(spin_columns, (std::set<std::string>{"w1", "w2", "w3", "w4", "w5", "w6", "saw_speed"}));
}

TEST_F(ViewCli, DenseLogIsThinnedToMaxRateKeepingTheLastRow) {
  writeScenario();
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "r", "--log-rate", "1000", "--quiet"}).code, 0);
  ASSERT_EQ(runAmfce(s, {"view", "r", "--max-rate", "50", "--out", "page.html", "--quiet"}).code, 0);
  const auto rows = csvRows(readAll(s.work / "r" / "log.csv"));
  const YAML::Node t = pageData(readAll(s.work / "page.html"))["runs"][0]["data"][0];
  const std::size_t n = rows.size() - 1;  // 1 kHz rows; 50 Hz keeps every 20th and the last
  EXPECT_EQ(t.size(), (n - 1) / 20 + 1 + ((n - 1) % 20 != 0 ? 1 : 0));
  EXPECT_NEAR(t[1].as<double>() - t[0].as<double>(), 0.02, 1e-9);
  EXPECT_EQ(t[t.size() - 1].as<double>(), std::stod(rows.back()[0]));
  EXPECT_FALSE(fs::exists(s.work / "r" / "replay.html"));  // --out wrote elsewhere
}

TEST_F(ViewCli, CompareLogsOpenAsOneRunPerControllerOnTheirTruth) {
  writeScenario();
  const RunResult c = runAmfce(s, {"compare", "short.yaml", "--controllers", "pid,ndo_nftsm", "--logs", "--out", "c", "--quiet"});
  ASSERT_EQ(c.code, 0) << c.err;
  for (const char* f : {"log_pid.csv", "log_ndo_nftsm.csv", "metrics_pid.json", "metrics_ndo_nftsm.json", "truth.yaml",
                        "log.schema.json", "compare.csv"})
    EXPECT_TRUE(fs::is_regular_file(s.work / "c" / f)) << f;
  // Each controller's metrics say what its compare.csv row says.
  const auto table = csvRows(readAll(s.work / "c" / "compare.csv"));
  for (std::size_t i = 1; i < table.size(); ++i) {
    const YAML::Node m = YAML::LoadFile((s.work / "c" / ("metrics_" + table[i][0] + ".json")).string());
    EXPECT_EQ(m["status"].as<std::string>(), table[i][1]);
  }
  ASSERT_EQ(runAmfce(s, {"view", "c", "--quiet"}).code, 0);
  const YAML::Node d = pageData(readAll(s.work / "c" / "replay.html"));
  ASSERT_EQ(d["runs"].size(), 2u);
  EXPECT_EQ(d["runs"][0]["name"].as<std::string>(), "pid");  // compare.csv's order
  EXPECT_EQ(d["runs"][1]["name"].as<std::string>(), "ndo_nftsm");
}

// Names and metrics reach the page as data only: the data element holds no '<' (so no
// "</script>" or "<!--" can end it or change how the page is parsed), and the name reads back.
TEST_F(ViewCli, NoTextOfARunCanEndThePagesDataElement) {
  writeScenario();
  const std::string name = "a<!--<script>x</script>&b";
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "set/" + name, "--quiet"}).code, 0);
  std::string metrics = readAll(s.work / "set" / name / "metrics.json");
  metrics.insert(metrics.find('{') + 1, "\"note\": \"</script><script>alert(1)</script>\", ");
  std::ofstream(s.work / "set" / name / "metrics.json", std::ios::trunc) << metrics;
  ASSERT_EQ(runAmfce(s, {"view", "set", "--quiet"}).code, 0);
  const std::string html = readAll(s.work / "set" / "replay.html");
  const std::string open = "<script type=\"application/json\" id=\"amfce-data\">";
  const std::size_t a = html.find(open) + open.size(), b = html.find("</script>", a);
  EXPECT_EQ(html.substr(a, b - a).find_first_of("<>&"), std::string::npos);
  const YAML::Node d = pageData(html);
  EXPECT_EQ(d["runs"][0]["name"].as<std::string>(), name);
  EXPECT_NE(d["runs"][0]["metrics_text"].as<std::string>().find("alert(1)"), std::string::npos);
}

// A compare written again without --logs (or for other controllers) drops the earlier logs,
// metrics, truth and page instead of keeping them beside tables they no longer match.
TEST_F(ViewCli, ACompareWrittenAgainDropsTheEarlierLogs) {
  writeScenario();
  ASSERT_EQ(runAmfce(s, {"compare", "short.yaml", "--controllers", "pid,smc", "--logs", "--out", "c", "--quiet"}).code, 0);
  ASSERT_EQ(runAmfce(s, {"view", "c", "--quiet"}).code, 0);
  std::ofstream(s.work / "c" / "notes.txt") << "mine\n";
  ASSERT_EQ(runAmfce(s, {"compare", "short.yaml", "--controllers", "pid", "--out", "c", "--force", "--quiet"}).code, 0);
  for (const char* f : {"log_pid.csv", "log_smc.csv", "metrics_smc.json", "truth.yaml", "replay.html"})
    EXPECT_FALSE(fs::exists(s.work / "c" / f)) << f;
  EXPECT_TRUE(fs::exists(s.work / "c" / "notes.txt"));  // a user's own file stays
  EXPECT_TRUE(fs::exists(s.work / "c" / "compare.csv"));
}

TEST_F(ViewCli, DirectoryOfRunsOpensEachSortedByName) {
  writeScenario();
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "set/b", "--quiet"}).code, 0);
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "set/a", "--controller", "pid", "--quiet"}).code, 0);
  ASSERT_EQ(runAmfce(s, {"view", "set", "--quiet"}).code, 0);
  const YAML::Node d = pageData(readAll(s.work / "set" / "replay.html"));
  ASSERT_EQ(d["runs"].size(), 2u);
  EXPECT_EQ(d["runs"][0]["name"].as<std::string>(), "a");
  EXPECT_EQ(d["runs"][1]["name"].as<std::string>(), "b");
}

struct BadView {
  const char* what;
  std::vector<std::string> args;
  std::string prepare;  // "badnum", "nocol", "headeronly", "onerow", "badmetrics", "noconfig" or ""
  std::string expect;   // in the one line
};

void PrintTo(const BadView& b, std::ostream* os) { *os << b.what; }

class ViewBadInput : public ::testing::TestWithParam<BadView> {};

TEST_P(ViewBadInput, ExitsTwoWithOneLineAndWritesNothing) {
  const BadView& b = GetParam();
  Scratch s("amfce_viewbad_");
  std::ofstream(s.work / "short.yaml") << kShortScenario;
  ASSERT_EQ(runAmfce(s, {"run", "short.yaml", "--out", "r", "--quiet"}).code, 0);
  const fs::path log = s.work / "r" / "log.csv";
  if (b.prepare == "badnum" || b.prepare == "nocol") {
    std::string text = readAll(log);
    if (b.prepare == "badnum") {
      const std::size_t line3 = text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1;
      text.replace(line3, text.find(',', line3) - line3, "1.5x");
    } else {
      text.replace(text.find(",psi,"), 5, ",yaw,");
    }
    std::ofstream(log, std::ios::binary | std::ios::trunc) << text;
  }
  if (b.prepare == "headeronly" || b.prepare == "onerow") {
    const std::string text = readAll(log);
    const std::size_t first = text.find('\n') + 1;
    std::ofstream(log, std::ios::binary | std::ios::trunc)
        << (b.prepare == "headeronly" ? text.substr(0, first) : text.substr(0, text.find('\n', first) + 1));
  }
  if (b.prepare == "badmetrics") std::ofstream(s.work / "r" / "metrics.json", std::ios::trunc) << "[1, 2";
  if (b.prepare == "noconfig") fs::remove(s.work / "r" / "config.yaml");
  fs::create_directories(s.work / "empty");
  const auto before = snapshot(s.work);
  const RunResult r = runAmfce(s, b.args);
  EXPECT_EQ(r.code, 2) << b.what << ": " << r.err;
  ASSERT_EQ(r.err_lines.size(), 1u) << b.what << ": " << r.err;
  EXPECT_EQ(r.err_lines[0].rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(b.expect), std::string::npos) << b.what << ": " << r.err;
  EXPECT_EQ(snapshot(s.work), before) << b.what << ": something was written";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ViewBadInput,
    ::testing::Values(
        BadView{"missing dir", {"view", "nowhere"}, "", "DIR = \"nowhere\": must be a directory"},
        BadView{"no logs", {"view", "empty"}, "", "holds no log.csv"},
        BadView{"out not html", {"view", "r", "--out", "r/page.txt"}, "", "key 'out' = r/page.txt: must name a .html file"},
        BadView{"out dir missing", {"view", "r", "--out", "no/page.html"}, "", "directory no does not exist"},
        BadView{"max rate", {"view", "r", "--max-rate", "0"}, "", "key 'max_rate' = 0.0: must be in [1, 10000] Hz"},
        BadView{"not a number", {"view", "r"}, "badnum", "line 4, column 't' = \"1.5x\": must be a number"},
        BadView{"missing column", {"view", "r"}, "nocol", "column 'psi' is missing"},
        BadView{"header only", {"view", "r"}, "headeronly", "log.csv: has 0 rows: the replay needs at least 2"},
        BadView{"one row", {"view", "r"}, "onerow", "log.csv: has 1 rows: the replay needs at least 2"},
        BadView{"bad metrics", {"view", "r"}, "badmetrics", "metrics.json: is not a JSON object"},
        BadView{"no config", {"view", "r"}, "noconfig", "config.yaml: is missing"}),
    [](const ::testing::TestParamInfo<BadView>& i) {
      std::string n = i.param.what;
      for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return n;
    });

}  // namespace
}  // namespace amfce

#endif
