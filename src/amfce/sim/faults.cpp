#include "amfce/sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "amfce/core/reflect.hpp"

namespace amfce {
namespace {

constexpr FaultType kAllTypes[kFaultTypes] = {
    FaultType::RotorLoss, FaultType::RotorStuck,  FaultType::SawJam,     FaultType::BranchBreak,
    FaultType::ContactLoss, FaultType::Gust,      FaultType::SensorNoise, FaultType::SensorBias,
    FaultType::EstimateDelay, FaultType::DroppedStep};

/// The sensor_noise faults, each seeded by its own `seed` plus the run's seed (so `--seed` varies
/// the noise and seed 0 keeps the fault's own stream).
std::vector<FaultSpec> noiseFaults(const std::vector<FaultSpec>& faults, std::uint64_t run_seed) {
  std::vector<FaultSpec> n;
  for (const FaultSpec& f : faults)
    if (f.type == FaultType::SensorNoise) {
      n.push_back(f);
      n.back().seed = f.seed + run_seed;
    }
  return n;
}

bool samePlantFaults(const PlantFaults& a, const PlantFaults& b) {
  return a.effectiveness == b.effectiveness && a.stuck == b.stuck && a.cutting_force_scale == b.cutting_force_scale &&
         a.contact_lost == b.contact_lost;
}

std::string pct(double x) { return formatNumber(std::round(1000.0 * x) / 10.0) + " %"; }

}  // namespace

const char* faultTypeName(FaultType t) {
  switch (t) {
    case FaultType::RotorLoss: return "rotor_loss";
    case FaultType::RotorStuck: return "rotor_stuck";
    case FaultType::SawJam: return "saw_jam";
    case FaultType::BranchBreak: return "branch_break";
    case FaultType::ContactLoss: return "contact_loss";
    case FaultType::Gust: return "gust";
    case FaultType::SensorNoise: return "sensor_noise";
    case FaultType::SensorBias: return "sensor_bias";
    case FaultType::EstimateDelay: return "estimate_delay";
    case FaultType::DroppedStep: return "dropped_step";
  }
  return "?";
}

bool faultTypeFromName(const std::string& name, FaultType& t) {
  for (FaultType x : kAllTypes)
    if (name == faultTypeName(x)) {
      t = x;
      return true;
    }
  return false;
}

std::vector<std::string> faultTypeNames() {
  std::vector<std::string> v;
  for (FaultType x : kAllTypes) v.push_back(faultTypeName(x));
  return v;
}

bool faultActsOnCut(FaultType t) {
  return t == FaultType::SawJam || t == FaultType::BranchBreak || t == FaultType::ContactLoss;
}

std::string faultTriggerText(const FaultSpec& f) {
  return f.after_contact ? "contact + " + formatNumber(f.start) + " s" : "t = " + formatNumber(f.start) + " s";
}

std::string faultSeverityText(const FaultSpec& f) {
  const std::string dur = f.duration > 0.0 ? " for " + formatNumber(f.duration) + " s" : "";
  switch (f.type) {
    case FaultType::RotorLoss: return "rotor " + std::to_string(f.rotor) + " loses " + pct(f.loss) + dur;
    case FaultType::RotorStuck: return "rotor " + std::to_string(f.rotor) + " stopped" + (dur.empty() ? " for good" : dur);
    case FaultType::SawJam: return "cutting force x" + formatNumber(f.scale) + dur;
    case FaultType::BranchBreak: return "branch breaks off";
    case FaultType::ContactLoss: return "blade out of the kerf" + dur;
    case FaultType::Gust:
      return formatNumber(f.speed) + " m/s towards " + formatNumber(std::round(f.direction * kDegPerRad)) + " deg" + dur;
    case FaultType::SensorNoise:
      return "std " + formatNumber(1000.0 * f.noise_position) + " mm, " +
             formatNumber(std::round(1e4 * f.noise_attitude * kDegPerRad) / 1e4) + " deg, " +
             formatNumber(f.noise_rate) + " rad/s" + dur;
    case FaultType::SensorBias: {
      const Vec3 a = f.bias_attitude * kDegPerRad;
      return "position (" + formatNumber(f.bias_position.x()) + ", " + formatNumber(f.bias_position.y()) + ", " +
             formatNumber(f.bias_position.z()) + ") m, attitude (" + formatNumber(std::round(1e4 * a.x()) / 1e4) +
             ", " + formatNumber(std::round(1e4 * a.y()) / 1e4) + ", " + formatNumber(std::round(1e4 * a.z()) / 1e4) +
             ") deg" + dur;
    }
    case FaultType::EstimateDelay: return formatNumber(1000.0 * f.delay) + " ms" + dur;
    case FaultType::DroppedStep: return std::to_string(f.steps) + " step" + (f.steps == 1 ? "" : "s");
  }
  return "";
}

// --- FaultEstimator --------------------------------------------------------------------------

FaultEstimator::FaultEstimator(StateEstimator& inner, const std::vector<FaultSpec>& noise, double dt_ctrl)
    : inner_(inner) {
  for (const FaultSpec& f : noise) {
    RunSample s;
    s.position_noise = f.noise_position;
    s.attitude_noise = f.noise_attitude;
    s.rate_noise = f.noise_rate;
    s.noise_seed = f.seed;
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
      state_(faults.size()),
      truth_(truth),
      dt_ctrl_(dt_ctrl),
      est_(inner, noiseFaults(faults, run_seed), dt_ctrl),
      wrench_(other_wrench, faults.size()) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].type == FaultType::SensorNoise) state_[i].noise_index = n++;
    has_gust_ = has_gust_ || faults_[i].type == FaultType::Gust;
  }
}

