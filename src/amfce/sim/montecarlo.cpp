#include "amfce/sim/montecarlo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace amfce {
namespace {

// Uniform in [0, 1) from the top 53 bits (independent of the standard library's distributions,
// so a draw is the same everywhere).
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
double uniform(std::mt19937_64& g, double lo, double hi) { return lo + (hi - lo) * unit(g); }
double symmetric(std::mt19937_64& g, double half) { return uniform(g, -half, half); }

Percentiles percentilesOf(std::vector<double> v) {
  Percentiles p;
  p.n = static_cast<long>(v.size());
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  p.p5 = percentile(v, 0.05);
  p.p50 = percentile(v, 0.50);
  p.p95 = percentile(v, 0.95);
  p.max = v.back();
  return p;
}

}  // namespace

void MonteCarloRanges::check(ProblemList& p) const {
  p.require(gust_duration_min <= gust_duration_max, "gust_duration_min", gust_duration_min,
            "must be <= gust_duration_max (" + formatNumber(gust_duration_max) + ")");
}

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t runSeed(std::uint64_t seed, std::uint64_t index) { return splitmix64(splitmix64(seed) + index); }

RunSample drawSample(const MonteCarloRanges& r, std::uint64_t seed, std::uint64_t index, double mission_duration) {
  std::mt19937_64 g(runSeed(seed, index));
  RunSample s;
  // Fixed order and count of draws: adding a range of 0 does not shift the others.
  s.mass_scale = 1.0 + symmetric(g, r.mass_scale);
  for (int k = 0; k < 3; ++k) s.inertia_scale[k] = 1.0 + symmetric(g, r.inertia_scale[k]);
  for (int k = 0; k < 3; ++k) s.com_shift[k] = symmetric(g, r.com_shift[k]);
  s.branch_diameter = symmetric(g, r.branch_diameter);
  s.branch_lateral = symmetric(g, r.branch_lateral);
  s.branch_along = symmetric(g, r.branch_along);
  s.wood_constant_scale = 1.0 + symmetric(g, r.wood_constant);
  s.cutting_power_scale = 1.0 + symmetric(g, r.cutting_power);
  s.wind_speed = uniform(g, 0.0, r.wind_speed_max);
  s.wind_direction = uniform(g, -kPi, kPi);
  s.gust_speed = uniform(g, 0.0, r.gust_speed_max);
  s.gust_duration = uniform(g, r.gust_duration_min, r.gust_duration_max);
  s.gust_start = uniform(g, 0.0, std::max(0.0, mission_duration - s.gust_duration));
  s.position_noise = uniform(g, 0.0, r.position_noise_max);
  s.attitude_noise = uniform(g, 0.0, r.attitude_noise_max);
  s.rate_noise = uniform(g, 0.0, r.rate_noise_max);
  s.noise_seed = g();
  return s;
}

double expectedMissionDuration(const Config& cfg, const MissionSpec& mission) {
  double T = Mission(mission, cfg.plant).plannedDuration();
  for (const Segment& s : mission.segments) {
    const SegmentKind* k = findSegmentKind(s.type);
    if (k != nullptr && k->unused_wait) T -= k->unused_wait(s, cfg.plant);
  }
  return T;
}

RunSample nominalSample() {
  RunSample s;
  s.gust_speed = 0.0;
  return s;
}

Vec3 approachDirection(const Config& cfg, const MissionSpec& mission) {
  Vec3 d = cfg.plant.branch.base - mission.start_position;
  d.z() = 0.0;
  if (d.norm() < 1e-6) return Vec3(std::cos(mission.start_yaw), std::sin(mission.start_yaw), 0.0);
  return d.normalized();
}

