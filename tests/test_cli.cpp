// The command line as a user meets it: the real `amfce` binary (AMFCE_BINARY) run through the
// shell in a fresh temporary directory per test. Bad input of any kind (config files, scenario
// files, command-line values) must exit with 2, print exactly one `error:` line per problem
// naming the key (or the file) and the value, and leave no output behind. Runs use a 2.5 s
// scenario file (takeoff 1 s, hold 0.5 s, land 1 s) to keep the whole file fast.
#include <gtest/gtest.h>

#include <regex>

#include <yaml-cpp/yaml.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "amfce/control/gains.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/sim/config.hpp"
#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace amfce::testing_support;


std::string joinLines(const std::vector<std::string>& ls) {
  std::string s;
  for (const auto& l : ls) s += "  | " + l + "\n";
  return s;
}


class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<Scratch>("amfce_cli_");
    work_ = scratch_->work;  // the binary's working directory: everything it writes lands here
    cap_ = scratch_->cap;    // captured stdout and stderr, outside work_
    write("short.yaml", kShortScenario);
  }
  void TearDown() override { scratch_.reset(); }

  /// Writes a file in the working directory; a name ending in '/' makes a directory.
  void write(const std::string& name, const std::string& text) {
    if (!name.empty() && name.back() == '/') {
      fs::create_directories(work_ / name);
      return;
    }
    std::ofstream(work_ / name, std::ios::binary) << text;
  }

  RunResult amfce(const std::vector<std::string>& args) { return runAmfce(*scratch_, args); }

  std::unique_ptr<Scratch> scratch_;
  fs::path work_, cap_;
};

// --- the battery of bad inputs ----------------------------------------------------------------

