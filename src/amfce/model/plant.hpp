// The AMFCE plant: the true nonlinear model the simulator integrates (Sections 2.3-2.6).
//
// Rigid body (13 states) with the full Euler equation, 4 main rotors and 2 front ducts with
// first-order speed lag (exact discretisation), gyroscopic and spin-up torques of every
// spinning part, the saw blade's speed dynamics and reaction torque, the branch with its
// cutting force and cut progress, the saw-tip contact that holds the tip in the kerf, ground
// contact for take-off and landing, aerodynamic drag, and a hook for external wrenches.
// The simplifications of eq 9 (R = I, J theta_ddot) belong to the controller, not here.
#pragma once

#include <array>
#include <cstdint>

#include "amfce/model/airframe.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/state.hpp"

namespace amfce {

/// Source of external force and torque (wind gusts, pushes); filled by later layers.
class ExternalWrenchSource {
 public:
  virtual ~ExternalWrenchSource() = default;
  /// Force on the CoM expressed in E (N) and torque about the CoM in B (N m) at time t (s).
  virtual void wrench(double t, const RigidBodyState& s, Vec3& force_E, Vec3& torque_B) const = 0;
};

enum class ContactPhase : std::uint8_t {
  None = 0,      // the saw tip touches nothing
  Touching = 1,  // the tip presses on the bark with the saw stopped: unilateral normal force
  InKerf = 2,    // the blade is in the cut: the tip is held at the kerf bottom (Section 2.6)
};

/// Hybrid (discrete) state of the saw-branch interaction.
struct CutState {
  ContactPhase phase = ContactPhase::None;
  bool engaged = false;          // blade removing wood this step (fed against the kerf bottom, turning)
  double feed_ratio = 0.0;       // [0, 1], share of P_c the feed force allows (contact.engage_force)
  bool branch_cut = false;       // the cut is through; the upper part has fallen away
  double cut_area = 0.0;         // m^2, removed cross-section
  double depth = 0.0;            // m, kerf depth along the feed direction
  double z_cut = 0.0;            // m, height (E) of the kerf
  Vec3 entry_point_E = Vec3::Zero();  // m, where the blade entered the bark
  Vec3 feed_dir_E = Vec3::UnitX();    // unit, horizontal, into the branch
  double t_contact = -1.0;       // s, first touch with the saw running
  double t_release = -1.0;       // s, cut through
};

struct PlantState {
  RigidBodyState body{};
  RotorVec w = RotorVec::Zero();  // rad/s, actual rotor speeds (1..6)
  double saw_speed = 0.0;         // rad/s, blade speed Omega_c about its spin axis
  CutState cut{};
};

struct PlantInput {
  RotorVec w_cmd = RotorVec::Zero();  // rad/s, commanded rotor speeds (clamped to the limits)
  bool saw_on = false;
};

/// Every force and torque acting on the body at the start of the last step:
/// force in B on the CoM (N), torque in B about the CoM (N m).
struct ForceBreakdown {
  Wrench gravity;
  Wrench main_rotors;      // thrust and drag torque (eq 13-14)
  Wrench ducts;            // thrust and drag torque (eq 11-12, M15)
  Wrench spin_up;          // -J_k w_dot_k s_k of every rotor (reaction of the rotor's acceleration)
  Wrench gyro_rotors;      // -omega x J_R w_k s_k, main rotors (eq 20-23)
  Wrench gyro_ducts;       // same, front ducts
  Wrench gyro_saw;         // same, saw blade
  Wrench saw_reaction;     // -(J_C beta_dot + T_0) s_saw (eq 24-25, M9)
  Wrench cutting;          // main cutting force F_x at the tip (eq 26-28)
  Wrench contact;          // kerf / bark reaction at the tip (Figure 2's reaction force)
  Wrench ground;
  Wrench aero;
  Wrench external;
  Wrench total;
  Vec3 contact_force_E = Vec3::Zero();  // N, reaction on the vehicle at the tip, in E
  double cutting_force = 0.0;           // N, F_x = P_c / v (eq 28)
  double cutting_power = 0.0;           // W, P_c
  double saw_motor_torque = 0.0;        // N m, T_R
};

enum class PlantStatus : std::uint8_t { Ok = 0, NonFinite = 1 };

class Plant {
 public:
  explicit Plant(const PlantParams& params);

