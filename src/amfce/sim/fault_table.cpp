#include "amfce/sim/fault_table.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <stdexcept>
#include <mutex>
#include <thread>

namespace amfce {
namespace {

FaultSpec base(FaultType t, bool cuts, double t_start) {
  FaultSpec f;
  f.type = t;
  f.after_contact = cuts;
  f.start = cuts ? 1.0 : t_start;
  return f;
}

void add(std::vector<FaultCase>& v, const std::string& name, const FaultSpec& f) {
  v.push_back({name, faultSeverityText(f), faultTriggerText(f), {f}, f.after_contact, f.start});
}

/// Keeps (t, position error, attitude error) of every airborne row.
class ErrorSink final : public LogSink {
 public:
  ErrorSink() {
    const auto& names = logColumns();
    auto col = [&names](const char* n) {
      for (int i = 0; i < kLogColumns; ++i)
        if (std::string(names[i]) == n) return i;
      return -1;
    };
    for (int k = 0; k < 3; ++k) {
      p_[k] = col(std::array<const char*, 3>{"x", "y", "z"}[k]);
      pr_[k] = col(std::array<const char*, 3>{"x_ref", "y_ref", "z_ref"}[k]);
      a_[k] = col(std::array<const char*, 3>{"phi", "theta", "psi"}[k]);
      ar_[k] = col(std::array<const char*, 3>{"phi_ref", "theta_ref", "psi_ref"}[k]);
    }
    t_ = col("t");
    phase_ = col("phase");
  }
  void row(const LogRow& r) override {
    const auto ph = static_cast<MissionPhase>(static_cast<int>(r[phase_]));
    if (ph == MissionPhase::Takeoff || ph == MissionPhase::Landing) return;
    Vec3 dp, da;
    for (int k = 0; k < 3; ++k) {
      dp[k] = r[p_[k]] - r[pr_[k]];
      da[k] = wrapAngle(r[a_[k]] - r[ar_[k]]);
    }
    rows.push_back({r[t_], dp.norm(), da.norm() * kDegPerRad});
  }
  std::vector<std::array<double, 3>> rows;

