#include "amfce/model/plant.hpp"

namespace amfce {

Plant::Plant(const PlantParams& params) : m_(params), d_(m_) { reset(RigidBodyState{}, RotorVec::Zero()); }

void Plant::setFaults(const PlantFaults& f) {
  d_.faults = activeFaults(m_, f);
  if (d_.faults.any_stuck)
    for (int k = 0; k < kRotors; ++k)
      if (f.stuck[k]) d_.x.w[k] = 0.0;
  if (f.contact_lost) CutModel::loseContact(d_.x.cut);
  if (f.break_branch) m_.cut.breakOff(d_.x.cut, sawTipE(), d_.t);
}

void Plant::reset(const RigidBodyState& s0, const RotorVec& w0, double t0) {
  d_.x = PlantState{};
  d_.x.body = s0;
  d_.x.body.q_EB.normalize();
  d_.x.w = w0;
  if (d_.faults.any_stuck)
    for (int k = 0; k < kRotors; ++k)
      if (d_.faults.faults.stuck[k]) d_.x.w[k] = 0.0;
  d_.t = t0;
  d_.forces = ForceBreakdown{};
}

void Plant::updateCut(double h) {
  const CutModel& cm = m_.cut;
  CutState& cs = d_.x.cut;
  if (!cm.branchPresent()) return;
  if (d_.faults.faults.contact_lost) {  // the branch is away from the blade: no kerf, no bark, no cut
    CutModel::loseContact(cs);
    return;
  }
  // Far from the branch: of all below only Touching -> None and the reset of the engagement can
  // happen.
  if (cs.phase != ContactPhase::InKerf && cm.outOfReach(d_.x.body.p_EB_E)) {
    if (cs.phase == ContactPhase::Touching) cs.phase = ContactPhase::None;
    CutModel::clearEngagement(cs);
    return;
  }
  // The blade's point that meets the branch (the tip, or the rim point nearest it), held over the step.
  const Mat3 R_EB = d_.x.body.q_EB.toRotationMatrix();
  cm.contactPoint(d_.x.body.p_EB_E, R_EB, cs.contact_B, cs.cut_dir_B);
  const Vec3 p_T = d_.x.body.p_EB_E + R_EB * cs.contact_B;
  const Vec3 d = cm.radial(p_T);
  const bool on_bark = cm.insideBranch(cs, p_T, d.norm());
  cm.updatePhase(cs, p_T, d, d_.x.saw_speed, on_bark, d_.t);

  // Cut progress (eq 28-29), solved implicitly in the kerf bottom's advance (CutModel::feedRatioImplicit).
  CutModel::clearEngagement(cs);
  if (cs.phase != ContactPhase::InKerf) return;
  const double e_f = cm.penetration(cs, p_T);  // m, tip beyond the kerf bottom
  const double speed_ratio = cm.speedRatio(d_.x.saw_speed);
  if (e_f > 0.0 && speed_ratio > 0.0) {
    const double dA_max = cm.areaStepMax(h, speed_ratio);  // m^2
    const double ratio = cm.feedRatioImplicit(cs.depth, e_f, dA_max);
    cm.advance(cs, ratio, ratio * dA_max, d_.t);
  }
}

PlantStatus Plant::step(const PlantInput& u) {
  const int n = m_.params.integrator.substeps;
  const double h = m_.h;
  const RotorVec w_cmd = commandedSpeeds(m_, d_.faults, u);
  for (int i = 0; i < n; ++i) {
    d_.w_start = d_.x.w;
    rotorStage(m_, d_, w_cmd, m_.decay_none, d_.stage[0]);  // tau = 0 (decay 1: w_start - w_cmd times 1, exact)
    rotorStage(m_, d_, w_cmd, m_.decay_half, d_.stage[1]);  // tau = h/2 (stages 2 and 3)
    rotorStage(m_, d_, w_cmd, m_.decay_full, d_.stage[2]);  // tau = h
    const PlantX x0 = pack(d_.x);
    const PlantX k1 = derivative(m_, d_, x0, 0.0, d_.stage[0], u, i == 0 ? &d_.forces : nullptr);
    const PlantX k2 = derivative(m_, d_, x0 + 0.5 * h * k1, 0.5 * h, d_.stage[1], u, nullptr);
    const PlantX k3 = derivative(m_, d_, x0 + 0.5 * h * k2, 0.5 * h, d_.stage[1], u, nullptr);
    const PlantX k4 = derivative(m_, d_, x0 + h * k3, h, d_.stage[2], u, nullptr);
    const PlantX x1 = x0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (!x1.allFinite()) [[unlikely]] {
      PlantState bad = d_.x;
      unpack(x1, bad);  // only to name the quantity; the state before the step is kept
      d_.non_finite = nonFiniteNames(bad.body, bad.saw_speed);
      return PlantStatus::NonFinite;
    }
    unpack(x1, d_.x);
    d_.x.w = d_.stage[2].w;  // exact ZOH discretisation: w_cmd + (w_start - w_cmd) exp(-h/T)
    d_.t += h;
    updateCut(h);
  }
  return PlantStatus::Ok;
}

}  // namespace amfce
