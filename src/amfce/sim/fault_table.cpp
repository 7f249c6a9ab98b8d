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
  // Each type's own rows (FaultKind::catalogue), in registration order; the cut's only with a cut.
  std::vector<FaultVariant> rows;
  for (const std::string& name : faultTypeNames()) {
    const FaultKind& kind = *findFaultKind(name);
    if (!kind.catalogue || (kind.acts_on_cut && !cuts)) continue;
    FaultSpec base = makeFault(name);
    base.after_contact = cuts;
    base.start = cuts ? 1.0 : t_start;
    rows.clear();
    kind.catalogue(base, rows);
    for (const FaultVariant& r : rows)
      v.push_back({r.label, faultSeverityText(r.spec), faultTriggerText(r.spec), {r.spec}, r.spec.after_contact,
                   r.from >= 0.0 ? r.from : r.spec.start});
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