PlantParams applySample(const Config& cfg, const MissionSpec& mission, const RunSample& s) {
  PlantParams t = cfg.truth();
  t.vehicle.mass *= s.mass_scale;
  t.vehicle.inertia = t.vehicle.inertia.cwiseProduct(s.inertia_scale);
  // A rigid body's principal moments satisfy J_i <= J_j + J_k. Table 1's J_y = 5.79 is within
  // 8 % of J_x + J_z = 6.26, so independent +-10 % scales often break it (a body no mass
  // distribution has, which MuJoCo rightly refuses): such a moment is cut to the flat-body limit.
  Vec3& J = t.vehicle.inertia;
  for (int i = 0; i < 3; ++i) J[i] = std::min(J[i], J[(i + 1) % 3] + J[(i + 2) % 3]);
  t.vehicle.com_offset += s.com_shift;
  const Vec3 along = approachDirection(cfg, mission);
  const Vec3 lateral(-along.y(), along.x(), 0.0);  // +90 deg yaw (NED: to the right)
  t.branch.base += s.branch_along * along + s.branch_lateral * lateral;
  t.branch.diameter = clamp(t.branch.diameter + s.branch_diameter, 0.001, 0.499);
  t.branch.wood_constant *= s.wood_constant_scale;
  t.saw.cutting_power *= s.cutting_power_scale;
  t.environment.wind += s.wind_speed * Vec3(std::cos(s.wind_direction), std::sin(s.wind_direction), 0.0);
  return t;
}

GustWrench::GustWrench(const RunSample& s, const PlantParams& truth)
    : amplitude_(s.gust_speed),
      t0_(s.gust_start),
      duration_(s.gust_duration),
      dir_E_(std::cos(s.wind_direction), std::sin(s.wind_direction), 0.0),
      wind_E_(truth.environment.wind),
      drag_(truth.environment.air_density_ratio * truth.vehicle.drag_coefficient) {}

double GustWrench::speed(double t) const {
  if (amplitude_ <= 0.0 || duration_ <= 0.0 || t < t0_ || t > t0_ + duration_) return 0.0;
  return 0.5 * amplitude_ * (1.0 - std::cos(2.0 * kPi * (t - t0_) / duration_));
}

void GustWrench::wrench(double t, const RigidBodyState& s, Vec3& force_E, Vec3& torque_B) const {
  torque_B.setZero();
  const double u = speed(t);
  if (u == 0.0) {
    force_E.setZero();
    return;
  }
  const Mat3 R_EB = s.q_EB.toRotationMatrix();
  const Vec3 a = R_EB.transpose() * (s.v_EB_E - wind_E_);                // air-relative velocity, steady wind
  const Vec3 b = R_EB.transpose() * (s.v_EB_E - wind_E_ - u * dir_E_);   // with the gust
  const Vec3 extra_B = -drag_.cwiseProduct(b.cwiseProduct(b.cwiseAbs()) - a.cwiseProduct(a.cwiseAbs()));
  force_E = R_EB * extra_B;
}

NoisyEstimator::NoisyEstimator(const RunSample& s)
    : rng_(s.noise_seed), sp_(s.position_noise), sa_(s.attitude_noise), sr_(s.rate_noise) {}

