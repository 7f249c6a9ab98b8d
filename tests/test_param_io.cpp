// Tests of the parameter io layer: YAML load/override, --set, dump round trip, validation.
#include "amfce/io/param_io.hpp"

#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "amfce/model/params.hpp"

namespace {

using amfce::FieldInfo;
using amfce::PlantParams;
using amfce::Problem;
using amfce::ProblemList;
using amfce::Vec3;
using ::testing::HasSubstr;

// A small struct with the leaf types PlantParams lacks, a prefixed check, and a parent
// without check() that nests a PlantParams (whose check() takes no prefix).
struct Inner {
  std::string label = "x";
  int count = 3;
  bool flag = false;
  double gain = 0.1;

  template <class V>
  void visit(V& v) {
    v.field("label", label, {amfce::finite(), "", "test"});
    v.field("count", count, {amfce::closed(0, 10), "-", "test"});
    v.field("flag", flag, {});
    v.field("gain", gain, {amfce::positive(), "1/s", "test"});
  }
  void check(ProblemList& p, const std::string& pre) const {
    p.require(count != 7, pre + "count", count, "must not be 7");
  }
};

struct LocalConfig {
  std::string name = "demo";
  int level = 2;
  Inner inner{};
  PlantParams plant{};

  template <class V>
  void visit(V& v) {
    v.field("name", name, {amfce::finite(), "", "scenario"});
    v.field("level", level, {amfce::atLeast(0), "-", "default"});
    v.group("inner", inner);
    v.group("plant", plant);
  }
};

// Every leaf as (key, raw bytes), to compare trees bit for bit.
class LeafBits {
 public:
  explicit LeafBits(std::string prefix = "") : prefix_(std::move(prefix)) {}
  std::vector<std::pair<std::string, std::string>> leaves;

  void field(std::string_view name, double& x, const FieldInfo& = {}) { add(name, bits(x)); }
  void field(std::string_view name, int& x, const FieldInfo& = {}) { add(name, std::to_string(x)); }
  void field(std::string_view name, bool& x, const FieldInfo& = {}) { add(name, x ? "true" : "false"); }
  void field(std::string_view name, Vec3& x, const FieldInfo& = {}) {
    add(name, bits(x.x()) + bits(x.y()) + bits(x.z()));
  }
  void field(std::string_view name, std::string& x, const FieldInfo& = {}) { add(name, "s:" + x); }
  template <class G>
  void group(std::string_view name, G& g) {
    LeafBits child(prefix_ + std::string(name) + ".");
    g.visit(child);
    leaves.insert(leaves.end(), child.leaves.begin(), child.leaves.end());
  }

