#include "amfce/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "amfce/model/airframe.hpp"
#include "amfce/sim/faults.hpp"

namespace amfce {
namespace {

/// Engine steps per control step: the engine's dt into 1 / controller.rate_inner, at least one.
int enginePerControlStep(const Config& cfg, const Engine& engine) {
  return std::max(1, static_cast<int>(std::lround(1.0 / (cfg.controller.rate_inner * engine.dt()))));
}

/// The run's time limit (s): simulation.duration_max, or the mission's planned duration plus 30 s.
double timeLimit(const Config& cfg, const Mission& mission) {
  return cfg.simulation.duration_max > 0.0 ? cfg.simulation.duration_max : mission.plannedDuration() + 30.0;
}

[[gnu::cold, gnu::noinline]] void endMissionFailed(RunEnd& end, const char* reason) {
  end.status = RunStatus::Failed;
  end.reason = reason;
}

// A mission is completed only where it is meant to end: at its last reference point (on the
// ground after a landing, at the last waypoint otherwise), within this distance (m). A landing too
// short for its height, or a last waypoint the vehicle never reached, ends as failed.
constexpr double kEndTolerance = 0.25;  // m

[[gnu::cold, gnu::noinline]] void endAwayFromTheEnd(RunEnd& end, double off_m, double t) {
  end.status = RunStatus::Failed;
  char buf[160];
  std::snprintf(buf, sizeof buf, "the mission ended at t = %.3f s with the vehicle %.3f m from its end point (the last "
                "reference; more than %.2f m)", t, off_m, kEndTolerance);
  end.reason = buf;
}

[[gnu::cold, gnu::noinline]] void endStopped(RunEnd& end, double t) {
  end.status = RunStatus::Failed;
  end.reason = "stopped before the mission ended at t = " + std::to_string(t) + " s";
}

}  // namespace

ContactSignals truthContactSignals(double t, const PlantState& ps, const Vec3& v_prev_E, double dt, double gravity,
                                   const Vec3& thrust_applied_B, bool saw_on) {
  ContactSignals sg;
  sg.t = t;
  sg.specific_force_B = ps.body.q_EB.conjugate() * ((ps.body.v_EB_E - v_prev_E) / dt - Vec3(0.0, 0.0, gravity));
  sg.thrust_applied_B = thrust_applied_B;
  sg.q_EB = ps.body.q_EB;
  sg.contact_switch = ps.cut.phase == ContactPhase::InKerf;
  sg.saw_speed = ps.saw_speed;
  sg.saw_on = saw_on;
  return sg;
}

const char* runStatusName(RunStatus s) {
  switch (s) {
    case RunStatus::Completed: return "completed";
    case RunStatus::Crashed: return "crashed";
    case RunStatus::Diverged: return "diverged";
    case RunStatus::Failed: return "failed";
  }
  return "?";
}

Simulation::Simulation(const Config& cfg, const PlantParams& truth, const MissionSpec& mission, Controller& controller,
                       std::unique_ptr<Engine> engine)
    : cfg_(cfg),
      engine_(engine ? std::move(engine) : std::make_unique<Plant>(truth)),
      plant_(*engine_),
      start_(startState(mission)),
      mission_(mission, cfg.plant),
      controller_(controller),
      n_ctrl_(enginePerControlStep(cfg, *engine_)),
      dt_ctrl_(n_ctrl_ * engine_->dt()),
      end_(cfg.simulation, timeLimit(cfg, mission_)),
      log_(cfg.simulation.log_rate) {
  plant_.reset(start_, RotorVec::Zero());
  {
    const Airframe nominal = makeAirframe(cfg.plant);  // the controller's model of the vehicle
    detector_.configure(cfg.detection, nominal.mass, dt_ctrl_, cfg.plant.saw.speed_ref, cfg.plant.environment.gravity,
                        idealContactSensing(cfg));
    land_.configure(cfg.land_detector, nominal.mass * cfg.plant.environment.gravity, dt_ctrl_);
    // Lift per w^2 (up is -Z_B); the ducts thrust forwards and count nothing.
    const Mat<6, kRotors> B = effectivenessMatrix(nominal);
    for (int k = 0; k < kRotors; ++k) thrust_per_w2_[k] = std::max(0.0, -B(2, k));
  }
  if (cfg.plant.sensing.profileKind() != SensingProfile::Ideal) {
    sensed_ = std::make_unique<SensedEstimator>(cfg.plant.sensing, *engine_, cfg.plant.environment.gravity);
    estimator_ = sensed_.get();
  }
}

Simulation::~Simulation() = default;

void Simulation::setFaults(const std::vector<FaultSpec>& faults, const ExternalWrenchSource* other_wrench) {
  faults_ = faults;
  other_wrench_ = other_wrench;
}

void Simulation::reset() {
  plant_.reset(start_, RotorVec::Zero());
  begin();
}

void Simulation::beginFaults() {
  active_estimator_ = estimator_;
  if (injector_) {  // the previous run's: its gust and engine faults end with it
    if (injector_->hasGust()) plant_.setExternalWrench(other_wrench_);
    plant_.setFaults(PlantFaults{});
    injector_.reset();
  }
  if (faults_.empty()) return;
  injector_ = std::make_unique<FaultInjector>(faults_, plant_.params(), dt_ctrl_, *estimator_, other_wrench_, seed_);
  active_estimator_ = &injector_->estimator();
  if (injector_->hasGust()) plant_.setExternalWrench(&injector_->wrench());
  plant_.setFaults(PlantFaults{});
}

void Simulation::begin() {
  wall0_ = std::chrono::steady_clock::now();
  wall_s_ = -1.0;
  beginFaults();
  state_ = &plant_.state();
  const RigidBodyState& truth = state_->body;
  active_estimator_->reset(truth);
  est_ = &active_estimator_->estimate(plant_.time(), truth);
  controller_.reset(*est_, plant_.state().w);
  {
    const RotorVec& w = plant_.state().w;  // the ESC readings at rest
    land_.reset(*est_, thrust_per_w2_.dot(w.cwiseProduct(w)));
    controller_.setLanded(land_.landed());
  }
  mission_.start(plant_.time());
  detector_.reset();
  signals_ = ContactSignals{};
  t_prev_ = plant_.time();
  v_prev_E_ = truth.v_EB_E;
  last_co_ = nullptr;
  steps_ = 0;
  end_state_ = RunEnd{};
  metrics_.begin(plant_);
  estimation_.begin(plant_);
  detection_.begin(plant_);
  end_.begin(plant_);
  log_.begin(plant_);
  for (StepObserver* o : observers_) o->begin(plant_);
  stage_ = Stage::Ready;
}

void Simulation::sense(double t, const RigidBodyState& truth) {
  ContactSignals& sg = signals_;
  sg.t = t;
  if (const EstimatedState* se = active_estimator_->sensed()) {
    sg.specific_force_B = se->specific_force_B;
    sg.saw_speed = se->saw_speed;
  } else {
    const double dt = t - t_prev_;
    const Vec3 a_E = dt > 0.0 ? Vec3((truth.v_EB_E - v_prev_E_) / dt) : Vec3::Zero();
    sg.specific_force_B = truth.q_EB.conjugate() * (a_E - Vec3(0.0, 0.0, cfg_.plant.environment.gravity));
    sg.saw_speed = state_->saw_speed;
  }
  t_prev_ = t;
  v_prev_E_ = truth.v_EB_E;
  sg.thrust_applied_B = last_co_ != nullptr ? last_co_->thrust_applied_B : Vec3::Zero();
  sg.q_EB = est_->q_EB;
  sg.saw_on = mission_.output().saw_on;  // the command in force since the last step
  // The sensor model of a perfect contact switch (detection.method ideal): the plant's own state,
  // read here in the sensing step like every ideal sensor, never by the mission or controller.
  // It reports the saw in the cut from its first entry into a kerf until the branch has fallen
  // (the idealised setting: a blade that slips out of the kerf is still "in the cut").
  const CutState& cs = state_->cut;
  sg.contact_switch = detector_.ideal() && (cs.phase == ContactPhase::InKerf || (cs.t_contact >= 0.0 && !cs.branch_cut));
}

bool Simulation::stop() {
  end_state_.ended = true;
  stage_ = Stage::Ended;
  return false;
}

bool Simulation::advance() {
  const double t = plant_.time();
  if (end_.timeLimit(t, end_state_)) return stop();
  const PlantState& ps = *state_;
  bool drop = false;
  if (injector_) {
    injector_->update(t, plant_);
    drop = injector_->dropThisStep() && last_co_ != nullptr;
  }
  const RigidBodyState& truth = ps.body;
  const RigidBodyState& est = active_estimator_->estimate(t, truth);
  est_ = &est;
  sense(t, truth);
  MissionSensors sensors;
  sensors.contact = detector_.update(signals_);
  sensors.contact_exact = detector_.ideal();
  sensors.p_E = est.p_EB_E;
  sensors.q_EB = est.q_EB;
  const MissionOutput& mo = mission_.update(t, sensors);
  if (mo.rebase_detector) detector_.rebase(t);
  if (mo.assume_contact) detector_.assumeContact(t);
  detector_.expectReentry(mo.reentry);
  if (mo.done) {
    if (mo.failed) {
      endMissionFailed(end_state_, mo.reason);
    } else if (const double off = (truth.p_EB_E - mo.ref.p_E).norm(); off > kEndTolerance) {
      endAwayFromTheEnd(end_state_, off, t);
    }
    return stop();
  }
  controller_.setMode(mo.mode);
  controller_.setLanded(land_.update(est));
  const ControlOutput& co = drop ? *last_co_ : controller_.update(est, mo.ref);
  last_co_ = &co;
  ++steps_;

  const RigidBodyState body0 = truth;  // the true state before the period
  PlantInput u;
  u.w_cmd = co.w_cmd;
  u.saw_on = mo.saw_on;
  PlantStatus st = PlantStatus::Ok;
  for (int k = 0; k < n_ctrl_ && st == PlantStatus::Ok; ++k) st = plant_.step(u);
  if (end_.nonFinite(st, plant_, end_state_)) return stop();

  const Mat3 R1 = truth.q_EB.toRotationMatrix();
  const Euler e1 = eulerFromRotation(R1);  // = eulerFromQuaternion(truth.q_EB)
  const StepRecord rec{plant_, ps, body0, est, active_estimator_->sensed(), mo, co, detector_, R1, e1, dt_ctrl_};
  if (metrics_.observe(rec, end_state_)) return stop();
  estimation_.observe(rec, end_state_);
  detection_.observe(rec, end_state_);
  if (end_.observe(rec, end_state_)) return stop();
  if (log_.observe(rec, end_state_)) return stop();
  for (StepObserver* o : observers_)
    if (o->observe(rec, end_state_)) return stop();
  return true;
}

StepResult Simulation::step(long n) {
  if (stage_ == Stage::Idle) begin();
  const long steps0 = steps_;
  if (stage_ != Stage::Ended) stage_ = Stage::Running;
  for (long k = 0; k < n && stage_ != Stage::Ended; ++k) advance();
  StepResult r;
  r.ended = stage_ == Stage::Ended;
  r.status = end_state_.status;
  r.steps = steps_ - steps0;
  return r;
}

RunMetrics Simulation::metrics() const {
  RunMetrics M;
  M.status = end_state_.status;
  M.reason = end_state_.reason;
  metrics_.fill(M, plant_.state().cut);
  M.estimation = estimation_.result();
  M.detection = detection_.result();
  M.control_steps = steps_;
  M.sim_time_s = plant_.time();
  if (wall_s_ >= 0.0)
    M.wall_time_s = wall_s_;
  else if (stage_ != Stage::Idle)
    M.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  return M;
}

RunMetrics Simulation::finish() {
  if (stage_ == Stage::Idle) begin();
  if (stage_ != Stage::Ended) {
    endStopped(end_state_, plant_.time());
    stop();
  }
  if (wall_s_ < 0.0) wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  return metrics();
}

RunMetrics Simulation::run() {
  if (stage_ == Stage::Idle)
    begin();
  else if (stage_ != Stage::Ready)
    reset();
  stage_ = Stage::Running;
  while (advance()) {
  }
  return finish();
}

}  // namespace amfce
