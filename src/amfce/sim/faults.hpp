// Running a fault schedule (sim/fault_spec.hpp) in the closed loop: which faults are in force at
// each control step, the engine's PlantFaults, the estimator faults (noise, bias, delay) as a
// StateEstimator wrapper, the gusts as an external wrench and the dropped control steps.
// Everything is sized when the injector is built: a control step allocates nothing.
#pragma once

#include <optional>
#include <vector>

#include "amfce/model/engine.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {

/// The estimate of `inner` with noise, then bias, then delay applied while they are switched on.
/// The delay is a ring buffer of the last kMaxEstimateDelay / dt_ctrl estimates, one per call
/// (one call per control step): a delay of n steps returns the estimate of n calls ago (the
/// oldest one kept while fewer exist).
class FaultEstimator final : public StateEstimator {
 public:
  /// `noise`: one stream per fault that adds one (FaultKind::noise; its deviations and seed).
  FaultEstimator(StateEstimator& inner, const std::vector<NoiseStream>& noise, double dt_ctrl);
  void reset(const RigidBodyState& truth) override;
  const RigidBodyState& estimate(double t, const RigidBodyState& truth) override;
  const EstimatedState* sensed() const override { return inner_.sensed(); }

  void setNoise(std::size_t i, bool on) { noise_on_[i] = on ? 1 : 0; }
  void setBias(const Vec3& position_E, const Vec3& attitude, const Vec3& rate_B, bool on);
  /// Control steps of delay (clamped to the buffer).
  void setDelaySteps(int n);
  int delayCapacity() const { return static_cast<int>(buf_.size()) - 1; }

 private:
  StateEstimator& inner_;
  std::vector<NoisyEstimator> noise_;
  std::vector<char> noise_on_;
  bool bias_on_ = false;
  Vec3 bias_p_ = Vec3::Zero(), bias_r_ = Vec3::Zero();
  Quat bias_q_ = Quat::Identity();
  std::vector<RigidBodyState> buf_;
  std::size_t head_ = 0, count_ = 0;
  int delay_ = 0;
  RigidBodyState s_{};
};

/// Another wrench source (may be null) plus the gusts of the schedule once they have started.
class FaultWrench final : public ExternalWrenchSource {
 public:
  FaultWrench(const ExternalWrenchSource* other, std::size_t gusts) : other_(other), gusts_(gusts) {}
  void wrench(double t, const RigidBodyState& s, Vec3& force_E, Vec3& torque_B) const override;
  void start(std::size_t i, const RunSample& gust, const PlantParams& truth) { gusts_[i].emplace(gust, truth); }

 private:
  const ExternalWrenchSource* other_;
  std::vector<std::optional<GustWrench>> gusts_;
};

class FaultInjector {
 public:
  /// `truth`: the engine's parameters (for the gust's drag); `dt_ctrl` (s): the control period;
  /// `inner`: the estimator the faults act on; `other_wrench`: an external wrench kept besides the gusts;
  /// `run_seed`: the run's seed (Simulation::setSeed), added to each sensor_noise fault's own seed.
  /// Each fault's type is looked up once here (std::invalid_argument: unknown); a step then
  /// calls its kind's start and apply (sim/fault_spec.hpp).
  FaultInjector(const std::vector<FaultSpec>& faults, const PlantParams& truth, double dt_ctrl, StateEstimator& inner,
                const ExternalWrenchSource* other_wrench, std::uint64_t run_seed = 0);

  /// Once per control step at time t (s), before the estimate: starts and ends faults, gathers
  /// their FaultEffects and sets the engine's faults when they change.
  void update(double t, Engine& engine);
  /// True if this control step is dropped (the previous command is held).
  bool dropThisStep() const { return drop_; }
  StateEstimator& estimator() { return est_; }
  bool hasGust() const { return has_gust_; }
  const ExternalWrenchSource& wrench() const { return wrench_; }
  /// Time (s) each fault started, -1 if it has not.
  double startTime(std::size_t i) const { return state_[i].t0; }

 private:
  void start(std::size_t i, double t, bool& break_branch);

  std::vector<FaultSpec> faults_;
  std::vector<const FaultKind*> kinds_;  // per fault
  std::vector<FaultRun> state_;          // per fault
  std::size_t noise_streams_ = 0;
  std::vector<char> noise_on_;           // per noise stream, this step (FaultEffects::noise_on)
  PlantParams truth_;
  double dt_ctrl_;
  FaultEstimator est_;
  FaultWrench wrench_;
  bool has_gust_ = false;
  bool drop_ = false;
  PlantFaults applied_{};
};

}  // namespace amfce