void FaultInjector::update(double t, Engine& engine) {
  const CutState& cs = engine.state().cut;
  PlantFaults pf;
  bool break_now = false, bias_on = false;
  Vec3 bp = Vec3::Zero(), ba = Vec3::Zero(), br = Vec3::Zero();
  int delay = 0;
  drop_ = false;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const FaultSpec& f = faults_[i];
    State& st = state_[i];
    if (!st.started) {
      const double t0 = f.after_contact ? (cs.t_contact >= 0.0 ? cs.t_contact + f.start
                                                                : std::numeric_limits<double>::infinity())
                                        : f.start;
      if (!(t >= t0 - 1e-9)) continue;
      st.started = true;
      st.t0 = t;
      st.drops_left = f.steps;
      if (f.type == FaultType::BranchBreak) break_now = true;
      if (f.type == FaultType::Gust) {
        RunSample g;
        g.wind_direction = f.direction;
        g.gust_speed = f.speed;
        g.gust_start = t;
        g.gust_duration = f.duration;
        wrench_.start(i, g, truth_);
      }
    }
    const bool on = f.duration <= 0.0 || t < st.t0 + f.duration - 1e-9;
    switch (f.type) {
      case FaultType::RotorLoss:
        if (on) pf.effectiveness[f.rotor - 1] *= 1.0 - f.loss;
        break;
      case FaultType::RotorStuck:
        if (on) pf.stuck[static_cast<std::size_t>(f.rotor - 1)] = true;
        break;
      case FaultType::SawJam:
        if (on) pf.cutting_force_scale *= f.scale;
        break;
      case FaultType::ContactLoss:
        if (on) pf.contact_lost = true;
        break;
      case FaultType::SensorNoise: est_.setNoise(st.noise_index, on); break;
      case FaultType::SensorBias:
        if (on) {
          bias_on = true;
          bp += f.bias_position;
          ba += f.bias_attitude;
          br += f.bias_rate;
        }
        break;
      case FaultType::EstimateDelay:
        if (on) delay = std::max(delay, static_cast<int>(std::lround(f.delay / dt_ctrl_)));
        break;
      case FaultType::DroppedStep:
        if (st.drops_left > 0) {
          drop_ = true;
          --st.drops_left;
        }
        break;
      case FaultType::BranchBreak:
      case FaultType::Gust: break;  // one-shot / the gust's own profile
    }
  }
  est_.setBias(bp, ba, br, bias_on);
  est_.setDelaySteps(delay);
  if (break_now || !samePlantFaults(pf, applied_)) {
    applied_ = pf;
    pf.break_branch = break_now;
    engine.setFaults(pf);
  }
}

}  // namespace amfce
