// The AMFCE plant's model apart from its state (Sections 2.3-2.6), in the manner of a rigid-body
// library's Model and Data: PlantModel holds the parameters and every constant derived from them
// (fixed once built), PlantData the state, the time, the faults in force and the scratch of a
// step. The forces are functions of (model, data, the body at a stage, the input):
//
//   appliedTerms        rotors, ducts, spin-up, gyroscopic torques, saw reaction, cutting, drag,
//                       external: every source an engine that integrates the rigid body and
//                       resolves the contacts itself (mujoco/) does not model;
//   gravityContactTerms gravity, the ground under the gear and the saw tip on the branch: what
//                       only the native engine adds;
//   totalWrench         their sum in one fixed order; derivative() composes all three.
//
// The native engine (plant.hpp) integrates derivative() by RK4; the MuJoCo engine applies the
// applied sources' wrench through beginAppliedSubstep / endAppliedSubstep.
#pragma once

#include <array>

#include "amfce/model/airframe.hpp"
#include "amfce/model/cut_model.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/plant_types.hpp"

namespace amfce {

/// Offsets into the integrated state vector PlantX.
struct StateIndex {
  static constexpr int p_E = 0;        // m, CoM position in E (3)
  static constexpr int v_E = 3;        // m/s, CoM velocity in E (3)
  static constexpr int q_w = 6;        // q_EB (w, x, y, z), not normalised between stages
  static constexpr int q_x = 7;
  static constexpr int q_y = 8;
  static constexpr int q_z = 9;
  static constexpr int omega_B = 10;   // rad/s, body rates in B (3)
  static constexpr int saw_speed = 13; // rad/s, blade speed
  static constexpr int size = 14;
};
using PlantX = Vec<StateIndex::size>;

/// The plant's parameters and the constants derived from them alone; fixed once built.
struct PlantModel {
  explicit PlantModel(const PlantParams& p);

  PlantParams params;
  Airframe airframe;
  CutModel cut;                // the saw, the branch, the kerf and the cut
  double dt = 1e-3;            // s, one step
  double h = 1e-3;             // s, one substep (dt / integrator.substeps)
  // Exact first-order lag within a substep: w(tau) = w_cmd + (w0 - w_cmd) exp(-tau/T).
  RotorVec decay_none = RotorVec::Ones();  // tau = 0
  RotorVec decay_half, decay_full;         // tau = h/2, h
  // The rotors' constants across the rotors (one RotorVec per coefficient or vector component),
  // so the per-rotor arithmetic runs on whole RotorVecs; the sums over the rotors keep their order.
  RotorVec thrust_coef, drag_coef, spin_inertia;  // healthy (ActiveFaults applies the effectiveness)
  std::array<RotorVec, 3> thrust_dir, position, spin_axis;
  double gear_reach = 0.0;  // m, largest |gear_B|: no gear point is farther from the CoM

