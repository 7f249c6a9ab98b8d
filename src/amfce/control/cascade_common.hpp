// Pieces every cascaded controller shares (ndo_nftsm / nftsm, pid, smc), so that the
// controllers differ only in their channel laws:
//
// * the output maps of eq 46 (cutting) and 47 (free flight), labels per errata C4;
// * the 2nd-order prefilter of the attitude reference;
// * the nominal model: inertia J about the CoM and J' about the contact point (eq 30, M11),
//   the gravity moment about O_C, the coupling terms of eq 10/30, the allocator (eq 31-33);
// * the mode bookkeeping and the outer stage: lift from the altitude demand (eq 41-44, C3),
//   the horizontal demand rotated into K (eq 39, C6), the maps, the lift and roll held from
//   the contact instant while cutting, the feed force, the bumpless blend after a switch;
// * the rotor-lag model (T_r of Table 1) with the rotors' spin-up torque, and the channel
//   models the simulator uses to log the true lumped disturbance.
//
// The sequence of a control step that uses them is CascadeController's (cascade.hpp). See
// docs/control.md (the cascade) and docs/baselines.md (the baselines).
#pragma once

#include <algorithm>
#include <array>

#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/model/airframe.hpp"
#include "amfce/model/allocation.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// Outputs of the horizontal channels (eq 46, 47): attitude reference and duct thrust.
struct HorizontalCommand {
  double phi_des = 0.0;    // rad
  double theta_des = 0.0;  // rad
  double F_h = 0.0;        // N, front duct thrust along +X_B
};

/// eq 47 (free flight, labels per errata C4): (u1, u2) in K (m/s^2) -> roll, pitch, F_h = 0.
HorizontalCommand freeFlightMap(double u1, double u2, double F_t, double m, double tilt_max);
/// eq 46 (cutting): theta_des = 0 and F_h = m (u1 + c(phi) s(theta) F_t / m) / c(theta) + feed_force,
/// clamped to [0, F_h_max]; (phi, theta) the current attitude (rad).
HorizontalCommand cuttingMap(double u1, double u2, double F_t, double m, double phi, double theta, double feed_force,
                             double F_h_max, double cut_pitch_max, double tilt_max);

/// Second-order critically damped prefilter: gives x, x_dot, x_ddot of a step-wise input.
struct RefFilter {
  double x = 0.0, xd = 0.0, xdd = 0.0;
  void reset(double x0) { x = x0; xd = 0.0; xdd = 0.0; }
  void update(double target, double wn, double dt);
};

/// The controller's nominal model of the vehicle and the loop timing.
struct CascadeModel {
  CascadeModel(const ControllerParams& params, const PlantParams& nominal);

  Airframe airframe;
  Allocator allocator;
  double dt = 1e-3;       // s, inner period
  int outer_every = 1;    // inner steps per outer step
  double mass = 0.0;      // kg
  double gravity = 0.0;   // m/s^2
  double F_t_max = 0.0;   // N, the four main rotors at full speed
  Vec3 J_free = Vec3::Zero();  // kg m^2, diagonal about the CoM
  Vec3 J_pivot = Vec3::Zero(); // kg m^2, diagonal about O_C (eq 30, parallel axis)
  Vec3 J_cut = Vec3::Zero();   // kg m^2, the cutting mode's inertia per axis: J_pivot, or J_free
                               // about the axes a physical kerf leaves free (roll, yaw)
  Vec3 r_C_B = Vec3::Zero();   // m, contact point (saw tip) from the CoM
  Vec3 pivot_axes = Vec3::Ones();  // per B axis: 1 turns about O_C while cutting, 0 about the CoM
  bool force_feed = false;     // controller.feed_control == "force"
  bool cut_hold = true;        // controller.cut_hold
  bool cut_pitch_hold = false; // controller.cut_pitch == "hold"
  // The physical kerf holds the blade only out of its plane: across the feed, in the blade's
  // plane, only friction (1-4 N) holds it, so the lateral translation is not constrained while
  // cutting (false with the universal-joint kerf, which holds the tip in every direction).
  bool kerf_slides_sideways = false;

  /// Gravity acts at the CoM, r = -r_C from O_C: moment (-r_C) x F_g (B frame), N m, on the
  /// pivot axes (0 on the others).
  Vec3 gravityMomentAboutContact(const Mat3& R_EB) const;
  /// A demand's torque expressed about O_C: tau_C = tau_CoM - r_C x F (M11), N m, on the pivot
  /// axes; the other axes stay about the CoM (the cutting mode's torque on them).
  Vec3 torqueAboutContact(const AllocationInput& demand) const;
  /// The inverse: a cutting-mode demand's torque about the CoM, tau_CoM = tau_C + r_C x F, N m.
  Vec3 torqueAboutCoM(const AllocationInput& demand) const;
};

