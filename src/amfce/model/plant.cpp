#include "amfce/model/plant.hpp"

#include <algorithm>

namespace amfce {
namespace {

constexpr double kGroundFriction = 1.0;  // -, Coulomb cap of the gear's viscous friction

/// Area of a circular segment of radius rho cut to depth c in [0, 2 rho] (m^2).
double segmentArea(double rho, double c) {
  c = clamp(c, 0.0, 2.0 * rho);
  const double a = rho - c;
  return rho * rho * std::acos(clamp(a / rho, -1.0, 1.0)) - a * std::sqrt(std::max(0.0, 2.0 * rho * c - c * c));
}

/// No-load torque T_0 (eq 24) opposing the blade's spin, smoothed through zero speed.
double noLoadTorque(double T0, double speed) { return T0 * std::tanh(speed / 1.0); }

/// Reaction of the branch on the saw tip in E (N): kerf or bark (Section 2.6, Figure 2); only
/// while the tip touches the branch.
inline Vec3 contactForceE(const CutState& cs, const ContactParams& cp, const BranchParams& br, const Vec3& p_E,
                          const Vec3& v_E, const Mat3& R_EB, const Vec3& omega_B, const Vec3& tip_B) {
  Vec3 F_contact_E = Vec3::Zero();
  const Vec3 p_T = p_E + R_EB * tip_B;
  const Vec3 v_T = v_E + R_EB * omega_B.cross(tip_B);
  if (cs.phase == ContactPhase::InKerf) {
    // The kerf holds the tip laterally and vertically; the kerf bottom pushes back along the feed.
    const Vec3 anchor = cs.entry_point_E + cs.depth * cs.feed_dir_E;
    const Vec3 e = p_T - anchor;
    const Vec3& n = cs.feed_dir_E;
    const double e_f = e.dot(n), v_f = v_T.dot(n);
    const Vec3 e_perp = e - e_f * n, v_perp = v_T - v_f * n;
    F_contact_E = -cp.stiffness * e_perp - cp.damping * v_perp;
    if (e_f > 0.0) F_contact_E -= std::max(0.0, cp.stiffness * e_f + cp.damping * v_f) * n;
  } else {
    // Bark: unilateral normal force from the branch axis outwards.
    const Vec3 axis(br.base.x(), br.base.y(), p_T.z());
    Vec3 d = p_T - axis;
    d.z() = 0.0;
    const double rho = d.norm();
    if (rho > 1e-9) {
      const Vec3 n = d / rho;
      const double pen = 0.5 * br.diameter - rho;
      if (pen > 0.0) F_contact_E = std::max(0.0, cp.stiffness * pen - cp.damping * v_T.dot(n)) * n;
    }
  }
  return F_contact_E;
}

/// Ground under the landing gear (z = 0 plane, NED), summed into `ground` (B frame, about the
/// CoM); only near the ground.
inline void groundWrench(const GroundParams& gp, const std::array<Vec3, 4>& gear_B, const Vec3& p_E, const Vec3& v_E,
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

}  // namespace

Plant::Plant(const PlantParams& params) : p_(params), af_(makeAirframe(params)) {
  dt_ = p_.integrator.dt;
  h_ = dt_ / p_.integrator.substeps;
  for (int k = 0; k < kRotors; ++k) {
    decay_half_[k] = std::exp(-0.5 * h_ / af_.time_constant[k]);
    decay_full_[k] = std::exp(-h_ / af_.time_constant[k]);
  }
  for (const Vec3& g_B : af_.gear_B) gear_reach_ = std::max(gear_reach_, g_B.norm());
  // The wood pushes the teeth against their motion: -(s x (tip - hub)) direction.
  cut_dir_B_ = -(af_.saw.spin_axis_B.cross(af_.saw_tip_B - af_.saw_hub_B)).normalized();
  tip_reach_ = af_.saw_tip_B.norm();
  for (int k = 0; k < kRotors; ++k) {
    const SpinningPart& r = af_.rotors[k];
    thrust_coef_[k] = r.thrust_coefficient;
    drag_coef_[k] = r.drag_coefficient;
    spin_inertia_[k] = r.spin_inertia;
    for (int j = 0; j < 3; ++j) {
      thrust_dir_[j][k] = r.thrust_dir_B[j];
      position_[j][k] = r.position_B[j];
      spin_axis_[j][k] = r.spin_axis_B[j];
    }
  }
  thrust_coef_healthy_ = thrust_coef_;
  drag_coef_healthy_ = drag_coef_;
  reset(RigidBodyState{}, RotorVec::Zero());
}

void Plant::setFaults(const PlantFaults& f) {
  faults_ = f;
  faults_.break_branch = false;
  // Effectiveness 1 multiplies exactly: the healthy coefficients are reproduced bit for bit.
  thrust_coef_ = thrust_coef_healthy_.cwiseProduct(f.effectiveness);
  drag_coef_ = drag_coef_healthy_.cwiseProduct(f.effectiveness);
  any_stuck_ = false;
  for (int k = 0; k < kRotors; ++k) any_stuck_ = any_stuck_ || f.stuck[k];
  if (any_stuck_)
    for (int k = 0; k < kRotors; ++k)
      if (f.stuck[k]) x_.w[k] = 0.0;
  if (f.contact_lost) {
    CutState& cs = x_.cut;
    if (cs.phase != ContactPhase::None) cs.phase = ContactPhase::None;
    cs.engaged = false;
    cs.feed_ratio = 0.0;
  }
  if (f.break_branch) breakBranch();
}

void Plant::breakBranch() {
  CutState& cs = x_.cut;
  const BranchParams& br = p_.branch;
  if (!br.present || cs.branch_cut) return;
  if (cs.cut_area <= 0.0) cs.z_cut = clamp(sawTipE().z(), -br.height, 0.0);  // no kerf yet: breaks at the tip
  cs.release(t_, true);
}

void Plant::reset(const RigidBodyState& s0, const RotorVec& w0, double t0) {
  x_ = PlantState{};
  x_.body = s0;
  x_.body.q_EB.normalize();
  x_.w = w0;
  if (any_stuck_)
    for (int k = 0; k < kRotors; ++k)
      if (faults_.stuck[k]) x_.w[k] = 0.0;
  t_ = t0;
  forces_ = ForceBreakdown{};
}

double Plant::hoverSpeed() const {
  return std::sqrt(af_.mass * p_.environment.gravity / (kMainRotors * p_.rotors.thrust_coefficient));
}

Vec3 Plant::sawTipE() const { return x_.body.p_EB_E + x_.body.q_EB.toRotationMatrix() * af_.saw_tip_B; }

Plant::X Plant::pack() const {
  X x;
  x.segment<3>(0) = x_.body.p_EB_E;
  x.segment<3>(3) = x_.body.v_EB_E;
  x[6] = x_.body.q_EB.w();
  x[7] = x_.body.q_EB.x();
  x[8] = x_.body.q_EB.y();
  x[9] = x_.body.q_EB.z();
  x.segment<3>(10) = x_.body.omega_B;
  x[13] = x_.saw_speed;
  return x;
}

void Plant::unpack(const X& x) {
  x_.body.p_EB_E = x.segment<3>(0);
  x_.body.v_EB_E = x.segment<3>(3);
  x_.body.q_EB = Quat(x[6], x[7], x[8], x[9]).normalized();
  x_.body.omega_B = x.segment<3>(10);
  x_.saw_speed = x[13];
}

void Plant::rotorStage(const RotorVec& w_cmd, const RotorVec& decay, RotorStage& out) const {
  // Rotor speeds inside the step from the exact first-order lag (T_r, Table 1).
  out.w = w_cmd + (w_start_ - w_cmd).cwiseProduct(decay);
  const RotorVec& w = out.w;
  // Per rotor k, as RotorVecs (element k is rotor k's value, computed as for one rotor):
  // f = (C_T w^2) d, torque (r x f) - (C_M w^2) s, spin-up reaction (J w_dot) s, momentum (J w) s.
  const RotorVec w_dot = (-(w - w_cmd)).cwiseQuotient(af_.time_constant);
  const RotorVec w2 = w.cwiseProduct(w);
  const RotorVec c_t = thrust_coef_.cwiseProduct(w2);
  const RotorVec c_m = drag_coef_.cwiseProduct(w2);
  const RotorVec j_wd = spin_inertia_.cwiseProduct(w_dot);
  const RotorVec j_w = spin_inertia_.cwiseProduct(w);
  std::array<RotorVec, 3> f, t, sp;
  for (int j = 0; j < 3; ++j) f[j] = c_t.cwiseProduct(thrust_dir_[j]);
  const std::array<RotorVec, 3>& p = position_;
  t[0] = (p[1].cwiseProduct(f[2]) - p[2].cwiseProduct(f[1])) - c_m.cwiseProduct(spin_axis_[0]);
  t[1] = (p[2].cwiseProduct(f[0]) - p[0].cwiseProduct(f[2])) - c_m.cwiseProduct(spin_axis_[1]);
  t[2] = (p[0].cwiseProduct(f[1]) - p[1].cwiseProduct(f[0])) - c_m.cwiseProduct(spin_axis_[2]);
  for (int j = 0; j < 3; ++j) {
    sp[j] = j_wd.cwiseProduct(spin_axis_[j]);
    out.momentum_B[j] = j_w.cwiseProduct(spin_axis_[j]);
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

Plant::SawTorques Plant::sawTorques(double saw_speed, const PlantInput& u) const {
  const SawParams& sp = p_.saw;
  SawTorques st;
  st.T0 = noLoadTorque(sp.no_load_torque, saw_speed);
  st.T_R = u.saw_on ? clamp(sp.no_load_torque + sp.speed_gain * (sp.speed_ref - saw_speed), 0.0, sp.torque_max) : 0.0;
  if (x_.cut.engaged) {
    // eq 28: F_x = P_c / v with v the rim speed; the power fades out if the blade bogs down.
    const double ratio = clamp((saw_speed - 0.1 * sp.speed_ref) / (0.4 * sp.speed_ref), 0.0, 1.0);
    st.P_c = sp.cutting_power * ratio * x_.cut.feed_ratio;  // the power the cut takes this step
    const double v_rim = std::max(saw_speed, 0.1 * sp.speed_ref) * sp.blade_radius;
    st.F_x = (st.P_c / v_rim) * faults_.cutting_force_scale;  // a saw jam scales it (1: exact)
  }
  const double T_cut = st.F_x * sp.blade_radius;
  st.acc = (st.T_R - st.T0 - T_cut) / sp.spin_inertia;
  return st;
}

Plant::X Plant::derivative(const X& x, double tau, const RotorStage& rs, const PlantInput& u,
                           ForceBreakdown* out) const {
  const Vec3 v_E = x.segment<3>(3);
  const Quat q(x[6], x[7], x[8], x[9]);
  const Vec3 omega_B = x.segment<3>(10);
  const double saw_speed = x[13];
  const Mat3 R_EB = q.normalized().toRotationMatrix();
  const Mat3 R_BE = R_EB.transpose();
  const double m = af_.mass;

  Wrench gravity, spin_up, gyro_r, gyro_d, gyro_s, saw_reac, cutting, contact, ground, aero, ext;
  const Wrench& main = rs.main;
  const Wrench& ducts = rs.ducts;
  spin_up.torque_B = rs.spin_up_torque_B;
  if (!cosim_) gravity.force_B = R_BE * Vec3(0.0, 0.0, m * p_.environment.gravity);

  // Gyroscopic torque of a part spinning at w about s: -omega x (J w s) (eq 20-23, M8); the
  // cross products of all rotors at once (component j of omega x h_k is element k of g[j]).
  {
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

  // Saw blade (eq 24-25, M9): J_C Omega_dot = T_R - T_0 - T_cut, reaction -(J_C Omega_dot + T_0) s.
  const SawParams& sp = p_.saw;
  const SawTorques st = sawTorques(saw_speed, u);
  const double T0 = st.T0, T_R = st.T_R, F_x = st.F_x, P_c = st.P_c, saw_acc = st.acc;
  const Vec3 tip_B = af_.saw_tip_B;
  const CutState& cs = x_.cut;
  if (cs.engaged) {
    // The wood pushes the teeth against their motion: -(s x (tip - hub)) direction.
    cutting.force_B = F_x * cut_dir_B_;
    cutting.torque_B = tip_B.cross(cutting.force_B);  // eq 26-27: F_x l_s about Z_B
  }
  saw_reac.torque_B = -(sp.spin_inertia * saw_acc + T0) * af_.saw.spin_axis_B;
  {
    // -omega x (J_C Omega_c s), negated per component (exact, as the vector negation) so the
    // cross product's scalars need not round-trip through memory.
    const Vec3 g = omega_B.cross(sp.spin_inertia * saw_speed * af_.saw.spin_axis_B);
    gyro_s.torque_B = Vec3(-g.x(), -g.y(), -g.z());
  }

  // Saw-tip contact with the branch (Section 2.6, Figure 2).
  Vec3 F_contact_E = Vec3::Zero();
  const bool contact_on = !cosim_ && cs.phase != ContactPhase::None;
  if (contact_on) {
    F_contact_E = contactForceE(cs, p_.contact, p_.branch, x.segment<3>(0), v_E, R_EB, omega_B, tip_B);
    contact.force_B = R_BE * F_contact_E;
    contact.torque_B = tip_B.cross(contact.force_B);
  }

  // Ground under the landing gear (z = 0 plane, NED). Skipped when the CoM is higher above the
  // ground than any gear point can reach (|R g_B| = |g_B|): every point would be skipped below.
  const bool ground_on = !cosim_ && p_.ground.enabled && !(x[2] < -(1.0 + 1e-6) * gear_reach_ - 1e-9);
  if (ground_on) {
    groundWrench(p_.ground, af_.gear_B, x.segment<3>(0), v_E, R_EB, R_BE, omega_B, ground);
  }

  // Quadratic drag along the body axes (assumption), relative to the steady wind.
  const Vec3 v_rel_B = R_BE * (v_E - p_.environment.wind);
  aero.force_B = -p_.environment.air_density_ratio *
                 p_.vehicle.drag_coefficient.cwiseProduct(v_rel_B.cwiseProduct(v_rel_B.cwiseAbs()));

  if (external_ != nullptr) {
    RigidBodyState s;
    s.p_EB_E = x.segment<3>(0);
    s.v_EB_E = v_E;
    s.q_EB = q.normalized();
    s.omega_B = omega_B;
    Vec3 f_E = Vec3::Zero(), t_B = Vec3::Zero();
    external_->wrench(t_ + tau, s, f_E, t_B);
    ext.force_B = R_BE * f_E;
    ext.torque_B = t_B;
  }

  // The sum in the order gravity, main rotors, ducts, spin-up, gyro (rotors, ducts, saw), saw
  // reaction, cutting, contact, ground, aero, external, with the terms that are exactly +0 left
  // out where that cannot change a bit: x + (+0) = x unless x = -0, a sum is -0 only when both
  // operands are, so once one +0 has been added (or the sum began at +0) the sum is never -0
  // again and adding further +0 terms is the identity.
  Wrench total;
  total.force_B = gravity.force_B + main.force_B;
  total.force_B += ducts.force_B;
  total.force_B.array() += 0.0;  // spin-up, gyro and saw reaction: no force (+0)
  if (cs.engaged) total.force_B += cutting.force_B;
  if (contact_on) total.force_B += contact.force_B;
  if (ground_on) total.force_B += ground.force_B;
  total.force_B += aero.force_B;
  if (external_ != nullptr) total.force_B += ext.force_B;
  // Gravity has no torque (+0): ((+0 + main) + ducts) + spin-up is the rotor stage's sum.
  total.torque_B = rs.rotor_torque_B + gyro_r.torque_B;
  total.torque_B += gyro_d.torque_B;
  total.torque_B += gyro_s.torque_B;
  total.torque_B += saw_reac.torque_B;
  if (cs.engaged) total.torque_B += cutting.torque_B;
  if (contact_on) total.torque_B += contact.torque_B;
  if (ground_on) total.torque_B += ground.torque_B;
  if (external_ != nullptr) total.torque_B += ext.torque_B;  // aero: no torque (+0)

  X dx;
  dx.segment<3>(0) = v_E;
  dx.segment<3>(3) = R_EB * total.force_B / m;  // eq 2 with M1, M2
  // q_dot = 1/2 q (x) (0, omega_B)
  const Quat qd = q * Quat(0.0, omega_B.x(), omega_B.y(), omega_B.z());
  dx[6] = 0.5 * qd.w();
  dx[7] = 0.5 * qd.x();
  dx[8] = 0.5 * qd.y();
  dx[9] = 0.5 * qd.z();
  // Full Euler equation: J omega_dot = -omega x J omega + M (eq 7, 19).
  dx.segment<3>(10) = af_.inertia_inv_B * (total.torque_B - omega_B.cross(af_.inertia_B * omega_B));
  dx[13] = saw_acc;

  if (out != nullptr) {
    out->gravity = gravity;
    out->main_rotors = main;
    out->ducts = ducts;
    out->spin_up = spin_up;
    out->gyro_rotors = gyro_r;
    out->gyro_ducts = gyro_d;
    out->gyro_saw = gyro_s;
    out->saw_reaction = saw_reac;
    out->cutting = cutting;
    out->contact = contact;
    out->ground = ground;
    out->aero = aero;
    out->external = ext;
    out->total = total;
    out->contact_force_E = F_contact_E;
    out->cutting_force = F_x;
    out->cutting_power = P_c;
    out->saw_motor_torque = T_R;
  }
  return dx;
}

double Plant::depthFromArea(double area, double guess) const {
  const double rho = 0.5 * p_.branch.diameter;
  double lo = 0.0, hi = 2.0 * rho;
  double c = clamp(guess, lo, hi);
  for (int i = 0; i < 30; ++i) {
    const double f = segmentArea(rho, c) - area;
    if (std::fabs(f) < 1e-12 * rho * rho) break;
    if (f > 0.0) hi = c; else lo = c;
    const double chord = 2.0 * std::sqrt(std::max(0.0, 2.0 * rho * c - c * c));  // dA/dc
    double next = chord > 1e-12 ? c - f / chord : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket: bisect
    c = next;
  }
  return c;
}

void Plant::updateCut(const PlantInput& u, double h) {
  (void)u;
  CutState& cs = x_.cut;
  const BranchParams& br = p_.branch;
  if (!br.present) return;
  if (faults_.contact_lost) {  // the branch is away from the blade: no kerf, no bark, no cut
    cs.phase = ContactPhase::None;
    cs.engaged = false;
    cs.feed_ratio = 0.0;
    return;
  }
  if (cs.phase != ContactPhase::InKerf) {
    // Far from the branch (the tip is within |tip_B| of the CoM, so its horizontal distance to
    // the axis exceeds the radius): of all below only Touching -> None and the reset of the
    // engagement can happen. The margin covers the rounding of the full test.
    const double dx = x_.body.p_EB_E.x() - br.base.x(), dy = x_.body.p_EB_E.y() - br.base.y();
    const double reach = (tip_reach_ + 0.5 * br.diameter) * (1.0 + 1e-6) + 1e-6;
    if (dx * dx + dy * dy > reach * reach) {
      if (cs.phase == ContactPhase::Touching) cs.phase = ContactPhase::None;
      cs.engaged = false;
      cs.feed_ratio = 0.0;
      return;
    }
  }
  const Mat3 R_EB = x_.body.q_EB.toRotationMatrix();
  const Vec3 p_T = x_.body.p_EB_E + R_EB * af_.saw_tip_B;
  const double rho_b = 0.5 * br.diameter;
  const double total_area = kPi * rho_b * rho_b;
  const SawParams& sp = p_.saw;

  // The branch occupies z in [z_top, 0]; after the cut only the stump below the kerf remains.
  const double z_top = cs.branch_cut ? cs.z_cut + sp.kerf : -br.height;
  Vec3 d = p_T - Vec3(br.base.x(), br.base.y(), p_T.z());
  d.z() = 0.0;
  const double rho = d.norm();
  const bool inside_height = p_T.z() >= z_top && p_T.z() <= 0.0;
  const bool running = x_.saw_speed > 0.5 * sp.speed_ref;

  if (cs.phase == ContactPhase::InKerf) {
    const double behind = (p_T - cs.entry_point_E).dot(cs.feed_dir_E);
    if (behind < -p_.contact.release_distance) cs.phase = ContactPhase::None;  // pulled out of the kerf
  } else if (!cs.branch_cut && inside_height && rho < rho_b && rho > 1e-9) {
    // The blade re-enters an existing kerf only at its height and from its side; elsewhere a
    // started cut is bark like any other (one kerf per branch in this model).
    const bool old_kerf = cs.cut_area > 0.0;
    const bool into_old_kerf = old_kerf && std::fabs(p_T.z() - cs.z_cut) <= 0.5 * sp.kerf &&
                               (-d / rho).dot(cs.feed_dir_E) > std::cos(0.2);
    if (running && (!old_kerf || into_old_kerf)) {
      cs.phase = ContactPhase::InKerf;
      if (!old_kerf) {  // a new kerf
        cs.feed_dir_E = -d / rho;
        cs.entry_point_E = Vec3(br.base.x(), br.base.y(), p_T.z()) + rho_b * (d / rho);
        cs.z_cut = p_T.z();
        cs.depth = 0.0;
      }
      if (cs.t_contact < 0.0) cs.t_contact = t_;
    } else {
      cs.phase = ContactPhase::Touching;
    }
  } else if (cs.phase == ContactPhase::Touching) {
    cs.phase = ContactPhase::None;
  }

  // Cut progress (eq 28-29): the blade turning in the kerf removes V_0 = P_c / K per second,
  // kerf wide, in proportion to the feed force up to contact.engage_force (full power above).
  // Solved implicitly in the advance dc of the kerf bottom, so the kerf never passes the tip
  // and the update is stable for any chord (the chord, hence dA/dc, vanishes at the bark).
  cs.engaged = false;
  cs.feed_ratio = 0.0;
  if (cs.phase == ContactPhase::InKerf) {
    const Vec3 anchor = cs.entry_point_E + cs.depth * cs.feed_dir_E;
    const double e_f = (p_T - anchor).dot(cs.feed_dir_E);  // m, tip beyond the kerf bottom
    const double speed_ratio = clamp((x_.saw_speed - 0.1 * sp.speed_ref) / (0.4 * sp.speed_ref), 0.0, 1.0);
    if (e_f > 0.0 && speed_ratio > 0.0) {
      const double dA_max = h * speed_ratio * sp.cutting_power / (br.wood_constant * sp.kerf);  // m^2
      const double c = cs.depth;
      const double chord = std::max(2.0 * std::sqrt(std::max(0.0, c * (br.diameter - c))), sp.kerf);  // m
      const double k_over_F = p_.contact.stiffness / std::max(p_.contact.engage_force, 1e-9);
      const double g = dA_max / chord * k_over_F;
      const double dc = std::min(dA_max / chord, g * e_f / (1.0 + g));
      const double ratio = clamp(k_over_F * (e_f - dc), 0.0, 1.0);
      cs.feed_ratio = ratio;
      cs.engaged = ratio > 0.0;
      cs.cut_area += ratio * dA_max;
      if (cs.cut_area >= total_area) {
        cs.cut_area = total_area;
        cs.depth = br.diameter;
        cs.release(t_, false);
        return;
      }
      cs.depth = depthFromArea(cs.cut_area, cs.depth);
    }
  }
}

Wrench Plant::coSimulationWrench(const PlantInput& u, bool breakdown) {
  cosim_ = true;
  const RotorVec w_cmd = commandedSpeeds(u);
  w_start_ = x_.w;
  rotorStage(w_cmd, decay_half_, stage_[1]);
  rotorStage(w_cmd, decay_full_, stage_[2]);
  const X x0 = pack();
  if (breakdown) {  // the breakdown at the start of the substep
    rotorStage(w_cmd, decay_none_, stage_[0]);
    derivative(x0, 0.0, stage_[0], u, &forces_);
  }
  ForceBreakdown mid;
  derivative(x0, 0.5 * h_, stage_[1], u, &mid);  // the rotors at mid-substep: a held wrench of 2nd order
  cosim_ = false;
  return mid.total;
}

void Plant::coSimulationAdvance(const PlantInput& u, const RigidBodyState& body) {
  // Saw speed by RK4 on its own equation (it does not depend on the body state).
  const double s0 = x_.saw_speed;
  const double a1 = sawTorques(s0, u).acc;
  const double a2 = sawTorques(s0 + 0.5 * h_ * a1, u).acc;
  const double a3 = sawTorques(s0 + 0.5 * h_ * a2, u).acc;
  const double a4 = sawTorques(s0 + h_ * a3, u).acc;
  x_.saw_speed = s0 + (h_ / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  x_.w = stage_[2].w;  // exact ZOH of the rotor lag over the substep
  x_.body = body;
  t_ += h_;
}

RotorVec Plant::commandedSpeeds(const PlantInput& u) const {
  RotorVec w_cmd = u.w_cmd.cwiseMax(af_.speed_min).cwiseMin(af_.speed_max);
  if (any_stuck_)
    for (int k = 0; k < kRotors; ++k)
      if (faults_.stuck[k]) w_cmd[k] = 0.0;  // a stopped motor: held at 0 whatever the command
  return w_cmd;
}

PlantStatus Plant::step(const PlantInput& u) {
  const int n = p_.integrator.substeps;
  const RotorVec w_cmd = commandedSpeeds(u);
  for (int i = 0; i < n; ++i) {
    w_start_ = x_.w;
    rotorStage(w_cmd, decay_none_, stage_[0]);  // tau = 0 (decay 1: w_start - w_cmd times 1, exact)
    rotorStage(w_cmd, decay_half_, stage_[1]);  // tau = h/2 (stages 2 and 3)
    rotorStage(w_cmd, decay_full_, stage_[2]);  // tau = h
    const X x0 = pack();
    const X k1 = derivative(x0, 0.0, stage_[0], u, i == 0 ? &forces_ : nullptr);
    const X k2 = derivative(x0 + 0.5 * h_ * k1, 0.5 * h_, stage_[1], u, nullptr);
    const X k3 = derivative(x0 + 0.5 * h_ * k2, 0.5 * h_, stage_[1], u, nullptr);
    const X k4 = derivative(x0 + h_ * k3, h_, stage_[2], u, nullptr);
    const X x1 = x0 + (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (!x1.allFinite()) [[unlikely]] {
      const PlantState kept = x_;
      unpack(x1);  // only to name the quantity; the state before the step is kept
      non_finite_ = nonFiniteNames(x_.body, x_.saw_speed);
      x_ = kept;
      return PlantStatus::NonFinite;
    }
    unpack(x1);
    x_.w = stage_[2].w;  // exact ZOH discretisation: w_cmd + (w_start - w_cmd) exp(-h/T)
    t_ += h_;
    updateCut(u, h_);
  }
  return PlantStatus::Ok;
}

}  // namespace amfce
