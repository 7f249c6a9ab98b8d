// A segment type and a fault type of one's own, registered by name from outside the library:
// the scenario loader reads their keys with their rules, the mission flies the segment, Monte
// Carlo plans with it, the fault injector runs the fault and the survival table lists its rows,
// with no edit anywhere else (sim/segment.hpp, sim/fault_spec.hpp).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "amfce/core/reflect.hpp"
#include "amfce/io/scenario_io.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/fault_table.hpp"
#include "amfce/sim/faults.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/montecarlo.hpp"

using namespace amfce;

namespace {

/// `rise`: climbs by `offset` (m, NED: negative z is up) and turns by `turn_deg` (a number of
/// its own, in slot 1) on a quintic of `duration`, then ends.
class RiseRunner final : public SegmentRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override {
    m.setQuintic(t, m.out.ref.p_E + s.offset, m.out.ref.psi + s.extra[1], s.duration);
  }
  double end(const MissionState& m, const Segment& s) const override { return m.t_seg + s.duration; }
  void update(MissionState& m, const Segment&, double t, const MissionSensors&) override { m.evalQuintic(t); }
};

/// `thrust_sag`: every main rotor loses `sag` (a number of its own, in slot 0) of its
/// effectiveness while in force.
FaultKind thrustSag() {
  FaultKind k;
  k.name = "thrust_sag";
  k.summary = "every main rotor loses a share of its thrust";
  k.fields = {{"sag", SpecSlot{0}, {0.0, 0.5, true, false}, "-", false, "required; in (0, 0.5]"},
              {"duration", &FaultSpec::duration, closed(0.0, 100.0), "s"}};
  k.defaults = [](FaultSpec& f) { f.duration = 2.0; };
  k.severity = [](const FaultSpec& f) { return "main rotors lose " + formatNumber(f.extra[0]) + faultDurationText(f); };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double, FaultEffects& fx) {
    if (!on) return;
    for (int i = 0; i < 4; ++i) fx.plant.effectiveness[i] *= 1.0 - f.extra[0];
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double sag : {0.1, 0.2}) {
      FaultSpec f = base;
      f.extra[0] = sag;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

void registerOnce() {
  static const bool done = [] {
    registerSegmentKind({"rise",
                         "climb by `offset` in `duration`",
                         {{"offset", &Segment::offset, closed(-10.0, 10.0), "m", false, "required; [x, y, z] in m (NED)"},
                          {"turn_deg", SpecSlot{1}, closed(-180.0, 180.0), "deg", true},
                          {"duration", &Segment::duration, {0.0, 100.0, true, false}, "s"}},
                         [](Segment& s) { s.duration = 3.0; },
                         [](const Segment& s) { return s.duration; },
                         {},
                         false,
                         [] { return std::make_unique<RiseRunner>(); }});
    registerFaultKind(thrustSag());
    return true;
  }();
  (void)done;
}

std::vector<Problem> parse(const std::string& text, ScenarioFile& sf) {
  std::vector<Problem> problems;
  parseScenario(YAML::Load(text), "test", sf, problems);
  return problems;
}

/// Forwards to a Plant and keeps the faults it was given.
class RecordingEngine final : public Engine {
 public:
  explicit RecordingEngine(const PlantParams& p) : plant_(p) {}
  const char* name() const override { return "recording"; }
  void reset(const RigidBodyState& s0, const RotorVec& w0, double t0) override { plant_.reset(s0, w0, t0); }
  PlantStatus step(const PlantInput& u) override { return plant_.step(u); }
  double time() const override { return plant_.time(); }
  double dt() const override { return plant_.dt(); }
  const PlantState& state() const override { return plant_.state(); }
  const ForceBreakdown& forces() const override { return plant_.forces(); }
  const Airframe& airframe() const override { return plant_.airframe(); }
  const PlantParams& params() const override { return plant_.params(); }
  void setExternalWrench(const ExternalWrenchSource* src) override { plant_.setExternalWrench(src); }
  void setFaults(const PlantFaults& f) override {
    faults = f;
    ++calls;
    plant_.setFaults(f);
  }
  PlantFaults faults{};
  int calls = 0;

 private:
  Plant plant_;
};

const char* kScenario =
    "mission:\n"
    "  - {type: takeoff, altitude: 2, duration: 4}\n"
    "  - {type: rise, offset: [0, 0, -1.5], turn_deg: 90, duration: 5}\n"
    "  - {type: land, duration: 4}\n"
    "faults:\n"
    "  - {type: thrust_sag, sag: 0.25, at: 1}\n";

}  // namespace