 private:
  static std::string bits(double x) {
    std::uint64_t u = 0;
    std::memcpy(&u, &x, sizeof u);
    return std::to_string(u) + ";";
  }
  void add(std::string_view name, std::string v) { leaves.emplace_back(prefix_ + std::string(name), std::move(v)); }
  std::string prefix_;
};

template <class T>
std::vector<std::pair<std::string, std::string>> leafBits(T t) {
  LeafBits b;
  t.visit(b);
  return b.leaves;
}

// Changes every leaf, so a round trip proves each value came from the YAML text.
class Scrambler {
 public:
  void field(std::string_view, double& x, const FieldInfo& = {}) { x = x * 3.0 + 1.0; }
  void field(std::string_view, int& x, const FieldInfo& = {}) { x ^= 1; }
  void field(std::string_view, bool& x, const FieldInfo& = {}) { x = !x; }
  void field(std::string_view, Vec3& x, const FieldInfo& = {}) { x = x * 3.0 + Vec3::Ones(); }
  void field(std::string_view, std::string& x, const FieldInfo& = {}) { x += "?"; }
  template <class G>
  void group(std::string_view, G& g) {
    g.visit(*this);
  }
};

template <class T>
T scrambled(T t) {
  Scrambler s;
  t.visit(s);
  return t;
}

template <class T>
std::vector<Problem> applyText(const std::string& yaml, T& params) {
  std::vector<Problem> problems;
  amfce::applyYaml(YAML::Load(yaml), params, "test.yaml", problems);
  return problems;
}

template <class T>
std::vector<Problem> set(const std::string& text, T& params) {
  std::vector<Problem> problems;
  amfce::applySet(text, params, problems);
  return problems;
}

std::string describe(const std::vector<Problem>& problems) {
  std::string s;
  for (const auto& p : problems) s += amfce::formatProblem(p, "test") + "\n";
  return s;
}

// A scratch directory of this process, removed at the end of each test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("amfce_param_io_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& content) const {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

// --- dump / load round trip ------------------------------------------------------------------

TEST(ParamIo, DumpThenLoadIsBitIdenticalForDefaults) {
  const PlantParams defaults;
  const std::string text = amfce::dumpYaml(defaults);
  PlantParams loaded = scrambled(defaults);
  ASSERT_NE(leafBits(loaded), leafBits(defaults));
  const auto problems = applyText(text, loaded);
  EXPECT_TRUE(problems.empty()) << describe(problems) << text;
  EXPECT_EQ(leafBits(loaded), leafBits(defaults));
}

TEST(ParamIo, DumpThenLoadIsBitIdenticalForAwkwardValues) {
  PlantParams p;
  p.vehicle.mass = 0.1;
  p.vehicle.arm_length = 1e-300;
  p.vehicle.y_l = 0.1 + 0.2;
  p.vehicle.y_r = 1.0 / 3.0;
  p.vehicle.inertia = Vec3(5e-324, 1.7976931348623157e308, 2.2250738585072014e-308);
  p.vehicle.inertia_products = Vec3(-0.0, -1e-17, 123456789.123456789);
  p.rotors.thrust_coefficient = 1.435e-5;
  p.rotors.speed_max = 1e22;
  p.integrator.substeps = 100;
  p.ground.enabled = false;
  LocalConfig c;
  c.name = "he said \"hi\": # not a comment\n\ttab \\ back, ü, 1.5, true";
  c.level = 2147483647;
  c.inner.label = "";
  c.inner.count = 0;
  c.inner.flag = true;
  c.inner.gain = 0.1;
  c.plant = p;

  {
    const std::string text = amfce::dumpYaml(p);
    PlantParams loaded = scrambled(p);
    const auto problems = applyText(text, loaded);
    EXPECT_TRUE(problems.empty()) << describe(problems) << text;
    EXPECT_EQ(leafBits(loaded), leafBits(p)) << text;
    EXPECT_THAT(text, HasSubstr("arm_length: 1e-300  # m, Table 1"));
    EXPECT_THAT(text, HasSubstr("thrust_coefficient: 1.435e-05  # N s^2/rad^2, Table 1"));
    EXPECT_THAT(text, HasSubstr("mass: 0.1  # kg, Table 1"));
  }
  {
    const std::string text = amfce::dumpYaml(c);
    LocalConfig loaded = scrambled(c);
    const auto problems = applyText(text, loaded);
    EXPECT_TRUE(problems.empty()) << describe(problems) << text;
    EXPECT_EQ(leafBits(loaded), leafBits(c)) << text;
    EXPECT_EQ(loaded.name, c.name);
  }
}

TEST(ParamIo, DumpHasOneCommentedLinePerLeaf) {
  PlantParams p;
  p.vehicle.mass = 19.12;
  p.vehicle.inertia = Vec3(0.79, 5.79, 5.47);
  p.rotors.speed_min = 150.0;
  p.integrator.dt = 0.001;
  p.integrator.substeps = 1;
  p.branch.present = true;
  const std::string text = amfce::dumpYaml(p);
  EXPECT_EQ(text.rfind("vehicle:\n  mass: 19.12  # kg, Table 1\n", 0), 0u) << text;
  EXPECT_THAT(text, HasSubstr("  inertia: [0.79, 5.79, 5.47]  # kg m^2, Table 1\n"));
  EXPECT_THAT(text, HasSubstr("\nintegrator:\n  dt: 0.001  # s, default\n  substeps: 1  # -, default\n"));
  EXPECT_THAT(text, HasSubstr("  present: true\n"));  // no unit and no source: no comment
  EXPECT_THAT(text, HasSubstr("  speed_min: 150.0  # rad/s, assumption\n"));
  // One line per leaf, plus a "name:" header per group.
  std::size_t leaf_lines = 0, headers = 0;
  std::size_t start = 0;
  std::string top_group;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    ASSERT_NE(end, std::string::npos);
    const std::string line = text.substr(start, end - start);
    if (line.back() == ':') {
      ++headers;
      // Top-level groups, and one level of subgroups in `sensing` only (imu, gnss, ...).
      if (line.find(' ') == std::string::npos) {
        top_group = line;
      } else {
        EXPECT_EQ(top_group, "sensing:") << line;
        EXPECT_EQ(line.rfind("  ", 0), 0u) << line;
        EXPECT_EQ(line.find(' ', 2), std::string::npos) << line;
      }
    } else {
      ++leaf_lines;
    }
    start = end + 1;
  }
  EXPECT_EQ(leaf_lines, amfce::listKeys(p).size());
  EXPECT_GE(headers, 9u);
}