double NoisyEstimator::gauss() {
  // Marsaglia's polar method on the run's own generator (the same numbers on every platform).
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, q;
  do {
    u = 2.0 * unit(rng_) - 1.0;
    v = 2.0 * unit(rng_) - 1.0;
    q = u * u + v * v;
  } while (q >= 1.0 || q == 0.0);
  const double f = std::sqrt(-2.0 * std::log(q) / q);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

void NoisyEstimator::reset(const RigidBodyState& truth) { s_ = truth; }

const RigidBodyState& NoisyEstimator::estimate(double, const RigidBodyState& truth) {
  s_ = truth;
  for (int k = 0; k < 3; ++k) s_.p_EB_E[k] += sp_ * gauss();
  const Vec3 da(sa_ * gauss(), sa_ * gauss(), sa_ * gauss());
  s_.q_EB = (truth.q_EB * Quat(1.0, 0.5 * da.x(), 0.5 * da.y(), 0.5 * da.z())).normalized();
  for (int k = 0; k < 3; ++k) s_.omega_B[k] += sr_ * gauss();
  return s_;
}

bool missionCuts(const Config& cfg, const MissionSpec& mission) {
  return cfg.plant.branch.present && missionCuts(mission);
}

bool runSucceeded(const RunMetrics& m, bool cuts) {
  return m.status == RunStatus::Completed && (!cuts || m.cut.completed);
}

RunMetrics simulateSample(const Config& cfg, const MissionSpec& mission, const RunSample& s, Controller& controller,
                          const std::vector<FaultSpec>& faults, const EngineFactory& engine, LogSink* log) {
  const PlantParams truth = applySample(cfg, mission, s);
  Simulation sim(cfg, truth, mission, controller, engine ? engine(truth) : nullptr);
  GustWrench gust(s, truth);
  NoisyEstimator est(s);
  sim.engine().setExternalWrench(&gust);
  // With the vehicle's own sensors (sensing.profile rtk or mocap) their noise, seeded per run,
  // replaces the white noise on the truth; with ideal sensing the sampled white noise applies.
  if (cfg.plant.sensing.profileKind() == SensingProfile::Ideal)
    sim.setEstimator(&est);
  else
    sim.setSeed(s.noise_seed);
  sim.setFaults(faults, &gust);
  if (log != nullptr) sim.setLogSink(log);
  return sim.run();
}

double percentile(const std::vector<double>& v, double p) {
  if (v.empty()) return 0.0;
  const double pos = clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  if (i + 1 >= v.size()) return v.back();
  const double f = pos - static_cast<double>(i);
  return v[i] + f * (v[i + 1] - v[i]);
}

SummaryAccumulator::SummaryAccumulator(bool cuts) { S_.cuts = cuts; }

void SummaryAccumulator::add(const RunRow& r) {
  const RunMetrics& m = r.metrics;
  const DetectionMetrics& d = m.detection;
  ++S_.finished;
  if (d.true_contacts > 0) ++S_.runs_with_contact;
  if (d.true_contacts > 0 && d.contact_delay_s >= 0.0 && d.contact_delay_s <= 0.05) ++S_.contact_within_50ms;
  if (d.contact_delay_s >= 0.0) cd_.push_back(d.contact_delay_s);
  if (d.release_delay_s >= 0.0) {
    rd_.push_back(d.release_delay_s);
    if (d.release_delay_s <= 0.1) ++S_.release_within_100ms;
  }
  S_.false_contacts += d.false_contacts;
  S_.false_releases += d.false_releases;
  switch (m.status) {
    case RunStatus::Completed: ++S_.completed; break;
    case RunStatus::Crashed: ++S_.crashed; break;
    case RunStatus::Diverged: ++S_.diverged; break;
    case RunStatus::Failed: ++S_.failed; break;
  }
  if (r.success) ++S_.succeeded;
  if (m.cut.completed) ++S_.cut_through;
  if (m.free_flight.samples > 0) ff_.push_back(m.free_flight.pos_rms_m);
  if (m.cut.t_contact_s >= 0.0) {
    rp_.push_back(m.cut.max_roll_pitch_dev_deg);
    rr_.push_back(m.cut.max_rotor_speed_ratio);
  }
  if (m.cut.completed) ++S_.runs_released;
  if (m.cut.completed) {
    rec_.push_back(m.recovery_time_s);
    dur_.push_back(m.cut.duration_s);
  }
}

MonteCarloSummary SummaryAccumulator::finish(long requested, bool interrupted) {
  MonteCarloSummary S = S_;
  S.requested = requested;
  S.interrupted = interrupted;
  S.success_rate = S.finished > 0 ? static_cast<double>(S.succeeded) / static_cast<double>(S.finished) : 0.0;
  S.free_flight_pos_rms_m = percentilesOf(std::move(ff_));
  S.cutting_roll_pitch_dev_deg = percentilesOf(std::move(rp_));
  S.recovery_time_s = percentilesOf(std::move(rec_));
  S.cut_duration_s = percentilesOf(std::move(dur_));
  S.cut_rotor_speed_ratio = percentilesOf(std::move(rr_));
  S.contact_delay_s = percentilesOf(std::move(cd_));
  S.release_delay_s = percentilesOf(std::move(rd_));
  ff_.clear(), rp_.clear(), rec_.clear(), dur_.clear(), rr_.clear(), cd_.clear(), rd_.clear();
  S_ = MonteCarloSummary{};
  S_.cuts = S.cuts;
  return S;
}

MonteCarloSummary summarize(const std::vector<RunRow>& rows, long requested, bool cuts, bool interrupted) {
  SummaryAccumulator acc(cuts);
  for (const RunRow& r : rows) acc.add(r);
  return acc.finish(requested, interrupted);
}

std::vector<long> shardIndices(long runs, long shard, long shards) {
  std::vector<long> v;
  if (shards < 1 || shard < 0 || shard >= shards) return v;
  v.reserve(static_cast<std::size_t>(std::max(0L, runs / shards + 1)));
  for (long k = shard; k < runs; k += shards) v.push_back(k);
  return v;
}

namespace {

/// One run as the campaign runner flies it: a failure of the flight (an exception) is a failed
/// run with the exception's text as reason.
RunRow flyRun(const Config& cfg, const Scenario& scenario, const std::string& controller, const ControllerFactory& make,
              const MonteCarloRanges& ranges, std::uint64_t seed, long index, double duration, bool cuts,
              const EngineFactory& engine, LogSink* log) {
  RunRow row;
  row.index = index;
  row.sample = drawSample(ranges, seed, static_cast<std::uint64_t>(index), duration);
  try {
    auto ctl = make(controller, cfg);
    row.metrics = simulateSample(cfg, scenario.mission, row.sample, *ctl, scenario.faults, engine, log);
  } catch (const std::exception& e) {
    row.metrics = RunMetrics{};
    row.metrics.status = RunStatus::Failed;
    row.metrics.reason = std::string("exception: ") + e.what();
  }
  row.metrics.wall_time_s = 0.0;
  row.success = runSucceeded(row.metrics, cuts);
  return row;
}

}  // namespace

RunRow flyCampaignRun(const Config& cfg, const Scenario& scenario, const std::string& controller,
                      const ControllerFactory& make, const MonteCarloRanges& ranges, std::uint64_t seed, long index,
                      const EngineFactory& engine, LogSink* log) {
  if (!make || !make(controller, cfg)) throw std::invalid_argument("unknown controller '" + controller + "'");
  return flyRun(cfg, scenario, controller, make, ranges, seed, index, expectedMissionDuration(cfg, scenario.mission),
                missionCuts(cfg, scenario.mission), engine, log);
}

MonteCarloResult runMonteCarlo(const Config& cfg, const Scenario& scenario, const std::string& controller,
                               const ControllerFactory& make, const MonteCarloRanges& ranges, long runs, int threads,
                               std::uint64_t seed, const MonteCarloProgressFn& progress, const std::atomic<bool>* stop,
                               const EngineFactory& engine) {
  if (runs < 1) throw std::invalid_argument("runs must be >= 1");
  return runMonteCarloIndices(cfg, scenario, controller, make, ranges, runs, shardIndices(runs, 0, 1), threads, seed,
                              progress, stop, engine);
}

namespace {

struct PoolCounts {
  int workers = 0;
  long done = 0, succeeded = 0;
};

/// Runs fly(j) for j = 0 .. count - 1 on up to `threads` workers, each j once, until every j is
/// done or *stop is set (then the runs in flight finish). fly returns whether the run succeeded.
/// The calling thread waits and calls tick(done, succeeded) about every 100 ms while workers run.
PoolCounts runPool(long count, int threads, const std::atomic<bool>* stop, const std::function<bool(long)>& fly,
                   const std::function<void(long, long)>& tick) {
  PoolCounts c;
  std::atomic<long> next{0};
  std::mutex mu;
  std::condition_variable cv;
  int active = 0;
  std::atomic<bool> abort_pool{false};  // set if the pool cannot be started
  auto worker = [&] {
    for (;;) {
      if (abort_pool.load(std::memory_order_relaxed)) break;
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
      const long j = next.fetch_add(1, std::memory_order_relaxed);
      if (j >= count) break;
      const bool ok = fly(j);
      {
        std::lock_guard<std::mutex> lock(mu);
        ++c.done;
        if (ok) ++c.succeeded;
      }
      cv.notify_one();
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      --active;
    }
    cv.notify_one();
  };

  c.workers = static_cast<int>(std::max<long>(1, std::min<long>(threads, count)));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(c.workers));
  active = c.workers;
  try {
    for (int k = 0; k < c.workers; ++k) pool.emplace_back(worker);
  } catch (...) {  // no thread left joinable when the exception leaves
    abort_pool = true;
    for (auto& t : pool) t.join();
    throw;
  }
  {
    std::unique_lock<std::mutex> lock(mu);
    auto last = std::chrono::steady_clock::now() - std::chrono::seconds(1);
    while (active > 0) {
      cv.wait_for(lock, std::chrono::milliseconds(100));
      const auto now = std::chrono::steady_clock::now();
      if (tick && active > 0 && now - last >= std::chrono::milliseconds(100)) {
        last = now;
        const long done = c.done, succeeded = c.succeeded;
        lock.unlock();
        tick(done, succeeded);
        lock.lock();
      }
    }
  }
  for (auto& t : pool) t.join();
  return c;
}

}  // namespace

