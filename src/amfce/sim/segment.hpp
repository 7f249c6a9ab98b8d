// Mission segments as units registered by name. A segment type is one SegmentKind: its fields
// with their rules (read by the scenario loader), its planned duration, whether it cuts, and a
// SegmentRunner that gives the reference while it runs. The built-in types (takeoff, hold, goto,
// step, saw, land, circle, cut: sim/segments/) register through the same call as a user's:
//
//   amfce::registerSegmentKind({"spiral", "climb on a helix around the tree", fields, {},
//       [](const amfce::Segment& s) { return s.duration; }, {}, false,
//       [] { return std::make_unique<SpiralRunner>(); }});
//
// or from a file of its own at start-up, AMFCE_REGISTER_SEGMENT(spiral, spiralKind()), after
// which `type: spiral` works in every scenario file, the mission flies it, Monte Carlo plans with
// it and `amfce list` names it (examples/custom_controller/pirouette.cpp). Registration is meant
// for start-up; lookups are safe from any thread. No I/O.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "amfce/control/controller.hpp"
#include "amfce/model/params.hpp"
#include "amfce/sim/spec_field.hpp"
#include "amfce/sim/trajectory.hpp"

namespace amfce {

/// How a cut segment approaches the bark: `aim` (a quintic of approach_duration aimed 3 cm into
/// the nominal bark, stopped at contact) or `creep` (to `standoff`, then at creep_speed until the
/// contact is detected, with search and retries).
enum class ApproachKind : std::uint8_t { Aim, Creep };

/// One mission segment: its type's name and the parameters of every built-in type (each type
/// reads only its own fields, listed by its SegmentKind; docs/scenarios.md). A type of one's own
/// whose numbers none of these carry declares them in `extra` (SpecSlot, sim/spec_field.hpp).
struct Segment {
  std::string type = "hold";        // a registered SegmentKind's name
  double duration = 1.0;            // s: takeoff, hold, goto, land, step (hold after the step)
  double altitude = 2.0;            // m above ground: takeoff
  Vec3 position = Vec3::Zero();     // m, E: goto
  double yaw = 0.0;                 // rad: goto (absolute), step (offset)
  Vec3 offset = Vec3::Zero();       // m, E: step
  Vec3 center = Vec3::Zero();       // m, E (x, y used): circle
  double radius = 4.0;              // m: circle
  double speed = 0.6;               // m/s: circle
  double laps = 1.0;                // -: circle
  double ramp = 4.0;                // s: circle speed ramp; cut feed ramp
  bool saw_on = false;              // saw
  ApproachKind approach = ApproachKind::Aim;  // cut: aim | creep
  double approach_duration = 5.0;   // s: cut, the approach's quintic (aim: to the bark; creep: to `standoff`)
  double standoff = 0.08;           // m: cut, where the creep starts, short of the nominal bark
  double creep_speed = 0.04;        // m/s: cut, along the heading until contact is detected
  double search_distance = 0.15;    // m: cut, longest creep of one attempt (past the bark by no more than the branch's radius and its uncertainty)
  int retries = 4;                  // -: cut, new attempts after a miss or a lost kerf
  double sweep_step = 0.025;        // m: cut, lateral shift of the creep line per attempt after a miss (+1, -1, +2, -2, ... steps)
  double backoff_distance = 0.02;   // m: cut, back along the heading before a new attempt after a lost kerf
  double feed_factor = 0.8;         // -: cut, planned feed time / expected cut time (< 1 keeps contact)
  double timeout = 20.0;            // s: cut, give up if the release does not come this long after contact
  double stop_duration = 0.5;       // s: cut, smooth stop at contact and after release
  std::array<double, kSpecSlots> extra{};  // a registered type's own numbers (SpecSlot), in its fields' units
};

struct MissionSpec {
  Vec3 start_position{0.0, 0.0, -0.35};  // m, E: CoM on the ground (landing gear 0.35 m)
  double start_yaw = 0.0;                 // rad
  std::vector<Segment> segments;
};

/// Phase of the mission, for logs and per-phase metrics.
enum class MissionPhase : std::uint8_t { Takeoff, Flight, Approach, Cutting, Recovery, Landing, Done };
const char* missionPhaseName(MissionPhase p);

/// What the mission reads of the vehicle: the contact detector's decision (control/contact_detector.hpp),
/// never the plant's contact state.
struct MissionSensors {
  bool contact = false;     // the detector says the saw is in the cut
  bool contact_exact = false;  // ... and it is a perfect sensor (detection.method ideal): never second-guessed
  Vec3 p_E = Vec3::Zero();  // m, E: the estimated position of the CoM (where the saw met the bark)
  Quat q_EB = Quat::Identity();  // the estimated attitude (where the blade is)
};

struct MissionOutput {
  Reference ref{};
  FlightMode mode = FlightMode::FreeFlight;
  bool saw_on = false;
  MissionPhase phase = MissionPhase::Takeoff;
  bool done = false;
  bool failed = false;
  const char* reason = "";
  // This step the mission decided on its own evidence (the saw tip left the kerf's height, or
  // the vehicle advanced past the branch) that the blade is out of the kerf while the detector
  // still says contact: the detector restarts from the present residual (ContactDetector::rebase).
  bool rebase_detector = false;
  // This step the mission takes the contact back on its own evidence (after a release too early
  // for a cut through, the vehicle did not lurch on: the branch still holds it): the detector
  // restarts in contact (ContactDetector::assumeContact).
  bool assume_contact = false;
  // The mission creeps on after a lost kerf, the blade where the branch's kerf was: the detector
  // takes a force along the feed or normal to the blade's plane as the contact
  // (ContactDetector::expectReentry).
  bool reentry = false;
};

/// What every segment shares of the mission while it runs: the output (reference, phase, mode,
/// saw), the current quintic, the segment's start and the cut events. A runner reads and writes
/// it; Mission (sim/mission.hpp) owns it.
struct MissionState {
  const MissionSpec* spec = nullptr;
  const PlantParams* nominal = nullptr;  // the saw geometry and the expected cut time
  MissionOutput out{};
  PoseQuintic q{};
  double t_seg = 0.0;       // s, start of the current segment
  bool saw = false;         // the saw command, kept across segments
  double t_contact = -1.0;  // s, the latest cut's first detected contact (-1: none)
  double t_release = -1.0;  // s, its detected release of the cut through (-1: none)
  int retries = 0;          // attempts of the latest cut after its first

