// Contact and release of the saw from the vehicle's own signals (the `detection` group): the
// mission and the controller switch to and from the cutting mode on what this detector says,
// never on the plant's contact state (docs/control.md, "Contact detection").
//
// The signal is the feed-axis force residual: what the accelerometer says the body feels along
// X_B, minus what the controller's model says its rotors and ducts gave it over the same period,
//   r = m f_Bx - F_x,applied        (N, B frame; f_B the specific force, m the nominal mass)
// so r is the external force along the heading (the branch's push is r < 0). A slow baseline
// (low-pass, frozen while in contact and for at most 0.2 s while a push builds up) takes out what the model gets wrong at rest
// (accelerometer bias estimate, drag, duct thrust error); the push p = -(r_fast - r_base).
// Contact: the saw is commanded on and running (ESC reading) and p > force_on for on_time (a
// switched-off blade spinning down and the landing gear touching the ground are not a cut). Release: the whole
// external force (all three axes of the residual, baseline removed: the kerf's walls hold the
// blade across the feed too) is below force_off while the vehicle's own drive along the feed (its thrust and the pull of its
// tilt, D = F_x,applied - m g sin(theta): the model's force on the body along X_B apart from the
// branch) exceeds it by drive_margin, for off_time: it pushes and nothing pushes back (the lurch
// of a cut through, or a blade out of the kerf). A small push while the vehicle does not drive is
// no evidence either way and keeps the contact, and so does anything in the first hold_time after
// the contact (the impact's rebound, before the feed force has built up: docs/control.md).
// Both are debounced by counts of control steps; no heap, no I/O.
#pragma once

#include <cstdint>
#include <string>

#include "amfce/core/math.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/core/text.hpp"

namespace amfce {

struct DetectionParams {
  /// How the vehicle knows it is in the cut: "signals" (this detector, on the IMU and the saw's
  /// ESC) or "ideal" (a perfect contact sensor: the paper's idealised setting). "auto": ideal with
  /// sensing.profile ideal, signals with the vehicle's own sensors (rtk, mocap).
  std::string method = "auto";
  double force_on = 4.0;          // N, push along the feed that declares contact
  double force_off = 2.5;         // N, external force below which the contact is over
  double on_time = 0.004;         // s, the push must last this long above force_on
  double off_time = 0.02;         // s, ... and this long below force_off
  double drive_margin = 0.5;      // N, the drive must exceed the push by this for a release
  double hold_time = 1.0;         // s after a contact with no release decision
  double filter = 150.0;          // rad/s, first-order low-pass of the residual (IMU noise)
  double baseline_filter = 2.0;   // rad/s, the slow baseline (frozen while in contact)
  double saw_running = 0.5;       // -, share of saw.speed_ref the ESC must read for a contact