  /// Places the vehicle at s0 with rotor speeds w0, saw stopped, branch intact.
  void reset(const RigidBodyState& s0, const RotorVec& w0, double t0 = 0.0);

  /// Advances by params.integrator.dt with RK4 (substeps allowed), commands held constant.
  PlantStatus step(const PlantInput& u);

  double time() const { return t_; }
  double dt() const { return dt_; }
  const PlantState& state() const { return x_; }
  PlantState& mutableState() { return x_; }
  const ForceBreakdown& forces() const { return forces_; }
  const Airframe& airframe() const { return af_; }
  const PlantParams& params() const { return p_; }
  void setExternalWrench(const ExternalWrenchSource* src) { external_ = src; }

  /// Saw-tip position in E (m).
  Vec3 sawTipE() const;
  /// Hover speed of each main rotor (rad/s).
  double hoverSpeed() const;

 private:
  using X = Vec<14>;  // p_E(3), v_E(3), q_EB(w,x,y,z)(4), omega_B(3), saw speed(1)
  /// The part of the derivative that depends only on the rotor speeds at a stage time (not on
  /// the body state): computed once per stage time and shared by RK4 stages 2 and 3.
  struct RotorStage {
    RotorVec w;                              // rad/s, rotor speeds at the stage time
    Wrench main, ducts;                      // thrust and drag torque
    Vec3 spin_up_torque_B;                   // -sum J_k w_dot_k s_k
    Vec3 rotor_torque_B;                     // ((+0 + main) + ducts) + spin-up, in the order of the sum
    std::array<RotorVec, 3> momentum_B;      // J_k w_k s_k per component (x, y, z), for the gyroscopic torques
  };
  X pack() const;
  void unpack(const X& x);
  /// Rotor speeds w_cmd + (w_start_ - w_cmd) decay and what follows from them alone.
  void rotorStage(const RotorVec& w_cmd, const RotorVec& decay, RotorStage& out) const;
  // Time derivative at stage time tau (s) into the step; fills `out` when non-null.
  X derivative(const X& x, double tau, const RotorStage& rs, const PlantInput& u, ForceBreakdown* out) const;
  void updateCut(const PlantInput& u, double h);
  double depthFromArea(double area, double guess) const;

  PlantParams p_;
  Airframe af_;
  const ExternalWrenchSource* external_ = nullptr;
  double t_ = 0.0;
  double dt_ = 1e-3;
  double h_ = 1e-3;  // substep
  // Exact first-order lag within a substep: w(tau) = w_cmd + (w0 - w_cmd) exp(-tau/T).
  RotorVec decay_half_, decay_full_;
  RotorVec decay_none_ = RotorVec::Ones();  // tau = 0
  // The rotors' constants across the rotors (one RotorVec per coefficient or vector component),
  // so the per-rotor arithmetic runs on whole RotorVecs; the sums over the rotors keep their order.
  RotorVec thrust_coef_, drag_coef_, spin_inertia_;
  std::array<RotorVec, 3> thrust_dir_, position_, spin_axis_;
  double gear_reach_ = 0.0;         // m, largest |gear_B|: no gear point is farther from the CoM
  double tip_reach_ = 0.0;          // m, |saw_tip_B|
  Vec3 cut_dir_B_ = Vec3::UnitX();  // unit, direction of the cutting force on the tip, in B
  RotorVec w_start_ = RotorVec::Zero();
  std::array<RotorStage, 3> stage_{};  // tau = 0, h/2, h of the current substep
  PlantState x_{};
  ForceBreakdown forces_{};
};

}  // namespace amfce
