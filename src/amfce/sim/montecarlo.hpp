// Monte Carlo of a mission: a sampling model of what the controller does not know (vehicle
// mass, inertia and CoM, the true branch, the wood and the saw, steady wind and a gust, sensor
// noise), a parallel runner and the summary statistics. No I/O: rows and summaries are
// returned; io/campaign_io.hpp writes them (runs.csv, summary.json).
//
// Every run is a function of (seed, run index) alone: its random stream is a std::mt19937_64
// seeded with splitmix64(splitmix64(seed) + index), so results do not depend on the number of
// threads or the order in which the runs finish.
//
// The sampled perturbations act on the TRUE plant only (`truth`): the controller and the mission
// keep the nominal parameters of the configuration (the cut mission aims at cfg.plant's branch).
// They are applied on top of the configuration's own `uncertainty:` (the scenario's saw): the
// true mass is plant.vehicle.mass * uncertainty.mass_scale * sample.mass_scale, and so on.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "amfce/control/controller.hpp"
#include "amfce/model/plant.hpp"
#include "amfce/sim/config.hpp"
#include "amfce/sim/mission.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"

namespace amfce {

/// Ranges of the sampled quantities; every quantity is uniform in its range. Symmetric ranges
/// are given by their half-width (+-), the others by their upper end (lower end 0). A range of
/// 0 switches the perturbation off.
struct MonteCarloRanges {
  double mass_scale = 0.05;                   // -, +- relative mass change
  Vec3 inertia_scale{0.10, 0.10, 0.10};       // -, +- relative change of J_x, J_y, J_z (then cut to
                                              //    the triangle inequality, see applySample)
  Vec3 com_shift{0.02, 0.01, 0.01};           // m, +- CoM shift along X_B, Y_B, Z_B
  double branch_diameter = 0.005;             // m, +- around the configured diameter (3 cm: 2.5-3.5 cm)
  double branch_lateral = 0.01;               // m, +- branch position across the approach direction
  double branch_along = 0.02;                 // m, +- branch position along the approach direction
  double wood_constant = 0.20;                // -, +- relative change of K
  double cutting_power = 0.15;                // -, +- relative change of P_c
  double wind_speed_max = 2.0;                // m/s, steady horizontal wind 0..max, direction uniform
  double gust_speed_max = 2.0;                // m/s, 1-cos gust amplitude 0..max, along the wind direction
  double gust_duration_min = 0.5;             // s
  double gust_duration_max = 2.0;             // s
  double position_noise_max = 0.005;          // m, white position noise, standard deviation 0..max
  double attitude_noise_max = 0.2 / kDegPerRad;  // rad, white attitude noise per axis, 0..max (0.2 deg)
  double rate_noise_max = 0.01;               // rad/s, white body-rate noise per axis, 0..max

