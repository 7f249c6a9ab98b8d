#include "amfce/model/cut_model.hpp"

namespace amfce {
namespace {

/// Area of a circular segment of radius rho cut to depth c in [0, 2 rho] (m^2).
double segmentArea(double rho, double c) {
  c = clamp(c, 0.0, 2.0 * rho);
  const double a = rho - c;
  return rho * rho * std::acos(clamp(a / rho, -1.0, 1.0)) - a * std::sqrt(std::max(0.0, 2.0 * rho * c - c * c));
}

}  // namespace

CutModel::CutModel(const PlantParams& p, const Airframe& af) : sp_(p.saw), br_(p.branch), ct_(p.contact) {
  hold_.stiffness = ct_.stiffness;
  hold_.damping = ct_.damping;
  ct_.kerfModelKind(hold_.physical);
  hold_.friction = ct_.kerf_friction;
  hold_.slip_speed = ct_.kerf_slip_speed;
  rho_b_ = 0.5 * br_.diameter;
  total_area_ = kPi * rho_b_ * rho_b_;
  reach_ = (af.saw_tip_B.norm() + 0.5 * br_.diameter) * (1.0 + 1e-6) + 1e-6;
  cut_dir_B_ = -(af.saw.spin_axis_B.cross(af.saw_tip_B - af.saw_hub_B)).normalized();
  rim_ = ct_.contact_point == "rim";
  hub_B_ = af.saw_hub_B;
  tip_B_ = af.saw_tip_B;
  spin_B_ = af.saw.spin_axis_B;
  blade_r_ = sp_.blade_radius;
}

void CutModel::contactPoint(const Vec3& p_EB_E, const Mat3& R_EB, Vec3& contact_B, Vec3& cut_dir_B) const {
  contact_B = tip_B_;
  cut_dir_B = cut_dir_B_;
  if (!rim_) return;
  constexpr double kRimArc = 1.0472;  // rad, 60 deg either side of straight ahead (the boom and frame behind)
  const Vec3 hub_E = p_EB_E + R_EB * hub_B_;
  const Vec3 to_axis_B = R_EB.transpose() * Vec3(br_.base.x() - hub_E.x(), br_.base.y() - hub_E.y(), 0.0);
  const Vec3 in_plane = to_axis_B - to_axis_B.dot(spin_B_) * spin_B_;  // the blade's plane (horizontal)
  const double n = in_plane.norm();
  if (n < 1e-9) return;
  double a = std::atan2(in_plane.y(), in_plane.x());  // from X_B, about Z_B (the blade spins about -Z_B)
  a = clamp(a, -kRimArc, kRimArc);
  const Vec3 u(std::cos(a), std::sin(a), 0.0);
  contact_B = hub_B_ + blade_r_ * u;
  cut_dir_B = -(spin_B_.cross(u)).normalized();
}

double CutModel::advanceSawSpeed(double s0, double h, bool saw_on, const CutState& cs, double force_scale) const {
  const double a1 = sawTorques(s0, saw_on, cs, force_scale).acc;
  const double a2 = sawTorques(s0 + 0.5 * h * a1, saw_on, cs, force_scale).acc;
  const double a3 = sawTorques(s0 + 0.5 * h * a2, saw_on, cs, force_scale).acc;
  const double a4 = sawTorques(s0 + h * a3, saw_on, cs, force_scale).acc;
  return s0 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
}

CutEvent CutModel::updatePhase(CutState& cs, const Vec3& p_T, const Vec3& d, double saw_speed, bool on_bark,
                               double t) const {
  const double rho = d.norm();
  if (cs.phase == ContactPhase::InKerf) {
    const double behind = (p_T - cs.entry_point_E).dot(cs.feed_dir_E);
    if (behind < -ct_.release_distance) {  // pulled out of the kerf
      cs.phase = ContactPhase::None;
      return CutEvent::LeftKerf;
    }
    return CutEvent::None;
  }
  if (!cs.branch_cut && on_bark && rho > 1e-9) {
    // The blade re-enters an existing kerf only at its height and from its side; elsewhere a
    // started cut is bark like any other (one kerf per branch), unless contact.recut.
    const bool old_kerf = cs.cut_area > 0.0;
    const bool into_old_kerf = old_kerf && std::fabs(p_T.z() - cs.z_cut) <= 0.5 * sp_.kerf &&
                               (-d / rho).dot(cs.feed_dir_E) > std::cos(0.2);
    // contact.recut: a blade that meets the bark away from the started kerf starts a new one
    // there (the started one is abandoned: its cross-section no longer counts).
    const bool fresh = !old_kerf || (ct_.recut && !into_old_kerf);
    if (running(saw_speed) && (fresh || into_old_kerf)) {
      cs.phase = ContactPhase::InKerf;
      if (fresh) {  // a new kerf
        // Along the radius from the bark inwards; but a branch that swings back after a
        // contact_loss meets a blade whose tip may be deep in it (past the axis, where the radius
        // points backwards): the blade goes on cutting the way it cut before.
        if (!(cs.branch_away && old_kerf)) cs.feed_dir_E = -d / rho;
        cs.entry_point_E = Vec3(br_.base.x(), br_.base.y(), p_T.z()) - rho_b_ * cs.feed_dir_E;
        cs.z_cut = p_T.z();
        cs.depth = 0.0;
        cs.cut_area = 0.0;
      }
      if (cs.branch_away) {
        // The branch swings back after a contact_loss fault and meets the spinning blade wherever
        // the tip is now, possibly on past the kerf bottom (the tip moved on along the feed): the
        // kerf bottom is taken at the tip (the wood in its path counts as cut) instead of a spring
        // pressed that far into the wood at once.
        const double advance = (p_T - cs.entry_point_E).dot(cs.feed_dir_E);  // m
        if (advance > cs.depth) {
          cs.depth = std::min(advance, 0.999 * br_.diameter);
          cs.cut_area = std::max(cs.cut_area, segmentArea(rho_b_, cs.depth));
        }
        cs.branch_away = false;
      }
      if (cs.t_contact < 0.0) cs.t_contact = t;
      return CutEvent::EnteredKerf;
    }
    cs.phase = ContactPhase::Touching;
  } else if (cs.phase == ContactPhase::Touching && !on_bark) {
    cs.phase = ContactPhase::None;
  }
  return CutEvent::None;
}

double CutModel::feedRatioImplicit(double depth, double e_f, double dA_max) const {
  const double c = depth;
  const double chord = std::max(2.0 * std::sqrt(std::max(0.0, c * (br_.diameter - c))), sp_.kerf);  // m
  const double k_over_F = hold_.stiffness / std::max(ct_.engage_force, 1e-9);
  const double g = dA_max / chord * k_over_F;
  const double dc = std::min(dA_max / chord, g * e_f / (1.0 + g));  // m, the kerf bottom's advance
  return clamp(k_over_F * (e_f - dc), 0.0, 1.0);
}

bool CutModel::advance(CutState& cs, double feed_ratio, double dA, double t) const {
  cs.feed_ratio = feed_ratio;
  cs.engaged = feed_ratio > 0.0;
  cs.cut_area += dA;
  if (cs.cut_area >= total_area_) {
    cs.cut_area = total_area_;
    cs.depth = br_.diameter;
    cs.release(t, false);
    return true;
  }
  cs.depth = depthFromArea(cs.cut_area, cs.depth);
  return false;
}

double CutModel::depthFromArea(double area, double guess) const {
  const double rho = rho_b_;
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

bool CutModel::breakOff(CutState& cs, const Vec3& p_T, double t) const {
  if (!br_.present || cs.branch_cut) return false;
  if (cs.cut_area <= 0.0) cs.z_cut = clamp(p_T.z(), -br_.height, 0.0);  // no kerf yet: breaks at the tip
  cs.release(t, true);
  return true;
}

}  // namespace amfce