  template <class V>
  void visit(V& v) {
    v.field("method", method, {finite(), "", "auto | signals | ideal"});
    v.field("force_on", force_on, {closed(0.1, 200.0), "N", "default (measured, docs/control.md)"});
    v.field("force_off", force_off, {closed(0.0, 200.0), "N", "default (measured, docs/control.md)"});
    v.field("on_time", on_time, {closed(0.0, 1.0), "s", "default"});
    v.field("off_time", off_time, {closed(0.0, 1.0), "s", "default"});
    v.field("drive_margin", drive_margin, {closed(0.0, 200.0), "N", "default (measured, docs/control.md)"});
    v.field("hold_time", hold_time, {closed(0.0, 10.0), "s", "default (controller.switch_blend)"});
    v.field("filter", filter, {closed(1.0, 5000.0), "rad/s", "default"});
    v.field("baseline_filter", baseline_filter, {closed(0.01, 100.0), "rad/s", "default"});
    v.field("saw_running", saw_running, {closed(0.0, 1.0), "-", "default (the kerf needs > 0.5, docs/model.md)"});
  }
  void check(ProblemList& p, const std::string& prefix) const {
    if (method != "auto" && method != "signals" && method != "ideal")
      p.add({prefix + "method", quoted(method), "must be one of auto, signals, ideal"});
    p.require(force_off < force_on, prefix + "force_off", force_off, "must be < detection.force_on");
  }
};

/// What the detector reads in one control step: only what the vehicle measures or commands.
struct ContactSignals {
  double t = 0.0;                         // s
  Vec3 specific_force_B = Vec3::Zero();   // m/s^2, accelerometer minus its estimated bias, B
  Vec3 thrust_applied_B = Vec3::Zero();   // N, B: the controller's model of its rotors' force over the last period
  Quat q_EB = Quat::Identity();           // the estimated attitude
  double saw_speed = 0.0;                 // rad/s, the saw's ESC reading
  bool saw_on = false;                    // the saw is commanded on (a blade spinning down cuts nothing)
  bool contact_switch = false;            // a perfect contact sensor's reading (method ideal only)
};

class ContactDetector {
 public:
  /// mass: the controller's nominal mass (kg); dt: the control period (s); saw_speed_ref (rad/s);
  /// gravity (m/s^2); ideal: decide from ContactSignals::contact_switch (a perfect sensor) instead.
  void configure(const DetectionParams& p, double mass, double dt, double saw_speed_ref, double gravity,
                 bool ideal = false);
  bool ideal() const { return ideal_; }
  void reset();
  /// Out of contact now, on other evidence (the mission's: the blade left the kerf's height or the
  /// vehicle advanced past the branch), and the present residual as the new baseline: an impact
  /// that shifted the estimate's accelerometer bias (0.5 m/s^2 measured after a 130 N knock)
  /// would otherwise hold the push above force_off and the contact for good. Nothing with the
  /// perfect sensor (method ideal), whose switch decides alone.
  void rebase(double t);
  /// In contact now, on other evidence (the mission's: after a release too early for a cut
  /// through the vehicle did not lurch on, so the branch still holds it): a contact decision at t,
  /// with its hold_time, and the baseline frozen as in any contact. Nothing with the perfect
  /// sensor (method ideal).
  void assumeContact(double t);
  /// The mission's word that the blade is where the branch's kerf was (it creeps on after a lost
  /// kerf): until told otherwise, contact is an external force of force_on along the feed or
  /// normal to the blade's plane (X_B, Z_B), not only a push along the feed. A branch that came
  /// back holds the blade in its slot with little push along the feed (the kerf bottom where the
  /// tip now is) but 5-15 N vertically, and free flight cannot push along the feed against that
  /// hold. Sideways (Y_B) a kerf holds by friction alone, and a side gust pushes there.
  void expectReentry(bool on) { reentry_ = on; }
  /// One control step; returns in_contact().
  bool update(const ContactSignals& s);
  bool inContact() const { return contact_; }
  /// N, the push along the feed, baseline removed (>= 0 when the branch pushes back).
  double push() const { return push_; }
  /// N, the magnitude of the external force (baseline removed), the release test's measure.
  double force() const { return force_; }
  /// N, the vehicle's own drive along X_B (thrust and tilt), the release test's condition.
  double drive() const { return drive_; }
  /// s, time of the latest contact / release decision (-1 before the first).
  double contactTime() const { return t_contact_; }
  double releaseTime() const { return t_release_; }
  int contacts() const { return contacts_; }  // decisions "contact" since reset

 private:
  DetectionParams p_{};
  double mass_ = 1.0, dt_ = 1e-3, saw_min_ = 0.0, gravity_ = 9.81;
  double b_fast_ = 1.0, b_base_ = 0.0;
  int n_on_ = 1, n_off_ = 1;
  bool first_ = true, ideal_ = false, reentry_ = false;
  Vec3 r_fast_ = Vec3::Zero(), r_base_ = Vec3::Zero();  // N, B
  double push_ = 0.0, drive_ = 0.0, force_ = 0.0;
  int count_ = 0;
  double frozen_ = 0.0;  // s the baseline has been frozen for
  bool contact_ = false;
  double t_contact_ = -1.0, t_release_ = -1.0;
  int contacts_ = 0;
};

}  // namespace amfce
