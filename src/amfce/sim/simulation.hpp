// Closed-loop simulation: plant (engine) + state estimate + mission + controller, advanced one
// control period per step(); metrics, end conditions and the log are observers of each step
// (docs/api.md, "One control step"). No I/O: rows go to a LogSink.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "amfce/control/contact_detector.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/detection_observer.hpp"
#include "amfce/sim/end_conditions.hpp"
#include "amfce/sim/estimation_observer.hpp"
#include "amfce/sim/estimator.hpp"
#include "amfce/sim/sensed_estimator.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/log_columns.hpp"
#include "amfce/sim/log_observer.hpp"
#include "amfce/sim/metrics_observer.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/run_metrics.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

/// What step() reports.
struct StepResult {
  bool ended = false;                       // the run is over; further steps do nothing
  RunStatus status = RunStatus::Completed;  // how it ended (Completed while running)
  long steps = 0;                           // control steps this call took (controlSteps() grew by this)
};

class FaultInjector;

/// The contact detector's inputs read from the truth, for loops without sensors: an ideal IMU
/// (the specific force over the last period dt, from the velocity v_prev_E at its start), the
/// true saw speed and a perfect contact switch (detection.method ideal).
ContactSignals truthContactSignals(double t, const PlantState& ps, const Vec3& v_prev_E, double dt, double gravity,
                                   const Vec3& thrust_applied_B, bool saw_on);

/// Builds the engine that integrates `truth` (io/setup.hpp's engineFactory names them); an empty
/// factory means the native plant.
using EngineFactory = std::function<std::unique_ptr<Engine>(const PlantParams& truth)>;

class Simulation {
 public:
  /// `truth` are the plant's parameters (they may differ from the controller's nominal model).
  /// `engine` integrates them; null means the native plant. An engine given here must have been
  /// built from `truth`. The engine is placed at the mission's start pose.
  Simulation(const Config& cfg, const PlantParams& truth, const MissionSpec& mission, Controller& controller,
             std::unique_ptr<Engine> engine = nullptr);
  ~Simulation();

  // Set-up. The estimator and the faults take effect at the start of a run (the first step,
  // reset() or run()); the log sink and added observers from the next step on.
  void setLogSink(LogSink* sink) { log_.setSink(sink); }
  /// The estimator the controller reads. The default follows sensing.profile: the truth for
  /// `ideal`, the vehicle's sensors and Kalman filter (SensedEstimator) for `rtk` and `mocap`.
  void setEstimator(StateEstimator* est) { estimator_ = est; }
  /// The run's seed (0 unless set): the vehicle's sensors' noise and, added to each fault's own
  /// `seed`, the sensor_noise faults' streams; a run with the same seed repeats exactly.
  void setSeed(std::uint64_t seed) {
    seed_ = seed;
    if (sensed_) sensed_->setSeed(seed);
  }
  Engine& engine() { return *engine_; }
  const Engine& engine() const { return *engine_; }
  /// Faults to inject (sim/fault_spec.hpp, run by sim/faults.hpp). They act on the engine
  /// (Engine::setFaults), on the estimate of the estimator set here (noise, bias, delay), as a
  /// gust and as dropped control steps (the previous command is held; never the first step).
  /// With a gust among them, a run sets the engine's external wrench to the schedule's own, which
  /// adds `other_wrench` (give here the source you would have set on the engine). No faults: a
  /// run is exactly as without this call.
  void setFaults(const std::vector<FaultSpec>& faults, const ExternalWrenchSource* other_wrench = nullptr);
  /// Another observer of every step, notified after the metrics, the end conditions and the log;
  /// it does not see a step that an end condition ended. Its begin() is called at the start of
  /// each run. Not owned; must outlive the simulation's runs.
  void addObserver(StepObserver& observer) { observers_.push_back(&observer); }