  template <class V>
  void visit(V& v) {
    v.field("mass_scale", mass_scale, {closed(0.0, 0.5), "-", "+- relative"});
    v.field("inertia_scale", inertia_scale, {closed(0.0, 0.5), "-", "+- relative, per axis"});
    v.field("com_shift", com_shift, {closed(0.0, 0.1), "m", "+- per axis, in B"});
    v.field("branch_diameter", branch_diameter, {closed(0.0, 0.1), "m", "+- around the configured diameter"});
    v.field("branch_lateral", branch_lateral, {closed(0.0, 0.5), "m", "+- across the approach"});
    v.field("branch_along", branch_along, {closed(0.0, 0.5), "m", "+- along the approach"});
    v.field("wood_constant", wood_constant, {closed(0.0, 0.9), "-", "+- relative (K)"});
    v.field("cutting_power", cutting_power, {closed(0.0, 0.9), "-", "+- relative (P_c)"});
    v.field("wind_speed_max", wind_speed_max, {closed(0.0, 20.0), "m/s", "steady wind 0..max"});
    v.field("gust_speed_max", gust_speed_max, {closed(0.0, 20.0), "m/s", "1-cos gust amplitude 0..max"});
    v.field("gust_duration_min", gust_duration_min, {closed(0.01, 60.0), "s", "gust length"});
    v.field("gust_duration_max", gust_duration_max, {closed(0.01, 60.0), "s", "gust length"});
    v.field("position_noise_max", position_noise_max, {closed(0.0, 1.0), "m", "noise std 0..max"});
    v.field("attitude_noise_max", attitude_noise_max, {closed(0.0, 0.1), "rad", "noise std 0..max, per axis"});
    v.field("rate_noise_max", rate_noise_max, {closed(0.0, 1.0), "rad/s", "noise std 0..max, per axis"});
  }
  void check(ProblemList& p) const;
};

/// One run's draw. Scales multiply, shifts and offsets add (to the configured truth).
struct RunSample {
  double mass_scale = 1.0;
  Vec3 inertia_scale{1.0, 1.0, 1.0};
  Vec3 com_shift = Vec3::Zero();       // m, in B
  double branch_diameter = 0.0;        // m, added to the configured diameter
  double branch_lateral = 0.0;         // m, across the approach direction (to its right, +90 deg yaw)
  double branch_along = 0.0;           // m, along the approach direction (positive: farther away)
  double wood_constant_scale = 1.0;
  double cutting_power_scale = 1.0;
  double wind_speed = 0.0;             // m/s
  double wind_direction = 0.0;         // rad, direction the wind blows towards, from North (x) to East (y)
  double gust_speed = 0.0;             // m/s, peak of the 1-cos gust, along wind_direction
  double gust_start = 0.0;             // s
  double gust_duration = 1.0;          // s
  double position_noise = 0.0;         // m, standard deviation
  double attitude_noise = 0.0;         // rad, standard deviation per axis
  double rate_noise = 0.0;             // rad/s, standard deviation per axis
  std::uint64_t noise_seed = 0;        // seed of the estimator's own generator
};

/// splitmix64 finaliser of x + golden ratio (a good 64-bit mix).
std::uint64_t splitmix64(std::uint64_t x);
/// The seed of run `index` of a Monte Carlo with seed `seed`.
std::uint64_t runSeed(std::uint64_t seed, std::uint64_t index);

/// The mission's expected duration (s) under the nominal parameters: Mission::plannedDuration()
/// but with each cut segment taking its approach, the expected cut time K kerf (pi D^2/4) / P_c
/// and its stop instead of the timeouts. The gust window of the runs.
double expectedMissionDuration(const Config& cfg, const MissionSpec& mission);

/// The draw of run `index`. `mission_duration` (s) bounds the gust start: the gust starts
/// uniformly in [0, mission_duration - gust_duration].
RunSample drawSample(const MonteCarloRanges& ranges, std::uint64_t seed, std::uint64_t index, double mission_duration);

/// No perturbation, no wind, no noise: the configuration as it is.
RunSample nominalSample();

/// Horizontal unit vector from the mission's start to the configured branch (the approach
/// direction); the start heading when the branch stands over the start point.
Vec3 approachDirection(const Config& cfg, const MissionSpec& mission);

/// The true plant of a run: cfg.truth() with the sample applied (branch diameter kept in
/// [1 mm, 0.499 m], steady wind added to environment.wind).
PlantParams applySample(const Config& cfg, const MissionSpec& mission, const RunSample& s);

/// The gust as an external wrench: the extra quadratic drag of the plant's own drag model
/// (vehicle.drag_coefficient along B, environment.air_density_ratio) when the air moves at
/// environment.wind + u(t) d instead of environment.wind, with the 1-cos profile
/// u(t) = U/2 (1 - cos(2 pi (t - t0) / T)) for t0 <= t <= t0 + T. The steady wind itself goes
/// through environment.wind (applySample). Force on the CoM, no torque.
class GustWrench final : public ExternalWrenchSource {
 public:
  GustWrench(const RunSample& s, const PlantParams& truth);
  void wrench(double t, const RigidBodyState& s, Vec3& force_E, Vec3& torque_B) const override;
  /// Gust speed (m/s) at time t.
  double speed(double t) const;