  /// A quintic from the current reference (position, velocity, acceleration, yaw, yaw rate) to
  /// rest at (p1_E, psi1) after T (s), starting at t (s).
  void setQuintic(double t, const Vec3& p1_E, double psi1, double T);
  /// The reference on the current quintic at t (s).
  void evalQuintic(double t);
  /// s, where the current quintic ends.
  double quinticEnd() const { return q.t0 + q.x.duration(); }
  /// Ends the mission as failed with `reason` (a literal: it outlives the call).
  void fail(const char* reason);
};

/// What a segment does while it runs: one per segment of a mission, built with it (no allocation
/// while it flies).
class SegmentRunner {
 public:
  virtual ~SegmentRunner() = default;
  /// At the segment's start t (s), from the reference the previous segment left in m.out.ref
  /// (continuous through acceleration from there on).
  virtual void begin(MissionState& m, const Segment& s, double t) = 0;
  /// s: when the segment is over; the mission moves on once t reaches it. May change while it
  /// runs (an event ends it).
  virtual double end(const MissionState& m, const Segment& s) const = 0;
  /// Once per control period while it runs, in time order: m.out's reference and phase (the
  /// mission sets the phase to Flight before the call).
  virtual void update(MissionState& m, const Segment& s, double t, const MissionSensors& sensors) = 0;
};

/// A registered segment type.
struct SegmentKind {
  std::string name;     // the `type` in a scenario file, [a-z0-9_]+
  std::string summary;  // one line
  std::vector<SpecField<Segment>> fields;  // its keys besides `type`, in the order they are read
  /// Its own defaults, applied to a Segment before a file's keys are read (may be empty).
  std::function<void(Segment&)> defaults;
  /// s, the planned duration with every event wait at its limit (an upper bound for the run's
  /// time budget).
  std::function<double(const Segment&)> planned_duration;
  /// s of planned_duration that a run under the nominal parameters does not use (the waits for
  /// events that come early); empty: none. Monte Carlo's gust window.
  std::function<double(const Segment&, const PlantParams& nominal)> unused_wait;
  /// The segment cuts the branch: a run succeeds only with the cut through, and faults triggered
  /// `after_contact` need one.
  bool cuts = false;
  std::function<std::unique_ptr<SegmentRunner>()> make;
};

/// Adds a segment type. Throws std::invalid_argument (naming the type and the rule) when the name
/// is taken or not [a-z0-9_]+, a field key is `type` or given twice, or a function is missing.
void registerSegmentKind(SegmentKind kind);
/// The type named `name`, or nullptr. The pointer stays valid for the life of the program.
const SegmentKind* findSegmentKind(std::string_view name);
/// Names in registration order: the built-ins (takeoff, hold, goto, step, circle, saw, cut,
/// land), then the others.
std::vector<std::string> segmentKindNames();

/// Registers at static initialisation (AMFCE_REGISTER_SEGMENT).
struct SegmentRegistrar {
  explicit SegmentRegistrar(SegmentKind kind) { registerSegmentKind(std::move(kind)); }
};

/// A segment of `type` with its type's defaults (throws std::invalid_argument on an unknown type).
Segment makeSegment(const std::string& type);
/// The mission has a segment that cuts.
bool missionCuts(const MissionSpec& mission);

}  // namespace amfce

/// Registers a segment type when the translation unit is loaded; `id` names the registrar object.
/// As for controllers (control/controller_registry.hpp), a registering object file in a static
/// library that nothing references is not linked: compile it into the executable.
#define AMFCE_REGISTER_SEGMENT(id, kind) \
  static const ::amfce::SegmentRegistrar amfce_segment_registrar_##id { kind }
