// The scenario files under scenarios/ against the built-in scenarios (same start pose, same
// segments, same parameter changes, same flight), and the problems the scenario parser reports
// for malformed files (docs/scenarios.md).
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/scenario_io.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"

namespace {

namespace fs = std::filesystem;
using amfce::Problem;
using amfce::Segment;
using amfce::Vec3;

std::string scenarioPath(const std::string& name) {
  return std::string(AMFCE_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

std::string vecText(const Vec3& v) { return amfce::param_io_detail::leafYaml(v); }

std::string problemsText(const std::vector<Problem>& ps) {
  std::string s;
  for (const Problem& p : ps) s += amfce::formatProblem(p, "scenario") + "\n";
  return s;
}

// Every field of Segment, compared exactly (the files give yaw in degrees; deg / kDegPerRad
// must give the bit-identical radians of the built-ins).
void expectSameSegment(const Segment& file, const Segment& builtin, const std::string& where) {
  SCOPED_TRACE(where + " (" + builtin.type + ")");
  EXPECT_EQ(file.type, builtin.type);
  EXPECT_EQ(file.duration, builtin.duration);
  EXPECT_EQ(file.altitude, builtin.altitude);
  EXPECT_EQ(vecText(file.position), vecText(builtin.position));
  EXPECT_EQ(file.yaw, builtin.yaw);
  EXPECT_EQ(vecText(file.offset), vecText(builtin.offset));
  EXPECT_EQ(vecText(file.center), vecText(builtin.center));
  EXPECT_EQ(file.radius, builtin.radius);
  EXPECT_EQ(file.speed, builtin.speed);
  EXPECT_EQ(file.laps, builtin.laps);
  EXPECT_EQ(file.ramp, builtin.ramp);
  EXPECT_EQ(file.saw_on, builtin.saw_on);
  EXPECT_EQ(file.approach_duration, builtin.approach_duration);
  EXPECT_EQ(file.approach, builtin.approach);
  EXPECT_EQ(file.standoff, builtin.standoff);
  EXPECT_EQ(file.creep_speed, builtin.creep_speed);
  EXPECT_EQ(file.search_distance, builtin.search_distance);
  EXPECT_EQ(file.retries, builtin.retries);
  EXPECT_EQ(file.sweep_step, builtin.sweep_step);
  EXPECT_EQ(file.backoff_distance, builtin.backoff_distance);
  EXPECT_EQ(file.feed_factor, builtin.feed_factor);
  EXPECT_EQ(file.timeout, builtin.timeout);
  EXPECT_EQ(file.stop_duration, builtin.stop_duration);
}

class ScenarioFileMatchesBuiltin : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioFileMatchesBuiltin, StartSegmentsAndNames) {
  const std::string name = GetParam();
  amfce::Scenario builtin;
  ASSERT_TRUE(amfce::builtinScenario(name, builtin));
  amfce::ScenarioFile sf;
  std::vector<Problem> problems;
  amfce::loadScenarioFile(scenarioPath(name), sf, problems);
  ASSERT_TRUE(problems.empty()) << problemsText(problems);

  EXPECT_EQ(sf.scenario.name, builtin.name);
  EXPECT_EQ(sf.scenario.description, builtin.description);
  // Start pose: position in E (m), yaw (rad).
  EXPECT_EQ(vecText(sf.scenario.mission.start_position), vecText(builtin.mission.start_position));
  EXPECT_EQ(sf.scenario.mission.start_yaw, builtin.mission.start_yaw);
  const auto& fs_ = sf.scenario.mission.segments;
  const auto& bs = builtin.mission.segments;
  ASSERT_EQ(fs_.size(), bs.size());
  for (std::size_t i = 0; i < bs.size(); ++i) expectSameSegment(fs_[i], bs[i], "mission[" + std::to_string(i) + "]");
}

TEST_P(ScenarioFileMatchesBuiltin, ParamsGiveTheSameTreeAsConfigure) {
  const std::string name = GetParam();
  amfce::Scenario builtin;
  ASSERT_TRUE(amfce::builtinScenario(name, builtin));
  amfce::ScenarioFile sf;
  std::vector<Problem> problems;
  amfce::loadScenarioFile(scenarioPath(name), sf, problems);
  ASSERT_TRUE(problems.empty()) << problemsText(problems);

  amfce::Config from_file;
  amfce::applyYaml(sf.params, from_file, scenarioPath(name) + ": params", problems);
  ASSERT_TRUE(problems.empty()) << problemsText(problems);
  amfce::Config from_builtin;
  ASSERT_NE(builtin.configure, nullptr);
  builtin.configure(from_builtin);
  EXPECT_EQ(amfce::dumpYaml(from_file), amfce::dumpYaml(from_builtin));
  // Not vacuous: every built-in changes something.
  EXPECT_NE(amfce::dumpYaml(from_builtin), amfce::dumpYaml(amfce::Config{}));
}

// The whole path of `amfce run NAME` and `amfce run scenarios/NAME.yaml`: resolved config, and
// the flight itself (log rows and metrics) are identical. Each run takes well under a second.
TEST_P(ScenarioFileMatchesBuiltin, FliesLikeTheBuiltin) {
  const std::string name = GetParam();
  amfce::SetupRequest rb, rf;
  rb.scenario = name;
  rf.scenario = scenarioPath(name);
  amfce::Setup sb, sf;
  const auto eb = amfce::resolveSetup(rb, sb), ef = amfce::resolveSetup(rf, sf);
  ASSERT_TRUE(eb.empty()) << eb.front();
  ASSERT_TRUE(ef.empty()) << ef.front();
  EXPECT_EQ(sf.scenario.name, sb.scenario.name);
  EXPECT_EQ(amfce::dumpYaml(sf.config), amfce::dumpYaml(sb.config));

  auto fly = [](const amfce::Setup& s, amfce::RunMetrics& m) {
    auto controller = amfce::makeController("ndo_nftsm", s.config);
    amfce::Simulation sim(s.config, s.config.truth(), s.scenario.mission, *controller);
    amfce::CsvLog log;
    sim.setLogSink(&log);
    m = sim.run();
    return log.text();
  };
  amfce::RunMetrics mb, mf;
  const std::string lb = fly(sb, mb), lf = fly(sf, mf);
  EXPECT_EQ(mb.status, amfce::RunStatus::Completed) << mb.reason;
  EXPECT_EQ(mf.status, mb.status);
  EXPECT_EQ(mf.sim_time_s, mb.sim_time_s);
  EXPECT_TRUE(lf == lb) << "log.csv differs between the built-in and the file";
  mb.wall_time_s = mf.wall_time_s = 0.0;
  const amfce::RunInfo info{name, "ndo_nftsm", "default", "native", 0};
  EXPECT_EQ(amfce::metricsJson(info, mf), amfce::metricsJson(info, mb));
}

INSTANTIATE_TEST_SUITE_P(Builtins, ScenarioFileMatchesBuiltin, ::testing::Values("hover", "circle", "cut", "circle_ideal", "cut_ideal"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

TEST(ScenarioFiles, EveryBuiltinHasAFile) {
  for (const std::string& n : amfce::builtinScenarioNames()) EXPECT_TRUE(fs::is_regular_file(scenarioPath(n))) << n;
}

// --- parse errors -----------------------------------------------------------------------------

std::vector<Problem> parse(const std::string& text, amfce::ScenarioFile* out = nullptr) {
  amfce::ScenarioFile sf;
  std::vector<Problem> problems;
  amfce::parseScenario(YAML::Load(text), "test.yaml", out ? *out : sf, problems);
  return problems;
}

// Exactly one problem, naming `key`; its rule contains `rule_part`, its value `value_part`.
void expectOne(const std::vector<Problem>& ps, const std::string& key, const std::string& value_part,
               const std::string& rule_part) {
  ASSERT_EQ(ps.size(), 1u) << problemsText(ps);
  EXPECT_EQ(ps[0].key, key) << problemsText(ps);
  EXPECT_NE(ps[0].value.find(value_part), std::string::npos) << problemsText(ps);
  EXPECT_NE(ps[0].rule.find(rule_part), std::string::npos) << problemsText(ps);
  const std::string line = amfce::formatProblem(ps[0], "test.yaml");
  EXPECT_EQ(line.rfind("error: test.yaml: ", 0), 0u) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
}

TEST(ScenarioParse, MinimalFileIsAccepted) {
  amfce::ScenarioFile sf;
  EXPECT_TRUE(parse("mission:\n  - {type: hold, duration: 0.5}\n", &sf).empty());
  ASSERT_EQ(sf.scenario.mission.segments.size(), 1u);
  EXPECT_EQ(sf.scenario.mission.segments[0].duration, 0.5);
  EXPECT_TRUE(!sf.params || sf.params.IsNull());  // no params: no overrides
}

TEST(ScenarioParse, UnknownSegmentTypeSuggestsTheClosest) {
  expectOne(parse("mission:\n  - {type: hovr, duration: 1}\n"), "mission[0].type", "hovr", "did you mean 'hold'?");
  expectOne(parse("mission:\n  - {type: hold}\n  - {type: lnd}\n"), "mission[1].type", "lnd", "did you mean 'land'?");
  expectOne(parse("mission:\n  - {type: teleport}\n"), "mission[0].type", "teleport", "must be one of: takeoff");
}

TEST(ScenarioParse, UnknownKeyInASegmentSuggestsTheClosest) {
  expectOne(parse("mission:\n  - {type: hold, duraton: 1}\n"), "mission[0].duraton", "1",
            "did you mean 'mission[0].duration'?");
  expectOne(parse("mission:\n  - {type: circle, radus: 3}\n"), "mission[0].radus", "3",
            "did you mean 'mission[0].radius'?");
  // A key of another segment type: no close spelling, the allowed keys are listed.
  expectOne(parse("mission:\n  - {type: hold, approach_duration: 3}\n"), "mission[0].approach_duration", "3",
            "allowed: type, duration");
  expectOne(parse("mision:\n  - {type: hold}\nmission:\n  - {type: hold}\n"), "mision", "", "did you mean 'mission'?");
  expectOne(parse("start: {positon: [0, 0, 0]}\nmission:\n  - {type: hold}\n"), "start.positon", "[0, 0, 0]",
            "did you mean 'start.position'?");
}

TEST(ScenarioParse, MissingMissionAndRequiredKeys) {
  expectOne(parse("name: x\n"), "mission", "(missing)", "list of segments");
  expectOne(parse("mission: []\n"), "mission", "[]", "non-empty list");
  expectOne(parse("mission:\n  - {duration: 1}\n"), "mission[0].type", "(missing)", "one of: takeoff");
  expectOne(parse("mission:\n  - {type: goto, duration: 3}\n"), "mission[0].position", "(missing)", "[x, y, z]");
  expectOne(parse("mission:\n  - {type: saw}\n"), "mission[0].on", "(missing)", "true or false");
}

TEST(ScenarioParse, WrongTypesNameTheKeyAndTheValue) {
  expectOne(parse("mission: 3\n"), "mission", "3", "list of segments");
  expectOne(parse("mission:\n  - 3\n"), "mission[0]", "3", "must be a map");
  expectOne(parse("mission:\n  - {type: [a]}\n"), "mission[0].type", "[a]", "segment type name");
  expectOne(parse("mission:\n  - {type: hold, duration: abc}\n"), "mission[0].duration", "abc", "expected a number");
  expectOne(parse("mission:\n  - {type: hold, duration: \"2\"}\n"), "mission[0].duration", "\"2\"",
            "quoted string");
  expectOne(parse("mission:\n  - {type: goto, position: [1, 2]}\n"), "mission[0].position", "[1, 2]",
            "sequence of 3 numbers");
  expectOne(parse("mission:\n  - {type: step, offset: [1, x, 2]}\n"), "mission[0].offset", "[1, x, 2]",
            "element 2 of 3");
  expectOne(parse("mission:\n  - {type: saw, on: yes}\n"), "mission[0].on", "yes", "true or false");
  expectOne(parse("start: 5\nmission:\n  - {type: hold}\n"), "start", "5", "must be a map");
  expectOne(parse("params: 5\nmission:\n  - {type: hold}\n"), "params", "5", "map of parameter overrides");
  expectOne(parse("name: [1]\nmission:\n  - {type: hold}\n"), "name", "[1]", "expected a string");
  expectOne(parse("mission:\n  - {type: hold, duration: .nan}\n"), "mission[0].duration", ".nan", "finite");
  // The name is the default output directory results/NAME: no paths.
  expectOne(parse("name: ../../etc\nmission:\n  - {type: hold}\n"), "name", "../../etc", "plain name");
  expectOne(parse("name: a b\nmission:\n  - {type: hold}\n"), "name", "a b", "plain name");
  EXPECT_TRUE(parse("name: my-flight_2.v1\nmission:\n  - {type: hold}\n").empty());
}

TEST(ScenarioParse, BoundsOfSegmentValues) {
  // A segment of 1e12 s (31,700 years) is a typo: rejected, naming the key and the value.
  expectOne(parse("mission:\n  - {type: hold, duration: 1e12}\n"), "mission[0].duration", "1e12", "1e+05");
  expectOne(parse("mission:\n  - {type: takeoff, duration: 0}\n"), "mission[0].duration", "0", "(0.0");
  expectOne(parse("mission:\n  - {type: takeoff, altitude: -2}\n"), "mission[0].altitude", "-2", "(0.0");
  expectOne(parse("mission:\n  - {type: circle, radius: 0}\n"), "mission[0].radius", "0", "(0.0");
  expectOne(parse("mission:\n  - {type: cut, feed_factor: 5}\n"), "mission[0].feed_factor", "5", "[0.1, 2.0]");
  expectOne(parse("start: {yaw_deg: 400}\nmission:\n  - {type: hold}\n"), "start.yaw_deg", "400",
            "[-360.0, 360.0]");
}

TEST(ScenarioParse, WholeMissionDurationIsBounded) {
  // Each segment within its bound, the sum not: a day and more of simulated flight.
  expectOne(parse("mission:\n  - {type: hold, duration: 99999}\n  - {type: hold, duration: 99999}\n"), "mission",
            "199998.0 s", "at most 1e+05 s");
  // A circle at a crawl: lap time 2 pi r / speed is astronomical.
  expectOne(parse("mission:\n  - {type: circle, speed: 1e-300}\n"), "mission", "s planned", "at most 1e+05 s");
}

TEST(ScenarioParse, DuplicateAndNonScalarKeys) {
  expectOne(parse("mission:\n  - {type: hold, duration: 1, duration: 2}\n"), "mission[0].duration", "2", "duplicate");
  expectOne(parse("mission:\n  - {type: hold}\nmission:\n  - {type: land}\n"), "mission", "", "duplicate");
  expectOne(parse("mission:\n  - {type: hold, [a]: 1}\n"), "mission[0].[a]", "1", "plain names");
}

TEST(ScenarioParse, SeveralProblemsGiveOneEachInFileOrder) {
  const auto ps = parse("mission:\n  - {type: hold, duration: -1}\n  - {type: hovr}\n  - {type: land, duraton: 2}\n");
  ASSERT_EQ(ps.size(), 3u) << problemsText(ps);
  EXPECT_EQ(ps[0].key, "mission[0].duration");
  EXPECT_EQ(ps[1].key, "mission[1].type");
  EXPECT_EQ(ps[2].key, "mission[2].duraton");
}

TEST(ScenarioParse, NonMapDocumentNamesTheFile) {
  const auto ps = parse("[1, 2]\n");
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].key, "");
  EXPECT_EQ(ps[0].value, "test.yaml");
  EXPECT_NE(ps[0].rule.find("must be a map with 'mission'"), std::string::npos);
  EXPECT_EQ(amfce::formatProblem(ps[0], "test.yaml").rfind("error: test.yaml: a scenario file must be a map", 0), 0u);
  EXPECT_EQ(parse("just a string\n").size(), 1u);
}

class ScenarioFileProblems : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("amfce_scenario_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::vector<Problem> load(const std::string& path) {
    amfce::ScenarioFile sf;
    std::vector<Problem> problems;
    amfce::loadScenarioFile(path, sf, problems);
    return problems;
  }
  fs::path dir_;
};

TEST_F(ScenarioFileProblems, EmptyFileIsAProblemNamingTheFile) {
  for (const std::string text : {"", "# only a comment\n", "\n\n"}) {
    const std::string p = write("empty.yaml", text);
    const auto ps = load(p);
    ASSERT_EQ(ps.size(), 1u) << "text: '" << text << "'";
    EXPECT_EQ(ps[0].value, p);
    EXPECT_NE(ps[0].rule.find("empty"), std::string::npos);
  }
}

TEST_F(ScenarioFileProblems, NonMapMissingBinaryAndSyntaxErrorsNameTheFile) {
  const std::string list = write("list.yaml", "- {type: hold}\n");
  const std::string bin = write("bin.yaml", std::string("mission:\x00\xff\xfe", 11));
  const std::string syn = write("syn.yaml", "mission:\n  - {type: hold\n");
  const std::string missing = (dir_ / "nope.yaml").string();
  for (const std::string& p : {list, bin, syn, missing, dir_.string()}) {
    const auto ps = load(p);
    ASSERT_EQ(ps.size(), 1u) << p << "\n" << problemsText(ps);
    EXPECT_EQ(ps[0].key, "") << p;
    EXPECT_EQ(ps[0].value, p);
    const std::string line = amfce::formatProblem(ps[0], p);
    EXPECT_EQ(line.rfind("error: " + p + ": ", 0), 0u) << line;
  }
  EXPECT_NE(load(syn)[0].rule.find("YAML syntax error at line"), std::string::npos) << load(syn)[0].rule;
  EXPECT_NE(load(bin)[0].rule.find("binary"), std::string::npos);
  EXPECT_NE(load(missing)[0].rule.find("not found"), std::string::npos);
}

TEST_F(ScenarioFileProblems, BadParamsAreReportedThroughSetupWithTheFile) {
  const std::string p = write("s.yaml", "params:\n  vehicle: {mas: 3}\nmission:\n  - {type: hold}\n");
  amfce::SetupRequest req;
  req.scenario = p;
  amfce::Setup s;
  const auto errors = amfce::resolveSetup(req, s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "error: " + p + ": key 'vehicle.mas' = 3: unknown key 'vehicle.mas'; did you mean 'vehicle.mass'?");
}

TEST_F(ScenarioFileProblems, NameDefaultsToTheFileStem) {
  const std::string p = write("my_flight.yaml", "mission:\n  - {type: hold}\n");
  amfce::SetupRequest req;
  req.scenario = p;
  amfce::Setup s;
  ASSERT_TRUE(amfce::resolveSetup(req, s).empty());
  EXPECT_EQ(s.scenario.name, "my_flight");
}

}  // namespace