/// Coupling terms of eq 10/30: J_x phi_ddot = theta_dot psi_dot (J_y - J_z) + U + d, G = -(...).
Vec3 couplingTerms(const Vec3& rate, const Vec3& J);

/// The NFTSM law of one channel linearised in msat's linear zone, for small errors
/// (docs/control.md, "default gains"): with |e1|^(k1-1) ~ 0, |e2|^(k2-1) ~ 1 and lambda = 1,
///   e_ddot = -(sl k3 + k4) e1 - (1/(k2 mu) + (sl k3 + k4) mu) e2,
/// sl = (delta/Delta)^alpha / delta the slope of msat at 0. omega_n^2 and 2 zeta omega_n are
/// the two coefficients. The baselines are tuned to the same omega_n and zeta
/// (docs/baselines.md, "Tuning").
struct LinearisedChannel {
  double wn = 0.0;          // rad/s, natural frequency
  double zeta = 0.0;        // -, damping ratio
  double msat_slope = 0.0;  // 1/u, slope of msat at 0
};
LinearisedChannel linearisedNftsm(const ChannelGains& g);

/// The state as the cascades read it in one control step.
struct CascadeFrame {
  Mat3 R_EB = Mat3::Identity();
  Euler e{};
  Vec3 rate = Vec3::Zero();   // rad/s, Euler rates (eq 8)
  bool cutting = false;
  AllocationMode amode = AllocationMode::FreeFlight;
  Vec3 J = Vec3::Zero();      // kg m^2, J (free flight) or J' (cutting)
  Vec3 tau_g = Vec3::Zero();  // N m, gravity moment about O_C while cutting, else 0
};
CascadeFrame makeFrame(const CascadeModel& m, const RigidBodyState& s, FlightMode mode);

/// The operating mode and whether a switch still has to be handled by the next update.
class ModeSwitch {
 public:
  void reset() {
    mode_ = FlightMode::FreeFlight;
    pending_ = false;
  }
  void request(FlightMode mode) {
    if (mode == mode_) return;
    mode_ = mode;
    pending_ = true;
  }
  FlightMode mode() const { return mode_; }
  bool cutting() const { return mode_ == FlightMode::Cutting; }
  bool pending() const { return pending_; }
  void done() { pending_ = false; }

 private:
  FlightMode mode_ = FlightMode::FreeFlight;
  bool pending_ = false;
};

/// What a position loop demands: accelerations in E (m/s^2, NED) and a force (N) added to
/// the lift equation, m (g - a_z) + d_z (the altitude observer's estimate; 0 without one).
struct OuterDemand {
  double a_x = 0.0, a_y = 0.0, a_z = 0.0;
  double d_z = 0.0;
  double v_err_x = 0.0, v_err_y = 0.0;  // m/s, E: v_ref - v, for the force feed (controller.feed_control)
  double a_ref_x = 0.0, a_ref_y = 0.0;  // m/s^2, E: the reference's acceleration
};

/// Outer stage of the cascade: demand -> (F_t, F_h, phi_des, theta_des), the cutting holds,
/// the bumpless blend, and the prefiltered attitude reference.
class OuterStage {
 public:
  void reset(const Euler& e, const AllocationInput& now, int outer_every);
  /// True when the outer loop runs in this step (every outer_every steps, and at a switch).
  bool due(bool switch_pending) const { return step_ % every_ == 0 || switch_pending; }
  /// At a mode switch to mode `to`: the outputs blend from their present values to the new
  /// mode's, except the duct force F_h into free flight: the feed force pushed against the
  /// branch, which is gone (a cut through, a lost kerf), and blended out over switch_blend it
  /// drove the vehicle on (3.6 cm in 0.3 s after a lost kerf, docs/control.md).
  void beginSwitch(FlightMode to);
  /// Free flight: F_t from eq 44 (mass form, C3), eq 47. Cutting: F_t and phi held from the
  /// contact instant, eq 46 with the feed force. (e the present attitude.)
  void update(const Euler& e, const OuterDemand& a, bool cutting, const CascadeModel& m, const ControllerParams& p);
  /// Smoothstep blend over T_b (s) since the last switch.
  void blend(double T_b);
  /// End of a control step: advances the blend clock, the step count and the prefilters.
  /// filter_wn (rad/s): the 2nd-order prefilter; demand_wn (rad/s, 0 = off): a first-order
  /// low-pass of (phi_des, theta_des) in front of it, so that the prefilter's acceleration
  /// output (fed forward as J q_ddot_ref) has no direct feedthrough of the outer loop's demand
  /// (which carries the position and velocity noise).
  void advance(double dt, double filter_wn, double demand_wn);