  // Stepping. A run starts at the first step() (or reset(), or run()) after construction.
  /// Back to the scenario start: engine at the start pose (its faults kept, see Engine::reset),
  /// then estimator, controller, mission, faults and observers reset. Random seeds are the
  /// estimator's and the fault schedule's own.
  void reset();
  /// One control period: the mission's reference and mode, the estimate, the controller's
  /// command, the engine advanced by the period (rate_inner), then the observers. A step that
  /// finds the mission done or the time limit passed ends the run without advancing.
  StepResult step() { return step(1); }
  /// Up to n steps, fewer if the run ends first.
  StepResult step(long n);
  bool ended() const { return stage_ == Stage::Ended; }
  /// The metrics so far; status and reason are final once ended(), wall time counts from the
  /// start of the run.
  RunMetrics metrics() const;
  /// The final metrics. A run not yet ended is ended here as Failed ("stopped before the mission
  /// ended").
  RunMetrics finish();
  /// The whole mission: reset (unless the run has just started and taken no step), steps until
  /// the run ends, finish().
  RunMetrics run();

  // Reading (valid between steps).
  const PlantState& truth() const { return engine_->state(); }
  double time() const { return engine_->time(); }  // s
  /// The estimate taken in the last step (before the first: the one the controller was reset from).
  const RigidBodyState& estimate() const { return est_ != nullptr ? *est_ : engine_->state().body; }
  const Reference& reference() const { return mission_.output().ref; }
  MissionPhase phase() const { return mission_.output().phase; }
  FlightMode mode() const { return mission_.output().mode; }
  /// The command applied in the last step (all zero before the first).
  const ControlOutput& control() const { return last_co_ != nullptr ? *last_co_ : no_control_; }
  /// The contact detector the mission and the controller's mode follow (control/contact_detector.hpp).
  const ContactDetector& detector() const { return detector_; }
  const LandDetector& landDetector() const { return land_; }
  /// What the detector read in the last step (the vehicle's own signals).
  const ContactSignals& signals() const { return signals_; }
  long controlSteps() const { return steps_; }
  double controlPeriod() const { return dt_ctrl_; }  // s

 private:
  enum class Stage : std::uint8_t { Idle, Ready, Running, Ended };
  void begin();
  void beginFaults();
  /// One control period; false once the run has ended. Inlined into run() and step(n), its
  /// only callers, which loop over it.
  [[gnu::always_inline]] inline bool advance();
  bool stop();
  /// The detector's inputs at time t from the estimate just taken: the IMU's specific force
  /// (the truth's, over the last period, without an IMU) and the saw's ESC reading.
  void sense(double t, const RigidBodyState& truth);

  Config cfg_;
  std::unique_ptr<Engine> engine_;
  Engine& plant_;  // *engine_
  RigidBodyState start_;
  Mission mission_;
  Controller& controller_;
  int n_ctrl_;      // engine steps per control step
  double dt_ctrl_;  // s
  PerfectEstimator perfect_;
  std::unique_ptr<SensedEstimator> sensed_;  // built when sensing.profile is not ideal
  StateEstimator* estimator_ = &perfect_;
  std::vector<FaultSpec> faults_;
  const ExternalWrenchSource* other_wrench_ = nullptr;
  std::unique_ptr<FaultInjector> injector_;
  ContactDetector detector_;
  LandDetector land_;
  std::uint64_t seed_ = 0;  // the run's seed (setSeed): the sensors' and the sensor_noise faults' streams
  Vec<kRotors> thrust_per_w2_ = Vec<kRotors>::Zero();  // N per (rad/s)^2, the nominal main rotors' lift (ducts: 0)
  ContactSignals signals_;
  Vec3 v_prev_E_ = Vec3::Zero();  // m/s, the true velocity at the previous step (ideal IMU)
  double t_prev_ = 0.0;           // s

  MetricsObserver metrics_;
  EstimationObserver estimation_;
  DetectionObserver detection_;
  EndConditions end_;
  LogObserver log_;
  std::vector<StepObserver*> observers_;

  // The run in progress.
  Stage stage_ = Stage::Idle;
  StateEstimator* active_estimator_ = &perfect_;  // estimator_, or the fault injector's wrapper of it
  const PlantState* state_ = nullptr;              // &plant_.state(), which stays put through a run
  const RigidBodyState* est_ = nullptr;
  const ControlOutput* last_co_ = nullptr;  // the previous step's command (held by a dropped step)
  ControlOutput no_control_{};
  long steps_ = 0;
  RunEnd end_state_;
  std::chrono::steady_clock::time_point wall0_{};
  double wall_s_ = -1.0;  // s, fixed by finish(); -1 until then
};

}  // namespace amfce
