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
#include "amfce/model/engine.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/plant_types.hpp"
#include "amfce/model/state.hpp"

namespace amfce {

class Plant final : public Engine {
 public:
  explicit Plant(const PlantParams& params);

  const char* name() const override { return "native"; }

  /// Places the vehicle at s0 with rotor speeds w0, saw stopped, branch intact.
  void reset(const RigidBodyState& s0, const RotorVec& w0, double t0 = 0.0) override;

  /// Advances by params.integrator.dt with RK4 (substeps allowed), commands held constant.
  PlantStatus step(const PlantInput& u) override;

  double time() const override { return t_; }
  double dt() const override { return dt_; }
  const PlantState& state() const override { return x_; }
  PlantState& mutableState() { return x_; }
  const ForceBreakdown& forces() const override { return forces_; }
  const Airframe& airframe() const override { return af_; }
  const PlantParams& params() const override { return p_; }
  void setExternalWrench(const ExternalWrenchSource* src) override { external_ = src; }
  void setFaults(const PlantFaults& f) override;
  const char* nonFiniteQuantity() const override { return non_finite_.text.data(); }
  /// The faults in force (break_branch is never kept).
  const PlantFaults& faults() const { return faults_; }

  // --- For an engine that integrates the rigid body and resolves the contacts itself (mujoco/),
  // one substep (dt / integrator.substeps) at a time. Its state is copied into mutableState()
  // before each substep. ---
  /// The wrench on the body (B, about the CoM) of every source such an engine does not model:
  /// rotors, ducts, spin-up, gyroscopic terms, saw reaction, cutting force, drag and the external
  /// source; not gravity, ground or the saw-branch contact. Rotor speeds at the middle of the
  /// substep (the wrench is held over it). With `breakdown`, forces() gets the same sources at
  /// its start.
  Wrench coSimulationWrench(const PlantInput& u, bool breakdown);
  /// Ends the substep begun by coSimulationWrench: rotor speeds by the exact lag, the saw speed by
  /// RK4 of its own equation, the body as the other engine integrated it; time += substep().
  void coSimulationAdvance(const PlantInput& u, const RigidBodyState& body);
  double substep() const { return h_; }
  /// Kerf depth (m) along the feed for a removed cross-section `area` (m^2), Newton from `guess`.
  double depthFromArea(double area, double guess) const;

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
  struct SawTorques {
    double T0 = 0.0, T_R = 0.0;   // N m, no-load and motor torque
    double F_x = 0.0, P_c = 0.0;  // N, W: cutting force and power (0 unless engaged)
    double acc = 0.0;             // rad/s^2, blade acceleration
  };
  /// The saw blade's equation (eq 24-25, 28) at blade speed saw_speed with the cut state held.
  SawTorques sawTorques(double saw_speed, const PlantInput& u) const;
  void breakBranch();
  /// The rotor commands clamped to the limits, a stuck rotor's at 0 (rad/s).
  RotorVec commandedSpeeds(const PlantInput& u) const;

  PlantParams p_;
  Airframe af_;
  const ExternalWrenchSource* external_ = nullptr;
  NonFiniteNames non_finite_{};  // after a NonFinite step: which quantities
  bool cosim_ = false;       // inside coSimulationWrench: gravity, ground and contact left to the other engine
  double t_ = 0.0;
  double dt_ = 1e-3;
  double h_ = 1e-3;  // substep
  // Exact first-order lag within a substep: w(tau) = w_cmd + (w0 - w_cmd) exp(-tau/T).
  RotorVec decay_half_, decay_full_;
  RotorVec decay_none_ = RotorVec::Ones();  // tau = 0
  // The rotors' constants across the rotors (one RotorVec per coefficient or vector component),
  // so the per-rotor arithmetic runs on whole RotorVecs; the sums over the rotors keep their order.
  RotorVec thrust_coef_, drag_coef_, spin_inertia_;  // with the faults' effectiveness applied
  RotorVec thrust_coef_healthy_, drag_coef_healthy_;
  PlantFaults faults_{};
  bool any_stuck_ = false;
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