struct BadCase {
  std::string name;
  std::vector<std::pair<std::string, std::string>> files;  // written into the working directory
  std::vector<std::string> args;
  std::vector<std::string> expect;  // substrings of the one error line (key or file, value, rule)
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

std::string binaryGarbage() {
  std::string s = "vehicle:\n  mass: ";
  for (int i = 0; i < 64; ++i) s += static_cast<char>((i * 37 + 11) & 0xff);  // NUL, 0xff, ... bytes
  return s;
}

/// The short flight with a `faults:` section (the YAML lines under it).
std::string withFaults(const std::string& entries) { return std::string(kShortScenario) + "faults:\n" + entries; }

std::vector<BadCase> badCases() {
  using F = std::vector<std::pair<std::string, std::string>>;
  const std::vector<std::string> run_cfg{"run", "short.yaml", "--config", "c.yaml", "--out", "out"};
  const std::vector<std::string> run_bad{"run", "bad.yaml", "--out", "out"};
  auto runWith = [](std::vector<std::string> extra) {
    std::vector<std::string> a{"run", "short.yaml", "--out", "out"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  return {
      // Config files (--config).
      {"cfg_yaml_syntax", F{{"c.yaml", "vehicle:\n  mass: [1\n"}}, run_cfg,
       {"error: c.yaml: ", "YAML syntax error at line"}},
      {"cfg_wrong_type_number", F{{"c.yaml", "vehicle:\n  mass: abc\n"}}, run_cfg,
       {"error: c.yaml: key 'vehicle.mass' = abc", "expected a number"}},
      {"cfg_wrong_type_vec3", F{{"c.yaml", "vehicle:\n  inertia: [1, 2]\n"}}, run_cfg,
       {"key 'vehicle.inertia' = [1, 2]", "sequence of 3 numbers"}},
      {"cfg_group_not_a_map", F{{"c.yaml", "vehicle: 3\n"}}, run_cfg, {"key 'vehicle' = 3", "map"}},
      {"cfg_wrong_type_bool", F{{"c.yaml", "branch:\n  present: maybe\n"}}, run_cfg,
       {"key 'branch.present' = maybe", "true or false"}},
      {"cfg_quoted_number", F{{"c.yaml", "vehicle:\n  mass: \"20\"\n"}}, run_cfg,
       {"key 'vehicle.mass' = \"20\"", "quoted string"}},
      {"cfg_misspelt_key", F{{"c.yaml", "vehicle:\n  mas: 20\n"}}, run_cfg,
       {"key 'vehicle.mas' = 20", "did you mean 'vehicle.mass'?"}},
      {"cfg_misplaced_key", F{{"c.yaml", "mass: 20\n"}}, run_cfg, {"key 'mass' = 20", "did you mean 'vehicle.mass'?"}},
      {"cfg_misspelt_group", F{{"c.yaml", "vehicel:\n  mass: 20\n"}}, run_cfg,
       {"key 'vehicel' = {mass: 20}", "did you mean 'vehicle'?"}},
      {"cfg_dotted_key", F{{"c.yaml", "vehicle.mass: 20\n"}}, run_cfg,
       {"key 'vehicle.mass' = 20", "dotted keys work with --set only"}},
      {"cfg_nan", F{{"c.yaml", "vehicle:\n  mass: .nan\n"}}, run_cfg, {"key 'vehicle.mass' = .nan", "finite"}},
      {"cfg_inf", F{{"c.yaml", "rotors:\n  speed_max: .inf\n"}}, run_cfg, {"key 'rotors.speed_max' = .inf", "finite"}},
      {"cfg_negative_mass", F{{"c.yaml", "vehicle:\n  mass: -19.12\n"}}, run_cfg,
       {"key 'vehicle.mass' = -19.12", "must be > 0"}},
      {"cfg_speed_min_above_max", F{{"c.yaml", "rotors:\n  speed_min: 2500\n"}}, run_cfg,
       {"key 'rotors.speed_min' = 2500", "must be < rotors.speed_max"}},
      {"cfg_unsafe_gain_k1", F{{"c.yaml", "controller:\n  gains:\n    roll:\n      k1: 0.5\n"}}, run_cfg,
       {"key 'controller.gains.roll.k1' = 0.5", "must be > k2", "--allow-unsafe-gains"}},
      {"cfg_binary_garbage", F{{"c.yaml", binaryGarbage()}}, run_cfg, {"error: c.yaml: ", "binary data"}},
      {"cfg_missing_file", F{}, {"run", "short.yaml", "--config", "nofile.yaml", "--out", "out"},
       {"error: nofile.yaml: ", "file not found"}},
      {"cfg_is_a_directory", F{{"adir/", ""}}, {"run", "short.yaml", "--config", "adir", "--out", "out"},
       {"error: adir: ", "is a directory"}},
      {"cfg_two_documents", F{{"c.yaml", "vehicle: {mass: 20}\n---\nvehicle: {mass: 21}\n"}}, run_cfg,
       {"error: c.yaml: ", "2 YAML documents"}},
      {"cfg_top_level_list", F{{"c.yaml", "- 1\n- 2\n"}}, run_cfg, {"error: c.yaml: ", "top level must be a map"}},
      {"cfg_duplicate_key", F{{"c.yaml", "vehicle:\n  mass: 20\n  mass: 21\n"}}, run_cfg,
       {"key 'vehicle.mass' = 21", "duplicate key"}},
      {"cfg_beyond_double", F{{"c.yaml", "vehicle:\n  mass: 1e400\n"}}, run_cfg,
       {"key 'vehicle.mass' = 1e400", "range of a double"}},
      // Scenario files.
      {"scn_start_underground",
       F{{"bad.yaml", "start:\n  position: [0, 0, 10]\nmission:\n  - {type: takeoff, altitude: 2, duration: 6}\n"}},
       run_bad, {"error: bad.yaml: key 'start.position' = [0.0, 0.0, 10.0]", "on or above the ground: z <= -0.35 m"}},
      {"scn_start_outside_the_flight_volume",
       F{{"bad.yaml", "start:\n  position: [600, 0, -1]\nmission:\n  - {type: hold, duration: 1}\n"}}, run_bad,
       {"key 'start.position' = [600.0, 0.0, -1.0]", "inside the flight volume, |p| < 500.0 m"}},
      {"scn_unknown_segment_type", F{{"bad.yaml", "mission:\n  - {type: hovr, duration: 1}\n"}}, run_bad,
       {"error: bad.yaml: key 'mission[0].type' = hovr", "did you mean 'hold'?"}},
      {"scn_unknown_segment_key", F{{"bad.yaml", "mission:\n  - {type: hold, duraton: 1}\n"}}, run_bad,
       {"key 'mission[0].duraton' = 1", "did you mean 'mission[0].duration'?"}},
      {"scn_missing_mission", F{{"bad.yaml", "name: x\n"}}, run_bad, {"key 'mission' = (missing)"}},
      {"scn_wrong_type", F{{"bad.yaml", "mission:\n  - {type: goto, position: [1, 2]}\n"}}, run_bad,
       {"key 'mission[0].position' = [1, 2]", "sequence of 3 numbers"}},
      {"scn_huge_segment_duration", F{{"bad.yaml", "mission:\n  - {type: hold, duration: 1e12}\n"}}, run_bad,
       {"key 'mission[0].duration' = 1e12", "1e+05"}},
      {"scn_huge_mission_duration",
       F{{"bad.yaml", "mission:\n  - {type: hold, duration: 99999}\n  - {type: hold, duration: 99999}\n"}}, run_bad,
       {"key 'mission' = 199998.0 s planned", "at most 1e+05 s"}},
      {"scn_empty_file", F{{"bad.yaml", ""}}, run_bad, {"error: bad.yaml: ", "empty"}},
      {"scn_not_a_map", F{{"bad.yaml", "[1, 2]\n"}}, run_bad, {"error: bad.yaml: ", "must be a map with 'mission'"}},
      {"scn_yaml_syntax", F{{"bad.yaml", "mission:\n  - {type: hold\n"}}, run_bad,
       {"error: bad.yaml: ", "YAML syntax error"}},
      {"scn_params_misspelt", F{{"bad.yaml", "params:\n  vehicle: {mas: 3}\nmission:\n  - {type: hold}\n"}}, run_bad,
       {"error: bad.yaml: key 'vehicle.mas' = 3", "did you mean 'vehicle.mass'?"}},
      {"scn_params_out_of_bounds",
       F{{"bad.yaml", "params:\n  uncertainty: {mass_scale: 5}\nmission:\n  - {type: hold}\n"}}, run_bad,
       {"key 'uncertainty.mass_scale' = 5", "[0.5, 2.0]"}},
      {"scn_missing_file", F{}, {"run", "gone.yaml", "--out", "out"}, {"error: gone.yaml: ", "file not found"}},
      // The faults section of scenario files.
      {"scn_fault_unknown_type", F{{"bad.yaml", withFaults("  - {type: rotor_los, at: 1}\n")}}, run_bad,
       {"error: bad.yaml: key 'faults[0].type' = rotor_los", "did you mean 'rotor_loss'?"}},
      {"scn_fault_missing_type", F{{"bad.yaml", withFaults("  - {at: 1}\n")}}, run_bad,
       {"key 'faults[0].type' = (missing)", "rotor_loss, rotor_stuck"}},
      {"scn_fault_no_trigger", F{{"bad.yaml", withFaults("  - {type: gust, speed: 3}\n")}}, run_bad,
       {"key 'faults[0].at' = (missing)", "after_contact"}},
      {"scn_fault_two_triggers", F{{"bad.yaml", withFaults("  - {type: gust, at: 1, after_contact: 2}\n")}}, run_bad,
       {"key 'faults[0].after_contact' = 2", "either at or after_contact"}},
      {"scn_fault_loss_above_one",
       F{{"bad.yaml", withFaults("  - {type: rotor_loss, rotor: 1, loss: 1.5, at: 1}\n")}}, run_bad,
       {"key 'faults[0].loss' = 1.5", "(0.0, 1.0]"}},
      {"scn_fault_rotor_out_of_range", F{{"bad.yaml", withFaults("  - {type: rotor_stuck, rotor: 7, at: 1}\n")}},
       run_bad, {"key 'faults[0].rotor' = 7", "[1.0, 6.0]"}},
      {"scn_fault_rotor_not_integer",
       F{{"bad.yaml", withFaults("  - {type: rotor_loss, rotor: 1.5, loss: 0.3, at: 1}\n")}}, run_bad,
       {"key 'faults[0].rotor' = 1.5", "integer"}},
      {"scn_fault_rotor_missing", F{{"bad.yaml", withFaults("  - {type: rotor_loss, loss: 0.3, at: 1}\n")}}, run_bad,
       {"key 'faults[0].rotor' = (missing)", "1..4 main rotors"}},
      {"scn_fault_misspelt_key", F{{"bad.yaml", withFaults("  - {type: gust, at: 1, sped: 3}\n")}}, run_bad,
       {"key 'faults[0].sped' = 3", "did you mean 'faults[0].speed'?"}},
      {"scn_fault_key_of_other_type", F{{"bad.yaml", withFaults("  - {type: gust, at: 1, loss: 0.3}\n")}}, run_bad,
       {"key 'faults[0].loss' = 0.3", "unknown key"}},
      {"scn_fault_negative_start", F{{"bad.yaml", withFaults("  - {type: gust, at: -1}\n")}}, run_bad,
       {"key 'faults[0].at' = -1", "[0.0, 1e+05]"}},
      {"scn_fault_contact_without_cut", F{{"bad.yaml", withFaults("  - {type: gust, after_contact: 1}\n")}}, run_bad,
       {"key 'faults[0].after_contact' = 1", "needs a cut segment"}},
      {"scn_fault_cut_fault_without_cut", F{{"bad.yaml", withFaults("  - {type: saw_jam, at: 1}\n")}}, run_bad,
       {"key 'faults[0].type' = saw_jam", "needs a cut segment"}},
      {"scn_fault_delay_too_long", F{{"bad.yaml", withFaults("  - {type: estimate_delay, delay: 1, at: 0}\n")}},
       run_bad, {"key 'faults[0].delay' = 1", "(0.0, 0.5]"}},
      {"scn_fault_zero_steps", F{{"bad.yaml", withFaults("  - {type: dropped_step, steps: 0, at: 1}\n")}}, run_bad,
       {"key 'faults[0].steps' = 0", "[1.0, 1e+05]"}},
      {"scn_fault_gust_zero_length", F{{"bad.yaml", withFaults("  - {type: gust, at: 1, duration: 0}\n")}}, run_bad,
       {"key 'faults[0].duration' = 0", "(0.0, 60.0]"}},
      {"scn_fault_bias_wrong_type",
       F{{"bad.yaml", withFaults("  - {type: sensor_bias, at: 1, position: 0.01}\n")}}, run_bad,
       {"key 'faults[0].position' = 0.01", "sequence of 3 numbers"}},
      {"scn_faults_not_a_list", F{{"bad.yaml", withFaults("  type: gust\n")}}, run_bad,
       {"key 'faults' = {type: gust}", "must be a list of faults"}},
      {"scn_fault_not_a_map", F{{"bad.yaml", withFaults("  - gust\n")}}, run_bad,
       {"key 'faults[0]' = gust", "must be a map with a 'type'"}},
      {"faults_unknown_controller", F{}, {"faults", "short.yaml", "--controller", "lqr9", "--out", "out"},
       {"error: --controller: key 'controller' = lqr9", "must be one of: ndo_nftsm"}},
      {"faults_zero_threads", F{}, {"faults", "short.yaml", "--threads", "0", "--out", "out"},
       {"error: --threads: key 'threads' = 0", "[1, 256]"}},
      {"faults_bad_scenario_file", F{{"bad.yaml", withFaults("  - {type: gust, at: 1, sped: 3}\n")}},
       {"faults", "bad.yaml", "--out", "out"}, {"key 'faults[0].sped' = 3"}},
      // Command lines.
      {"cli_unknown_preset", F{}, runWith({"--preset", "foo"}), {"key 'preset' = foo", "default, paper"}},
      {"cli_unknown_controller", F{}, runWith({"--controller", "lqr9"}),
       {"key 'controller' = lqr9", "must be one of: ndo_nftsm, nftsm"}},
      {"cli_unknown_scenario", F{}, {"run", "nosuch", "--out", "out"},
       {"key 'scenario' = nosuch", "hover, circle, cut"}},
      {"cli_set_without_equals", F{}, runWith({"--set", "foo"}), {"error: --set: foo: ", "KEY=VALUE"}},
      {"cli_set_not_a_number", F{}, runWith({"--set", "vehicle.mass=abc"}),
       {"error: --set: key 'vehicle.mass' = abc", "expected a number"}},
      {"cli_set_unknown_key", F{}, runWith({"--set", "vehicle.mas=20"}),
       {"key 'vehicle.mas' = 20", "did you mean 'vehicle.mass'?"}},
      {"cli_set_zero_mass", F{}, runWith({"--set", "vehicle.mass=0"}), {"key 'vehicle.mass' = 0", "must be > 0"}},
      {"cli_set_tiny_mass", F{}, runWith({"--set", "vehicle.mass=1e-300"}),
       {"key 'vehicle.mass' = 1e-300", "thrust-to-weight ratio of at most 20"}},
      {"cli_set_zero_inertia", F{}, runWith({"--set", "vehicle.inertia=[0, 0, 0]"}),
       {"key 'vehicle.inertia' = [0, 0, 0]", "must be > 0"}},
      {"cli_set_unsafe_gain_k2", F{}, runWith({"--set", "controller.gains.x.k2=2.5"}),
       {"key 'controller.gains.x.k2' = 2.5", "must be in (1, 2)", "--allow-unsafe-gains"}},
      {"cli_set_huge_duration", F{}, runWith({"--set", "simulation.duration_max=1e12"}),
       {"key 'simulation.duration_max' = 1e12", "86400"}},
      {"cli_out_under_a_file", F{{"afile", "x"}}, {"run", "short.yaml", "--out", "afile/sub"},
       {"error: --out: ", "'afile/sub'"}},
      {"cli_out_is_a_file", F{{"afile", "x"}}, {"run", "short.yaml", "--out", "afile"},
       {"error: --out: ", "'afile' exists and is not a directory"}},
      {"cli_out_empty", F{}, {"run", "short.yaml", "--out", ""}, {"error: --out: key 'out' = \"\""}},
      {"cli_log_rate_not_a_number", F{}, runWith({"--log-rate", "abc"}), {"--log-rate", "abc"}},
      {"cli_log_rate_out_of_bounds", F{}, runWith({"--log-rate", "1e9"}),
       {"error: --log-rate: key 'log_rate' = 1e+09", "[1, 10000] Hz"}},
      {"cli_log_rate_zero", F{}, runWith({"--log-rate", "0"}), {"error: --log-rate: key 'log_rate' = 0", "[1, 10000] Hz"}},
      {"cli_log_rate_above_the_control_rate", F{}, runWith({"--log-rate", "5000"}),
       {"error: --log-rate: key 'log_rate' = 5000", "<= controller.rate_inner (1000.0 Hz)", "one row per control step"}},
      {"cli_set_log_rate_above_the_control_rate", F{}, runWith({"--set", "simulation.log_rate=2000"}),
       {"key 'simulation.log_rate' = 2000", "<= controller.rate_inner"}},
      {"cli_seed_negative", F{}, runWith({"--seed", "-1"}), {"error: --seed: key 'seed' = -1", "whole number"}},
      {"cli_unknown_option", F{}, runWith({"--bogus"}), {"error: command line: ", "--bogus"}},
      {"cli_no_subcommand", F{}, {}, {"error: command line: ", "subcommand"}},
      {"params_unknown_preset", F{}, {"params", "--preset", "foo"}, {"key 'preset' = foo"}},
      {"params_misspelt_config", F{{"c.yaml", "vehicle:\n  mas: 20\n"}}, {"params", "--config", "c.yaml"},
       {"error: c.yaml: key 'vehicle.mas' = 20", "did you mean 'vehicle.mass'?"}},
      {"params_unknown_scenario", F{}, {"params", "--scenario", "nosuch"}, {"key 'scenario' = nosuch"}},
      {"cli_unknown_engine", F{}, runWith({"--engine", "ode"}), {"error: --engine: key 'engine' = ode", "native"}},
      {"cli_empty_engine", F{}, runWith({"--engine", ""}), {"error: --engine: key 'engine' = ", "must be one of"}},
      {"cli_bad_contact_point", F{}, runWith({"--set", "contact.contact_point=edge"}),
       {"key 'contact.contact_point' = \"edge\"", "must be one of tip, rim"}},
      {"cli_bad_detection_method", F{}, runWith({"--set", "detection.method=psychic"}),
       {"key 'detection.method' = \"psychic\"", "must be one of auto, signals, ideal"}},
      {"cli_bad_feed_control", F{}, runWith({"--set", "controller.feed_control=admittance"}),
       {"key 'controller.feed_control' = \"admittance\"", "must be one of: position, force"}},
      {"cli_bad_cut_pitch", F{}, runWith({"--set", "controller.cut_pitch=level"}),
       {"key 'controller.cut_pitch' = \"level\"", "must be one of: zero, hold"}},
      {"cli_bad_land_detector", F{}, runWith({"--set", "land_detector.touchdown_height=0.2"}),
       {"key 'land_detector.touchdown_height' = 0.2", "must be <= land_detector.liftoff_height"}},
      {"bench_unknown_engine", F{}, {"bench", "short.yaml", "--engines", "native,ode"},
       {"error: --engines: key 'engines' = ode", "must be one of"}},
      {"compare_unknown_engine", F{}, {"compare", "short.yaml", "--engine", "ode", "--out", "out"},
       {"error: --engine: key 'engine' = ode", "must be one of"}},
      {"montecarlo_unknown_engine", F{}, {"montecarlo", "short.yaml", "--runs", "2", "--engine", "ode", "--out", "out"},
       {"error: --engine: key 'engine' = ode", "must be one of"}},
      {"faults_unknown_engine", F{}, {"faults", "short.yaml", "--engine", "ode", "--out", "out"},
       {"error: --engine: key 'engine' = ode", "must be one of"}},
      {"mjcf_bad_set", F{}, {"export-mjcf", "--set", "vehicle.mass=-1"}, {"key 'vehicle.mass' = -1", "must be > 0"}},
      {"mjcf_unknown_scenario", F{}, {"export-mjcf", "--scenario", "nosuch"}, {"key 'scenario' = nosuch"}},
  };
}

class BadInput : public CliTest, public ::testing::WithParamInterface<BadCase> {};

TEST_P(BadInput, ExitsTwoWithOneErrorLineAndWritesNothing) {
  const BadCase& c = GetParam();
  for (const auto& [name, text] : c.files) write(name, text);
  const auto before = snapshot(work_);
  const RunResult r = amfce(c.args);
  EXPECT_EQ(r.code, 2) << "stderr:\n" << r.err;
  ASSERT_EQ(r.err_lines.size(), 1u) << "stderr:\n" << joinLines(r.err_lines);
  const std::string& line = r.err_lines[0];
  EXPECT_EQ(line.rfind("error: ", 0), 0u) << line;
  for (const auto& e : c.expect) EXPECT_NE(line.find(e), std::string::npos) << "missing '" << e << "' in:\n" << line;
  EXPECT_EQ(r.out, "") << "nothing on stdout for bad input";
  EXPECT_EQ(snapshot(work_), before) << "bad input created or changed files";
}

INSTANTIATE_TEST_SUITE_P(Rejects, BadInput, ::testing::ValuesIn(badCases()),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return i.param.name; });

TEST_F(CliTest, SeveralProblemsGiveOneLineEach) {
  write("c.yaml", "vehicle:\n  mas: 20\n  inertia: [1, 2]\nrotors:\n  speed_max: -1\n");
  const auto before = snapshot(work_);
  const RunResult r = amfce({"run", "short.yaml", "--config", "c.yaml", "--set", "ground.stiffness=abc", "--out", "out"});
  EXPECT_EQ(r.code, 2);
  ASSERT_EQ(r.err_lines.size(), 4u) << joinLines(r.err_lines);
  for (const auto& l : r.err_lines) EXPECT_EQ(l.rfind("error: ", 0), 0u) << l;
  EXPECT_NE(r.err.find("key 'vehicle.mas' = 20"), std::string::npos);
  EXPECT_NE(r.err.find("key 'vehicle.inertia' = [1, 2]"), std::string::npos);
  EXPECT_NE(r.err.find("key 'rotors.speed_max' = -1"), std::string::npos);
  EXPECT_NE(r.err.find("error: --set: key 'ground.stiffness' = abc"), std::string::npos);
  EXPECT_EQ(snapshot(work_), before);
}

TEST_F(CliTest, CommandLineAndSetupProblemsAreAllReported) {
  const auto before = snapshot(work_);
  const RunResult r = amfce({"run", "short.yaml", "--seed", "-3", "--controller", "lqr9", "--set", "vehicle.mass=-1",
                             "--out", "out"});
  EXPECT_EQ(r.code, 2);
  ASSERT_EQ(r.err_lines.size(), 3u) << joinLines(r.err_lines);
  EXPECT_NE(r.err_lines[0].find("key 'seed' = -3"), std::string::npos) << r.err_lines[0];
  EXPECT_NE(r.err_lines[1].find("key 'controller' = lqr9"), std::string::npos) << r.err_lines[1];
  EXPECT_NE(r.err_lines[2].find("key 'vehicle.mass' = -1"), std::string::npos) << r.err_lines[2];
  EXPECT_EQ(snapshot(work_), before);
}

// A result file that cannot be written (here log.csv is in the way as a directory) fails the
// run with 2 and removes the files of this run already written: no partial result set.
TEST_F(CliTest, WriteFailureLeavesNoPartialResults) {
  write("out/", "");
  write("out/log.csv/", "");
  write("out/log.csv/x", "in the way");
  const auto before = snapshot(work_);
  const RunResult r = amfce({"run", "short.yaml", "--out", "out", "--force", "--quiet"});
  EXPECT_EQ(r.code, 2);
  ASSERT_EQ(r.err_lines.size(), 1u) << joinLines(r.err_lines);
  EXPECT_EQ(r.err_lines[0].rfind("error: --out: ", 0), 0u) << r.err_lines[0];
  EXPECT_NE(r.err_lines[0].find("log.csv"), std::string::npos) << r.err_lines[0];
  EXPECT_EQ(snapshot(work_), before) << "config.yaml or a temporary file was left behind";
}

// --- what must work -----------------------------------------------------------------------------

TEST_F(CliTest, ShortRunCompletesWithExitZero) {
  const RunResult r = amfce({"run", "short.yaml", "--out", "out"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("completed"), std::string::npos) << r.out;
  for (const char* f : {"config.yaml", "log.csv", "log.schema.json", "metrics.json"})
    EXPECT_TRUE(fs::is_regular_file(work_ / "out" / f)) << f;
  // Nothing else: no temporary or probe files left in the directory.
  EXPECT_EQ(std::distance(fs::directory_iterator(work_ / "out"), fs::directory_iterator()), 4);
  const YAML::Node m = YAML::LoadFile((work_ / "out" / "metrics.json").string());
  EXPECT_EQ(m["scenario"].as<std::string>(), "short");  // the file's stem
  EXPECT_EQ(m["status"].as<std::string>(), "completed");
  // The schema beside the log names its header's columns in order.
  const YAML::Node schema = YAML::LoadFile((work_ / "out" / "log.schema.json").string());
  std::string header = readAll(work_ / "out" / "log.csv");
  header = header.substr(0, header.find('\n'));
  std::string names;
  for (const YAML::Node& c : schema["columns"]) {
    if (!names.empty()) names += ',';
    names += c["name"].as<std::string>();
  }
  EXPECT_EQ(names, header);
}

// Bounded input: a file over 1 MiB is refused in one line before it is parsed, and a file of many
// problems prints the first 50 and how many more, not one line each (100 000 unknown keys took
// 29 s and printed 100 000 lines).
TEST_F(CliTest, LargeFilesAndManyProblemsAreBounded) {
  std::string big;
  for (int i = 0; i < 110000; ++i) {  // 1.1 MB
    big += 'k';
    big += std::to_string(1000000 + i);
    big += ": 1\n";
  }
  write("big.yaml", big);
  const RunResult b = amfce({"params", "--config", "big.yaml"});
  EXPECT_EQ(b.code, 2);
  ASSERT_EQ(b.err_lines.size(), 1u);
  EXPECT_NE(b.err_lines[0].find("big.yaml: is larger than 1 MiB"), std::string::npos) << b.err_lines[0];
  write("many.yaml", big.substr(0, 20000 * 12));  // 20 000 unknown keys of 12 bytes, 240 kB
  const RunResult m = amfce({"params", "--config", "many.yaml"});
  EXPECT_EQ(m.code, 2);
  ASSERT_EQ(m.err_lines.size(), 51u);
  EXPECT_EQ(m.err_lines[0], "error: many.yaml: key 'k1000000' = 1: unknown key 'k1000000'");
  EXPECT_EQ(m.err_lines[50], "error: 19950 more problems not shown (20000 in all; the first 50 above)");
  // A flow list of 520 000 numbers under the size cap (yaml-cpp took 275 MB and 2 s for it) is
  // refused before it is parsed.
  std::string flow = "vehicle:\n  inertia: [1";
  for (int i = 1; i < 520000; ++i) flow += ",1";
  write("flow.yaml", flow + "]\n");
  const RunResult f = amfce({"params", "--config", "flow.yaml"});
  EXPECT_EQ(f.code, 2);
  ASSERT_EQ(f.err_lines.size(), 1u) << f.err;
  EXPECT_NE(f.err_lines[0].find("flow.yaml: has 520001 lines and commas; more than 100000"), std::string::npos) << f.err_lines[0];
}

// A rule across keys (detection.force_off < detection.force_on) names where the offending value
// came from: the --config file, --set, or the source of the other key when it kept its default.
TEST_F(CliTest, CrossKeyErrorsNameTheSourceOfTheValue) {
  write("c.yaml", "detection:\n  force_off: 10\n");
  const RunResult f = amfce({"run", "short.yaml", "--config", "c.yaml", "--out", "out"});
  EXPECT_EQ(f.code, 2);
  ASSERT_EQ(f.err_lines.size(), 1u) << f.err;
  EXPECT_EQ(f.err_lines[0].rfind("error: c.yaml: key 'detection.force_off' = 10", 0), 0u) << f.err_lines[0];
  const RunResult s = amfce({"run", "short.yaml", "--config", "c.yaml", "--set", "detection.force_off=9", "--out", "out"});
  ASSERT_EQ(s.err_lines.size(), 1u) << s.err;
  EXPECT_EQ(s.err_lines[0].rfind("error: --set: key 'detection.force_off' = 9", 0), 0u) << s.err_lines[0];
  const RunResult o = amfce({"run", "short.yaml", "--set", "detection.force_on=1", "--out", "out"});
  ASSERT_EQ(o.err_lines.size(), 1u) << o.err;
  EXPECT_EQ(o.err_lines[0].rfind("error: --set: key 'detection.force_off' = 2.5", 0), 0u) << o.err_lines[0];
  EXPECT_FALSE(fs::exists(work_ / "out"));
}

// What did not happen is null in metrics.json, never a number, and the summary leaves it out: a
// flight without a cut has no cutting or recovery phase, no contact, no release, no recovery time.
TEST_F(CliTest, MetricsAreNullForWhatDidNotHappen) {
  const RunResult r = amfce({"run", "short.yaml", "--out", "out"});
  ASSERT_EQ(r.code, 0) << r.err;
  const YAML::Node m = YAML::LoadFile((work_ / "out" / "metrics.json").string());
  EXPECT_TRUE(m["phases"]["free_flight"].IsMap());
  EXPECT_TRUE(m["phases"]["cutting"].IsNull());
  EXPECT_TRUE(m["phases"]["recovery"].IsNull());
  EXPECT_FALSE(m["cut"]["completed"].as<bool>());
  for (const char* k : {"t_contact_s", "t_release_s", "duration_s", "max_roll_pitch_dev_deg", "max_rotor_speed_ratio"})
    EXPECT_TRUE(m["cut"][k].IsNull()) << k;
  EXPECT_TRUE(m["recovery_time_s"].IsNull());
  EXPECT_TRUE(m["recovery_band_m"].IsNull());
  EXPECT_EQ(m["recovery_note"].as<std::string>(), "no cut through");
  EXPECT_TRUE(m["estimation"]["cutting"].IsNull());
  EXPECT_EQ(r.out.find("cutting"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("recovery"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("free_flight"), std::string::npos) << r.out;
}

TEST_F(CliTest, DefaultOutputDirectoryIsResultsScenario) {
  const RunResult r = amfce({"run", "short.yaml", "--quiet", "--seed", "7"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");  // --quiet
  ASSERT_TRUE(fs::is_regular_file(work_ / "results" / "short" / "metrics.json"));
  const YAML::Node m = YAML::LoadFile((work_ / "results" / "short" / "metrics.json").string());
  EXPECT_EQ(m["seed"].as<unsigned long>(), 7u);
}

TEST_F(CliTest, EmptyConfigFileIsAccepted) {
  write("empty.yaml", "");
  write("comments.yaml", "# nothing to override\n");
  const RunResult r = amfce({"run", "short.yaml", "--config", "empty.yaml", "--config", "comments.yaml", "--out", "out"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST_F(CliTest, UnsafeGainsRunWithAllowUnsafeGains) {
  write("c.yaml", "controller:\n  gains:\n    roll:\n      k1: 0.5\n");
  const RunResult r = amfce({"run", "short.yaml", "--config", "c.yaml", "--set", "controller.gains.x.k2=1.5",
                             "--set", "controller.gains.z.delta=0.6", "--allow-unsafe-gains", "--out", "out"});
  EXPECT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(r.err_lines.size(), 2u) << joinLines(r.err_lines);  // k2 = 1.5 is fine; k1 and delta are not
  EXPECT_EQ(r.err_lines[0].rfind("warning: gains: key 'controller.gains.roll.k1' = 0.5", 0), 0u) << r.err_lines[0];
  EXPECT_EQ(r.err_lines[1].rfind("warning: gains: key 'controller.gains.z.delta' = 0.6", 0), 0u) << r.err_lines[1];
  EXPECT_TRUE(fs::is_regular_file(work_ / "out" / "log.csv"));
}

TEST_F(CliTest, ListNamesScenariosPresetsControllersSegmentAndFaultTypes) {
  const RunResult r = amfce({"list"});
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");
  for (const char* n : {"hover", "circle", "cut", "default", "paper", "ndo_nftsm", "nftsm", "takeoff", "circle",
                        "land", "rotor_loss", "dropped_step"})
    EXPECT_NE(r.out.find(std::string("  ") + n + "  "), std::string::npos) << n << " in:\n" << r.out;
  // Each type with the keys a scenario file gives it.
  EXPECT_NE(r.out.find("[rotor, loss, duration]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[position, yaw_deg, duration]"), std::string::npos) << r.out;
}

TEST_F(CliTest, ParamsOutputReadsBackAndReprintsIdentically) {
  const RunResult a = amfce({"params"});
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(a.err, "");
  write("p.yaml", a.out);
  const RunResult b = amfce({"params", "--config", "p.yaml"});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(b.out, a.out);
  // The same with a scenario's changes and an override: the printed tree is complete.
  const RunResult c = amfce({"params", "--scenario", "cut", "--set", "vehicle.mass=20.5"});
  ASSERT_EQ(c.code, 0) << c.err;
  write("q.yaml", c.out);
  const RunResult d = amfce({"params", "--config", "q.yaml"});
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(d.out, c.out);
  EXPECT_NE(d.out.find("mass: 20.5"), std::string::npos);
  EXPECT_NE(d.out.find("mass_scale: 1.04"), std::string::npos);
}

TEST_F(CliTest, ParamsPaperPresetPrintsTable2AndWarnsOnceForYk2) {
  const RunResult r = amfce({"params", "--preset", "paper"});
  EXPECT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(r.err_lines.size(), 1u) << joinLines(r.err_lines);
  EXPECT_EQ(r.err_lines[0].rfind("warning: ", 0), 0u) << r.err_lines[0];
  EXPECT_NE(r.err_lines[0].find("key 'controller.gains.y.k2' = 2.1"), std::string::npos) << r.err_lines[0];
  EXPECT_NE(r.out.find("preset 'paper'"), std::string::npos);

  YAML::Node doc = YAML::Load(r.out);
  const YAML::Node g = doc["controller"]["gains"];
  // Table 2 as printed (a few entries by value) and Table 1's gamma.
  EXPECT_EQ(doc["controller"]["gamma"].as<double>(), 0.72);
  EXPECT_EQ(g["y"]["k2"].as<double>(), 2.1);
  EXPECT_EQ(g["y"]["eta"].as<double>(), 44.0);
  EXPECT_EQ(g["z"]["k2"].as<double>(), 1.8);
  EXPECT_EQ(g["x"]["mu"].as<double>(), 0.32);
  EXPECT_EQ(g["roll"]["L"].as<double>(), 150.0);
  EXPECT_EQ(g["roll"]["lambda"].as<double>(), 0.1);
  EXPECT_EQ(g["pitch"]["k1"].as<double>(), 26.0);
  // ... and every gain equal to the library's Table 2.
  amfce::Config printed;
  std::vector<amfce::Problem> problems;
  ASSERT_TRUE(doc["run"]);  // which scenario the tree is of (none here), and the preset
  EXPECT_EQ(doc["run"]["scenario"].as<std::string>(), "");
  EXPECT_EQ(doc["run"]["preset"].as<std::string>(), "paper");
  doc.remove("run");
  amfce::applyYaml(doc, printed, "params output", problems);
  ASSERT_TRUE(problems.empty()) << amfce::formatProblem(problems.front(), "params output");
  EXPECT_EQ(amfce::dumpYaml(printed.controller.gains), amfce::dumpYaml(amfce::paperGains()));
}

TEST_F(CliTest, NonEmptyOutNeedsForce) {
  write("out/", "");
  write("out/old.txt", "keep me");
  const auto before = snapshot(work_);
  const RunResult r = amfce({"run", "short.yaml", "--out", "out"});
  EXPECT_EQ(r.code, 2);
  ASSERT_EQ(r.err_lines.size(), 1u) << joinLines(r.err_lines);
  EXPECT_EQ(r.err_lines[0].rfind("error: --out: ", 0), 0u) << r.err_lines[0];
  EXPECT_NE(r.err_lines[0].find("'out' is not empty (use --force"), std::string::npos) << r.err_lines[0];
  EXPECT_EQ(snapshot(work_), before);

  const RunResult f = amfce({"run", "short.yaml", "--out", "out", "--force"});
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_TRUE(fs::is_regular_file(work_ / "out" / "log.csv"));
  EXPECT_EQ(readAll(work_ / "out" / "old.txt"), "keep me");
  // An existing empty directory needs no --force.
  write("empty_out/", "");
  EXPECT_EQ(amfce({"run", "short.yaml", "--out", "empty_out", "--quiet"}).code, 0);
}

TEST_F(CliTest, RerunFromSavedConfigReproducesTheRun) {
  const RunResult a = amfce({"run", "short.yaml", "--out", "r1", "--seed", "3", "--set", "environment.wind=[1, -0.5, 0]"});
  ASSERT_EQ(a.code, 0) << a.err;
  const RunResult b = amfce({"run", "short.yaml", "--config", "r1/config.yaml", "--out", "r2", "--seed", "3"});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_TRUE(readAll(work_ / "r1" / "log.csv") == readAll(work_ / "r2" / "log.csv")) << "log.csv differs";
  EXPECT_EQ(readAll(work_ / "r1" / "config.yaml"), readAll(work_ / "r2" / "config.yaml"));
  auto withoutWallTime = [](const std::string& text) {
    std::string s;
    int dropped = 0;
    for (const auto& l : lines(text)) {
      if (l.find("\"wall_time_s\":") != std::string::npos) {
        ++dropped;
        continue;
      }
      s += l + "\n";
    }
    EXPECT_EQ(dropped, 1);
    return s;
  };
  EXPECT_EQ(withoutWallTime(readAll(work_ / "r1" / "metrics.json")),
            withoutWallTime(readAll(work_ / "r2" / "metrics.json")));
}

// `amfce faults` on the short flight (no cut: the cut faults are left out, the others start
// half way): 25 cases, one controller; the table in faults.csv and faults.md, nothing else.
TEST_F(CliTest, FaultsWritesTheSurvivalTable) {
  const RunResult r = amfce({"faults", "short.yaml", "--controller", "pid", "--out", "out", "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  // stderr (not a terminal): a progress line per tenth of the 25 flights, the last one complete.
  ASSERT_GE(r.err_lines.size(), 2u) << r.err;
  ASSERT_LE(r.err_lines.size(), 11u) << r.err;
  for (const auto& l : r.err_lines) EXPECT_EQ(l.rfind("faults short: ", 0), 0u) << l;
  EXPECT_EQ(r.err_lines.back().rfind("faults short: 25/25 flights (100.0 %), ", 0), 0u) << r.err_lines.back();
  EXPECT_EQ(amfce({"faults", "short.yaml", "--controller", "pid", "--out", "quiet", "--quiet"}).err, "");
  EXPECT_NE(r.out.find("rotor_loss"), std::string::npos) << r.out;
  for (const char* f : {"faults.csv", "faults.md", "config.yaml"}) EXPECT_TRUE(fs::is_regular_file(work_ / "out" / f)) << f;
  EXPECT_EQ(std::distance(fs::directory_iterator(work_ / "out"), fs::directory_iterator()), 3);
  const auto csv = lines(readAll(work_ / "out" / "faults.csv"));
  ASSERT_EQ(csv.size(), 26u);  // header, the healthy run, 8 faults x 3 severities
  EXPECT_EQ(csv[0].rfind("fault,severity,trigger,controller,status,", 0), 0u) << csv[0];
  EXPECT_EQ(csv[1].rfind("none,healthy,", 0), 0u) << csv[1];
  for (const char* t : {"saw_jam", "branch_break", "contact_loss"}) EXPECT_EQ(readAll(work_ / "out" / "faults.csv").find(t), std::string::npos) << t;
  const std::string md = readAll(work_ / "out" / "faults.md");
  EXPECT_NE(md.find("| pid | "), std::string::npos);
  // A second time needs --force.
  EXPECT_EQ(amfce({"faults", "short.yaml", "--controller", "pid", "--out", "out", "--quiet"}).code, 2);
}

// A scenario file's faults act in `amfce run`: a rotor stopped for good leaves it at 0 rad/s.
TEST_F(CliTest, RunAppliesTheScenarioFilesFaults) {
  write("f.yaml", std::string(kShortScenario) + "faults:\n  - {type: rotor_stuck, rotor: 6, at: 0.5}\n");
  const RunResult r = amfce({"run", "f.yaml", "--out", "out", "--quiet"});
  EXPECT_EQ(r.code, 0) << r.err;
  const auto rows = lines(readAll(work_ / "out" / "log.csv"));
  ASSERT_GT(rows.size(), 100u);
  std::vector<std::string> head;
  {
    std::istringstream in(rows[0]);
    for (std::string c; std::getline(in, c, ',');) head.push_back(c);
  }
  const auto w6 = std::find(head.begin(), head.end(), "w6") - head.begin();
  const auto t = std::find(head.begin(), head.end(), "t") - head.begin();
  int checked = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    std::vector<std::string> v;
    std::istringstream in(rows[i]);
    for (std::string c; std::getline(in, c, ',');) v.push_back(c);
    if (std::stod(v[t]) > 0.51) {
      EXPECT_EQ(std::stod(v[w6]), 0.0) << rows[i];
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST_F(CliTest, ScenarioFileRunsLikeTheBuiltin) {
  // hover (~37 s simulated, a few hundredths of a second): `run hover` and `run scenarios/hover.yaml`.
  const std::string file = std::string(AMFCE_SOURCE_DIR) + "/scenarios/hover.yaml";
  const RunResult a = amfce({"run", "hover", "--out", "a", "--quiet"});
  const RunResult b = amfce({"run", file, "--out", "b", "--quiet"});
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_TRUE(readAll(work_ / "a" / "log.csv") == readAll(work_ / "b" / "log.csv"));
  // The same tree; the run sections differ only in how the scenario was named.
  std::string ca = readAll(work_ / "a" / "config.yaml"), cb = readAll(work_ / "b" / "config.yaml");
  const std::string na = "scenario: \"hover\"", nb = "scenario: \"" + file + "\"";
  ASSERT_NE(ca.find(na), std::string::npos);
  ASSERT_NE(cb.find(nb), std::string::npos);
  cb.replace(cb.find(nb), nb.size(), na);
  EXPECT_EQ(ca, cb);
}

// A result set's config.yaml records how the run was made (scenario, preset, controller, engine,
// seed): `run --config DIR/config.yaml` alone flies the same run, log byte for byte; a flag on the
// command line still wins. A parameter dump of another scenario, or of none, is refused rather
// than silently replacing the scenario's own parameter changes.
TEST_F(CliTest, ConfigOfAResultSetRepeatsTheRun) {
  const RunResult a = amfce({"run", "hover", "--controller", "pid", "--seed", "7", "--out", "a", "--quiet"});
  ASSERT_EQ(a.code, 0) << a.err;
  const std::string cfg = (work_ / "a" / "config.yaml").string();
  const RunResult b = amfce({"run", "--config", cfg, "--out", "b", "--quiet"});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_TRUE(readAll(work_ / "a" / "log.csv") == readAll(work_ / "b" / "log.csv"));
  EXPECT_NE(readAll(work_ / "b" / "metrics.json").find("\"controller\": \"pid\""), std::string::npos);
  const RunResult c = amfce({"run", "--config", cfg, "--controller", "ndo_nftsm", "--out", "c", "--quiet"});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_FALSE(readAll(work_ / "a" / "log.csv") == readAll(work_ / "c" / "log.csv"));

  const RunResult p = amfce({"params"});
  ASSERT_EQ(p.code, 0) << p.err;
  write("p.yaml", p.out);
  const RunResult d = amfce({"run", "cut", "--config", "p.yaml", "--out", "d"});
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("error: p.yaml: key 'run.scenario' = \"\""), std::string::npos) << d.err;
  EXPECT_NE(d.err.find("amfce params --scenario cut"), std::string::npos) << d.err;
  EXPECT_FALSE(std::filesystem::exists(work_ / "d"));
  const RunResult q = amfce({"params", "--scenario", "hover"});
  write("q.yaml", q.out);
  const RunResult e = amfce({"run", "cut", "--config", "q.yaml", "--out", "e"});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("key 'run.scenario' = \"hover\""), std::string::npos) << e.err;
  const RunResult f = amfce({"run", "--config", "q.yaml", "--out", "f", "--quiet"});
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_TRUE(readAll(work_ / "f" / "log.csv") == readAll(work_ / "c" / "log.csv"));  // hover, ndo_nftsm, seed 0
  write("r.yaml", "run:\n  scenario: hover\n  controller: lqr\n");
  const RunResult g = amfce({"run", "--config", "r.yaml", "--out", "g"});
  EXPECT_EQ(g.code, 2);
  EXPECT_NE(g.err.find("error: r.yaml: key 'run.controller' = lqr: must be one of"), std::string::npos) << g.err;
}

}  // namespace

namespace {

// SIGTERM (a job scheduler's stop, `kill`) behaves as SIGINT (Ctrl-C) in a Monte Carlo campaign:
// the runs in flight finish, the finished ones are written with the summary marked interrupted,
// and the exit code is 128 + the signal. The test signals only the process it started, by its id.
TEST_F(CliTest, MonteCarloStopsCleanlyOnSigtermAndSigint) {
  for (const auto& [sig, code] : {std::pair<const char*, int>{"TERM", 143}, {"INT", 130}}) {
    const std::string out = std::string("mc_") + sig;
    const std::string cmd = "cd " + quote(work_.string()) + " && { " + quote(AMFCE_BINARY) +
                            " montecarlo short.yaml --runs 100000 --threads 2 --quiet --out " + out +
                            " < /dev/null > /dev/null 2> " + quote((cap_ / "stderr").string()) +
                            " & pid=$!; sleep 2; kill -" + sig + " $pid; wait $pid; exit $?; }";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), code) << sig;  // (the shell's 128 + signal too if it killed it:
    const std::string summary = readAll(work_ / out / "summary.json");
    // the summary, written only by the handled stop, tells them apart)
    EXPECT_NE(summary.find("\"interrupted\": true"), std::string::npos) << sig << "\n" << summary;
    const std::vector<std::string> rows = lines(readAll(work_ / out / "runs.csv"));
    EXPECT_GE(rows.size(), 1u) << sig;            // the header and the runs finished in 2 s
    EXPECT_LT(rows.size(), 100001u) << sig;
    EXPECT_NE(readAll(cap_ / "stderr").find("interrupted: "), std::string::npos) << sig;
  }
}

}  // namespace

namespace {

// Two writers into one output directory: the first holds a lock on it until its results are
// written, so a second `run --force` started meanwhile is refused (exit 2, one line) instead of
// mixing its files with the first's; the first (a long campaign, then stopped by the test with
// SIGINT, exit 130) still writes its set.
TEST_F(CliTest, SecondWriterIntoTheSameDirectoryIsRefused) {
  const std::string cmd = "cd " + quote(work_.string()) + " && { " + quote(AMFCE_BINARY) +
                          " montecarlo short.yaml --runs 100000 --threads 2 --quiet --out same < /dev/null > /dev/null 2>&1" +
                          " & pid=$!; sleep 2; " + quote(AMFCE_BINARY) + " run short.yaml --out same --force --quiet" +
                          " < /dev/null > /dev/null 2> " + quote((cap_ / "stderr").string()) +
                          "; second=$?; kill -INT $pid; wait $pid; first=$?; exit $((second * 100 + first - 128)); }";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status) / 100, 2) << "the second writer";
  EXPECT_EQ(WEXITSTATUS(status) % 100, 2) << "the first writer: 130, SIGINT";
  const std::string err = readAll(cap_ / "stderr");
  EXPECT_NE(err.find("error: --out: output directory 'same' is being written by another amfce process"), std::string::npos)
      << err;
  EXPECT_EQ(lines(err).size(), 1u) << err;
  EXPECT_TRUE(fs::exists(work_ / "same" / "summary.json"));
  EXPECT_TRUE(fs::exists(work_ / "same" / "runs.csv"));
  EXPECT_FALSE(fs::exists(work_ / "same" / "log.csv"));  // nothing of the refused run
}

}  // namespace

namespace {

// tools/plot_results.py on Debian's interpreter: a directory without log.csv, and an interpreter
// without numpy (-S: no site packages), each give one line and exit 2, not a traceback.
TEST_F(CliTest, PlotScriptFailsWithOneLine) {
  const std::string script = quote(std::string(AMFCE_SOURCE_DIR) + "/tools/plot_results.py");
  auto runPy = [&](const std::string& flags) {
    const std::string cmd = "cd " + quote(work_.string()) + " && /usr/bin/python3 " + flags + " " + script +
                            " . < /dev/null > /dev/null 2> " + quote((cap_ / "stderr").string());
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(runPy("-S"), 2);
  std::string err = readAll(cap_ / "stderr");
  EXPECT_EQ(lines(err).size(), 1u) << err;
  EXPECT_NE(err.find("lacks numpy"), std::string::npos) << err;
  EXPECT_EQ(runPy(""), 2);  // the work directory has no log.csv
  err = readAll(cap_ / "stderr");
  EXPECT_EQ(lines(err).size(), 1u) << err;
  EXPECT_NE(err.find("log.csv"), std::string::npos) << err;
}

// tools/plot_campaign.py draws a Monte Carlo directory and a compare directory; elsewhere, and
// without numpy, one line and exit 2.
TEST_F(CliTest, CampaignPlotsDrawMonteCarloAndCompareOrSayWhyNot) {
  ASSERT_EQ(amfce({"montecarlo", "short.yaml", "--runs", "6", "--threads", "2", "--out", "mc", "--quiet"}).code, 0);
  ASSERT_EQ(amfce({"compare", "short.yaml", "--controllers", "pid,ndo_nftsm", "--out", "cmp", "--quiet"}).code, 0);
  const std::string script = quote(std::string(AMFCE_SOURCE_DIR) + "/tools/plot_campaign.py");
  auto runPy = [&](const std::string& flags, const std::string& dir) {
    const std::string cmd = "cd " + quote(work_.string()) + " && /usr/bin/python3 " + flags + " " + script + " " +
                            quote(dir) + " < /dev/null > /dev/null 2> " + quote((cap_ / "stderr").string());
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  ASSERT_EQ(runPy("", "mc"), 0) << readAll(cap_ / "stderr");
  for (const char* f : {"campaign_metrics.png", "campaign_outcomes.png", "campaign_sensitivity.png"})
    EXPECT_GT(fs::file_size(work_ / "mc" / f), 10000u) << f;
  ASSERT_EQ(runPy("", "cmp"), 0) << readAll(cap_ / "stderr");
  EXPECT_GT(fs::file_size(work_ / "cmp" / "compare_metrics.png"), 10000u);
  EXPECT_EQ(runPy("", "."), 2);  // neither runs.csv nor compare.csv
  std::string err = readAll(cap_ / "stderr");
  EXPECT_EQ(lines(err).size(), 1u) << err;
  EXPECT_NE(err.find("neither runs.csv"), std::string::npos) << err;
  EXPECT_EQ(runPy("-S", "mc"), 2);
  err = readAll(cap_ / "stderr");
  EXPECT_EQ(lines(err).size(), 1u) << err;
  EXPECT_NE(err.find("lacks numpy"), std::string::npos) << err;
}

}  // namespace

namespace {

// `compare` takes --controller as `faults` does (and --controllers): one controller, one row.
TEST_F(CliTest, CompareTakesControllerAsFaultsDoes) {
  const RunResult r = amfce({"compare", "short.yaml", "--controller", "pid", "--out", "cmp", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> rows = lines(readAll(work_ / "cmp" / "compare.csv"));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].rfind("pid,", 0), 0u) << rows[1];
}

// One spelling everywhere: --controller and --controllers both work on every command; a command
// that flies one controller says so for a list instead of calling the list an unknown name.
TEST_F(CliTest, ControllerHasOneSpellingOnEveryCommand) {
  EXPECT_EQ(amfce({"run", "short.yaml", "--controllers", "pid", "--out", "r", "--quiet"}).code, 0);
  EXPECT_NE(readAll(work_ / "r" / "metrics.json").find("\"controller\": \"pid\""), std::string::npos);
  EXPECT_EQ(amfce({"montecarlo", "short.yaml", "--controllers", "pid", "--runs", "1", "--out", "m", "--quiet"}).code, 0);
  for (const char* cmd : {"run", "montecarlo"}) {
    std::vector<std::string> a{cmd, "short.yaml", "--controller", "pid,smc", "--out", "x"};
    if (std::string(cmd) == "montecarlo") a.insert(a.end(), {"--runs", "1"});
    const RunResult r = amfce(a);
    EXPECT_EQ(r.code, 2) << cmd;
    ASSERT_EQ(r.err_lines.size(), 1u) << cmd << ": " << r.err;
    EXPECT_EQ(r.err_lines[0], std::string("error: --controller: key 'controller' = pid,smc: ") + cmd +
                                  " flies one controller (compare and faults take a comma-separated list)");
    EXPECT_FALSE(fs::exists(work_ / "x")) << cmd;
  }
}

}  // namespace

namespace {

// `amfce --version` names the version, the commit the build was configured from and the build
// type; a run's config.yaml opens with the same, metrics.json and a campaign's summary.json carry
// them, and the config.yaml and summary of montecarlo, compare and faults name the same build.
TEST_F(CliTest, VersionNamesTheCommitAndEveryOutputRecordsIt) {
  const RunResult v = amfce({"--version"});
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_EQ(v.err, "");
  ASSERT_EQ(v.out.rfind("amfce ", 0), 0u) << v.out;
  EXPECT_NE(v.out.find(" (commit "), std::string::npos) << v.out;
  EXPECT_NE(v.out.find(" build)"), std::string::npos) << v.out;
  const std::string line = v.out.substr(0, v.out.find('\n'));
  const RunResult r = amfce({"run", "short.yaml", "--out", "r", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string first = lines(readAll(work_ / "r" / "config.yaml")).at(0);
  EXPECT_EQ(first.rfind("# " + line + ";", 0), 0u) << first;
  const YAML::Node m = YAML::LoadFile((work_ / "r" / "metrics.json").string());
  const std::string version = m["amfce"]["version"].as<std::string>(), commit = m["amfce"]["commit"].as<std::string>();
  const std::string build = m["amfce"]["build_type"].as<std::string>();
  EXPECT_EQ(line, "amfce " + version + " (commit " + commit + ", " + (build.empty() ? "unknown" : build) + " build)");
  const RunResult mc = amfce({"montecarlo", "short.yaml", "--runs", "2", "--out", "mc", "--quiet"});
  ASSERT_EQ(mc.code, 0) << mc.err;
  const YAML::Node sj = YAML::LoadFile((work_ / "mc" / "summary.json").string());
  EXPECT_EQ(sj["amfce"]["commit"].as<std::string>(), commit);
  EXPECT_EQ(lines(readAll(work_ / "mc" / "config.yaml")).at(0), "# " + line);
  const RunResult f = amfce({"faults", "short.yaml", "--controller", "pid", "--out", "f", "--quiet"});
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NE(readAll(work_ / "f" / "faults.md").find("Made by " + line + "."), std::string::npos);
  EXPECT_EQ(lines(readAll(work_ / "f" / "config.yaml")).at(0), "# " + line);
}

// `amfce bench` with two sensing profiles flies their missions in alternation and reports the
// ratio of each side-by-side pair's speeds as a median with its range: the line make results
// reads (tools/make_results.py), with as many pairs as repeats.
TEST_F(CliTest, BenchPairsTheProfilesMissionsAndReportsTheMedianRatio) {
  const RunResult b = amfce({"bench", "short.yaml", "--sensing", "ideal,rtk", "--repeats", "3", "--no-log"});
  ASSERT_EQ(b.code, 0) << b.err;
  const std::regex line(R"(sensing rtk / ideal \(engine native\) steps per second: ([0-9.]+) \(median of 3 side-by-side pairs, range ([0-9.]+) to ([0-9.]+)\))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(b.out, m, line)) << b.out;
  const double med = std::stod(m[1]), lo = std::stod(m[2]), hi = std::stod(m[3]);
  EXPECT_GT(med, 0.0);
  EXPECT_LE(lo, med);
  EXPECT_LE(med, hi);
  EXPECT_NE(b.out.find("sensing ideal\nbench short.yaml, engine native"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("sensing rtk\nbench short.yaml, engine native"), std::string::npos) << b.out;
}

}  // namespace
