// Types shared by every physics engine: plant state, inputs, the force breakdown, faults.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "amfce/model/airframe.hpp"  // RotorVec, Wrench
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
  bool broken = false;           // the branch broke off before the cut was through (a fault)
  bool branch_away = false;      // a contact_loss fault took the branch away; cleared when it meets the blade again
  // contact.contact_point rim: the blade's point nearest the branch and the teeth's cutting
  // direction there (B); zero until the first hybrid update (then the tip's).
  Vec3 contact_B = Vec3::Zero();  // m, from the CoM
  Vec3 cut_dir_B = Vec3::Zero();  // unit
  /// The branch is off at time t (s): cut through, or broken off before the cut was (`broke`).
  void release(double t, bool broke) {
    branch_cut = true;
    broken = broke;
    t_release = t;
    phase = ContactPhase::None;
    engaged = false;
    feed_ratio = 0.0;
  }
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

/// Faults of the vehicle and of the cut, set on an engine by Engine::setFaults (the closed loop's
/// fault schedule sets them; the default is the healthy vehicle). Every engine honours them.
struct PlantFaults {
  /// -, per rotor 1..6 (index 0..5): multiplies the rotor's thrust and drag torque at a given
  /// speed (1 healthy, 0.7 a 30 % loss of effectiveness).
  RotorVec effectiveness = RotorVec::Ones();
  /// Per rotor: the rotor's actual speed is forced to 0 whatever its command (motor stopped).
  std::array<bool, kRotors> stuck{};
  /// -, multiplies the cutting force F_x and its torque on the blade (a saw jam: > 1).
  double cutting_force_scale = 1.0;
  /// Held: while true the branch neither holds nor is cut by the blade (the tip is out of the
  /// kerf, as if the branch had swung away); when it clears, the kerf and bark act again.
  bool contact_lost = false;
  /// One-shot: the branch breaks off now, before the cut is through (applied by the call that
  /// carries it; not kept).
  bool break_branch = false;
};

enum class PlantStatus : std::uint8_t { Ok = 0, NonFinite = 1 };

/// Names of the state's quantities that are not finite ("velocity, body rate, ..."), written
/// into `out` (no allocation: the step's failure path); an empty name when all are finite.
/// The rates come first: a non-finite force spoils the velocity, then the position; a torque
/// the body rate, then the attitude and, through the thrust's direction, the velocity.
struct NonFiniteNames {
  std::array<char, 64> text{};
  bool any() const { return text[0] != '\0'; }
};
inline NonFiniteNames nonFiniteNames(const RigidBodyState& s, double saw_speed) {
  NonFiniteNames n;
  std::size_t k = 0;
  auto add = [&](bool bad, const char* name) {
    if (!bad) return;
    if (k > 0) { n.text[k++] = ','; n.text[k++] = ' '; }
    for (const char* c = name; *c != '\0' && k + 1 < n.text.size(); ++c) n.text[k++] = *c;
  };
  add(!s.v_EB_E.allFinite(), "velocity");
  add(!s.omega_B.allFinite(), "body rate");
  add(!std::isfinite(saw_speed), "saw speed");
  add(!s.q_EB.coeffs().allFinite(), "attitude");
  add(!s.p_EB_E.allFinite(), "position");
  n.text[k] = '\0';
  return n;
}

}  // namespace amfce
