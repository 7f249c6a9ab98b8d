// The saw, the branch and the cut as one unit (Section 2.4-2.6, eq 24-29): the blade's speed
// equation and cutting force, the saw-branch contact's hybrid state (None / Touching / InKerf),
// the kerf's hold on the tip, the cut advance and the release of the branch. Both engines call
// it: the native plant with its own bark test and spring contact, the MuJoCo engine with the
// contacts MuJoCo resolves (mujoco/mujoco_engine.cpp). Every function is of the parameters and
// the state it is given; the unit holds no state of its own.
#pragma once

#include <algorithm>
#include <cmath>

#include "amfce/model/airframe.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/plant_types.hpp"

namespace amfce {

/// The saw blade's torques and the cut's load at one blade speed (eq 24-25, 28).
struct SawTorques {
  double T0 = 0.0, T_R = 0.0;   // N m, no-load and motor torque
  double F_x = 0.0, P_c = 0.0;  // N, W: cutting force and power (0 unless engaged)
  double acc = 0.0;             // rad/s^2, blade acceleration
};

/// What the hybrid-state update did, for an engine that acts on it (MuJoCo switches the tip's
/// collisions and places its kerf body).
enum class CutEvent : std::uint8_t { None = 0, EnteredKerf = 1, LeftKerf = 2 };

/// The kerf's holding law: the force of the kerf on the saw tip while it is in the cut
/// (Section 2.6, docs/model.md "The kerf"). Two laws, chosen by contact.kerf_model:
/// - universal joint (the paper's idealisation): the tip is held at the kerf bottom by a
///   spring-damper across the feed in every direction (laterally and vertically);
/// - physical: the slot holds the blade only out of its plane (its roof and floor, along the
///   slot's normal e_z, bilateral spring-damper); in the plane, across the feed, only Coulomb
///   friction, regularised, with the normal load of the roof, the floor and the bottom.
/// In both the kerf bottom pushes back along the feed, unilaterally; the cut advance reads only
/// its feed stiffness, which both laws share.
struct KerfHold {
  double stiffness = 0.0;   // N/m, contact.stiffness
  double damping = 0.0;     // N s/m, contact.damping
  bool physical = false;    // contact.kerf_model == "physical"
  double friction = 0.0;    // -, contact.kerf_friction (Coulomb, the blade on the kerf walls)
  double slip_speed = 1.0;  // m/s, contact.kerf_slip_speed (the friction's regularisation)

  /// The kerf bottom's unilateral push (N, >= 0, along -n) for the tip e_f (m) beyond it at feed
  /// speed v_f (m/s).
  double bottomForce(double e_f, double v_f) const {
    return e_f > 0.0 ? std::max(0.0, stiffness * e_f + damping * v_f) : 0.0;
  }
  /// Universal joint: force on the tip (N, E) for the tip's offset `e` (m, E) from the kerf
  /// bottom's anchor, its velocity v_T (m/s, E) and the feed direction n (unit, E).
  Vec3 universalJointE(const Vec3& e, const Vec3& v_T, const Vec3& n) const {
    const double e_f = e.dot(n), v_f = v_T.dot(n);
    const Vec3 e_perp = e - e_f * n, v_perp = v_T - v_f * n;
    Vec3 F_E = -stiffness * e_perp - damping * v_perp;  // across the feed: held
    if (e_f > 0.0) F_E -= std::max(0.0, stiffness * e_f + damping * v_f) * n;  // the kerf bottom
    return F_E;
  }
  /// Physical kerf: force on the tip (N, E), same arguments, n horizontal. With the slot's normal
  /// e_z and its lateral direction l = e_z x n (in the blade's plane, across the feed):
  ///   F_z = -(k e_z + c v_z)                    roof and floor, bilateral
  ///   F_b = max(0, k e_f + c v_f) if e_f > 0    the kerf bottom, unilateral
  ///   F_l = -mu (|F_z| + F_b) tanh(v_l / v_s)   Coulomb friction, regularised
  ///   F = F_z e_z - F_b n + F_l l.
  Vec3 physicalE(const Vec3& e, const Vec3& v_T, const Vec3& n) const {
    const Vec3 l(-n.y(), n.x(), 0.0);  // e_z x n
    const double F_z = -(stiffness * e.z() + damping * v_T.z());
    const double F_b = bottomForce(e.dot(n), v_T.dot(n));
    return Vec3(0.0, 0.0, F_z) - F_b * n + lateralFriction(std::fabs(F_z) + F_b, v_T.dot(l)) * l;
  }
  /// N: the regularised Coulomb friction along l for the normal load N (N >= 0) and the tip's
  /// lateral speed v_l (m/s): -mu N tanh(v_l / v_s); below v_s a viscous band of slope mu N / v_s.
  double lateralFriction(double N, double v_l) const { return -friction * N * std::tanh(v_l / slip_speed); }
  /// The law in use.
  Vec3 forceE(const Vec3& e, const Vec3& v_T, const Vec3& n) const {
    return physical ? physicalE(e, v_T, n) : universalJointE(e, v_T, n);
  }
};

class CutModel {
 public:
  CutModel(const PlantParams& p, const Airframe& af);