  /// Hover speed of each main rotor (rad/s).
  double hoverSpeed() const;
  /// Saw-tip position in E (m) with the body at s.
  Vec3 sawTipE(const RigidBodyState& s) const { return s.p_EB_E + s.q_EB.toRotationMatrix() * airframe.saw_tip_B; }
};

/// The faults in force as the force functions read them (break_branch is never kept).
struct ActiveFaults {
  PlantFaults faults{};
  bool any_stuck = false;
  RotorVec thrust_coef, drag_coef;  // the model's, times the effectiveness
};
/// The faults f on the model m (effectiveness 1 multiplies exactly: the healthy coefficients
/// are reproduced bit for bit).
ActiveFaults activeFaults(const PlantModel& m, const PlantFaults& f);
/// The rotor commands clamped to the limits, a stuck rotor's at 0 (rad/s).
RotorVec commandedSpeeds(const PlantModel& m, const ActiveFaults& f, const PlantInput& u);

/// The part of the derivative that depends only on the rotor speeds at a stage time (not on
/// the body state): computed once per stage time and shared by RK4 stages 2 and 3.
struct RotorStage {
  RotorVec w;                              // rad/s, rotor speeds at the stage time
  Wrench main, ducts;                      // thrust and drag torque
  Vec3 spin_up_torque_B;                   // -sum J_k w_dot_k s_k
  Vec3 rotor_torque_B;                     // ((+0 + main) + ducts) + spin-up, in the order of the sum
  std::array<RotorVec, 3> momentum_B;      // J_k w_k s_k per component (x, y, z), for the gyroscopic torques
};

/// The state, the time, the faults in force and the scratch of a step: everything that changes.
struct PlantData {
  explicit PlantData(const PlantModel& m) : faults(activeFaults(m, PlantFaults{})) {}
  PlantState x{};
  double t = 0.0;  // s
  ActiveFaults faults;
  const ExternalWrenchSource* external = nullptr;
  RotorVec w_start = RotorVec::Zero();  // rad/s, rotor speeds at the substep's start
  std::array<RotorStage, 3> stage{};    // tau = 0, h/2, h of the current substep
  ForceBreakdown forces{};              // at the start of the last step
  NonFiniteNames non_finite{};          // after a NonFinite step: which quantities
};

/// The body and the blade at one RK4 stage, read from the integrated vector.
struct StageBody {
  explicit StageBody(const PlantX& x)
      : p_E(x.segment<3>(StateIndex::p_E)),
        v_E(x.segment<3>(StateIndex::v_E)),
        q(x[StateIndex::q_w], x[StateIndex::q_x], x[StateIndex::q_y], x[StateIndex::q_z]),
        omega_B(x.segment<3>(StateIndex::omega_B)),
        saw_speed(x[StateIndex::saw_speed]),
        R_EB(q.normalized().toRotationMatrix()),
        R_BE(R_EB.transpose()) {}
  Vec3 p_E, v_E;
  Quat q;  // as integrated (not normalised)
  Vec3 omega_B;
  double saw_speed;
  Mat3 R_EB, R_BE;  // of q normalised
};

/// The applied sources at one stage (B, about the CoM).
struct AppliedTerms {
  Wrench spin_up, gyro_rotors, gyro_ducts, gyro_saw, saw_reaction, cutting, aero, external;
  SawTorques saw;
  bool cutting_on = false;   // the blade is engaged
  bool external_on = false;  // an external source is set
};
/// Gravity, ground and the saw tip on the branch at one stage (B, about the CoM); all zero and
/// off as constructed (what a co-simulating engine leaves to itself).
struct GravityContactTerms {
  Wrench gravity, contact, ground;
  Vec3 contact_force_E = Vec3::Zero();  // N, the branch's reaction at the tip, in E
  bool contact_on = false, ground_on = false;
};

/// Rotor speeds w_cmd + (d.w_start - w_cmd) decay and what follows from them alone.
void rotorStage(const PlantModel& m, const PlantData& d, const RotorVec& w_cmd, const RotorVec& decay, RotorStage& out);
/// The applied sources at stage time tau (s) into the substep, the cut state d.x.cut held.
void appliedTerms(const PlantModel& m, const PlantData& d, const StageBody& b, double tau, const RotorStage& rs,
                  const PlantInput& u, AppliedTerms& out);
/// Gravity, ground and tip contact, the cut state d.x.cut held.
void gravityContactTerms(const PlantModel& m, const PlantData& d, const StageBody& b, GravityContactTerms& out);
/// The total wrench in the order gravity, main rotors, ducts, spin-up, gyro (rotors, ducts, saw),
/// saw reaction, cutting, contact, ground, aero, external.
Wrench totalWrench(const RotorStage& rs, const AppliedTerms& a, const GravityContactTerms& g);
/// Every term into a breakdown.
void fillBreakdown(const RotorStage& rs, const AppliedTerms& a, const GravityContactTerms& g, const Wrench& total,
                   ForceBreakdown& out);
/// Time derivative of the integrated state at stage time tau (s) into the substep (every source);
/// fills `out` when non-null.
PlantX derivative(const PlantModel& m, const PlantData& d, const PlantX& x, double tau, const RotorStage& rs,
                  const PlantInput& u, ForceBreakdown* out);

PlantX pack(const PlantState& s);
/// The body and blade speed of s from x (the quaternion normalised).
void unpack(const PlantX& x, PlantState& s);

// --- For an engine that integrates the rigid body and resolves the contacts itself, one substep
// (m.h) at a time, d.x its state at the substep's start. ---
/// The applied sources' wrench on the body (B, about the CoM) over the substep: rotor speeds at
/// its middle (the wrench is held over it, 2nd order). With `breakdown`, d.forces gets the
/// applied sources at its start (gravity, contact and ground zero: the engine fills them).
Wrench beginAppliedSubstep(const PlantModel& m, PlantData& d, const PlantInput& u, bool breakdown);
/// Ends the substep begun by beginAppliedSubstep, after the engine has written the body into
/// d.x.body: rotor speeds by the exact lag, the saw speed by RK4 of its own equation; d.t += h.
void endAppliedSubstep(const PlantModel& m, PlantData& d, const PlantInput& u);

}  // namespace amfce
