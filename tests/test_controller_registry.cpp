// The controller registry (control/controller_registry.hpp): the built-ins register through it,
// a controller registered from here (as a user's library would) is found by name, its own
// parameters are `controller.<name>.<key>` in --set, the parameter dump and the factory, and
// bad registrations are refused with the name and the rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "amfce/control/controller_registry.hpp"
#include "amfce/control/pid_cascade.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {
namespace {

/// The pid baseline under another name, with one own parameter it only records: flying it must
/// give the pid's flight exactly, and `gain` shows what the factory was given.
class WrappedPid final : public Controller {
 public:
  WrappedPid(const ControllerContext& c) : inner_(c.params, c.plant), gain(c.own.get("gain")) {}
  const char* name() const override { return "test_wrapped_pid"; }
  void reset(const RigidBodyState& s, const RotorVec& w) override { inner_.reset(s, w); }
  void setMode(FlightMode m) override { inner_.setMode(m); }
  void setLanded(bool landed) override { inner_.setLanded(landed); }
  const ControlOutput& update(const RigidBodyState& e, const Reference& r) override { return inner_.update(e, r); }

 private:
  PidCascadeController inner_;

 public:
  const double gain;
};

// Registered at static initialisation, as AMFCE_REGISTER_CONTROLLER does in a user's file.
AMFCE_REGISTER_CONTROLLER(wrapped_pid, {"test_wrapped_pid",
                                        "the pid baseline under another name (test)",
                                        {{"gain", 1.5, positive(), "1/s", "test default"},
                                         {"window", 0.2, closed(0.0, 1.0), "s", "test default"}},
                                        [](const ControllerContext& c) { return std::make_unique<WrappedPid>(c); }});

std::vector<std::string> resolveErrors(const std::vector<std::string>& sets, Setup& s) {
  SetupRequest req;
  req.scenario = "hover";
  req.sets = sets;
  return resolveSetup(req, s);
}

TEST(ControllerRegistry, BuiltinsComeFirstInTheirOrderAndOthersAfter) {
  const std::vector<std::string> names = registeredControllers();
  ASSERT_GE(names.size(), 5u);
  EXPECT_EQ(names[0], "ndo_nftsm");
  EXPECT_EQ(names[1], "nftsm");
  EXPECT_EQ(names[2], "pid");
  EXPECT_EQ(names[3], "smc");
  EXPECT_NE(std::find(names.begin() + 4, names.end(), "test_wrapped_pid"), names.end());
  EXPECT_EQ(controllerNames(), names);
  ASSERT_NE(findController("pid"), nullptr);
  EXPECT_NE(findController("pid")->description.find("PID"), std::string::npos);
  EXPECT_EQ(findController("no_such_controller"), nullptr);
}

TEST(ControllerRegistry, BuiltinsAreWhatTheirNamesSay) {
  amfce::Setup s;
  ASSERT_TRUE(resolveErrors({}, s).empty());
  for (const char* n : {"ndo_nftsm", "nftsm", "pid", "smc"}) {
    const auto c = makeController(n, s.config);
    ASSERT_NE(c, nullptr) << n;
    // nftsm is the paper's controller with its observer off: same class, its own name.
    EXPECT_STREQ(c->name(), n);
  }
  EXPECT_EQ(makeController("no_such_controller", s.config), nullptr);
}

TEST(ControllerRegistry, OwnParametersHaveDefaultsAndTakeSetOverrides) {
  amfce::Setup s;
  ASSERT_TRUE(resolveErrors({}, s).empty());
  EXPECT_EQ(s.config.controller.own.of("test_wrapped_pid").get("gain"), 1.5);
  EXPECT_EQ(s.config.controller.own.of("test_wrapped_pid").get("window"), 0.2);
  EXPECT_TRUE(s.config.controller.own.of("pid").entries.empty());
  EXPECT_THROW(s.config.controller.own.of("test_wrapped_pid").get("nope"), std::out_of_range);

  amfce::Setup t;
  const auto errors = resolveErrors({"controller.test_wrapped_pid.gain=2.5"}, t);
  ASSERT_TRUE(errors.empty()) << errors[0];
  EXPECT_EQ(t.config.controller.own.of("test_wrapped_pid").get("gain"), 2.5);
  const auto c = makeController("test_wrapped_pid", t.config);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(dynamic_cast<const WrappedPid&>(*c).gain, 2.5);

  // The dump (amfce params, each run's config.yaml) carries the group with unit and source.
  const std::string yaml = dumpYaml(t.config);
  EXPECT_NE(yaml.find("test_wrapped_pid:"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("gain: 2.5"), std::string::npos);
  EXPECT_NE(yaml.find("test default"), std::string::npos);
}

TEST(ControllerRegistry, OwnParametersAreValidatedWithTheirKeyAndRule) {
  amfce::Setup s;
  auto errors = resolveErrors({"controller.test_wrapped_pid.gain=-1"}, s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("controller.test_wrapped_pid.gain"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("-1"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("> 0"), std::string::npos) << errors[0];

  errors = resolveErrors({"controller.test_wrapped_pid.window=2"}, s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("controller.test_wrapped_pid.window"), std::string::npos) << errors[0];

  errors = resolveErrors({"controller.test_wrapped_pid.gian=2"}, s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("controller.test_wrapped_pid.gian"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("controller.test_wrapped_pid.gain"), std::string::npos) << "spelling hint: " << errors[0];
}

TEST(ControllerRegistry, BadRegistrationsAreRefusedWithNameAndRule) {
  const auto make = [](const ControllerContext& c) { return std::make_unique<WrappedPid>(c); };
  const auto refused = [&](ControllerEntry e, const std::string& expect) {
    try {
      registerController(std::move(e));
      ADD_FAILURE() << "accepted; expected: " << expect;
    } catch (const std::invalid_argument& x) {
      EXPECT_NE(std::string(x.what()).find(expect), std::string::npos) << x.what();
    }
  };
  refused({"pid", "again", {}, make}, "controller 'pid': already registered");
  refused({"test_wrapped_pid", "again", {}, make}, "already registered");
  refused({"Bad-Name", "", {}, make}, "[a-z0-9_]");
  refused({"", "", {}, make}, "non-empty");
  refused({"gamma", "", {}, make}, "a key of the controller group");
  refused({"gains", "", {}, make}, "a key of the controller group");
  refused({"test_no_factory", "", {}, nullptr}, "the factory is empty");
  refused({"test_bad_default", "", {{"k", -2.0, positive(), "-", ""}}, make},
          "controller.test_bad_default.k = -2");
  refused({"test_twice", "", {{"k", 1.0, positive(), "-", ""}, {"k", 2.0, positive(), "-", ""}}, make},
          "controller.test_twice.k: declared twice");
  refused({"test_bad_key", "", {{"K.x", 1.0, positive(), "-", ""}}, make}, "controller.test_bad_key.K.x");
  // Nothing refused was added.
  for (const char* n : {"Bad-Name", "gamma", "test_no_factory", "test_bad_default", "test_twice", "test_bad_key"})
    EXPECT_EQ(findController(n), nullptr) << n;
}

TEST(ControllerRegistry, ARegisteredControllerFliesThroughTheSimulator) {
  // The wrapper delegates every call to a pid: its hover is the pid's, bit for bit.
  amfce::Setup s;
  ASSERT_TRUE(resolveErrors({}, s).empty());
  const auto fly = [&](const std::string& name) {
    auto c = makeController(name, s.config);
    EXPECT_NE(c, nullptr);
    const PlantParams truth = s.config.truth();
    std::string error;
    auto engine = makeEngine("native", truth, error);
    EXPECT_NE(engine, nullptr) << error;
    Simulation sim(s.config, truth, s.scenario.mission, *c, std::move(engine));
    RunMetrics m = sim.run();
    m.wall_time_s = 0.0;
    return metricsJson(RunInfo{}, m);
  };
  const std::string pid = fly("pid");
  EXPECT_EQ(fly("test_wrapped_pid"), pid);
  EXPECT_NE(pid.find("\"status\": \"completed\""), std::string::npos) << pid;
}

}  // namespace
}  // namespace amfce