  bool branchPresent() const { return br_.present; }
  const KerfHold& kerfHold() const { return hold_; }
  /// Unit direction of the cutting force on the tip in B: the wood pushes the teeth against their
  /// motion, -(s x (tip - hub)).
  const Vec3& cutDirB() const { return cut_dir_B_; }

  // --- The saw blade (eq 24-25, 28) ---
  /// -, s_Omega in [0, 1]: the share of P_c the blade can take at speed saw_speed (rad/s); the
  /// power fades out between 50 % and 10 % of speed_ref as the blade bogs down.
  double speedRatio(double saw_speed) const {
    return clamp((saw_speed - 0.1 * sp_.speed_ref) / (0.4 * sp_.speed_ref), 0.0, 1.0);
  }
  /// The blade turns fast enough to enter the wood (> 0.5 speed_ref).
  bool running(double saw_speed) const { return saw_speed > 0.5 * sp_.speed_ref; }
  /// The blade's equation at blade speed saw_speed (rad/s) with the cut state cs held; the saw's
  /// speed loop when saw_on; `force_scale` multiplies F_x (a saw jam; 1 exactly for none).
  SawTorques sawTorques(double saw_speed, bool saw_on, const CutState& cs, double force_scale) const {
    SawTorques st;
    st.T0 = noLoadTorque(saw_speed);
    st.T_R = saw_on ? clamp(sp_.no_load_torque + sp_.speed_gain * (sp_.speed_ref - saw_speed), 0.0, sp_.torque_max) : 0.0;
    if (cs.engaged) {
      // eq 28: F_x = P_c / v with v the rim speed.
      st.P_c = sp_.cutting_power * speedRatio(saw_speed) * cs.feed_ratio;  // the power the cut takes this step
      const double v_rim = std::max(saw_speed, 0.1 * sp_.speed_ref) * sp_.blade_radius;
      st.F_x = (st.P_c / v_rim) * force_scale;
    }
    const double T_cut = st.F_x * sp_.blade_radius;
    st.acc = (st.T_R - st.T0 - T_cut) / sp_.spin_inertia;
    return st;
  }
  /// The blade speed (rad/s) after h (s) from s0 by RK4 of its own equation, cs held.
  double advanceSawSpeed(double s0, double h, bool saw_on, const CutState& cs, double force_scale) const;

  /// contact.contact_point rim: the blade can meet the branch anywhere on its front arc.
  bool rimContact() const { return rim_; }
  /// The blade's point nearest the branch axis (B, m from the CoM) and the teeth's cutting
  /// direction there, for the body at p_EB_E with attitude R_EB: the rim point of the horizontal
  /// blade towards the axis, within kRimArc of straight ahead (the tip and cutDirB() for `tip`).
  void contactPoint(const Vec3& p_EB_E, const Mat3& R_EB, Vec3& contact_B, Vec3& cut_dir_B) const;

  // --- The tip against the branch (Section 2.6) ---
  /// Horizontal offset (m, E, z = 0) of the point p_E from the branch axis.
  Vec3 radial(const Vec3& p_E) const {
    Vec3 d = p_E - Vec3(br_.base.x(), br_.base.y(), p_E.z());
    d.z() = 0.0;
    return d;
  }
  /// The CoM at p_EB_E is too far from the branch for the tip to reach it (with a margin that
  /// covers the rounding of the full test): a shortcut for the native bark test.
  bool outOfReach(const Vec3& p_EB_E) const {
    const double dx = p_EB_E.x() - br_.base.x(), dy = p_EB_E.y() - br_.base.y();
    return dx * dx + dy * dy > reach_ * reach_;
  }
  /// The native bark test: the tip p_T (E) at distance rho (m) from the axis is inside the
  /// branch's cylinder, which spans z in [z_top, 0] (after the cut only the stump below the kerf).
  bool insideBranch(const CutState& cs, const Vec3& p_T, double rho) const {
    const double z_top = cs.branch_cut ? cs.z_cut + sp_.kerf : -br_.height;
    return p_T.z() >= z_top && p_T.z() <= 0.0 && rho < rho_b_ && rho > 1e-9;
  }
  /// Reaction of the branch on the tip (N, E) at tip position p_T and velocity v_T (E): the
  /// kerf's hold while InKerf, the bark's unilateral normal force otherwise.
  Vec3 tipForceE(const CutState& cs, const Vec3& p_T, const Vec3& v_T) const {
    if (cs.phase == ContactPhase::InKerf) return kerfForceE(cs, p_T, v_T);
    return barkForceE(p_T, v_T);
  }
  /// The kerf's force on the tip (N, E) by the holding law (KerfHold).
  Vec3 kerfForceE(const CutState& cs, const Vec3& p_T, const Vec3& v_T) const {
    return hold_.forceE(p_T - anchorE(cs), v_T, cs.feed_dir_E);
  }
  /// The bark's force on the tip (N, E): unilateral, normal, from the branch axis outwards.
  Vec3 barkForceE(const Vec3& p_T, const Vec3& v_T) const {
    const Vec3 d = radial(p_T);
    const double rho = d.norm();
    if (rho > 1e-9) {
      const Vec3 n = d / rho;
      const double pen = 0.5 * br_.diameter - rho;
      if (pen > 0.0) return std::max(0.0, hold_.stiffness * pen - hold_.damping * v_T.dot(n)) * n;
    }
    return Vec3::Zero();
  }
  /// m, E: the kerf bottom's centre, `depth` along the feed from the entry point.
  Vec3 anchorE(const CutState& cs) const { return cs.entry_point_E + cs.depth * cs.feed_dir_E; }