 private:
  double amplitude_, t0_, duration_;
  Vec3 dir_E_;
  Vec3 wind_E_;
  Vec3 drag_;  // drag_coefficient * air_density_ratio
};

/// White Gaussian noise on position, attitude (a small body-axis rotation) and body rates; the
/// velocity is passed through. Its own generator, seeded from the sample: the noise sequence
/// depends only on the run and on the number of estimates taken.
class NoisyEstimator final : public StateEstimator {
 public:
  explicit NoisyEstimator(const RunSample& s);
  void reset(const RigidBodyState& truth) override;
  const RigidBodyState& estimate(double t, const RigidBodyState& truth) override;

 private:
  double gauss();
  std::mt19937_64 rng_;
  double sp_, sa_, sr_;
  double spare_ = 0.0;
  bool has_spare_ = false;
  RigidBodyState s_{};
};

/// True if the mission has a cut segment and the configuration a branch.
bool missionCuts(const Config& cfg, const MissionSpec& mission);
/// Success: the run completed and, when the mission cuts, the branch is cut through.
bool runSucceeded(const RunMetrics& m, bool cuts);

/// Flies one run: truth from the sample, the gust wrench and the noisy estimator, fresh
/// Simulation; `controller` is used as given (reset by the simulation). `faults` (a scenario's
/// faults: section) act on top of the sampled perturbations.
/// `log` (optional) receives the flight's log rows (the same flight with or without it).
RunMetrics simulateSample(const Config& cfg, const MissionSpec& mission, const RunSample& s, Controller& controller,
                          const std::vector<FaultSpec>& faults = {}, const EngineFactory& engine = {},
                          LogSink* log = nullptr);

struct RunRow {
  long index = 0;
  RunSample sample;
  RunMetrics metrics;  // wall_time_s is zeroed (rows are deterministic)
  bool success = false;
};

struct Percentiles {
  long n = 0;  // runs the quantity is defined for
  double p5 = 0.0, p50 = 0.0, p95 = 0.0, max = 0.0;
};

struct MonteCarloSummary {
  long requested = 0, finished = 0, succeeded = 0;
  bool interrupted = false;
  bool cuts = false;
  long completed = 0, crashed = 0, diverged = 0, failed = 0;
  long cut_through = 0;
  double success_rate = 0.0;            // succeeded / finished
  Percentiles free_flight_pos_rms_m;    // runs with free-flight samples
  Percentiles cutting_roll_pitch_dev_deg;  // runs that reached contact
  Percentiles recovery_time_s;          // runs that cut through
  Percentiles cut_duration_s;           // runs that cut through
  Percentiles cut_rotor_speed_ratio;    // runs that reached contact: CutMetrics::max_rotor_speed_ratio
  // The contact detector against the truth (RunMetrics::detection).
  long runs_with_contact = 0;           // runs in which the saw entered a kerf
  long contact_within_50ms = 0;         // ... and the first contact was detected within 50 ms
  long runs_released = 0;               // runs with a true cut through (or break-off)
  long release_within_100ms = 0;        // ... detected within 100 ms
  long false_contacts = 0, false_releases = 0;  // over all runs
  Percentiles contact_delay_s;          // runs with a detected first contact
  Percentiles release_delay_s;          // runs with a detected release
};

struct MonteCarloResult {
  std::string scenario, controller;
  std::uint64_t seed = 0;
  int threads = 1;
  double wall_time_s = 0.0;
  std::vector<RunRow> rows;  // finished runs, in run-index order
  MonteCarloSummary summary;
};

struct MonteCarloProgress {
  long done = 0, total = 0, succeeded = 0;
  double elapsed_s = 0.0;
};
/// Called on the calling thread of runMonteCarlo, at most every 100 ms and once at the end.
using MonteCarloProgressFn = std::function<void(const MonteCarloProgress&)>;
/// Builds a controller by name from the (nominal) configuration; nullptr if unknown.
using ControllerFactory = std::function<std::unique_ptr<Controller>(const std::string& name, const Config& cfg)>;

/// Percentile p in [0, 1] of sorted values, linear between order statistics.
double percentile(const std::vector<double>& sorted, double p);
MonteCarloSummary summarize(const std::vector<RunRow>& rows, long requested, bool cuts, bool interrupted);

/// summarize() of rows given one at a time (a merge streams its rows): it keeps the counts and
/// the seven columns of the percentiles only, 7 numbers a run at most, instead of the rows.
/// finish() gives exactly the summary summarize() gives of the same rows in the same order.
class SummaryAccumulator {
 public:
  explicit SummaryAccumulator(bool cuts);
  void add(const RunRow& row);
  /// The summary of the rows added (`requested` runs asked for); starts the accumulator afresh.
  MonteCarloSummary finish(long requested, bool interrupted);