TEST(ParamIo, ListKeysGivesDottedLeafKeysInOrder) {
  const auto keys = amfce::listKeys(PlantParams{});
  ASSERT_FALSE(keys.empty());
  EXPECT_EQ(keys.front(), "vehicle.mass");
  EXPECT_EQ(keys.back(), "integrator.substeps");
  EXPECT_NE(std::find(keys.begin(), keys.end(), "ducts.speed_max"), keys.end());
  EXPECT_EQ(std::find(keys.begin(), keys.end(), "vehicle"), keys.end());  // groups are not leaves
  const auto local = amfce::listKeys(LocalConfig{});
  EXPECT_EQ(local[0], "name");
  EXPECT_EQ(local[2], "inner.label");
  EXPECT_NE(std::find(local.begin(), local.end(), "plant.vehicle.mass"), local.end());
}

// --- applyYaml -------------------------------------------------------------------------------

TEST(ParamIo, PartialOverrideChangesOnlyNamedKeys) {
  PlantParams p;
  const auto problems = applyText("vehicle:\n  mass: 20.5\nrotors:\n  speed_max: 2500\nbranch:\n", p);
  EXPECT_TRUE(problems.empty()) << describe(problems);
  PlantParams expected;
  expected.vehicle.mass = 20.5;
  expected.rotors.speed_max = 2500.0;
  EXPECT_EQ(leafBits(p), leafBits(expected));
  // An empty document overrides nothing.
  EXPECT_TRUE(applyText("", p).empty());
  EXPECT_EQ(leafBits(p), leafBits(expected));
}

TEST(ParamIo, UnknownKeySuggestsClosestKey) {
  PlantParams p;
  auto problems = applyText("vehicle:\n  mas: 20\n", p);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].key, "vehicle.mas");
  EXPECT_EQ(problems[0].value, "20");
  EXPECT_EQ(problems[0].rule, "unknown key 'vehicle.mas'; did you mean 'vehicle.mass'?");
  EXPECT_EQ(amfce::formatProblem(problems[0], "cfg.yaml"),
            "error: cfg.yaml: key 'vehicle.mas' = 20: unknown key 'vehicle.mas'; did you mean 'vehicle.mass'?");
  EXPECT_EQ(p.vehicle.mass, PlantParams{}.vehicle.mass);

  problems = applyText("vehicl:\n  mass: 20\n", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("did you mean 'vehicle'?"));

  problems = applyText("mass: 20\n", p);  // forgot the group
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("did you mean 'vehicle.mass'?"));

  problems = applyText("zzzzzzzzzzzz: 1\n", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "unknown key 'zzzzzzzzzzzz'");

  problems = applyText("vehicle.mass: 20\n", p);  // dotted keys belong to --set
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("--set only"));

  problems = applyText("vehicle:\n  mass: 20\n  mass: 21\n", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("duplicate key"));
}

