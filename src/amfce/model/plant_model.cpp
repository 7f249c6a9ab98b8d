#include "amfce/model/plant_model.hpp"

#include <algorithm>

namespace amfce {
namespace {

constexpr double kGroundFriction = 1.0;  // -, Coulomb cap of the gear's viscous friction

/// Ground under the landing gear (z = 0 plane, NED), summed into `ground` (B frame, about the
/// CoM); only near the ground.
[[gnu::always_inline]] inline void groundWrench(const GroundParams& gp, const std::array<Vec3, 4>& gear_B, const Vec3& p_E, const Vec3& v_E,
                         const Mat3& R_EB, const Mat3& R_BE, const Vec3& omega_B, Wrench& ground) {
  for (const Vec3& g_B : gear_B) {
    const Vec3 p_g = p_E + R_EB * g_B;
    if (p_g.z() <= 0.0) continue;
    const Vec3 v_g = v_E + R_EB * omega_B.cross(g_B);
    const double N = std::max(0.0, gp.stiffness * p_g.z() + gp.damping * v_g.z());
    Vec3 F_E(-gp.friction * v_g.x(), -gp.friction * v_g.y(), -N);
    const double ft = F_E.head<2>().norm(), cap = kGroundFriction * N;
    if (ft > cap) F_E.head<2>() *= cap / ft;
    const Vec3 F_B = R_BE * F_E;
    ground.force_B += F_B;
    ground.torque_B += g_B.cross(F_B);
  }
}

/// Gyroscopic torques of the rotors and ducts, -omega x (J w s) (eq 20-23, M8); the cross
/// products of all rotors at once (component j of omega x h_k is element k of g[j]).
[[gnu::always_inline]] inline void rotorGyro(const Vec3& omega_B, const RotorStage& rs, Wrench& gyro_r, Wrench& gyro_d) {
  const std::array<RotorVec, 3>& h = rs.momentum_B;
  std::array<RotorVec, 3> g;
  g[0] = omega_B.y() * h[2] - omega_B.z() * h[1];
  g[1] = omega_B.z() * h[0] - omega_B.x() * h[2];
  g[2] = omega_B.x() * h[1] - omega_B.y() * h[0];
  for (int j = 0; j < 3; ++j) {
    double gr = 0.0, gd = 0.0;
    for (int k = 0; k < kMainRotors; ++k) gr -= g[j][k];
    for (int k = kMainRotors; k < kRotors; ++k) gd -= g[j][k];
    gyro_r.torque_B[j] = gr;
    gyro_d.torque_B[j] = gd;
  }
}

}  // namespace

// The stage functions (the *Impl) are forced inline where derivative() composes them, so that
// the body, the terms and the sums stay in registers as in one function; the public names call
// the same code.

PlantModel::PlantModel(const PlantParams& p) : params(p), airframe(makeAirframe(p)), cut(p, airframe) {
  dt = params.integrator.dt;
  h = dt / params.integrator.substeps;
  for (int k = 0; k < kRotors; ++k) {
    decay_half[k] = std::exp(-0.5 * h / airframe.time_constant[k]);
    decay_full[k] = std::exp(-h / airframe.time_constant[k]);
  }
  for (const Vec3& g_B : airframe.gear_B) gear_reach = std::max(gear_reach, g_B.norm());
  for (int k = 0; k < kRotors; ++k) {
    const SpinningPart& r = airframe.rotors[k];
    thrust_coef[k] = r.thrust_coefficient;
    drag_coef[k] = r.drag_coefficient;
    spin_inertia[k] = r.spin_inertia;
    for (int j = 0; j < 3; ++j) {
      thrust_dir[j][k] = r.thrust_dir_B[j];
      position[j][k] = r.position_B[j];
      spin_axis[j][k] = r.spin_axis_B[j];
    }
  }
}

double PlantModel::hoverSpeed() const {
  return std::sqrt(airframe.mass * params.environment.gravity / (kMainRotors * params.rotors.thrust_coefficient));
}

ActiveFaults activeFaults(const PlantModel& m, const PlantFaults& f) {
  ActiveFaults a;
  a.faults = f;
  a.faults.break_branch = false;
  a.thrust_coef = m.thrust_coef.cwiseProduct(f.effectiveness);
  a.drag_coef = m.drag_coef.cwiseProduct(f.effectiveness);
  for (int k = 0; k < kRotors; ++k) a.any_stuck = a.any_stuck || f.stuck[k];
  return a;
}

RotorVec commandedSpeeds(const PlantModel& m, const ActiveFaults& f, const PlantInput& u) {
  RotorVec w_cmd = u.w_cmd.cwiseMax(m.airframe.speed_min).cwiseMin(m.airframe.speed_max);
  if (f.any_stuck)
    for (int k = 0; k < kRotors; ++k)
      if (f.faults.stuck[k]) w_cmd[k] = 0.0;  // a stopped motor: held at 0 whatever the command
  return w_cmd;
}

PlantX pack(const PlantState& s) {
  using I = StateIndex;
  PlantX x;
  x.segment<3>(I::p_E) = s.body.p_EB_E;
  x.segment<3>(I::v_E) = s.body.v_EB_E;
  x[I::q_w] = s.body.q_EB.w();
  x[I::q_x] = s.body.q_EB.x();
  x[I::q_y] = s.body.q_EB.y();
  x[I::q_z] = s.body.q_EB.z();
  x.segment<3>(I::omega_B) = s.body.omega_B;
  x[I::saw_speed] = s.saw_speed;
  return x;
}

void unpack(const PlantX& x, PlantState& s) {
  using I = StateIndex;
  s.body.p_EB_E = x.segment<3>(I::p_E);
  s.body.v_EB_E = x.segment<3>(I::v_E);
  s.body.q_EB = Quat(x[I::q_w], x[I::q_x], x[I::q_y], x[I::q_z]).normalized();
  s.body.omega_B = x.segment<3>(I::omega_B);
  s.saw_speed = x[I::saw_speed];
}

[[gnu::always_inline]] inline void rotorStageImpl(const PlantModel& m, const PlantData& d, const RotorVec& w_cmd, const RotorVec& decay, RotorStage& out) {
  // Rotor speeds inside the step from the exact first-order lag (T_r, Table 1).
  out.w = w_cmd + (d.w_start - w_cmd).cwiseProduct(decay);
  const RotorVec& w = out.w;
  // Per rotor k, as RotorVecs (element k is rotor k's value, computed as for one rotor):
  // f = (C_T w^2) d, torque (r x f) - (C_M w^2) s, spin-up reaction (J w_dot) s, momentum (J w) s.
  const RotorVec w_dot = (-(w - w_cmd)).cwiseQuotient(m.airframe.time_constant);
  const RotorVec w2 = w.cwiseProduct(w);
  const RotorVec c_t = d.faults.thrust_coef.cwiseProduct(w2);
  const RotorVec c_m = d.faults.drag_coef.cwiseProduct(w2);
  const RotorVec j_wd = m.spin_inertia.cwiseProduct(w_dot);
  const RotorVec j_w = m.spin_inertia.cwiseProduct(w);
  const std::array<RotorVec, 3>& s = m.spin_axis;
  std::array<RotorVec, 3> f, t, sp;
  for (int j = 0; j < 3; ++j) f[j] = c_t.cwiseProduct(m.thrust_dir[j]);
  const std::array<RotorVec, 3>& p = m.position;
  t[0] = (p[1].cwiseProduct(f[2]) - p[2].cwiseProduct(f[1])) - c_m.cwiseProduct(s[0]);
  t[1] = (p[2].cwiseProduct(f[0]) - p[0].cwiseProduct(f[2])) - c_m.cwiseProduct(s[1]);
  t[2] = (p[0].cwiseProduct(f[1]) - p[1].cwiseProduct(f[0])) - c_m.cwiseProduct(s[2]);
  for (int j = 0; j < 3; ++j) {
    sp[j] = j_wd.cwiseProduct(s[j]);
    out.momentum_B[j] = j_w.cwiseProduct(s[j]);
  }
  // Sums over the rotors in rotor order, from +0 as the Wrench accumulators.
  for (int j = 0; j < 3; ++j) {
    double mf = 0.0, mt = 0.0, df = 0.0, dt = 0.0, su = 0.0;
    for (int k = 0; k < kMainRotors; ++k) {
      mf += f[j][k];
      mt += t[j][k];
    }
    for (int k = kMainRotors; k < kRotors; ++k) {
      df += f[j][k];
      dt += t[j][k];
    }
    for (int k = 0; k < kRotors; ++k) su -= sp[j][k];
    out.main.force_B[j] = mf;
    out.main.torque_B[j] = mt;
    out.ducts.force_B[j] = df;
    out.ducts.torque_B[j] = dt;
    out.spin_up_torque_B[j] = su;
  }
  out.rotor_torque_B = Vec3::Zero();
  out.rotor_torque_B += out.main.torque_B;
  out.rotor_torque_B += out.ducts.torque_B;
  out.rotor_torque_B += out.spin_up_torque_B;
}

[[gnu::always_inline]] inline void appliedTermsImpl(const PlantModel& m, const PlantData& d, const StageBody& b, double tau,
                                         const RotorStage& rs, const PlantInput& u, AppliedTerms& out) {
  const Airframe& af = m.airframe;
  const PlantParams& p = m.params;
  const CutState& cs = d.x.cut;
  out.spin_up.torque_B = rs.spin_up_torque_B;
  rotorGyro(b.omega_B, rs, out.gyro_rotors, out.gyro_ducts);

  // Saw blade (eq 24-25, M9): J_C Omega_dot = T_R - T_0 - T_cut, reaction -(J_C Omega_dot + T_0) s.
  const double J_C = p.saw.spin_inertia;
  out.saw = m.cut.sawTorques(b.saw_speed, u.saw_on, cs, d.faults.faults.cutting_force_scale);
  out.cutting_on = cs.engaged;
  if (out.cutting_on) {
    // eq 26-27: F_x l_s about Z_B, at the blade's contact point (the tip unless contact_point rim).
    const bool rim = m.cut.rimContact();
    out.cutting.force_B = out.saw.F_x * (rim ? cs.cut_dir_B : m.cut.cutDirB());
    out.cutting.torque_B = (rim ? cs.contact_B : af.saw_tip_B).cross(out.cutting.force_B);
  }
  out.saw_reaction.torque_B = -(J_C * out.saw.acc + out.saw.T0) * af.saw.spin_axis_B;
  {
    // -omega x (J_C Omega_c s), negated per component (exact, as the vector negation) so the
    // cross product's scalars need not round-trip through memory.
    const Vec3 g = b.omega_B.cross(J_C * b.saw_speed * af.saw.spin_axis_B);
    out.gyro_saw.torque_B = Vec3(-g.x(), -g.y(), -g.z());
  }

  // Quadratic drag along the body axes (assumption), relative to the steady wind.
  const Vec3 v_rel_B = b.R_BE * (b.v_E - p.environment.wind);
  out.aero.force_B = -p.environment.air_density_ratio *
                     p.vehicle.drag_coefficient.cwiseProduct(v_rel_B.cwiseProduct(v_rel_B.cwiseAbs()));

  out.external_on = d.external != nullptr;
  if (out.external_on) {
    RigidBodyState s;
    s.p_EB_E = b.p_E;
    s.v_EB_E = b.v_E;
    s.q_EB = b.q.normalized();
    s.omega_B = b.omega_B;
    Vec3 f_E = Vec3::Zero(), t_B = Vec3::Zero();
    d.external->wrench(d.t + tau, s, f_E, t_B);
    out.external.force_B = b.R_BE * f_E;
    out.external.torque_B = t_B;
  }
}

[[gnu::always_inline]] inline void gravityContactTermsImpl(const PlantModel& m, const PlantData& d, const StageBody& b,
                                                GravityContactTerms& out) {
  const PlantParams& p = m.params;
  const CutState& cs = d.x.cut;
  out.gravity.force_B = b.R_BE * Vec3(0.0, 0.0, m.airframe.mass * p.environment.gravity);

  // Saw-tip contact with the branch (Section 2.6, Figure 2).
  out.contact_on = cs.phase != ContactPhase::None;
  if (out.contact_on) {
    const Vec3& tip_B = m.cut.rimContact() ? cs.contact_B : m.airframe.saw_tip_B;
    const Vec3 p_T = b.p_E + b.R_EB * tip_B;
    const Vec3 v_T = b.v_E + b.R_EB * b.omega_B.cross(tip_B);
    out.contact_force_E = m.cut.tipForceE(cs, p_T, v_T);
    out.contact.force_B = b.R_BE * out.contact_force_E;
    out.contact.torque_B = tip_B.cross(out.contact.force_B);
  }

  // Ground under the landing gear (z = 0 plane, NED). Skipped when the CoM is higher above the
  // ground than any gear point can reach (|R g_B| = |g_B|): every point would be skipped below.
  out.ground_on = p.ground.enabled && !(b.p_E.z() < -(1.0 + 1e-6) * m.gear_reach - 1e-9);
  if (out.ground_on) groundWrench(p.ground, m.airframe.gear_B, b.p_E, b.v_E, b.R_EB, b.R_BE, b.omega_B, out.ground);
}

[[gnu::always_inline]] inline Wrench totalWrenchImpl(const RotorStage& rs, const AppliedTerms& a, const GravityContactTerms& g) {
  // The terms that are exactly +0 are left out where that cannot change a bit: x + (+0) = x
  // unless x = -0, a sum is -0 only when both operands are, so once one +0 has been added (or the
  // sum began at +0) the sum is never -0 again and adding further +0 terms is the identity.
  Wrench total;
  total.force_B = g.gravity.force_B + rs.main.force_B;
  total.force_B += rs.ducts.force_B;
  total.force_B.array() += 0.0;  // spin-up, gyro and saw reaction: no force (+0)
  if (a.cutting_on) total.force_B += a.cutting.force_B;
  if (g.contact_on) total.force_B += g.contact.force_B;
  if (g.ground_on) total.force_B += g.ground.force_B;
  total.force_B += a.aero.force_B;
  if (a.external_on) total.force_B += a.external.force_B;
  // Gravity has no torque (+0): ((+0 + main) + ducts) + spin-up is the rotor stage's sum.
  total.torque_B = rs.rotor_torque_B + a.gyro_rotors.torque_B;
  total.torque_B += a.gyro_ducts.torque_B;
  total.torque_B += a.gyro_saw.torque_B;
  total.torque_B += a.saw_reaction.torque_B;
  if (a.cutting_on) total.torque_B += a.cutting.torque_B;
  if (g.contact_on) total.torque_B += g.contact.torque_B;
  if (g.ground_on) total.torque_B += g.ground.torque_B;
  if (a.external_on) total.torque_B += a.external.torque_B;  // aero: no torque (+0)
  return total;
}

[[gnu::always_inline]] inline void fillBreakdownImpl(const RotorStage& rs, const AppliedTerms& a,
                                                    const GravityContactTerms& g, const Wrench& total,
                                                    ForceBreakdown& out) {
  out.gravity = g.gravity;
  out.main_rotors = rs.main;
  out.ducts = rs.ducts;
  out.spin_up = a.spin_up;
  out.gyro_rotors = a.gyro_rotors;
  out.gyro_ducts = a.gyro_ducts;
  out.gyro_saw = a.gyro_saw;
  out.saw_reaction = a.saw_reaction;
  out.cutting = a.cutting;
  out.contact = g.contact;
  out.ground = g.ground;
  out.aero = a.aero;
  out.external = a.external;
  out.total = total;
  out.contact_force_E = g.contact_force_E;
  out.cutting_force = a.saw.F_x;
  out.cutting_power = a.saw.P_c;
  out.saw_motor_torque = a.saw.T_R;
}

void rotorStage(const PlantModel& m, const PlantData& d, const RotorVec& w_cmd, const RotorVec& decay, RotorStage& out) {
  rotorStageImpl(m, d, w_cmd, decay, out);
}
void appliedTerms(const PlantModel& m, const PlantData& d, const StageBody& b, double tau, const RotorStage& rs,
                  const PlantInput& u, AppliedTerms& out) {
  appliedTermsImpl(m, d, b, tau, rs, u, out);
}
void gravityContactTerms(const PlantModel& m, const PlantData& d, const StageBody& b, GravityContactTerms& out) {
  gravityContactTermsImpl(m, d, b, out);
}
Wrench totalWrench(const RotorStage& rs, const AppliedTerms& a, const GravityContactTerms& g) {
  return totalWrenchImpl(rs, a, g);
}
void fillBreakdown(const RotorStage& rs, const AppliedTerms& a, const GravityContactTerms& g, const Wrench& total,
                   ForceBreakdown& out) {
  fillBreakdownImpl(rs, a, g, total, out);
}

PlantX derivative(const PlantModel& m, const PlantData& d, const PlantX& x, double tau, const RotorStage& rs,
                  const PlantInput& u, ForceBreakdown* out) {
  using I = StateIndex;
  const StageBody b(x);
  AppliedTerms a;
  GravityContactTerms g;
  appliedTermsImpl(m, d, b, tau, rs, u, a);
  gravityContactTermsImpl(m, d, b, g);
  const Wrench total = totalWrenchImpl(rs, a, g);

  const Airframe& af = m.airframe;
  PlantX dx;
  dx.segment<3>(I::p_E) = b.v_E;
  dx.segment<3>(I::v_E) = b.R_EB * total.force_B / af.mass;  // eq 2 with M1, M2
  // q_dot = 1/2 q (x) (0, omega_B)
  const Quat qd = b.q * Quat(0.0, b.omega_B.x(), b.omega_B.y(), b.omega_B.z());
  dx[I::q_w] = 0.5 * qd.w();
  dx[I::q_x] = 0.5 * qd.x();
  dx[I::q_y] = 0.5 * qd.y();
  dx[I::q_z] = 0.5 * qd.z();
  // Full Euler equation: J omega_dot = -omega x J omega + M (eq 7, 19).
  dx.segment<3>(I::omega_B) = af.inertia_inv_B * (total.torque_B - b.omega_B.cross(af.inertia_B * b.omega_B));
  dx[I::saw_speed] = a.saw.acc;
  if (out != nullptr) fillBreakdownImpl(rs, a, g, total, *out);
  return dx;
}

Wrench beginAppliedSubstep(const PlantModel& m, PlantData& d, const PlantInput& u, bool breakdown) {
  const RotorVec w_cmd = commandedSpeeds(m, d.faults, u);
  d.w_start = d.x.w;
  rotorStage(m, d, w_cmd, m.decay_half, d.stage[1]);
  rotorStage(m, d, w_cmd, m.decay_full, d.stage[2]);
  const StageBody b(pack(d.x));
  const GravityContactTerms none;  // the engine's own
  if (breakdown) {  // the breakdown at the start of the substep
    rotorStage(m, d, w_cmd, m.decay_none, d.stage[0]);
    AppliedTerms a0;
    appliedTermsImpl(m, d, b, 0.0, d.stage[0], u, a0);
    fillBreakdownImpl(d.stage[0], a0, none, totalWrenchImpl(d.stage[0], a0, none), d.forces);
  }
  AppliedTerms a;
  appliedTermsImpl(m, d, b, 0.5 * m.h, d.stage[1], u, a);  // the rotors at mid-substep: a held wrench of 2nd order
  return totalWrenchImpl(d.stage[1], a, none);
}

void endAppliedSubstep(const PlantModel& m, PlantData& d, const PlantInput& u) {
  // Saw speed by RK4 on its own equation (it does not depend on the body state).
  d.x.saw_speed = m.cut.advanceSawSpeed(d.x.saw_speed, m.h, u.saw_on, d.x.cut, d.faults.faults.cutting_force_scale);
  d.x.w = d.stage[2].w;  // exact ZOH of the rotor lag over the substep
  d.t += m.h;
}

}  // namespace amfce
