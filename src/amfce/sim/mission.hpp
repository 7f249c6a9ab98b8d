// Missions: a list of segments (take-off, go-to, steps, circle, cut, land) that produce the
// smooth reference, the operating mode and the saw command, driven by time and by the
// contact and release events of the saw.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "amfce/control/controller.hpp"
#include "amfce/model/params.hpp"
#include "amfce/sim/trajectory.hpp"

namespace amfce {

enum class SegmentType : std::uint8_t { Takeoff, Hold, Goto, Step, Circle, Saw, Cut, Land };

const char* segmentTypeName(SegmentType t);

/// How a cut segment approaches the bark: `aim` (a quintic of approach_duration aimed 3 cm into
/// the nominal bark, stopped at contact) or `creep` (to `standoff`, then at creep_speed until the
/// contact is detected, with search and retries).
enum class ApproachKind : std::uint8_t { Aim, Creep };

/// One mission segment; which fields matter depends on the type (docs/scenarios.md).
struct Segment {
  SegmentType type = SegmentType::Hold;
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

class Mission {
 public:
  /// `nominal` gives the saw geometry and the expected cut time (for the planned feed).
  Mission(const MissionSpec& spec, const PlantParams& nominal);

  void start(double t);
  /// Called once per control period, in time order.
  const MissionOutput& update(double t, const MissionSensors& sensors);
  const MissionOutput& output() const { return out_; }
  /// Total planned duration without event waits (s), an upper bound for the run time budget.
  double plannedDuration() const;
  /// s, the first detected contact and the detected release of the cut through (-1: none).
  double contactTime() const { return t_contact_; }
  double releaseTime() const { return t_release_; }
  /// Attempts of the cut segment after the first (misses and lost kerfs).
  int retriesUsed() const { return attempts_; }

 private:
  void beginSegment(double t);
  void setQuintic(double t, const Vec3& p1, double psi1, double T);
  void evalQuintic(double t);
  void fail(const char* reason);
  void updateCut(double t, const MissionSensors& sensors, const Segment& s);
  /// The estimated height (E z, m) of the nominal saw tip.
  double tipHeight(const MissionSensors& sensors) const;
  void startCreep(double t);
  void backOff(double t, const Vec3& p1, double T);
  void stopReference(double t, double T);
  /// A lost kerf: back off `backoff_distance` along the heading and creep again (or fail after
  /// `retries` attempts).
  void lostKerf(double t, const Segment& s);

  MissionSpec spec_;
  PlantParams nominal_;
  std::size_t index_ = 0;
  double t_seg_ = 0.0;          // s, start of the current segment
  PoseQuintic q_{};
  MissionOutput out_{};
  // Circle state.
  double circle_angle0_ = 0.0, circle_z_ = 0.0, circle_T_ = 0.0, circle_omega_ = 0.0;
  // Cut state.
  enum class CutStage : std::uint8_t { Approach, Creep, BackOff, Feed, Dwell, Stop } cut_stage_ = CutStage::Approach;
  Vec3 heading_E_ = Vec3::UnitX();
  double feed_speed_ = 0.0, feed_max_ = 0.0, t_cut_ = 0.0;
  double t_contact_ = -1.0, t_release_ = -1.0;
  double t_creep_ = 0.0, t_feed_ = 0.0, t_searched_ = -1.0;  // s: creep start, feed start, end of the search
  double t_dwell_ = 0.0;  // s, start of the wait after a lost kerf (CutStage::Dwell)
  Vec3 dwell_p_E_ = Vec3::Zero();  // m, E: the estimated position there
  bool dwell_lurched_ = false;     // the vehicle moved on along the heading since (kLurch)
  double cut_time_ = 0.0;  // s in the cut over all attempts
  Vec3 creep_start_E_ = Vec3::Zero();  // m, E: the reference where the latest creep began
  double creep_limit_ = -1.0;          // m, a shorter search than search_distance (-1: none)
  bool await_release_ = false;         // the mission left the kerf on its own: ignore the detector's contact until it releases
  Vec3 contact_p_E_ = Vec3::Zero();    // m, E: the estimated position at the first contact
  double contact_tip_z_ = 0.0;         // m, E: the estimated height of the saw tip at the first contact
  Vec3 line_start_E_ = Vec3::Zero();   // m, E: where the first creep began (the sweep's centre line)
  bool line_set_ = false;
  int misses_ = 0;
  bool shift_pending_ = false;          // after a back-off straight back: move sideways to shift_to_E_
  Vec3 shift_to_E_ = Vec3::Zero();
  int attempts_ = 0;
  bool had_contact_ = false;
  bool saw_ = false;
};

/// The vehicle at rest at the mission's start pose (on the ground, level, at start_yaw).
RigidBodyState startState(const MissionSpec& spec);

/// The built-in scenarios' missions (also as YAML files under scenarios/).
MissionSpec hoverMission();
MissionSpec circleMission();
MissionSpec cutMission();       // creeping approach (the vehicle detects the contact itself)
MissionSpec cutIdealMission();  // the approach aimed 3 cm into the nominal bark (a perfect contact sensor)

}  // namespace amfce