TEST(Registries, OwnSegmentTypeIsLoadedFlownAndPlanned) {
  registerOnce();
  ScenarioFile sf;
  const std::vector<Problem> problems = parse(kScenario, sf);
  ASSERT_TRUE(problems.empty()) << problems[0].key << " = " << problems[0].value << ": " << problems[0].rule;
  const MissionSpec& spec = sf.scenario.mission;
  ASSERT_EQ(spec.segments.size(), 3u);
  EXPECT_EQ(spec.segments[1].type, "rise");
  EXPECT_EQ(spec.segments[1].offset.z(), -1.5);
  EXPECT_DOUBLE_EQ(spec.segments[1].extra[1], 0.5 * kPi);  // 90 deg, held in radians
  EXPECT_FALSE(missionCuts(spec));

  PlantParams nominal;
  Mission m(spec, nominal);
  EXPECT_DOUBLE_EQ(m.plannedDuration(), 4.0 + 5.0 + 4.0 + 1.0);  // land settles 1 s
  Config cfg;
  EXPECT_DOUBLE_EQ(expectedMissionDuration(cfg, spec), m.plannedDuration());  // no event waits
  m.start(0.0);
  // At the end of the rise the reference is 1.5 m above the take-off height, at rest.
  for (int k = 0; k < 900; ++k) EXPECT_FALSE(m.update(0.01 * k, MissionSensors{}).done);
  const MissionOutput& o = m.update(9.0 - 1e-9, MissionSensors{});
  // From the take-off's last reference (t = 3.99 s, 0.3 um short of its 2 m), 1.5 m up.
  EXPECT_NEAR(o.ref.p_E.z(), -3.5, 1e-6);
  EXPECT_LT(o.ref.v_E.norm(), 1e-9);
  EXPECT_NEAR(o.ref.psi, 0.5 * kPi, 1e-9);
  EXPECT_EQ(o.phase, MissionPhase::Flight);
  EXPECT_EQ(m.update(9.5, MissionSensors{}).phase, MissionPhase::Landing);
}

TEST(Registries, OwnSegmentTypesKeysKeepTheirRules) {
  registerOnce();
  ScenarioFile sf;
  std::vector<Problem> p = parse("mission:\n  - {type: rise, duration: 2}\n", sf);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].key, "mission[0].offset");
  EXPECT_EQ(p[0].rule, "required; [x, y, z] in m (NED)");
  p = parse("mission:\n  - {type: rise, offset: [0, 0, -1], duraton: 2}\n", sf);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].key, "mission[0].duraton");
  EXPECT_EQ(p[0].rule, "unknown key; did you mean 'mission[0].duration'?");
  p = parse("mission:\n  - {type: rise, offset: [0, 0, -20]}\n", sf);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].key, "mission[0].offset");
  p = parse("mission:\n  - {type: rise, offset: [0, 0, -1], turn_deg: 200}\n", sf);  // its own number's rule
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].key, "mission[0].turn_deg");
  EXPECT_EQ(p[0].value, "200");
  p = parse("mission:\n  - {type: rize, offset: [0, 0, -1]}\n", sf);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].rule, "unknown segment type; did you mean 'rise'?");
  // Its own default (3 s) when the file gives none.
  p = parse("mission:\n  - {type: rise, offset: [0, 0, -1]}\n", sf);
  ASSERT_TRUE(p.empty());
  EXPECT_EQ(sf.scenario.mission.segments[0].duration, 3.0);
}

TEST(Registries, OwnFaultTypeIsLoadedInjectedAndTabled) {
  registerOnce();
  ScenarioFile sf;
  ASSERT_TRUE(parse(kScenario, sf).empty());
  ASSERT_EQ(sf.scenario.faults.size(), 1u);
  const FaultSpec& f = sf.scenario.faults[0];
  EXPECT_EQ(f.type, "thrust_sag");
  EXPECT_EQ(f.extra[0], 0.25);
  EXPECT_EQ(f.duration, 2.0);  // its own default
  EXPECT_EQ(faultSeverityText(f), "main rotors lose 0.25 for 2.0 s");

  PlantParams params;
  RecordingEngine engine(params);
  engine.reset(RigidBodyState{}, RotorVec::Zero(), 0.0);
  PerfectEstimator perfect;
  FaultInjector inj(sf.scenario.faults, params, 0.01, perfect, nullptr);
  inj.update(0.5, engine);
  EXPECT_EQ(engine.calls, 0);  // not started: the engine's faults are untouched
  inj.update(1.0, engine);
  ASSERT_EQ(engine.calls, 1);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(engine.faults.effectiveness[i], 0.75);
  EXPECT_DOUBLE_EQ(engine.faults.effectiveness[4], 1.0);
  inj.update(2.5, engine);
  EXPECT_EQ(engine.calls, 1);  // unchanged: not set again
  inj.update(3.0, engine);     // 2 s after its start: over
  ASSERT_EQ(engine.calls, 2);
  EXPECT_DOUBLE_EQ(engine.faults.effectiveness[0], 1.0);

  // Its rows in the survival table, after the built-ins', with its severity text.
  const std::vector<FaultCase> cases = faultCatalogue(false, 5.0);
  int rows = 0;
  for (const FaultCase& c : cases)
    if (c.fault == "thrust_sag") {
      ++rows;
      EXPECT_EQ(c.trigger, "t = 5.0 s");
    }
  EXPECT_EQ(rows, 2);
  EXPECT_EQ(cases.back().fault, "thrust_sag");
}