TEST(ParamIo, WrongTypesNameKeyValueAndExpectedType) {
  PlantParams p;
  const PlantParams defaults;
  struct Case {
    std::string yaml, key, value, rule;
  };
  const std::vector<Case> cases = {
      {"vehicle: {mass: abc}", "vehicle.mass", "abc", "expected a number, got a string"},
      {"vehicle: {mass: \"19.5\"}", "vehicle.mass", "\"19.5\"", "expected a number, got a quoted string"},
      {"vehicle: {mass: {a: 1}}", "vehicle.mass", "{a: 1}", "expected a number, got a map"},
      {"vehicle: {mass: [1, 2]}", "vehicle.mass", "[1, 2]", "expected a number, got a sequence of 2 elements"},
      {"vehicle: {mass: }", "vehicle.mass", "null", "expected a number, got an empty value"},
      {"vehicle: {mass: true}", "vehicle.mass", "true", "expected a number, got a boolean"},
      {"vehicle: {inertia: 3}", "vehicle.inertia", "3", "expected a sequence of 3 numbers, got a number"},
      {"ground: {enabled: 3}", "ground.enabled", "3", "expected true or false, got a number"},
      {"ground: {enabled: yes}", "ground.enabled", "yes", "expected true or false, got a string"},
      {"integrator: {substeps: 2.5}", "integrator.substeps", "2.5", "must be an integer"},
      {"integrator: {substeps: x}", "integrator.substeps", "x", "expected an integer, got a string"},
      {"vehicle: 3", "vehicle", "3", "expected a map of the group's keys, got a number"},
  };
  for (const auto& c : cases) {
    const auto problems = applyText(c.yaml, p);
    ASSERT_EQ(problems.size(), 1u) << c.yaml << "\n" << describe(problems);
    EXPECT_EQ(problems[0].key, c.key) << c.yaml;
    EXPECT_EQ(problems[0].value, c.value) << c.yaml;
    EXPECT_EQ(problems[0].rule, c.rule) << c.yaml;
  }
  EXPECT_EQ(leafBits(p), leafBits(defaults));  // nothing wrong was stored

  EXPECT_TRUE(applyText("integrator: {substeps: 3.0}", p).empty());  // integral: fine
  EXPECT_EQ(p.integrator.substeps, 3);
  EXPECT_TRUE(applyText("- 1\n- 2\n", p).size() == 1);
  EXPECT_THAT(applyText("- 1\n", p)[0].rule, HasSubstr("top level must be a map"));
  EXPECT_EQ(applyText("- 1\n", p)[0].value, "test.yaml");
}

