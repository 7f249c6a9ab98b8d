// Missions: a list of segments (take-off, go-to, steps, circle, cut, land, or a type of one's
// own: sim/segment.hpp) that produce the smooth reference, the operating mode and the saw
// command, driven by time and by the contact and release events of the saw.
#pragma once

#include <memory>
#include <vector>

#include "amfce/sim/segment.hpp"

namespace amfce {

/// Flies a MissionSpec: each segment's runner (its SegmentKind, sim/segment.hpp) in turn, moving
/// on when the runner's end time comes; the recovery phase after the cut's release.
class Mission {
 public:
  /// `nominal` gives the saw geometry and the expected cut time (for the planned feed). Throws
  /// std::invalid_argument when a segment's type is not registered.
  Mission(const MissionSpec& spec, const PlantParams& nominal);
  Mission(const Mission&) = delete;  // the state points at its own spec and parameters
  Mission& operator=(const Mission&) = delete;

  void start(double t);
  /// Called once per control period, in time order.
  const MissionOutput& update(double t, const MissionSensors& sensors);
  const MissionOutput& output() const { return m_.out; }
  /// Total planned duration without event waits (s), an upper bound for the run time budget.
  double plannedDuration() const;
  /// s, the first detected contact and the detected release of the cut through (-1: none).
  double contactTime() const { return m_.t_contact; }
  double releaseTime() const { return m_.t_release; }
  /// Attempts of the cut segment after the first (misses and lost kerfs).
  int retriesUsed() const { return m_.retries; }

 private:
  void beginSegment(double t);

  MissionSpec spec_;
  PlantParams nominal_;
  std::vector<const SegmentKind*> kinds_;  // per segment
  std::vector<std::unique_ptr<SegmentRunner>> runners_;  // per segment, built with the mission
  std::size_t index_ = 0;
  MissionState m_{};
};

/// The vehicle at rest at the mission's start pose (on the ground, level, at start_yaw).
RigidBodyState startState(const MissionSpec& spec);

/// The built-in scenarios' missions (also as YAML files under scenarios/).
MissionSpec hoverMission();
MissionSpec circleMission();
MissionSpec cutMission();       // creeping approach (the vehicle detects the contact itself)
MissionSpec cutIdealMission();  // the approach aimed 3 cm into the nominal bark (a perfect contact sensor)

}  // namespace amfce
