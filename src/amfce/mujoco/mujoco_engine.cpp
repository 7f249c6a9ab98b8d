#include "amfce/mujoco/mujoco_engine.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace amfce::mj {
namespace {

// MuJoCo's default handlers print and write a log file, and its error handler exits the
// process; a library may do neither. Errors become exceptions, warnings are read from
// mjData::warning after each step.
[[noreturn]] void throwError(const char* msg) { throw std::runtime_error(std::string("MuJoCo: ") + msg); }
void ignoreWarning(const char*) {}

void installHandlers() {
  mju_user_error = throwError;
  mju_user_warning = ignoreWarning;
}

mjModel* compile(const std::string& xml) {
  installHandlers();
  return compileMjcf(xml);
}

int findId(const mjModel* m, int type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::runtime_error(std::string("MuJoCo model lacks '") + name + "'");
  return id;
}

Vec3 vec3(const mjtNum* v) { return Vec3(v[0], v[1], v[2]); }

}  // namespace

MujocoEngine::MujocoEngine(const PlantParams& p, const MjcfOptions& o) : model_(p), data_(model_) {
  MjcfOptions opt = o;
  opt.timestep = model_.h;
  xml_ = buildMjcf(p, opt);
  m_ = compile(xml_);
  d_ = mj_makeData(m_);
  if (d_ == nullptr) {
    mj_deleteModel(m_);
    throw std::runtime_error("MuJoCo could not allocate the model's data");
  }
  body_ = findId(m_, mjOBJ_BODY, kVehicleBody);
  tip_geom_ = findId(m_, mjOBJ_GEOM, kSawTipGeom);
  if (p.branch.present) {
    stem_geom_ = findId(m_, mjOBJ_GEOM, kStemGeom);
    crown_body_ = findId(m_, mjOBJ_BODY, kCrownBody);
    crown_geom_ = findId(m_, mjOBJ_GEOM, kCrownGeom);
    kerf_body_ = findId(m_, mjOBJ_BODY, kKerfBody);
    kerf_qpos_ = m_->jnt_qposadr[m_->body_jntadr[kerf_body_]];
    kerf_dof_ = m_->jnt_dofadr[m_->body_jntadr[kerf_body_]];
    for (int k = 0; k < 5; ++k) kerf_geom_[k] = findId(m_, mjOBJ_GEOM, kKerfGeoms[k]);
    park_eq_ = findId(m_, mjOBJ_EQUALITY, kCrownPark);
    crown_qpos_ = m_->jnt_qposadr[m_->body_jntadr[crown_body_]];
    crown_dof_ = m_->jnt_dofadr[m_->body_jntadr[crown_body_]];
    for (int k = 0; k < 3; ++k) {
      stem_size0_[k] = m_->geom_size[3 * stem_geom_ + k];
      stem_pos0_[k] = m_->geom_pos[3 * stem_geom_ + k];
    }
    stem_rbound0_ = m_->geom_rbound[stem_geom_];
  }
  reset(RigidBodyState{}, RotorVec::Zero());
}