TEST(ParamIo, Vec3NeedsExactlyThreeNumbers) {
  PlantParams p;
  auto problems = applyText("vehicle: {inertia: [1, 2]}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].key, "vehicle.inertia");
  EXPECT_EQ(problems[0].value, "[1, 2]");
  EXPECT_EQ(problems[0].rule, "expected a sequence of 3 numbers, got a sequence of 2 elements");

  problems = applyText("vehicle: {inertia: [1, 2, 3, 4]}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("got a sequence of 4 elements"));

  problems = applyText("vehicle: {inertia: [1, x, 3]}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "expected a sequence of 3 numbers; element 2 of 3 is a string");

  problems = applyText("vehicle: {inertia: [1, -2, 3]}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "element 2 of 3 must be > 0.0");
  EXPECT_EQ(p.vehicle.inertia, PlantParams{}.vehicle.inertia);

  EXPECT_TRUE(applyText("vehicle: {inertia: [1, 2, 2.5]}", p).empty());
  EXPECT_EQ(p.vehicle.inertia, Vec3(1, 2, 2.5));
}

TEST(ParamIo, NanAndInfParseButFailTheBound) {
  PlantParams p;
  for (const std::string v : {".nan", ".NaN", ".inf", "-.inf", "+.Inf"}) {
    const auto problems = applyText("vehicle: {mass: " + v + "}", p);
    ASSERT_EQ(problems.size(), 1u) << v;
    EXPECT_EQ(problems[0].key, "vehicle.mass");
    EXPECT_EQ(problems[0].value, v);
    EXPECT_EQ(problems[0].rule, "must be finite and > 0.0") << v;
  }
  auto problems = applyText("vehicle: {inertia_products: [0, .nan, 0]}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "element 2 of 3 must be a finite number");
  problems = applyText("integrator: {substeps: .inf}", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "must be finite and in [1.0, 100.0]");
  EXPECT_EQ(leafBits(p), leafBits(PlantParams{}));
}

TEST(ParamIo, NegativeMassIsRejected) {
  PlantParams p;
  const auto problems = applyText("vehicle:\n  mass: -1\n", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("must be > 0"));
  EXPECT_EQ(amfce::formatProblem(problems[0], "scenario.yaml"),
            "error: scenario.yaml: key 'vehicle.mass' = -1: must be > 0.0");
  EXPECT_EQ(p.vehicle.mass, PlantParams{}.vehicle.mass);
}

// --- validate --------------------------------------------------------------------------------

TEST(ParamIo, ValidateRunsBoundsAndCrossFieldChecks) {
  std::vector<Problem> problems;
  amfce::validate(PlantParams{}, problems);
  EXPECT_TRUE(problems.empty()) << describe(problems);

  // speed_min = speed_max: each value is in its bound, only the cross-field rule fails.
  PlantParams p;
  const std::string limit = amfce::formatNumber(p.rotors.speed_max);
  ASSERT_TRUE(applyText("rotors: {speed_min: " + limit + "}", p).empty());
  amfce::validate(p, problems);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].key, "rotors.speed_min");
  EXPECT_EQ(problems[0].value, limit);
  EXPECT_EQ(problems[0].rule, "must be < rotors.speed_max");
  problems.clear();
  ASSERT_TRUE(applyText("rotors: {speed_min: " + amfce::formatNumber(p.rotors.speed_max + 1.0) + "}", p).empty());
  amfce::validate(p, problems);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].key, "rotors.speed_min");

  // Equal limits are rejected too; bounds come before the cross-field rules.
  p = PlantParams{};
  p.ducts.speed_min = p.ducts.speed_max;
  p.vehicle.mass = -3.0;
  problems.clear();
  amfce::validate(p, problems);
  ASSERT_EQ(problems.size(), 2u) << describe(problems);
  EXPECT_EQ(problems[0].key, "vehicle.mass");
  EXPECT_EQ(problems[0].rule, "must be > 0.0");
  EXPECT_EQ(problems[1].key, "ducts.speed_min");
}

// contact.kerf_model names one of the two holding laws; anything else is one problem naming the
// key, the value and the rule.
TEST(ParamIo, KerfModelMustNameALaw) {
  PlantParams p;
  ASSERT_TRUE(applyText("contact: {kerf_model: physical}", p).empty());
  std::vector<Problem> problems;
  amfce::validate(p, problems);
  EXPECT_TRUE(problems.empty()) << describe(problems);
  ASSERT_TRUE(applyText("contact: {kerf_model: hinge}", p).empty());
  amfce::validate(p, problems);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].key, "contact.kerf_model");
  EXPECT_EQ(problems[0].value, "\"hinge\"");
  EXPECT_EQ(problems[0].rule, "must be one of universal_joint, physical");
}

TEST(ParamIo, ValidateNestedStructsGetPrefixedKeys) {
  LocalConfig c;
  std::vector<Problem> problems;
  amfce::validate(c, problems);
  EXPECT_TRUE(problems.empty()) << describe(problems);

  c.inner.count = 7;     // Inner::check(p, "inner.")
  c.inner.gain = 0.0;    // bound
  c.plant.rotors.speed_min = c.plant.rotors.speed_max + 1.0;  // PlantParams::check(p): keys get "plant."
  amfce::validate(c, problems);
  ASSERT_EQ(problems.size(), 3u) << describe(problems);
  EXPECT_EQ(problems[0].key, "inner.gain");
  EXPECT_EQ(problems[1].key, "inner.count");
  EXPECT_EQ(problems[1].rule, "must not be 7");
  EXPECT_EQ(problems[2].key, "plant.rotors.speed_min");
}

// --- --set -----------------------------------------------------------------------------------