 private:
  int p_[3], pr_[3], a_[3], ar_[3], t_ = 0, phase_ = 0;
};

}  // namespace

std::vector<FaultCase> faultCatalogue(bool cuts, double t_start) {
  std::vector<FaultCase> v;
  v.push_back({"none", "healthy", cuts ? "contact + " + formatNumber(1.0) + " s" : "t = " + formatNumber(t_start) + " s", {}, cuts,
               cuts ? 1.0 : t_start});
  for (double loss : {0.15, 0.30, 0.50}) {
    FaultSpec f = base(FaultType::RotorLoss, cuts, t_start);
    f.rotor = 1;
    f.loss = loss;
    add(v, "rotor_loss", f);
  }
  for (double d : {0.2, 1.0, 0.0}) {
    FaultSpec f = base(FaultType::RotorStuck, cuts, t_start);
    f.rotor = 5;  // a front duct
    f.duration = d;
    add(v, "rotor_stuck", f);
  }
  if (cuts) {
    for (double s : {20.0, 50.0, 100.0}) {
      FaultSpec f = base(FaultType::SawJam, cuts, t_start);
      f.scale = s;
      f.duration = 0.2;
      add(v, "saw_jam", f);
    }
    for (double at : {0.5, 1.5, 3.0}) {
      FaultSpec f = base(FaultType::BranchBreak, cuts, t_start);
      f.start = at;
      add(v, "branch_break", f);
      v.back().from = 1.0;  // errors counted from contact + 1 s like every other row
    }
    for (double d : {0.1, 0.3, 1.0}) {
      FaultSpec f = base(FaultType::ContactLoss, cuts, t_start);
      f.duration = d;
      add(v, "contact_loss", f);
    }
  }
  for (double u : {3.0, 6.0, 10.0}) {
    FaultSpec f = base(FaultType::Gust, cuts, t_start);
    f.speed = u;
    f.duration = 1.0;
    f.direction = 0.5 * kPi;  // towards East: across the approach of the built-in missions
    add(v, "gust", f);
  }
  for (double k : {1.0, 2.0, 4.0}) {
    FaultSpec f = base(FaultType::SensorNoise, cuts, t_start);
    f.noise_position = 0.0025 * k;
    f.noise_attitude = k * 0.1 / kDegPerRad;
    f.noise_rate = 0.005 * k;
    add(v, "sensor_noise", f);
  }
  for (double y : {0.005, 0.01, 0.02}) {
    FaultSpec f = base(FaultType::SensorBias, cuts, t_start);
    f.bias_position = Vec3(0.0, y, 0.0);
    add(v, "sensor_bias (position)", f);
  }
  for (double deg : {0.5, 1.0, 2.0}) {
    FaultSpec f = base(FaultType::SensorBias, cuts, t_start);
    f.bias_attitude = Vec3(deg / kDegPerRad, 0.0, 0.0);
    add(v, "sensor_bias (attitude)", f);
  }
  for (double d : {0.002, 0.005, 0.010}) {
    FaultSpec f = base(FaultType::EstimateDelay, cuts, t_start);
    f.delay = d;
    add(v, "estimate_delay", f);
  }
  for (int n : {5, 20, 50}) {
    FaultSpec f = base(FaultType::DroppedStep, cuts, t_start);
    f.steps = n;
    add(v, "dropped_step", f);
  }
  return v;
}

FaultRow flyFaultCase(const Config& cfg, const Scenario& scenario, const FaultCase& fc, const std::string& controller,
                      const ControllerFactory& make, const EngineFactory& engine) {
  FaultRow r;
  r.fault = fc;
  r.controller = controller;
  auto ctl = make ? make(controller, cfg) : nullptr;
  if (!ctl) throw std::invalid_argument("unknown controller '" + controller + "'");
  std::vector<FaultSpec> specs = scenario.faults;
  specs.insert(specs.end(), fc.specs.begin(), fc.specs.end());
  try {
    Config c = cfg;
    c.simulation.log_rate = c.controller.rate_inner;  // a row per control step
    const PlantParams truth = c.truth();
    Simulation sim(c, truth, scenario.mission, *ctl, engine ? engine(truth) : nullptr);
    ErrorSink sink;
    sim.setLogSink(&sink);
    sim.setFaults(specs);
    r.metrics = sim.run();
    r.broken = sim.engine().state().cut.broken;
    const double t_contact = r.metrics.cut.t_contact_s;
    if (!fc.from_contact || t_contact >= 0.0) {
      r.fault_start_s = (fc.from_contact ? t_contact : 0.0) + fc.from;
      for (const auto& e : sink.rows) {
        if (e[0] < r.fault_start_s - 1e-9) continue;
        r.worst_pos_m = std::max(r.worst_pos_m, e[1]);
        r.worst_att_deg = std::max(r.worst_att_deg, e[2]);
      }
    }
  } catch (const std::exception& e) {
    r.metrics = RunMetrics{};
    r.metrics.status = RunStatus::Failed;
    r.metrics.reason = std::string("exception: ") + e.what();
  }
  r.metrics.wall_time_s = 0.0;
  r.success = runSucceeded(r.metrics, missionCuts(cfg, scenario.mission));
  return r;
}

std::vector<FaultRow> runFaultTable(const Config& cfg, const Scenario& scenario, const std::vector<FaultCase>& cases,
                                    const std::vector<std::string>& controllers, const ControllerFactory& make,
                                    int threads, const EngineFactory& engine, const TaskProgressFn& progress) {
  if (threads < 1) throw std::invalid_argument("threads must be >= 1");
  for (const std::string& c : controllers)
    if (!make || !make(c, cfg)) throw std::invalid_argument("unknown controller '" + c + "'");
  const std::size_t n = cases.size() * controllers.size();
  std::vector<FaultRow> rows(n);
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  long done = 0;
  auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) {
      rows[i] =
          flyFaultCase(cfg, scenario, cases[i / controllers.size()], controllers[i % controllers.size()], make, engine);
      if (progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, static_cast<long>(n));
      }
    }
  };
  const int nw = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  try {
    for (int k = 1; k < nw; ++k) pool.emplace_back(worker);
  } catch (const std::exception&) {
    // fewer threads than asked: the ones started and this one share the cases
  }
  worker();
  for (auto& t : pool) t.join();
  return rows;
}

}  // namespace amfce