MujocoEngine::~MujocoEngine() {
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void MujocoEngine::setKerf(bool in_kerf) {
  // In the kerf the tip collides with the kerf's boxes only (mjcf.hpp's bits), else with the
  // bark and the ground; while the contact is lost (a fault) with nothing.
  const bool lost = data_.faults.faults.contact_lost;
  m_->geom_contype[tip_geom_] = lost || in_kerf ? 0 : kBitVehicle;
  m_->geom_conaffinity[tip_geom_] = lost ? 0 : (in_kerf ? kBitKerf : kBitStatic);
}

void MujocoEngine::setFaults(const PlantFaults& f) {
  data_.faults = activeFaults(model_, f);  // effectiveness, stuck rotors and the saw jam act in the shared models
  for (int k = 0; k < kRotors; ++k)
    if (f.stuck[k]) data_.x.w[k] = 0.0;  // a stopped motor, now (as the native plant)
  if (f.contact_lost) CutModel::loseContact(data_.x.cut);
  setKerf(data_.x.cut.phase == ContactPhase::InKerf);
  if (!f.contact_lost && data_.x.cut.branch_away && data_.x.cut.phase != ContactPhase::InKerf) rejoinBranch();
  if (f.break_branch) breakBranch();
}

void MujocoEngine::rejoinBranch() {
  // The branch comes back after a contact_loss and meets the spinning blade wherever its tip is
  // now: a tip inside the wood (the native bark test, CutModel::insideBranch) enters the kerf
  // before MuJoCo's bark contact acts on it, with the kerf bottom at the tip
  // (CutModel::updatePhase); elsewhere the bark contact decides as always (docs/reliability.md).
  const CutModel& cm = model_.cut;
  if (!cm.branchPresent()) return;
  CutState& cs = data_.x.cut;
  const Mat3 R_EB = data_.x.body.q_EB.toRotationMatrix();
  cm.contactPoint(data_.x.body.p_EB_E, R_EB, cs.contact_B, cs.cut_dir_B);
  placeContactSphere(cs.contact_B);  // MuJoCo's contacts act where the cut state says the blade meets the branch
  const Vec3 p_T = data_.x.body.p_EB_E + R_EB * cs.contact_B;
  const Vec3 d = cm.radial(p_T);
  if (!cm.insideBranch(cs, p_T, d.norm())) return;
  if (cm.updatePhase(cs, p_T, d, data_.x.saw_speed, true, data_.t) != CutEvent::EnteredKerf) return;
  placeKerf();
  setKerf(true);
}

void MujocoEngine::breakBranch() {
  // The branch breaks off before the cut is through (CutModel::breakOff), and the crown falls.
  if (!model_.cut.breakOff(data_.x.cut, model_.sawTipE(data_.x.body), data_.t)) return;  // the tip, as the native plant
  kerf_speed_ = 0.0;
  setKerf(false);
  releaseCrown();
}

void MujocoEngine::reset(const RigidBodyState& s0, const RotorVec& w0, double t0) {
  mj_resetData(m_, d_);
  data_.x = PlantState{};
  data_.x.body = s0;
  data_.x.body.q_EB.normalize();
  data_.x.w = w0;
  data_.t = t0;
  d_->time = t0;
  data_.forces = ForceBreakdown{};
  readout_ = ContactReadout{};
  setKerf(false);
  placeContactSphere(model_.airframe.saw_tip_B);
  if (stem_geom_ >= 0) {
    for (int k = 0; k < 3; ++k) {
      m_->geom_size[3 * stem_geom_ + k] = stem_size0_[k];
      m_->geom_pos[3 * stem_geom_ + k] = stem_pos0_[k];
    }
    m_->geom_rbound[stem_geom_] = stem_rbound0_;
    m_->eq_active[park_eq_] = 1;
    m_->geom_contype[crown_geom_] = 0;
    m_->geom_conaffinity[crown_geom_] = 0;
    m_->geom_rgba[4 * crown_geom_ + 3] = 0.0f;
  }
  writeBody(data_.x.body);
  kerf_speed_ = 0.0;
  if (kerf_body_ >= 0) placeKerf();
  mj_forward(m_, d_);
}

void MujocoEngine::writeBody(const RigidBodyState& s) {
  const int qa = m_->jnt_qposadr[m_->body_jntadr[body_]];
  const int va = m_->jnt_dofadr[m_->body_jntadr[body_]];
  const Vec3 p_W = toWorld(s.p_EB_E), v_W = toWorld(s.v_EB_E);
  const Quat q_WB = toWorld(s.q_EB);
  for (int k = 0; k < 3; ++k) {
    d_->qpos[qa + k] = p_W[k];
    d_->qvel[va + k] = v_W[k];
    d_->qvel[va + 3 + k] = s.omega_B[k];
  }
  d_->qpos[qa + 3] = q_WB.w();
  d_->qpos[qa + 4] = q_WB.x();
  d_->qpos[qa + 5] = q_WB.y();
  d_->qpos[qa + 6] = q_WB.z();
}

void MujocoEngine::readBody() {
  const int qa = m_->jnt_qposadr[m_->body_jntadr[body_]];
  const int va = m_->jnt_dofadr[m_->body_jntadr[body_]];
  RigidBodyState& s = data_.x.body;
  s.p_EB_E = fromWorld(vec3(d_->qpos + qa));
  s.v_EB_E = fromWorld(vec3(d_->qvel + va));
  s.omega_B = vec3(d_->qvel + va + 3);
  Quat q = fromWorld(Quat(d_->qpos[qa + 3], d_->qpos[qa + 4], d_->qpos[qa + 5], d_->qpos[qa + 6]));
  // Keep the native sign convention (w >= 0 when the two differ only by sign is not required;
  // continuity is): pick the sign nearest the previous estimate.
  if (q.coeffs().dot(s.q_EB.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
  s.q_EB = q.normalized();
}

void MujocoEngine::readContacts() {
  // Every MuJoCo contact of a vehicle geom, as a force on the vehicle in W: the bark and the
  // kerf at the tip (saw-branch contact) and the ground at the gear.
  readout_ = ContactReadout{};
  Vec3 tip_W = Vec3::Zero();
  Wrench ground;
  const RigidBodyState& body = data_.x.body;
  const Mat3 R_BE = body.q_EB.toRotationMatrix().transpose();
  readout_.contacts = d_->ncon;
  for (int i = 0; i < d_->ncon; ++i) {
    const mjContact& c = d_->contact[i];
    const bool v1 = m_->geom_bodyid[c.geom1] == body_, v2 = m_->geom_bodyid[c.geom2] == body_;
    if (v1 == v2) continue;
    mjtNum f6[6];
    mj_contactForce(m_, d_, i, f6);
    // The contact frame's rows are the normal (from geom1 to geom2) and two tangents; the force
    // is the one geom1 exerts on geom2.
    Vec3 f_W = Vec3::Zero();
    const int ndir = c.dim >= 3 ? 3 : 1;
    for (int k = 0; k < ndir; ++k) f_W += f6[k] * Vec3(c.frame[3 * k], c.frame[3 * k + 1], c.frame[3 * k + 2]);
    if (v1) f_W = -f_W;
    const int other = v1 ? c.geom2 : c.geom1;
    const int mine = v1 ? c.geom1 : c.geom2;
    if (mine == tip_geom_) {
      tip_W += f_W;
      if (other == kerf_geom_[0]) {
        readout_.feed_force = std::max(0.0, f6[0]);
        readout_.feed_penetration = std::max(readout_.feed_penetration, -c.dist);
      }
      if (other == kerf_geom_[0] || other == kerf_geom_[1] || other == kerf_geom_[2]) readout_.kerf_normal += std::max(0.0, f6[0]);
      if (other == stem_geom_) readout_.bark = true;
    } else {
      const Vec3 F_B = R_BE * fromWorld(f_W);
      const Vec3 r_B = R_BE * (fromWorld(vec3(c.pos)) - body.p_EB_E);
      ground.force_B += F_B;
      ground.torque_B += r_B.cross(F_B);
    }
  }
  readout_.kerf_friction_E = kerf_friction_E_;
  readout_.tip_force_E = fromWorld(tip_W);
  if (model_.cut.kerfHold().physical) readout_.tip_force_E += kerf_friction_E_;
  const Vec3& tip_B = contactB();
  ForceBreakdown& F = data_.forces;
  F.contact_force_E = readout_.tip_force_E;
  F.contact.force_B = R_BE * F.contact_force_E;
  F.contact.torque_B = tip_B.cross(F.contact.force_B);
  F.ground = ground;
}

PlantStatus MujocoEngine::step(const PlantInput& u) {
  const int n = model_.params.integrator.substeps;
  for (int i = 0; i < n; ++i) {
    const bool first = i == 0;  // the breakdown is the first substep's, as the native plant's
    const Wrench W = beginAppliedSubstep(model_, data_, u, first);
    const Mat3 R_EB = data_.x.body.q_EB.toRotationMatrix();
    const Vec3 F_W = toWorld(R_EB * W.force_B), T_W = toWorld(R_EB * W.torque_B);
    for (int k = 0; k < 3; ++k) {
      d_->xfrc_applied[6 * body_ + k] = F_W[k];
      d_->xfrc_applied[6 * body_ + 3 + k] = T_W[k];
    }
    applyKerfFriction();
    // mj_step's work, split so that the contacts are read where the native breakdown is: the
    // forward dynamics at the substep's start (the RK4 stages would leave the last stage's
    // constraint forces behind), then the integrator.
    if (kerf_body_ >= 0) placeKerf();  // the kerf body's pose and velocity are the cut's, not integrated
    mj_forward(m_, d_);
    readContacts();
    if (first) {
      // The breakdown: the shared models' sources plus gravity, contact and ground from MuJoCo.
      const Mat3 R_BE = R_EB.transpose();
      ForceBreakdown& F = data_.forces;
      F.gravity.force_B = R_BE * Vec3(0.0, 0.0, model_.airframe.mass * params().environment.gravity);
      F.total.force_B += F.gravity.force_B + F.contact.force_B + F.ground.force_B;
      F.total.torque_B += F.contact.torque_B + F.ground.torque_B;
    }
    if (m_->opt.integrator == mjINT_RK4) {
      mj_RungeKutta(m_, d_, 4);
    } else {
      mj_Euler(m_, d_);
    }
    const RigidBodyState before = data_.x.body;
    readBody();
    if (const NonFiniteNames bad = nonFiniteNames(data_.x.body, data_.x.saw_speed); bad.any()) [[unlikely]] {
      data_.non_finite = bad;
      data_.x.body = before;  // as the native plant: the state before the step is kept
      return PlantStatus::NonFinite;
    }
    endAppliedSubstep(model_, data_, u);
    updateCut();
  }
  return PlantStatus::Ok;
}

void MujocoEngine::applyKerfFriction() {
  // The physical kerf's lateral Coulomb friction (KerfHold::lateralFriction), applied at the tip
  // through xfrc_applied: MuJoCo's roof, floor and bottom carry the normal load (the last
  // substep's), the shared law gives the friction for the tip's lateral speed at the substep's
  // start, held over the substep.
  kerf_friction_E_ = Vec3::Zero();
  const CutState& cs = data_.x.cut;
  const KerfHold& hold = model_.cut.kerfHold();
  if (!hold.physical || cs.phase != ContactPhase::InKerf || data_.faults.faults.contact_lost) return;
  const RigidBodyState& s = data_.x.body;
  const Mat3 R_EB = s.q_EB.toRotationMatrix();
  const Vec3& tip_B = contactB();
  const Vec3 r_E = R_EB * tip_B;
  const Vec3 v_T = s.v_EB_E + R_EB * s.omega_B.cross(tip_B);
  const Vec3& n = cs.feed_dir_E;
  const Vec3 l(-n.y(), n.x(), 0.0);  // e_z x n, as KerfHold::physicalE
  kerf_friction_E_ = hold.lateralFriction(readout_.kerf_normal, v_T.dot(l)) * l;
  const Vec3 F_W = toWorld(kerf_friction_E_), T_W = toWorld(r_E.cross(kerf_friction_E_));
  for (int k = 0; k < 3; ++k) {
    d_->xfrc_applied[6 * body_ + k] += F_W[k];
    d_->xfrc_applied[6 * body_ + 3 + k] += T_W[k];
  }
}

const Vec3& MujocoEngine::contactB() const {
  return model_.cut.rimContact() ? data_.x.cut.contact_B : model_.airframe.saw_tip_B;
}

void MujocoEngine::placeContactSphere(const Vec3& contact_B) {
  // The vehicle body's frame is B (mjcf.cpp), so the geom's position is the point in B.
  for (int k = 0; k < 3; ++k) m_->geom_pos[3 * tip_geom_ + k] = contact_B[k];
}

void MujocoEngine::placeKerf() {
  // The kerf body at the kerf bottom, x along the feed, z up (W), moving at the cut's advance
  // rate; its weight is cancelled so that only the contact acts on it within a step.
  const CutState& cs = data_.x.cut;
  const Vec3 a_W = toWorld(model_.cut.anchorE(cs));
  const Vec3 n_W = toWorld(cs.feed_dir_E);
  const double yaw = std::atan2(n_W.y(), n_W.x());
  mjtNum* q = d_->qpos + kerf_qpos_;
  mjtNum* v = d_->qvel + kerf_dof_;
  for (int k = 0; k < 3; ++k) {
    q[k] = a_W[k];
    v[k] = kerf_speed_ * n_W[k];
    v[3 + k] = 0.0;
  }
  q[3] = std::cos(0.5 * yaw);
  q[4] = q[5] = 0.0;
  q[6] = std::sin(0.5 * yaw);
  d_->xfrc_applied[6 * kerf_body_ + 2] = kKerfMass * params().environment.gravity;
}

void MujocoEngine::updateCut() {
  // The hybrid state and the cut advance are the shared cut unit's; the bark contact and the
  // kerf bottom's feed force are MuJoCo's.
  const CutModel& cm = model_.cut;
  CutState& cs = data_.x.cut;
  if (!cm.branchPresent()) return;
  if (data_.faults.faults.contact_lost) {  // the branch is away from the blade (a fault)
    CutModel::loseContact(cs);
    kerf_speed_ = 0.0;
    return;
  }
  const double saw_speed = data_.x.saw_speed;
  // The blade's point that meets the branch (the tip, or with contact.contact_point rim the rim
  // point nearest the branch, as the native plant), held over the next substep: the contact
  // sphere is moved there, so MuJoCo's bark and kerf contacts act at that point.
  const Mat3 R_EB = data_.x.body.q_EB.toRotationMatrix();
  cm.contactPoint(data_.x.body.p_EB_E, R_EB, cs.contact_B, cs.cut_dir_B);
  placeContactSphere(cs.contact_B);
  const Vec3 p_T = data_.x.body.p_EB_E + R_EB * cs.contact_B;
  switch (cm.updatePhase(cs, p_T, cm.radial(p_T), saw_speed, readout_.bark, data_.t)) {
    case CutEvent::EnteredKerf:
      placeKerf();
      setKerf(true);
      break;
    case CutEvent::LeftKerf: setKerf(false); break;
    case CutEvent::None: break;
  }

  CutModel::clearEngagement(cs);
  if (cs.phase != ContactPhase::InKerf) return;
  // Cut progress (eq 28-29) from the feed force MuJoCo's kerf-bottom contact carries, the kerf
  // body moving at the advance rate (see placeKerf).
  const double speed_ratio = cm.speedRatio(saw_speed);
  kerf_speed_ = 0.0;
  if (readout_.feed_force > 0.0 && speed_ratio > 0.0) {
    const double h = model_.h;
    const double dA_max = cm.areaStepMax(h, speed_ratio);  // m^2
    const double dA = cm.feedRatioOfForce(readout_.feed_force) * dA_max;
    const double depth0 = cs.depth;
    if (cm.advance(cs, dA / dA_max, dA, data_.t)) {
      setKerf(false);
      releaseCrown();
      return;
    }
    kerf_speed_ = (cs.depth - depth0) / h;
  }
}

void MujocoEngine::releaseCrown() {
  // The stem becomes the stump below the kerf; the crown above it, until now parked and hidden,
  // appears in place, is set free (its weld off) and falls under MuJoCo's gravity and contacts.
  const BranchParams& br = params().branch;
  const double rho = 0.5 * br.diameter, kerf = params().saw.kerf;
  const double z_cut_up = -data_.x.cut.z_cut;                  // m, height of the kerf above the ground
  const double stump = std::max(z_cut_up - kerf, 1e-3);   // as the native plant: [z_cut + kerf, 0]
  const double bottom = z_cut_up + 0.5 * kerf;
  const double L = std::max(br.height - bottom, 1e-3);
  const Vec3 base_W = toWorld(Vec3(br.base.x(), br.base.y(), 0.0));
  m_->geom_size[3 * stem_geom_ + 1] = 0.5 * stump;
  m_->geom_pos[3 * stem_geom_ + 2] = base_W.z() + 0.5 * stump;
  m_->geom_rbound[stem_geom_] = std::sqrt(rho * rho + 0.25 * stump * stump);

  const double m_c = MjcfOptions{}.wood_density * kPi * rho * rho * L;
  m_->body_mass[crown_body_] = m_c;
  m_->body_inertia[3 * crown_body_ + 0] = m_c * (3.0 * rho * rho + L * L) / 12.0;
  m_->body_inertia[3 * crown_body_ + 1] = m_c * (3.0 * rho * rho + L * L) / 12.0;
  m_->body_inertia[3 * crown_body_ + 2] = 0.5 * m_c * rho * rho;
  m_->geom_size[3 * crown_geom_ + 1] = 0.5 * L;
  m_->geom_rbound[crown_geom_] = std::sqrt(rho * rho + 0.25 * L * L);
  m_->geom_contype[crown_geom_] = kBitCrown;
  m_->geom_conaffinity[crown_geom_] = kBitStatic;
  m_->geom_rgba[4 * crown_geom_ + 3] = 1.0f;
  m_->eq_active[park_eq_] = 0;
  mjtNum* q = d_->qpos + crown_qpos_;
  q[0] = base_W.x();
  q[1] = base_W.y();
  q[2] = bottom + 0.5 * L;
  q[3] = 1.0;
  q[4] = q[5] = q[6] = 0.0;
  // A straight stem balanced on its stump would stand forever; the blade's last push tips it
  // over along the feed: 0.3 rad/s about z_W x n_W (a choice of the scene, not of the model).
  const Vec3 n_W = toWorld(data_.x.cut.feed_dir_E);
  const Vec3 axis = Vec3::UnitZ().cross(n_W).normalized();
  mjtNum* v = d_->qvel + crown_dof_;
  for (int k = 0; k < 3; ++k) {
    v[k] = 0.0;
    v[3 + k] = 0.3 * axis[k];
  }
}

}  // namespace amfce::mj