TEST(ParamIo, SetOverridesOneKey) {
  PlantParams p;
  EXPECT_TRUE(set("vehicle.mass=20", p).empty());
  EXPECT_EQ(p.vehicle.mass, 20.0);
  EXPECT_TRUE(set("vehicle.inertia=[1,2,3]", p).empty());
  EXPECT_EQ(p.vehicle.inertia, Vec3(1, 2, 3));
  EXPECT_TRUE(set(" ground.enabled = false ", p).empty());
  EXPECT_FALSE(p.ground.enabled);
  EXPECT_TRUE(set("integrator.substeps=4", p).empty());
  EXPECT_EQ(p.integrator.substeps, 4);
  EXPECT_TRUE(set("vehicle={mass: 21, y_l: 1.5}", p).empty());  // a group with a flow map
  EXPECT_EQ(p.vehicle.mass, 21.0);
  EXPECT_EQ(p.vehicle.y_l, 1.5);

  LocalConfig c;
  EXPECT_TRUE(set("inner.label=hello world", c).empty());
  EXPECT_EQ(c.inner.label, "hello world");
  EXPECT_TRUE(set("plant.vehicle.mass=18", c).empty());
  EXPECT_EQ(c.plant.vehicle.mass, 18.0);
}

TEST(ParamIo, SetRejectsMalformedArguments) {
  PlantParams p;
  auto problems = set("foo", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].key, "");
  EXPECT_EQ(problems[0].value, "foo");
  EXPECT_EQ(amfce::formatProblem(problems[0], "--set"),
            "error: --set: foo: expected KEY=VALUE (e.g. vehicle.mass=20), found no '='");

  problems = set("=3", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("no key before '='"));

  problems = set("vehicle.mass=abc", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(amfce::formatProblem(problems[0], "--set"),
            "error: --set: key 'vehicle.mass' = abc: expected a number, got a string");

  problems = set("vehicle.mas=3", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "unknown key 'vehicle.mas'; did you mean 'vehicle.mass'?");

  problems = set("vehicl.mass=3", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "unknown key 'vehicl.mass'; did you mean 'vehicle.mass'?");

  problems = set("vehicle..mass=3", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("malformed key"));

  problems = set("vehicle.inertia=[1,2", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("cannot parse the value"));

  problems = set("vehicle.inertia=[1,2]", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("got a sequence of 2 elements"));

  problems = set("vehicle.mass=", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("got an empty value"));

  problems = set("vehicle=3", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("expected a map"));

  problems = set("vehicle.mass=-5", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "must be > 0.0");

  problems = set("vehicle.mass=.nan", p);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("must be finite"));

  EXPECT_EQ(leafBits(p), leafBits(PlantParams{}));
}

// --- files -----------------------------------------------------------------------------------

TEST(ParamIo, LoadFileAppliesOverrides) {
  TempDir dir;
  const std::string path = dir.write("ok.yaml", "# scenario\nvehicle:\n  mass: 20  # heavier\n");
  PlantParams p;
  std::vector<Problem> problems;
  amfce::loadYamlFile(path, p, problems);
  EXPECT_TRUE(problems.empty()) << describe(problems);
  EXPECT_EQ(p.vehicle.mass, 20.0);
}

