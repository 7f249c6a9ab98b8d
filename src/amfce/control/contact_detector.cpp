#include "amfce/control/contact_detector.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {

void ContactDetector::configure(const DetectionParams& p, double mass, double dt, double saw_speed_ref,
                                double gravity, bool ideal) {
  p_ = p;
  ideal_ = ideal;
  gravity_ = gravity;
  mass_ = mass;
  dt_ = dt;
  saw_min_ = p.saw_running * saw_speed_ref;
  b_fast_ = -std::expm1(-p.filter * dt);  // exact discretisation of the first-order lags
  b_base_ = -std::expm1(-p.baseline_filter * dt);
  n_on_ = std::max(1, static_cast<int>(std::lround(p.on_time / dt)));
  n_off_ = std::max(1, static_cast<int>(std::lround(p.off_time / dt)));
  reset();
}

void ContactDetector::reset() {
  first_ = true;
  r_fast_.setZero();
  r_base_.setZero();
  push_ = drive_ = force_ = 0.0;
  count_ = 0;
  frozen_ = 0.0;
  contact_ = false;
  reentry_ = false;
  t_contact_ = t_release_ = -1.0;
  contacts_ = 0;
}

void ContactDetector::rebase(double t) {
  if (ideal_) return;
  if (contact_) t_release_ = t;
  contact_ = false;
  count_ = 0;
  frozen_ = 0.0;
  r_base_ = r_fast_;
  push_ = force_ = 0.0;
}

void ContactDetector::assumeContact(double t) {
  if (ideal_ || contact_) return;
  contact_ = true;
  count_ = 0;
  t_contact_ = t;
  ++contacts_;
}

bool ContactDetector::update(const ContactSignals& s) {
  const Vec3 r = mass_ * s.specific_force_B - s.thrust_applied_B;  // N, B: the external force
  if (first_) {
    r_fast_ = r_base_ = r;
    first_ = false;
  }
  r_fast_ += b_fast_ * (r - r_fast_);
  const Vec3 ext = r_fast_ - r_base_;  // N, B: the external force, baseline removed
  push_ = -ext.x();
  force_ = ext.norm();
  // Gravity along X_B: (R_EB^T e_z)_x g = -g sin(theta); the drive is the model's force along X_B.
  const Vec3 down_B = s.q_EB.conjugate() * Vec3::UnitZ();
  drive_ = s.thrust_applied_B.x() + mass_ * gravity_ * down_B.x();
  if (ideal_) {  // a perfect contact sensor: the residual above is only logged
    if (s.contact_switch && !contact_) {
      t_contact_ = s.t;
      ++contacts_;
    }
    if (!s.contact_switch && contact_) t_release_ = s.t;
    contact_ = s.contact_switch;
    return contact_;
  }
  if (!contact_) {
    const bool armed = s.saw_on && s.saw_speed > saw_min_;
    // Re-entry: the kerf's hold, in the blade's own plane's normal (Z_B) and along the feed (X_B);
    // not sideways (Y_B), where a kerf holds by friction alone and a side gust pushes.
    const double evidence = reentry_ ? std::sqrt(ext.x() * ext.x() + ext.z() * ext.z()) : push_;  // N
    const bool candidate = evidence > p_.force_on && armed;
    count_ = candidate ? count_ + 1 : 0;
    // The baseline follows while nothing is building up. A push above half the threshold with the
    // saw armed freezes it for at most kFreeze (a contact builds up within tens of ms, so it cannot
    // hide in the baseline; an offset that stays, such as the drag of a steady wind, is absorbed).
    constexpr double kFreeze = 0.2;  // s
    const bool building = armed && push_ >= 0.5 * p_.force_on;
    frozen_ = building ? frozen_ + dt_ : 0.0;
    if (!building || frozen_ > kFreeze) r_base_ += b_base_ * (r_fast_ - r_base_);
    if (count_ >= n_on_) {
      contact_ = true;
      count_ = 0;
      t_contact_ = s.t;
      ++contacts_;
    }
  } else {
    const bool held = s.t - t_contact_ < p_.hold_time - 1e-9;
    count_ = (!held && force_ < p_.force_off && drive_ - push_ > p_.drive_margin) ? count_ + 1 : 0;
    if (count_ >= n_off_) {
      contact_ = false;
      count_ = 0;
      t_release_ = s.t;
    }
  }
  return contact_;
}

}  // namespace amfce