TEST(Registries, BadRegistrationsAreRefusedNamingTheRule) {
  registerOnce();
  SegmentKind dup{"rise", "", {}, {}, [](const Segment&) { return 0.0; }, {}, false,
                  [] { return std::make_unique<RiseRunner>(); }};
  try {
    registerSegmentKind(dup);
    FAIL() << "a second 'rise' was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "segment type 'rise': already registered");
  }
  SegmentKind bad_key = dup;
  bad_key.name = "rise2";
  bad_key.fields = {{"type", &Segment::duration}};
  try {
    registerSegmentKind(bad_key);
    FAIL() << "a field named 'type' was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "segment type 'rise2', field 'type': a key must be of [a-z0-9_] and not one of: type");
  }
  SegmentKind no_runner = dup;
  no_runner.name = "rise3";
  no_runner.make = nullptr;
  EXPECT_THROW(registerSegmentKind(no_runner), std::invalid_argument);
  FaultKind f = thrustSag();
  f.name = "thrust_sag2";
  f.fields.push_back({"at", &FaultSpec::start});
  EXPECT_THROW(registerFaultKind(f), std::invalid_argument);
  // A slot past the end, or one two fields share.
  f.fields.pop_back();
  f.fields.push_back({"more", SpecSlot{kSpecSlots}});
  EXPECT_THROW(registerFaultKind(f), std::invalid_argument);
  f.fields.back() = {"more", SpecSlot{0}};
  try {
    registerFaultKind(f);
    FAIL() << "two fields in slot 0 were taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "fault type 'thrust_sag2', field 'more': slot 0 is field 'sag''s already");
  }
  EXPECT_EQ(findSegmentKind("rise2"), nullptr);
  EXPECT_EQ(findFaultKind("thrust_sag2"), nullptr);
  // A spec of a type nobody registered is refused where it is flown.
  MissionSpec m;
  m.segments.push_back(Segment{});
  m.segments.back().type = "nope";
  EXPECT_THROW({ Mission bad(m, PlantParams{}); }, std::invalid_argument);
  FaultSpec unknown;
  unknown.type = "nope";
  PerfectEstimator perfect;
  EXPECT_THROW(FaultInjector({unknown}, PlantParams{}, 0.01, perfect, nullptr), std::invalid_argument);
}

// A schedule longer than a scenario file may give (the survival table adds its fault to the
// scenario's own): every noise stream is its fault's.
TEST(Registries, InjectorTakesMoreFaultsThanAFileAndKeepsEachNoiseStreamItsOwn) {
  std::vector<FaultSpec> faults;
  for (int i = 0; i < kMaxFaults + 6; ++i) {
    FaultSpec f = makeFault(i % 2 == 0 ? "sensor_noise" : "rotor_loss");
    f.start = 0.01 * i;
    f.noise_position = 0.001;
    faults.push_back(f);
  }
  PlantParams params;
  RecordingEngine engine(params);
  engine.reset(RigidBodyState{}, RotorVec::Zero(), 0.0);
  PerfectEstimator perfect;
  FaultInjector inj(faults, params, 0.01, perfect, nullptr);
  inj.estimator().reset(engine.state().body);
  // Before any noise fault starts the estimate is the truth; after the first it is not.
  inj.update(0.0 - 1e-3, engine);
  EXPECT_EQ(inj.estimator().estimate(0.0, engine.state().body).p_EB_E, engine.state().body.p_EB_E);
  inj.update(1.0, engine);
  EXPECT_NE(inj.estimator().estimate(1.0, engine.state().body).p_EB_E, engine.state().body.p_EB_E);
  for (std::size_t i = 0; i < faults.size(); ++i) EXPECT_GE(inj.startTime(i), 0.0) << i;
}