MonteCarloResult runMonteCarloIndices(const Config& cfg, const Scenario& scenario, const std::string& controller,
                                      const ControllerFactory& make, const MonteCarloRanges& ranges, long runs,
                                      const std::vector<long>& indices, int threads, std::uint64_t seed,
                                      const MonteCarloProgressFn& progress, const std::atomic<bool>* stop,
                                      const EngineFactory& engine, const RunRowFn& on_row) {
  if (runs < 1) throw std::invalid_argument("runs must be >= 1");
  if (threads < 1) throw std::invalid_argument("threads must be >= 1");
  for (std::size_t j = 0; j < indices.size(); ++j)
    if (indices[j] < 0 || indices[j] >= runs || (j > 0 && indices[j] <= indices[j - 1]))
      throw std::invalid_argument("run indices must be ascending, distinct and in [0, runs)");
  if (!make || !make(controller, cfg)) throw std::invalid_argument("unknown controller '" + controller + "'");
  const auto wall0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(); };
  const double duration = expectedMissionDuration(cfg, scenario.mission);
  const bool cuts = missionCuts(cfg, scenario.mission);
  const long count = static_cast<long>(indices.size());

  std::vector<RunRow> slots(indices.size());
  std::vector<char> filled(indices.size(), 0);  // each slot written by the one worker that flew it
  std::mutex record_mu;
  auto fly = [&](long j) {
    const auto k = static_cast<std::size_t>(j);
    RunRow row = flyRun(cfg, scenario, controller, make, ranges, seed, indices[k], duration, cuts, engine, nullptr);
    const bool ok = row.success;
    if (on_row) {
      std::lock_guard<std::mutex> lock(record_mu);
      on_row(row);
    }
    slots[k] = std::move(row);
    filled[k] = 1;
    return ok;
  };
  std::function<void(long, long)> tick;
  if (progress) tick = [&](long done, long succeeded) { progress({done, count, succeeded, elapsed()}); };
  const PoolCounts pc = runPool(count, threads, stop, fly, tick);

  MonteCarloResult R;
  R.scenario = scenario.name;
  R.controller = controller;
  R.seed = seed;
  R.threads = pc.workers;
  R.rows.reserve(static_cast<std::size_t>(pc.done));
  for (std::size_t j = 0; j < indices.size(); ++j)
    if (filled[j]) R.rows.push_back(std::move(slots[j]));
  const bool interrupted = static_cast<long>(R.rows.size()) < count;
  R.summary = summarize(R.rows, count, cuts, interrupted);
  R.wall_time_s = elapsed();
  if (progress) progress({pc.done, count, pc.succeeded, R.wall_time_s});
  return R;
}