TEST(ParamIo, LoadFileProblemsNameTheFile) {
  TempDir dir;
  PlantParams p;
  auto load = [&](const std::string& path) {
    std::vector<Problem> problems;
    amfce::loadYamlFile(path, p, problems);
    return problems;
  };

  const std::string missing = dir.path("missing.yaml");
  auto problems = load(missing);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, missing);
  EXPECT_EQ(amfce::formatProblem(problems[0], missing), "error: " + missing + ": file not found");

  const std::string sub = dir.path("sub.yaml");
  std::filesystem::create_directory(sub);
  problems = load(sub);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, sub);
  EXPECT_EQ(problems[0].rule, "is a directory, not a file");

  const std::string bad = dir.write("bad.yaml", "vehicle:\n  mass: 20\n  inertia: [1, 2\nrotors:\n  speed_max: 3\n");
  problems = load(bad);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, bad);
  EXPECT_THAT(problems[0].rule, HasSubstr("YAML syntax error at line "));
  EXPECT_THAT(problems[0].rule, HasSubstr("column"));
  const std::string bad2 = dir.write("bad2.yaml", "vehicle:\n  mass: 20: 3\n");
  problems = load(bad2);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("at line 2, column"));

  const std::string garbage = dir.write("garbage.yaml", std::string("\x7f" "ELF\x02\x01\x01\x00\x00\xff\xfe", 11));
  problems = load(garbage);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, garbage);
  EXPECT_THAT(problems[0].rule, HasSubstr("binary data"));
  const std::string latin1 = dir.write("latin1.yaml", "name: caf\xe9\n");
  problems = load(latin1);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("binary data (byte 0xe9 at offset 9, line 1)"));

  const std::string list = dir.write("list.yaml", "- 1\n- 2\n");
  problems = load(list);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].value, list);
  EXPECT_EQ(amfce::formatProblem(problems[0], list),
            "error: " + list + ": the top level must be a map of keys, got a sequence of 2 elements");
  const std::string scalar = dir.write("scalar.yaml", "just some words\n");
  problems = load(scalar);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("top level must be a map"));

  const std::string two = dir.write("two.yaml", "vehicle: {mass: 1}\n---\nvehicle: {mass: 2}\n");
  problems = load(two);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("2 YAML documents"));

  const std::string wrong = dir.write("wrong.yaml", "vehicle:\n  mass: heavy\n");
  problems = load(wrong);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(amfce::formatProblem(problems[0], wrong),
            "error: " + wrong + ": key 'vehicle.mass' = heavy: expected a number, got a string");

  EXPECT_EQ(leafBits(p), leafBits(PlantParams{}));
}

TEST(ParamIo, EmptyFileMeansNoOverrides) {
  TempDir dir;
  for (const std::string content : {"", "# only a comment\n", "---\n", "\n\n"}) {
    const std::string path = dir.write("empty.yaml", content);
    PlantParams p;
    std::vector<Problem> problems;
    amfce::loadYamlFile(path, p, problems);
    EXPECT_TRUE(problems.empty()) << describe(problems);
    EXPECT_EQ(leafBits(p), leafBits(PlantParams{}));
  }
}

// --- misc ------------------------------------------------------------------------------------

TEST(ParamIo, LocalStructStringIntBoolFields) {
  LocalConfig c;
  auto problems = applyText("name: \"a: b # c\"\nlevel: 5\ninner:\n  label: 123\n  count: 10\n  flag: true\n", c);
  EXPECT_TRUE(problems.empty()) << describe(problems);
  EXPECT_EQ(c.name, "a: b # c");
  EXPECT_EQ(c.level, 5);
  EXPECT_EQ(c.inner.label, "123");  // any scalar is text for a string field
  EXPECT_EQ(c.inner.count, 10);
  EXPECT_TRUE(c.inner.flag);

  problems = applyText("inner: {count: 11}\n", c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].key, "inner.count");
  EXPECT_EQ(problems[0].rule, "must be in [0.0, 10.0]");
  problems = applyText("level: 3000000000\n", c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("must be an integer in"));
  problems = applyText("name: [a, b]\n", c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "expected a string, got a sequence of 2 elements");
  problems = applyText("name:\n", c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].rule, HasSubstr("got an empty value"));
  problems = applyText("plant:\n  vehicle:\n    mas: 1\n", c);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].rule, "unknown key 'plant.vehicle.mas'; did you mean 'plant.vehicle.mass'?");
  EXPECT_EQ(c.name, "a: b # c");
  EXPECT_EQ(c.level, 5);
}

TEST(ParamIo, FormatProblemIsOneLine) {
  const Problem p{"name", "line one\nline two", "expected\ta number"};
  const std::string s = amfce::formatProblem(p, "f.yaml");
  EXPECT_EQ(s.find('\n'), std::string::npos);
  EXPECT_EQ(s, "error: f.yaml: key 'name' = line one\\nline two: expected\\ta number");
}

}  // namespace