  // --- The hybrid state ---
  /// The branch is away from the blade (a fault): no kerf, no bark, no cut.
  static void loseContact(CutState& cs) {
    cs.phase = ContactPhase::None;
    cs.branch_away = true;
    clearEngagement(cs);
  }
  static void clearEngagement(CutState& cs) {
    cs.engaged = false;
    cs.feed_ratio = 0.0;
  }
  /// The phase after a step that left the tip at p_T (E), radial offset d (radial(p_T)), blade
  /// speed saw_speed, touching the bark or not (each engine's own test), at time t (s). The tip
  /// leaves the kerf when pulled release_distance back out of the bark; it enters one with the
  /// blade running, a new kerf or the old one at its height and from its side (one per branch).
  CutEvent updatePhase(CutState& cs, const Vec3& p_T, const Vec3& d, double saw_speed, bool on_bark, double t) const;

  // --- The cut advance (eq 28-29) ---
  /// m^2: the most cross-section the blade removes in h (s) at speed ratio s_Omega,
  /// h s_Omega P_c / (K kerf), from V_0 = P_c / K.
  double areaStepMax(double h, double speed_ratio) const {
    return h * speed_ratio * sp_.cutting_power / (br_.wood_constant * sp_.kerf);
  }
  /// m, the tip beyond the kerf bottom along the feed.
  double penetration(const CutState& cs, const Vec3& p_T) const { return (p_T - anchorE(cs)).dot(cs.feed_dir_E); }
  /// The feed ratio in [0, 1] of an implicit advance against the kerf bottom's spring: the tip
  /// e_f (m) beyond the bottom, at most dA_max (m^2) removed. The bottom's advance dc and the spring
  /// force after it, k (e_f - dc) / engage_force, solved together so that the bottom never passes
  /// the tip and the step is stable where the chord vanishes at the bark.
  double feedRatioImplicit(double depth, double e_f, double dA_max) const;
  /// The feed ratio in [0, 1] of a feed force (N) on the kerf bottom.
  double feedRatioOfForce(double feed_force) const { return clamp(feed_force / std::max(ct_.engage_force, 1e-9), 0.0, 1.0); }
  /// Advances the cut by the removed area dA (m^2) at feed ratio feed_ratio: the blade engaged if
  /// > 0, the depth from the area; the branch released at time t (s) when the cut is through
  /// (returns true).
  bool advance(CutState& cs, double feed_ratio, double dA, double t) const;
  /// Kerf depth (m) along the feed for a removed cross-section `area` (m^2), Newton from `guess`.
  double depthFromArea(double area, double guess) const;
  /// The branch breaks off at time t (s) before the cut is through: at the kerf, or at the height
  /// of the tip p_T (E) if there is no kerf yet. False if there is no branch to break.
  bool breakOff(CutState& cs, const Vec3& p_T, double t) const;

 private:
  /// No-load torque T_0 (eq 24) opposing the blade's spin, smoothed through zero speed.
  double noLoadTorque(double speed) const { return sp_.no_load_torque * std::tanh(speed / 1.0); }

  SawParams sp_;
  BranchParams br_;
  ContactParams ct_;
  KerfHold hold_;
  double rho_b_ = 0.0;       // m, branch radius
  double total_area_ = 0.0;  // m^2, branch cross-section
  double reach_ = 0.0;       // m, |saw_tip_B| + radius with the margin of outOfReach
  Vec3 cut_dir_B_ = Vec3::UnitX();
  bool rim_ = false;
  Vec3 hub_B_ = Vec3::Zero(), tip_B_ = Vec3::Zero(), spin_B_ = -Vec3::UnitZ();
  double blade_r_ = 0.1;
};

}  // namespace amfce