std::vector<CompareRow> compareControllers(const Config& cfg, const Scenario& scenario,
                                           const std::vector<std::string>& controllers, const ControllerFactory& make,
                                           const RunSample& sample, const EngineFactory& engine,
                                           const TaskProgressFn& progress, const std::vector<LogSink*>& logs) {
  if (!logs.empty() && logs.size() != controllers.size())
    throw std::invalid_argument("compareControllers: one log sink per controller, or none");
  std::vector<std::unique_ptr<Controller>> ctls;
  for (const std::string& name : controllers) {
    ctls.push_back(make ? make(name, cfg) : nullptr);
    if (!ctls.back()) throw std::invalid_argument("unknown controller '" + name + "'");
  }
  const bool cuts = missionCuts(cfg, scenario.mission);
  std::vector<CompareRow> rows;
  for (std::size_t k = 0; k < controllers.size(); ++k) {
    CompareRow r;
    r.controller = controllers[k];
    r.sample = sample;
    r.truth = applySample(cfg, scenario.mission, sample);
    r.metrics = simulateSample(cfg, scenario.mission, sample, *ctls[k], scenario.faults, engine,
                               logs.empty() ? nullptr : logs[k]);
    r.success = runSucceeded(r.metrics, cuts);
    rows.push_back(std::move(r));
    if (progress) progress(static_cast<long>(k + 1), static_cast<long>(controllers.size()));
  }
  return rows;
}

}  // namespace amfce