 private:
  MonteCarloSummary S_;
  std::vector<double> ff_, rp_, rr_, rec_, dur_, cd_, rd_;
};

/// Runs `runs` runs of `scenario` (mission) with `controller` on `threads` worker threads that
/// take run indices from an atomic counter. When `*stop` becomes true, no new run starts; the
/// runs in flight finish and are kept (the result then holds runs 0..k-1 and is marked
/// interrupted). A run that throws counts as failed with the exception text as reason.
/// Throws std::invalid_argument on runs < 1, threads < 1 or an unknown controller.
MonteCarloResult runMonteCarlo(const Config& cfg, const Scenario& scenario, const std::string& controller,
                               const ControllerFactory& make, const MonteCarloRanges& ranges, long runs, int threads,
                               std::uint64_t seed, const MonteCarloProgressFn& progress = {},
                               const std::atomic<bool>* stop = nullptr, const EngineFactory& engine = {});

/// The run indices of shard `shard` of `shards` in a campaign of `runs` runs: every index k in
/// [0, runs) with k % shards == shard, ascending. A run's draw depends on (seed, k) only, so the
/// shards of a campaign fly exactly the runs one process would.
std::vector<long> shardIndices(long runs, long shard, long shards);

/// Called once per finished run (any worker thread, one call at a time), before the run counts
/// as done: where a campaign records its runs durably as they finish.
using RunRowFn = std::function<void(const RunRow&)>;

/// runMonteCarlo over the given run indices only (each in [0, runs), ascending, distinct):
/// a shard, or the runs a resumed campaign still lacks. The summary counts `indices.size()` runs
/// as requested. Throws std::invalid_argument on an index outside [0, runs) or out of order.
MonteCarloResult runMonteCarloIndices(const Config& cfg, const Scenario& scenario, const std::string& controller,
                                      const ControllerFactory& make, const MonteCarloRanges& ranges, long runs,
                                      const std::vector<long>& indices, int threads, std::uint64_t seed,
                                      const MonteCarloProgressFn& progress = {}, const std::atomic<bool>* stop = nullptr,
                                      const EngineFactory& engine = {}, const RunRowFn& on_row = {});

/// Flies run `index` of a campaign alone, as its runner does (fresh controller, the same draw;
/// wall_time_s zeroed), its log rows into `log` when given: the row a campaign records for it.
RunRow flyCampaignRun(const Config& cfg, const Scenario& scenario, const std::string& controller,
                      const ControllerFactory& make, const MonteCarloRanges& ranges, std::uint64_t seed, long index,
                      const EngineFactory& engine = {}, LogSink* log = nullptr);

/// One row per controller, every controller flying the identical truth, gust and noise of
/// `sample` (each with a fresh estimator and gust source). Throws std::invalid_argument on an
/// unknown controller.
struct CompareRow {
  std::string controller;
  RunSample sample;
  PlantParams truth;
  RunMetrics metrics;  // wall_time_s kept
  bool success = false;
};
/// Progress of a batch of flights: `done` of `total` finished. Called on one thread at a time.
using TaskProgressFn = std::function<void(long done, long total)>;

/// `progress` (optional) is called after each controller's flight; `logs` (empty, or one sink per
/// controller, null for none) receive each flight's log rows.
std::vector<CompareRow> compareControllers(const Config& cfg, const Scenario& scenario,
                                           const std::vector<std::string>& controllers, const ControllerFactory& make,
                                           const RunSample& sample, const EngineFactory& engine = {},
                                           const TaskProgressFn& progress = {}, const std::vector<LogSink*>& logs = {});


}  // namespace amfce
