// What one control step hands its observers, and the interface they implement. The metrics
// (sim/metrics_observer.hpp), the end conditions (sim/end_conditions.hpp) and the log
// (sim/log_observer.hpp) are observers; Simulation::addObserver adds more (docs/api.md).
#pragma once

#include <string>

#include "amfce/control/contact_detector.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/core/math.hpp"
#include "amfce/model/engine.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/run_metrics.hpp"

namespace amfce {

/// One control step, seen after the engine advanced one control period with a finite state.
/// The references are valid only during the notification.
struct StepRecord {
  const Engine& engine;            // the truth after the period: state(), time(), forces(), params()
  const PlantState& truth;         // engine.state()
  const RigidBodyState& body0;     // the true rigid-body state before the period
  const RigidBodyState& estimate;  // what the estimator gave this step (unused when the step was dropped)
  const EstimatedState* sensed;    // the sensing layer's full estimate; null without sensors
  const MissionOutput& mission;    // reference, mode, saw command and phase of this period
  const ControlOutput& control;    // the command applied (the previous one when the step was dropped)
  const ContactDetector& detector; // the contact detector after this step's update
  const Mat3& R_EB;                // truth.body.q_EB as a rotation matrix
  const Euler& euler;              // eulerFromRotation(R_EB), rad
  double dt_ctrl;                  // s, the control period
};

/// How a run ended: Completed with no reason until something ends it.
struct RunEnd {
  bool ended = false;
  RunStatus status = RunStatus::Completed;
  std::string reason;
};

class StepObserver {
 public:
  virtual ~StepObserver() = default;
  /// At the start of a run: the engine, estimator, controller and mission have been reset.
  virtual void begin(const Engine& engine) { (void)engine; }
  /// After each control step that advanced the engine. Returns true if the run ends here, with
  /// `end` filled; false to go on. Must not allocate (no heap allocation inside a step), except
  /// for the reason of an end.
  virtual bool observe(const StepRecord& s, RunEnd& end) = 0;
};

}  // namespace amfce