  double F_t = 0.0, F_h = 0.0, phi_des = 0.0, theta_des = 0.0;  // N, N, rad, rad
  double u1 = 0.0, u2 = 0.0;  // m/s^2, the K-frame demand of the last update (eq 45)
  RefFilter phi_f, theta_f;   // prefiltered roll and pitch reference
  double phi_lp = 0.0, theta_lp = 0.0;  // rad, the demand after the first-order low-pass

 private:
  int every_ = 1;
  int step_ = 0;
  std::array<double, 4> blend_from_{};  // phi_des, theta_des, F_t, F_h at the last mode switch
  double blend_elapsed_ = 1e9;           // s since the last mode switch
  bool blend_feed_ = true;               // F_h blends too (a switch into cutting)
  bool hold_valid_ = false;              // cutting: lift and roll held from the contact instant
  double hold_F_t_ = 0.0, hold_phi_ = 0.0;
  bool pitch_hold_valid_ = false;        // cutting with cut_pitch hold: the pitch reference of the contact instant
  double hold_theta_ = 0.0;
};

/// The demand and the observer estimates of the last control steps. A mode switch is decided by
/// the contact detector some milliseconds after the event (control/contact_detector.hpp), when the
/// impact has already moved the command and the estimates; the switch starts from the values of
/// `lookback` steps before it instead (controller.switch_lookback, docs/control.md). Fixed size.
class SwitchHistory {
 public:
  static constexpr int kCapacity = 256;
  void configure(int lookback_steps) { lookback_ = std::max(0, std::min(lookback_steps, kCapacity - 1)); }
  void reset(const AllocationInput& demand, const ChannelVec& d_hat) {
    for (Entry& e : buf_) e = Entry{demand, d_hat};
    head_ = 0;
  }
  /// At the end of each control step.
  void push(const AllocationInput& demand, const ChannelVec& d_hat) {
    head_ = (head_ + 1) % kCapacity;
    buf_[static_cast<std::size_t>(head_)] = Entry{demand, d_hat};
  }
  /// The values `lookback` steps before the last push (the last one for 0).
  const AllocationInput& demand() const { return at().demand; }
  const ChannelVec& dHat() const { return at().d_hat; }
  int lookback() const { return lookback_; }

 private:
  struct Entry {
    AllocationInput demand{};
    ChannelVec d_hat{};
  };
  const Entry& at() const { return buf_[static_cast<std::size_t>((head_ - lookback_ + kCapacity) % kCapacity)]; }
  std::array<Entry, kCapacity> buf_{};
  int head_ = 0;
  int lookback_ = 0;
};

/// Bumpless transfer of the torque command for a controller without an observer or integrator
/// to re-initialise: at a switch the offset between the last demand (expressed about the new
/// rotation centre) and the new mode's first command is added to the command and faded out
/// with the outer stage's smoothstep over T_b.
class TorqueBlend {
 public:
  void reset() {
    offset_.setZero();
    elapsed_ = 1e9;
  }
  /// At the switch step: U_target the last demand about the new centre, U_new the new command.
  void begin(const Vec3& U_target, const Vec3& U_new) {
    offset_ = U_target - U_new;
    elapsed_ = 0.0;
  }
  /// The command with the fading offset; advances the clock by dt.
  Vec3 apply(const Vec3& U, double T_b, double dt);

 private:
  Vec3 offset_ = Vec3::Zero();  // N m
  double elapsed_ = 1e9;        // s since the switch
};

/// The controller's model of the rotor speeds (first-order lag T_r per rotor, exact
/// discretisation) and of what they give over the coming step: the wrench at mid-step plus
/// the rotors' spin-up reaction -J_k w_dot_k s_k, which acts at once, without the lag.
class RotorLagModel {
 public:
  void configure(const Airframe& a, double dt);
  void reset(const RotorVec& w) { w_ = w; }
  /// The wrench the command w_cmd gives over the coming step (allocation units of `mode`).
  AllocationInput applied(const Allocator& alloc, const RotorVec& w_cmd, AllocationMode mode);
  /// Moves the model to the end of the step (after applied()).
  void advance() { w_ = w_next_; }
  const RotorVec& speeds() const { return w_; }

 private:
  double dt_ = 1e-3;
  RotorVec w_ = RotorVec::Zero();       // rad/s
  RotorVec w_next_ = RotorVec::Zero();  // rad/s
  RotorVec lag_half_ = RotorVec::Zero();  // exp(-dt / 2 T_r)
  RotorVec lag_full_ = RotorVec::Zero();  // exp(-dt / T_r)
  std::array<double, kRotors> spin_inertia_{};  // kg m^2
  std::array<Vec3, kRotors> spin_axis_{};
};

}  // namespace amfce
