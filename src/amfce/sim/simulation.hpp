// Closed-loop simulation: plant + state estimate + mission + controller, with per-step
// logging rows, end conditions and metrics. No I/O: rows go to a LogSink.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "amfce/control/controller.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/mission.hpp"

namespace amfce {

/// The state estimate the controller reads. Perfect by default; noise and delay plug in here.
class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  virtual void reset(const RigidBodyState& truth) = 0;
  virtual const RigidBodyState& estimate(double t, const RigidBodyState& truth) = 0;
};

class PerfectEstimator final : public StateEstimator {
 public:
  void reset(const RigidBodyState& truth) override { s_ = truth; }
  const RigidBodyState& estimate(double, const RigidBodyState& truth) override {
    s_ = truth;
    return s_;
  }

 private:
  RigidBodyState s_{};
};

/// One row of log.csv (SI units); column names in logColumns().
inline constexpr int kLogColumns = 64;
using LogRow = std::array<double, kLogColumns>;
const std::array<const char*, kLogColumns>& logColumns();

class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void row(const LogRow& r) = 0;
};

enum class RunStatus { Completed, Crashed, Diverged, Failed };
const char* runStatusName(RunStatus s);

struct PhaseMetrics {
  double pos_rms_m = 0.0, pos_max_m = 0.0, att_rms_deg = 0.0, att_max_deg = 0.0;
  long samples = 0;
};

struct CutMetrics {
  bool completed = false;
  double t_contact_s = -1.0, t_release_s = -1.0, duration_s = 0.0;
  double max_roll_pitch_dev_deg = 0.0;  // from the attitude held just before contact
  double max_yaw_dev_deg = 0.0;         // from the yaw reference
  double max_pos_dev_m = 0.0;           // from the position reference
};

struct RunMetrics {
  RunStatus status = RunStatus::Completed;
  std::string reason;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  PhaseMetrics overall, free_flight, cutting, recovery;
  CutMetrics cut;
  double recovery_time_s = 0.0;      // after release, until |p - p_ref| stays below 2 cm
  double saturation_fraction = 0.0;  // share of airborne control steps with allocation saturated
  double effort_rms = 0.0;           // rms of sum_k (w_k / w_max,k)^2 / 6 over the airborne steps
  double max_rotor_speed = 0.0;      // rad/s
  long control_steps = 0;
};

class FaultInjector;

class Simulation {
 public:
  /// `truth` are the plant's parameters (they may differ from the controller's nominal model).
  /// `engine` integrates them; null means the native plant. An engine given here must have been
  /// built from `truth`.
  Simulation(const Config& cfg, const PlantParams& truth, const MissionSpec& mission, Controller& controller,
             std::unique_ptr<Engine> engine = nullptr);
  ~Simulation();

  void setLogSink(LogSink* sink) { sink_ = sink; }
  void setEstimator(StateEstimator* est) { estimator_ = est; }
  Engine& engine() { return *engine_; }
  /// Faults for run() to inject (sim/fault_spec.hpp, run by sim/faults.hpp). They act on the
  /// engine (Engine::setFaults), on the estimate of the estimator set here (noise, bias, delay),
  /// as a gust and as dropped control steps (the previous command is held; never the first step).
  /// With a gust among them, run() sets the engine's external wrench to the schedule's own, which
  /// adds `other_wrench` (give here the source you would have set on the engine). No faults: run()
  /// is exactly as without this call.
  void setFaults(const std::vector<FaultSpec>& faults, const ExternalWrenchSource* other_wrench = nullptr);

  /// Runs the mission to its end (or to an end condition).
  RunMetrics run();

 private:
  struct PhaseAcc {
    long n = 0;
    double pos2 = 0.0, pos_max = 0.0, att2 = 0.0, att_max = 0.0;
    void add(double pos, double att_deg);
    PhaseMetrics result() const;
  };
  void fillRow(LogRow& r, const ControlOutput& co, const MissionOutput& mo, const std::array<double, kChannels>& d) const;

  Config cfg_;
  std::unique_ptr<Engine> engine_;
  Engine& plant_;  // *engine_
  Mission mission_;
  Controller& controller_;
  PerfectEstimator perfect_;
  StateEstimator* estimator_ = &perfect_;
  LogSink* sink_ = nullptr;
  std::vector<FaultSpec> faults_;
  const ExternalWrenchSource* other_wrench_ = nullptr;
  std::unique_ptr<FaultInjector> injector_;
};

}  // namespace amfce
