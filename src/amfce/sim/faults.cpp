#include "amfce/sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>


namespace amfce {
namespace {

/// The noise streams of the schedule's faults that add one to the estimate (FaultKind::noise).
std::vector<NoiseStream> noiseStreams(const std::vector<const FaultKind*>& kinds, const std::vector<FaultSpec>& faults,
                                      std::uint64_t run_seed) {
  std::vector<NoiseStream> n;
  for (std::size_t i = 0; i < faults.size(); ++i)
    if (kinds[i]->noise) n.push_back(kinds[i]->noise(faults[i], run_seed));
  return n;
}

/// The registered kind of each fault (throws std::invalid_argument on an unknown type).
std::vector<const FaultKind*> kindsOf(const std::vector<FaultSpec>& faults) {
  std::vector<const FaultKind*> k;
  for (std::size_t i = 0; i < faults.size(); ++i) {
    k.push_back(findFaultKind(faults[i].type));
    if (k.back() == nullptr)
      throw std::invalid_argument("fault " + std::to_string(i) + ": type '" + faults[i].type + "' is not registered");
  }
  return k;
}

bool samePlantFaults(const PlantFaults& a, const PlantFaults& b) {
  return a.effectiveness == b.effectiveness && a.stuck == b.stuck && a.cutting_force_scale == b.cutting_force_scale &&
         a.contact_lost == b.contact_lost;
}

}  // namespace

// --- FaultEstimator --------------------------------------------------------------------------

FaultEstimator::FaultEstimator(StateEstimator& inner, const std::vector<NoiseStream>& noise, double dt_ctrl)
    : inner_(inner) {
  for (const NoiseStream& n : noise) {
    RunSample s;
    s.position_noise = n.position;
    s.attitude_noise = n.attitude;
    s.rate_noise = n.rate;
    s.noise_seed = n.seed;
    noise_.emplace_back(s);
  }
  noise_on_.assign(noise_.size(), 0);
  const long cap = std::lround(kMaxEstimateDelay / dt_ctrl) + 1;
  buf_.resize(static_cast<std::size_t>(std::clamp<long>(cap, 2, 1000001)));
}

void FaultEstimator::reset(const RigidBodyState& truth) {
  inner_.reset(truth);
  s_ = truth;
  head_ = 0;
  count_ = 0;
}

void FaultEstimator::setBias(const Vec3& position_E, const Vec3& attitude, const Vec3& rate_B, bool on) {
  bias_on_ = on;
  bias_p_ = position_E;
  bias_r_ = rate_B;
  bias_q_ = quaternionFromEuler(Euler{attitude.x(), attitude.y(), attitude.z()});
}

void FaultEstimator::setDelaySteps(int n) { delay_ = std::clamp(n, 0, delayCapacity()); }

const RigidBodyState& FaultEstimator::estimate(double t, const RigidBodyState& truth) {
  RigidBodyState s = inner_.estimate(t, truth);
  for (std::size_t i = 0; i < noise_.size(); ++i)
    if (noise_on_[i]) s = noise_[i].estimate(t, s);
  if (bias_on_) {
    s.p_EB_E += bias_p_;
    s.q_EB = (s.q_EB * bias_q_).normalized();
    s.omega_B += bias_r_;
  }
  const std::size_t cap = buf_.size();
  head_ = count_ == 0 ? 0 : (head_ + 1) % cap;
  buf_[head_] = s;
  count_ = std::min(count_ + 1, cap);
  const std::size_t back = std::min<std::size_t>(static_cast<std::size_t>(delay_), count_ - 1);
  s_ = buf_[(head_ + cap - back) % cap];
  return s_;
}

// --- FaultWrench -------------------------------------------------------------------------------

void FaultWrench::wrench(double t, const RigidBodyState& s, Vec3& force_E, Vec3& torque_B) const {
  force_E.setZero();
  torque_B.setZero();
  Vec3 f = Vec3::Zero(), m = Vec3::Zero();
  if (other_ != nullptr) {
    other_->wrench(t, s, f, m);
    force_E += f;
    torque_B += m;
  }
  for (const auto& g : gusts_) {
    if (!g) continue;
    g->wrench(t, s, f, m);
    force_E += f;
    torque_B += m;
  }
}

// --- FaultInjector -----------------------------------------------------------------------------

FaultInjector::FaultInjector(const std::vector<FaultSpec>& faults, const PlantParams& truth, double dt_ctrl,
                             StateEstimator& inner, const ExternalWrenchSource* other_wrench, std::uint64_t run_seed)
    : faults_(faults),
      kinds_(kindsOf(faults)),
      state_(faults.size()),
      truth_(truth),
      dt_ctrl_(dt_ctrl),
      est_(inner, noiseStreams(kinds_, faults, run_seed), dt_ctrl),
      wrench_(other_wrench, faults.size()) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (kinds_[i]->noise) state_[i].noise_index = noise_streams_++;
    has_gust_ = has_gust_ || kinds_[i]->blows_gust;
  }
  noise_on_.assign(noise_streams_, 0);
}

void FaultInjector::start(std::size_t i, double t, bool& break_branch) {
  const FaultSpec& f = faults_[i];
  FaultRun& run = state_[i];
  run.started = true;
  run.t0 = t;
  FaultStart s;
  if (kinds_[i]->start) kinds_[i]->start(f, run, s);
  break_branch = break_branch || s.break_branch;
  if (s.gust) {
    RunSample g;
    g.wind_direction = s.gust_direction;
    g.gust_speed = s.gust_speed;
    g.gust_start = t;
    g.gust_duration = s.gust_duration;
    wrench_.start(i, g, truth_);
  }
}

void FaultInjector::update(double t, Engine& engine) {
  const CutState& cs = engine.state().cut;
  FaultEffects fx;
  std::fill(noise_on_.begin(), noise_on_.end(), 0);
  fx.noise_on = noise_on_;
  bool break_now = false;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const FaultSpec& f = faults_[i];
    if (!state_[i].started) {
      const double t0 = f.after_contact ? (cs.t_contact >= 0.0 ? cs.t_contact + f.start
                                                                : std::numeric_limits<double>::infinity())
                                        : f.start;
      if (!(t >= t0 - 1e-9)) continue;
      start(i, t, break_now);
    }
    const bool on = f.duration <= 0.0 || t < state_[i].t0 + f.duration - 1e-9;
    if (kinds_[i]->apply) kinds_[i]->apply(f, state_[i], on, dt_ctrl_, fx);
  }
  for (std::size_t k = 0; k < noise_streams_; ++k) est_.setNoise(k, noise_on_[k] != 0);
  est_.setBias(fx.bias_position_E, fx.bias_attitude, fx.bias_rate_B, fx.bias_on);
  est_.setDelaySteps(fx.delay_steps);
  drop_ = fx.drop_step;
  PlantFaults& pf = fx.plant;
  if (break_now || !samePlantFaults(pf, applied_)) {
    applied_ = pf;
    pf.break_branch = break_now;
    engine.setFaults(pf);
  }
}

}  // namespace amfce
