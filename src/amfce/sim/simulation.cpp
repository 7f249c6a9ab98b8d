#include "amfce/sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <string>

#include "amfce/sim/faults.hpp"

namespace amfce {
namespace {

constexpr double kRecoveryBand = 0.02;  // m, "back within 2 cm"

Vec3 eulerRates(const RigidBodyState& s, const Euler& e) { return eulerRateMatrix(e) * s.omega_B; }

/// Ends a run with `status` and the reason head + [to_string(*x) + mid] + to_string(t) + " s"
/// (the bracket only when x is given). Out of line and cold, so that the message building stays
/// out of the step loop's code.
[[gnu::cold, gnu::noinline]] void endRun(RunMetrics& M, RunStatus status, const char* head, const double* x,
                                         const char* mid, double t) {
  M.status = status;
  std::string r = head;
  if (x != nullptr) r += std::to_string(*x) + mid;
  M.reason = r + std::to_string(t) + " s";
}

[[gnu::cold, gnu::noinline]] void endNonFinite(RunMetrics& M, const char* quantity, double t) {
  M.status = RunStatus::Diverged;
  M.reason = std::string("non-finite ") + quantity + " at t = " + std::to_string(t) + " s";
}

[[gnu::cold, gnu::noinline]] void endRun(RunMetrics& M, RunStatus status, const char* reason) {
  M.status = status;
  M.reason = reason;
}

/// wrapAngle (core/math.hpp) without the fmod call when a + pi is already in [0, 2 pi):
/// fmod returns its argument unchanged there, so the result is identical.
inline double wrapAngleFast(double a) {
  double x = a + kPi;
  if (!(x >= 0.0 && x < 2.0 * kPi)) x = std::fmod(x, 2.0 * kPi);
  if (x <= 0.0) x += 2.0 * kPi;
  return x - kPi;
}

}  // namespace

const std::array<const char*, kLogColumns>& logColumns() {
  static const std::array<const char*, kLogColumns> names{
      "t",        "x",        "y",        "z",         "vx",         "vy",       "vz",      "phi",
      "theta",    "psi",      "p",        "q",         "r",          "x_ref",    "y_ref",   "z_ref",
      "phi_ref",  "theta_ref", "psi_ref", "w1",        "w2",         "w3",       "w4",      "w5",
      "w6",       "Ft",       "Fh",       "Ux",        "Uy",         "Uz",       "mode",    "contact",
      "saw_speed", "cut_progress", "F_cut", "fb_x",    "fb_y",       "fb_z",     "mb_x",    "mb_y",
      "mb_z",     "d_phi",    "d_theta",  "d_psi",     "d_x",        "d_y",      "d_z",     "dhat_phi",
      "dhat_theta", "dhat_psi", "dhat_x", "dhat_y",    "dhat_z",     "phase",    "saw_on",  "saturation",
      "Fc_x",     "Fc_y",     "Fc_z",     "vx_ref",    "vy_ref",     "vz_ref",   "cut_depth", "engaged"};
  return names;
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

void Simulation::PhaseAcc::add(double pos, double att_deg) {
  ++n;
  pos2 += pos * pos;
  att2 += att_deg * att_deg;
  pos_max = std::max(pos_max, pos);
  att_max = std::max(att_max, att_deg);
}

PhaseMetrics Simulation::PhaseAcc::result() const {
  PhaseMetrics m;
  m.samples = n;
  if (n == 0) return m;
  m.pos_rms_m = std::sqrt(pos2 / n);
  m.att_rms_deg = std::sqrt(att2 / n);
  m.pos_max_m = pos_max;
  m.att_max_deg = att_max;
  return m;
}

Simulation::Simulation(const Config& cfg, const PlantParams& truth, const MissionSpec& mission, Controller& controller,
                       std::unique_ptr<Engine> engine)
    : cfg_(cfg),
      engine_(engine ? std::move(engine) : std::make_unique<Plant>(truth)),
      plant_(*engine_),
      mission_(mission, cfg.plant),
      controller_(controller) {
  plant_.reset(startState(mission), RotorVec::Zero());
}

Simulation::~Simulation() = default;

void Simulation::setFaults(const std::vector<FaultSpec>& faults, const ExternalWrenchSource* other_wrench) {
  faults_ = faults;
  other_wrench_ = other_wrench;
}

void Simulation::fillRow(LogRow& r, const ControlOutput& co, const MissionOutput& mo,
                         const std::array<double, kChannels>& d) const {
  const PlantState& x = plant_.state();
  const RigidBodyState& b = x.body;
  const Euler e = eulerFromQuaternion(b.q_EB);
  const ForceBreakdown& F = plant_.forces();
  const double area = kPi * 0.25 * plant_.params().branch.diameter * plant_.params().branch.diameter;
  int i = 0;
  auto put = [&](double v) { r[i++] = v; };
  put(plant_.time());
  for (int k = 0; k < 3; ++k) put(b.p_EB_E[k]);
  for (int k = 0; k < 3; ++k) put(b.v_EB_E[k]);
  put(e.phi); put(e.theta); put(e.psi);
  for (int k = 0; k < 3; ++k) put(b.omega_B[k]);
  for (int k = 0; k < 3; ++k) put(mo.ref.p_E[k]);
  put(co.att_ref.phi); put(co.att_ref.theta); put(co.att_ref.psi);
  for (int k = 0; k < kRotors; ++k) put(x.w[k]);
  put(co.demand.F_t); put(co.demand.F_h);
  for (int k = 0; k < 3; ++k) put(co.demand.U_B[k]);
  put(static_cast<double>(co.mode));
  put(x.cut.phase == ContactPhase::InKerf ? 1.0 : (x.cut.phase == ContactPhase::Touching ? 0.5 : 0.0));
  put(x.saw_speed);
  put(area > 0.0 ? x.cut.cut_area / area : 0.0);
  put(F.cutting_force);
  for (int k = 0; k < 3; ++k) put(F.total.force_B[k]);
  for (int k = 0; k < 3; ++k) put(F.total.torque_B[k]);
  for (int k = 0; k < kChannels; ++k) put(d[k]);
  for (int k = 0; k < kChannels; ++k) put(co.d_hat[k]);
  put(static_cast<double>(mo.phase));
  put(mo.saw_on ? 1.0 : 0.0);
  put(co.allocation.saturation);
  for (int k = 0; k < 3; ++k) put(F.contact_force_E[k]);
  for (int k = 0; k < 3; ++k) put(mo.ref.v_E[k]);
  put(x.cut.depth);
  put(x.cut.engaged ? 1.0 : 0.0);
}

RunMetrics Simulation::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  RunMetrics M;
  const double dt = plant_.dt();
  const int n_ctrl = std::max(1, static_cast<int>(std::lround(1.0 / (cfg_.controller.rate_inner * dt))));
  const double dt_ctrl = n_ctrl * dt;
  const double t_end =
      cfg_.simulation.duration_max > 0.0 ? cfg_.simulation.duration_max : mission_.plannedDuration() + 30.0;
  const double log_period = 1.0 / cfg_.simulation.log_rate;
  double next_log = 0.0;

  StateEstimator* estimator = estimator_;
  injector_.reset();
  if (!faults_.empty()) {
    injector_ = std::make_unique<FaultInjector>(faults_, plant_.params(), dt_ctrl, *estimator_, other_wrench_);
    estimator = &injector_->estimator();
    if (injector_->hasGust()) plant_.setExternalWrench(&injector_->wrench());
    plant_.setFaults(PlantFaults{});
  }
  const ControlOutput* last_co = nullptr;  // the previous step's command (held by a dropped step)

  const RigidBodyState& truth = plant_.state().body;
  estimator->reset(truth);
  controller_.reset(estimator->estimate(plant_.time(), truth), plant_.state().w);
  mission_.start(plant_.time());

  PhaseAcc overall, free_flight, cutting, recovery;
  std::array<double, kChannels> d_true{};
  long saturated = 0, airborne = 0;
  double effort2 = 0.0;
  bool was_airborne = false;
  // Attitude held just before contact: mean over the last 50 control steps.
  constexpr int kHist = 50;
  std::array<double, kHist> phi_hist{}, theta_hist{};
  int hist_n = 0;
  double phi_c = 0.0, theta_c = 0.0;
  bool in_cut = false;
  double last_out_of_band = -1.0;
  LogRow row{};
  // cos of the tilt limit plus a margin: a larger cos(tilt) is surely within the limit, so acos
  // (which only decides the crash and names the angle) is needed only near or beyond it.
  const double cos_tilt_ok = std::cos(cfg_.simulation.tilt_limit) + 1e-9;

  for (;;) {
    const double t = plant_.time();
    if (t > t_end) {
      endRun(M, RunStatus::Failed, "time limit reached before the mission ended");
      break;
    }
    const PlantState& ps = plant_.state();
    MissionSensors sensors;
    sensors.contact = ps.cut.phase == ContactPhase::InKerf;
    sensors.released = ps.cut.branch_cut;
    const MissionOutput& mo = mission_.update(t, sensors);
    if (mo.done) {
      if (mo.failed) {
        endRun(M, RunStatus::Failed, mo.reason);
      }
      break;
    }
    bool drop = false;
    if (injector_) {
      injector_->update(t, plant_);
      drop = injector_->dropThisStep() && last_co != nullptr;
    }
    const RigidBodyState& est = estimator->estimate(t, truth);
    controller_.setMode(mo.mode);
    const ControlOutput& co = drop ? *last_co : controller_.update(est, mo.ref);
    last_co = &co;
    ++M.control_steps;

    // The true state before the period, for the lumped disturbance (PAPER_NOTES 4); only the
    // logged rows carry it, so its Euler rates are computed only for a row.
    const RigidBodyState body0 = truth;

    PlantInput u;
    u.w_cmd = co.w_cmd;
    u.saw_on = mo.saw_on;
    PlantStatus st = PlantStatus::Ok;
    for (int k = 0; k < n_ctrl && st == PlantStatus::Ok; ++k) st = plant_.step(u);
    if (st != PlantStatus::Ok) {
      endNonFinite(M, plant_.nonFiniteQuantity(), plant_.time());
      break;
    }
    const Mat3 R1 = truth.q_EB.toRotationMatrix();
    const Euler e1 = eulerFromRotation(R1);  // = eulerFromQuaternion(truth.q_EB)

    // Tracking errors and per-phase statistics.
    const double pos_err = (truth.p_EB_E - mo.ref.p_E).norm();
    const Vec3 att_err(wrapAngleFast(e1.phi - co.att_ref.phi), wrapAngleFast(e1.theta - co.att_ref.theta),
                       wrapAngleFast(e1.psi - co.att_ref.psi));
    const double att_deg = att_err.norm() * kDegPerRad;
    const bool airborne_phase = mo.phase != MissionPhase::Takeoff && mo.phase != MissionPhase::Landing;
    if (airborne_phase) {
      overall.add(pos_err, att_deg);
      ++airborne;
      if (co.allocation.saturated) ++saturated;
      const RotorVec r = ps.w.cwiseQuotient(plant_.airframe().speed_max);  // the same divisions, packed
      double eff = 0.0;
      for (int k = 0; k < kRotors; ++k) eff += r[k] * r[k];
      effort2 += (eff / kRotors) * (eff / kRotors);
    }
    for (int k = 0; k < kRotors; ++k) M.max_rotor_speed = std::max(M.max_rotor_speed, ps.w[k]);
    switch (mo.phase) {
      case MissionPhase::Flight:
      case MissionPhase::Approach: free_flight.add(pos_err, att_deg); break;
      case MissionPhase::Cutting: cutting.add(pos_err, att_deg); break;
      case MissionPhase::Recovery: recovery.add(pos_err, att_deg); break;
      default: break;
    }
    if (mo.phase == MissionPhase::Cutting) {
      if (!in_cut) {
        in_cut = true;
        const int n = std::min(hist_n, kHist);
        for (int k = 0; k < n; ++k) { phi_c += phi_hist[k] / n; theta_c += theta_hist[k] / n; }
      }
      M.cut.max_roll_pitch_dev_deg = std::max(
          {M.cut.max_roll_pitch_dev_deg, std::fabs(e1.phi - phi_c) * kDegPerRad, std::fabs(e1.theta - theta_c) * kDegPerRad});
      M.cut.max_yaw_dev_deg = std::max(M.cut.max_yaw_dev_deg, std::fabs(att_err.z()) * kDegPerRad);
      M.cut.max_pos_dev_m = std::max(M.cut.max_pos_dev_m, pos_err);
    } else {
      phi_hist[hist_n % kHist] = e1.phi;
      theta_hist[hist_n % kHist] = e1.theta;
      ++hist_n;
    }
    if (mo.phase == MissionPhase::Recovery && pos_err > kRecoveryBand) last_out_of_band = plant_.time();

    // End conditions (the simulator's, not the mission's).
    // cos(phi) cos(theta) equals R_zz up to rounding (~1e-13 while R_zz > 1e-3): well inside
    // the margin, the tilt is within the limit without the cosines; otherwise as before.
    double tilt = 0.0;  // 0: only "within the limit" matters
    if (!(e1.phi == e1.phi && R1(2, 2) > 1e-3 && R1(2, 2) > cos_tilt_ok + 1e-6)) {
      const double cos_tilt = clamp(e1.phi == e1.phi ? std::cos(e1.phi) * std::cos(e1.theta) : -1.0, -1.0, 1.0);
      tilt = cos_tilt > cos_tilt_ok ? 0.0 : std::acos(cos_tilt);
    }
    const bool on_ground = truth.p_EB_E.z() > -plant_.airframe().gear_B[0].z() - 0.02;
    if (!on_ground) was_airborne = true;
    if (tilt > cfg_.simulation.tilt_limit) {
      const double deg = tilt * kDegPerRad;
      endRun(M, RunStatus::Crashed, "tilt ", &deg, " deg beyond the limit at t = ", plant_.time());
      break;
    }
    if (was_airborne && on_ground && truth.v_EB_E.z() > cfg_.simulation.impact_speed) {
      const double vz = truth.v_EB_E.z();
      endRun(M, RunStatus::Crashed, "ground impact at ", &vz, " m/s at t = ", plant_.time());
      break;
    }
    // A runaway before anything is non-finite: far faster than the vehicle can fly or turn.
    if (const double speed = truth.v_EB_E.norm(); speed > cfg_.simulation.speed_limit) {
      endRun(M, RunStatus::Diverged, "runaway velocity ", &speed, " m/s (simulation.speed_limit) at t = ",
             plant_.time());
      break;
    }
    if (const double rate = truth.omega_B.norm(); rate > cfg_.simulation.rate_limit) {
      endRun(M, RunStatus::Diverged, "runaway body rate ", &rate, " rad/s (simulation.rate_limit) at t = ",
             plant_.time());
      break;
    }
    if (truth.p_EB_E.norm() > cfg_.simulation.flight_radius) {
      endRun(M, RunStatus::Diverged, "left the flight volume at t = ", nullptr, "", plant_.time());
      break;
    }
    if (sink_ != nullptr && plant_.time() + 1e-9 >= next_log) {
      // True lumped disturbance over the period, in the observers' units (PAPER_NOTES 4).
      const Vec3 rate0 = eulerRates(body0, eulerFromQuaternion(body0.q_EB));
      const Vec3 rate1 = eulerRates(truth, e1);
      for (int i = 0; i < 3; ++i) {
        const ChannelModel& c = co.channel[i];
        d_true[i] = c.M * (rate1[i] - rate0[i]) / dt_ctrl + c.G - c.T;
        const ChannelModel& ct = co.channel[kX + i];
        d_true[kX + i] = ct.M * (truth.v_EB_E[i] - body0.v_EB_E[i]) / dt_ctrl + ct.G - ct.T;
      }
      fillRow(row, co, mo, d_true);
      sink_->row(row);
      next_log += log_period;
    }
  }

  const CutState& cs = plant_.state().cut;
  M.cut.completed = cs.branch_cut;
  M.cut.t_contact_s = cs.t_contact;
  M.cut.t_release_s = cs.t_release;
  M.cut.duration_s = cs.branch_cut ? cs.t_release - cs.t_contact : 0.0;
  if (cs.branch_cut) M.recovery_time_s = last_out_of_band < 0.0 ? 0.0 : last_out_of_band - cs.t_release;
  M.overall = overall.result();
  M.free_flight = free_flight.result();
  M.cutting = cutting.result();
  M.recovery = recovery.result();
  M.saturation_fraction = airborne > 0 ? static_cast<double>(saturated) / airborne : 0.0;
  M.effort_rms = airborne > 0 ? std::sqrt(effort2 / airborne) : 0.0;
  M.sim_time_s = plant_.time();
  M.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return M;
}

}  // namespace amfce
