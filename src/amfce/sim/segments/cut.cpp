// The cut segment (Section 4.4): approach the branch along the heading, meet the bark (aimed at
// it, or creeping until the contact detector fires, with a sideways search after a miss), feed
// through it at the planned speed in the cutting mode, and stop after the release. A lost kerf
// (the release too early for a cut through) waits for the branch and creeps on; the mission's own
// evidence (the vehicle's lurch, the tip's height) overrules a detector that still says contact.
#include <algorithm>
#include <cmath>

#include "amfce/sim/segments/builtin.hpp"

namespace amfce::segments {
namespace {

constexpr double kIntoBark = 0.03;      // m, an `aim` approach aims this far into the bark (stopped at contact)
constexpr double kCreepRamp = 0.5;      // s, the creep's speed ramp
constexpr double kSearchDwell = 0.5;    // s at the end of a search before backing off
constexpr double kBackOffTime = 2.0;    // s, the back-off after a miss (to the creep's start)
constexpr double kShiftTime = 1.0;      // s, the sideways move to the next creep line
constexpr double kLostBackOffTime = 0.5;  // s, the back-off after a lost kerf
// After a lost kerf (a release too early for a cut through, the blade still at the kerf's height)
// the reference stops and the mission waits this long for the branch to come back (a bounce, or a
// branch the wind swung away) before it creeps on from where it is, no further than the branch's
// far side (a branch back in its place holds the blade in the slot with no push along the feed:
// the detector's re-entry test finds it, MissionOutput::reentry). Backing off with the blade
// still in the slot dragged it out along the kerf in free flight, against the slot's vertical
// hold (docs/control.md, "A lost kerf waits, then creeps on").
constexpr double kLostDwell = 1.0;       // s
constexpr double kHeldDwell = 0.3;       // s before a vehicle that did not lurch on takes the contact back (below)
constexpr double kLurch = 0.005;         // m along the heading since the release: a lurch
constexpr double kThroughShare = 0.5;   // a release after less than this share of the expected cut time is a lost kerf
// The vehicle's lurch: an estimated advance along the heading of more than the nominal diameter
// plus this since the first contact can only be a cut through, whatever the detector says (a
// rotor fault the controller's thrust model does not know keeps the force residual from vanishing;
// the force feed would then push on into the open).
constexpr double kThroughMargin = 0.05;  // m
// A kerf holds the blade's height within millimetres: a saw tip whose estimated height is this far
// from where it met the bark is not in one, whatever the detector says (its first second after a
// contact gives no release: a blade knocked out of the kerf then would keep the cutting mode on a
// vehicle that nothing holds). Above the estimate's error (rtk: 1-2 cm, plus 0.5 deg on the 2 m
// boom).
constexpr double kKerfHeightError = 0.08;  // m

/// Distance (m) along a smooth-start constant-speed profile: speed v reached over R (s), tau (s) in.
void creepProfile(double tau, double v, double R, double& f, double& fd, double& fdd) {
  if (tau <= 0.0) {
    f = fd = fdd = 0.0;
  } else if (tau < R) {
    f = v * R * rampPos(tau / R);
    fd = v * rampVel(tau / R);
    fdd = v * rampAcc(tau / R) / R;
  } else {
    f = v * (tau - 0.5 * R);
    fd = v;
    fdd = 0.0;
  }
}

class CutRunner final : public SegmentRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override;
  double end(const MissionState& m, const Segment&) const override {
    return stage_ == Stage::Stop ? m.quinticEnd() : 1e300;
  }
  void update(MissionState& m, const Segment& s, double t, const MissionSensors& sensed) override;

 private:
  enum class Stage : std::uint8_t { Approach, Creep, BackOff, Feed, Dwell, Stop };

  /// The approach's quintic; false when the step is over (the aimed approach found nothing).
  bool approach(MissionState& m, const Segment& s, double t, const MissionSensors& sensors);
  /// The back-off's quintic; false while it runs (or turns into the sideways shift).
  bool backingOff(MissionState& m, double t);
  /// Approach, creep and dwell: the reference until the contact, the search after a miss.
  void seek(MissionState& m, const Segment& s, double t, MissionSensors& sensors);
  /// The wait after a lost kerf; false when the mission failed.
  bool dwell(MissionState& m, const Segment& s, double t, MissionSensors& sensors);
  void creepReference(MissionState& m, const Segment& s, double t);
  void onContact(MissionState& m, const Segment& s, double t, const MissionSensors& sensors);
  void onSearchEnd(MissionState& m, const Segment& s, double t);
  /// Feeding through the branch in the cutting mode, until the release.
  void feed(MissionState& m, const Segment& s, double t, const MissionSensors& sensors);

  /// The estimated height (E z, m) of the nominal saw tip.
  double tipHeight(const MissionState& m, const MissionSensors& sensors) const {
    const PlantParams& p = *m.nominal;
    return (sensors.p_E + sensors.q_EB * (p.saw.tip_position - p.vehicle.com_offset)).z();
  }
  void startCreep(MissionState& m, double t);
  void backOff(MissionState& m, double t, const Vec3& p1, double T);
  void stopReference(MissionState& m, double t, double T);
  /// A lost kerf: back off `backoff_distance` along the heading and creep again (or fail after
  /// `retries` attempts).
  void lostKerf(MissionState& m, const Segment& s, double t);

  Stage stage_ = Stage::Approach;
  Vec3 heading_E_ = Vec3::UnitX();
  double feed_speed_ = 0.0, feed_max_ = 0.0, t_cut_ = 0.0;  // m/s, m, s: the planned feed and the expected cut time
  double t_creep_ = 0.0, t_feed_ = 0.0, t_searched_ = -1.0;  // s: creep start, feed start, end of the search
  double t_dwell_ = 0.0;  // s, start of the wait after a lost kerf (Stage::Dwell)
  Vec3 dwell_p_E_ = Vec3::Zero();  // m, E: the estimated position there
  bool dwell_lurched_ = false;     // the vehicle moved on along the heading since (kLurch)
  double cut_time_ = 0.0;  // s in the cut over all attempts
  Vec3 creep_start_E_ = Vec3::Zero();  // m, E: the reference where the latest creep began
  double creep_limit_ = -1.0;          // m, a shorter search than search_distance (-1: none)
  bool await_release_ = false;         // the mission left the kerf on its own: ignore the detector's contact until it releases
  Vec3 contact_p_E_ = Vec3::Zero();    // m, E: the estimated position at the first contact
  double contact_tip_z_ = 0.0;         // m, E: the estimated height of the saw tip at the first contact
  Vec3 line_start_E_ = Vec3::Zero();   // m, E: where the first creep began (the sweep's centre line)
  bool line_set_ = false;
  int misses_ = 0;
  bool shift_pending_ = false;  // after a back-off straight back: move sideways to shift_to_E_
  Vec3 shift_to_E_ = Vec3::Zero();
  bool had_contact_ = false;
};

void CutRunner::begin(MissionState& m, const Segment& s, double t) {
  // Approach along the current heading (Section 4.4): to `standoff` before the nominal bark,
  // then a creep at creep_speed until the contact detector fires (update).
  const PlantParams& nominal = *m.nominal;
  const Reference r = m.out.ref;
  heading_E_ = Vec3(std::cos(r.psi), std::sin(r.psi), 0.0);
  const Mat3 R_yaw = Eigen::AngleAxisd(r.psi, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 tip_E = r.p_E + R_yaw * (nominal.saw.tip_position - nominal.vehicle.com_offset);
  const Vec3 axis(nominal.branch.base.x(), nominal.branch.base.y(), tip_E.z());
  const Vec3 to_axis = axis - tip_E;
  const double along = to_axis.dot(heading_E_);
  const double rho = 0.5 * nominal.branch.diameter;
  if (!nominal.branch.present || along <= rho) {
    m.fail("the branch is not ahead of the saw along the heading");
    return;
  }
  // Aim the tip at the line through the axis along the heading (removes a lateral offset
  // between the hover point and the branch); stop short of the bark by at most `standoff`
  // (a hover point already closer creeps from where it is).
  const double gap = along - rho;
  // aim: 3 cm into the bark (stopped at contact); creep: `standoff` short of it.
  const Vec3 tip_target = s.approach == ApproachKind::Aim ? Vec3(axis - (rho - kIntoBark) * heading_E_)
                                                          : Vec3(axis - (rho + std::min(s.standoff, gap)) * heading_E_);
  m.setQuintic(t, r.p_E + (tip_target - tip_E), r.psi, s.approach_duration);
  stage_ = Stage::Approach;
  m.retries = 0;
  misses_ = 0;
  line_set_ = false;
  shift_pending_ = false;
  had_contact_ = false;
  await_release_ = false;
  cut_time_ = 0.0;
  t_searched_ = -1.0;
  // Planned feed: the expected cut time K kerf (pi D^2/4) / P_c (eq 28), shortened by feed_factor.
  const double area = kPi * rho * rho;
  t_cut_ = nominal.branch.wood_constant * nominal.saw.kerf * area / nominal.saw.cutting_power;
  feed_speed_ = nominal.branch.diameter / (s.feed_factor * t_cut_);
  feed_max_ = nominal.branch.diameter + 0.005;
}

void CutRunner::startCreep(MissionState& m, double t) {
  stage_ = Stage::Creep;
  t_creep_ = t;
  t_searched_ = -1.0;
  creep_start_E_ = m.out.ref.p_E;
  creep_limit_ = -1.0;
  if (!line_set_) {
    line_start_E_ = creep_start_E_;
    line_set_ = true;
  }
  const Reference& r = m.out.ref;
  m.q = PoseQuintic(t, r.p_E, Vec3::Zero(), Vec3::Zero(), r.psi, 0.0, r.p_E, r.psi, 1e-3);
}

void CutRunner::backOff(MissionState& m, double t, const Vec3& p1, double T) {
  stage_ = Stage::BackOff;
  m.setQuintic(t, p1, m.out.ref.psi, T);
  m.evalQuintic(t);
}

void CutRunner::stopReference(MissionState& m, double t, double T) {
  // A smooth stop from the current reference: it comes to rest half its speed x T further on.
  const Reference r = m.out.ref;
  const Vec3 p1 = r.p_E + 0.5 * T * r.v_E;
  m.q = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1, r.psi, T);
  m.evalQuintic(t);
}

void CutRunner::lostKerf(MissionState& m, const Segment& s, double t) {
  if (m.retries >= s.retries) {
    m.fail("the blade lost the kerf");
    return;
  }
  // The blade lost the kerf: back off and creep again.
  ++m.retries;
  const Reference r = m.out.ref;
  m.q = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, r.p_E - s.backoff_distance * heading_E_, r.psi,
                    kLostBackOffTime);
  stage_ = Stage::BackOff;
  m.evalQuintic(t);
  m.out.phase = MissionPhase::Approach;
}

void CutRunner::update(MissionState& m, const Segment& s, double t, const MissionSensors& sensed) {
  m.out.phase = MissionPhase::Approach;
  // After the mission itself decided the blade is out of the kerf (it fell out of it, in feed()),
  // the detector's contact that it has not released yet is the old one: a new contact needs a
  // release first.
  MissionSensors sensors = sensed;
  if (await_release_) {
    if (!sensed.contact) await_release_ = false;
    sensors.contact = false;
  }
  if (stage_ == Stage::Stop) {
    m.evalQuintic(t);
    m.out.phase = MissionPhase::Flight;
    return;
  }
  if (stage_ == Stage::Approach && !approach(m, s, t, sensors)) return;
  if (stage_ == Stage::BackOff && !backingOff(m, t)) return;
  if (stage_ == Stage::Feed) {
    feed(m, s, t, sensors);
    return;
  }
  seek(m, s, t, sensors);
}

bool CutRunner::approach(MissionState& m, const Segment& s, double t, const MissionSensors& sensors) {
  m.evalQuintic(t);
  if (s.approach == ApproachKind::Aim) {
    if (!sensors.contact && t - m.t_seg > s.approach_duration + s.timeout) {
      m.fail("no contact with the branch");
      return false;
    }
  } else if (t >= m.quinticEnd() && !sensors.contact) {
    startCreep(m, t);
  }
  return true;
}

bool CutRunner::backingOff(MissionState& m, double t) {
  m.evalQuintic(t);
  if (t < m.quinticEnd()) return false;
  if (shift_pending_) {  // clear of the branch: now sideways to the next line
    shift_pending_ = false;
    backOff(m, t, shift_to_E_, kShiftTime);
    return false;
  }
  startCreep(m, t);
  return true;
}

void CutRunner::seek(MissionState& m, const Segment& s, double t, MissionSensors& sensors) {
  if (stage_ == Stage::Dwell && !dwell(m, s, t, sensors)) return;
  if (stage_ == Stage::Creep) creepReference(m, s, t);
  if (sensors.contact) {
    onContact(m, s, t, sensors);
  } else if (stage_ != Stage::Dwell && t_searched_ >= 0.0 && t - t_searched_ > kSearchDwell) {
    onSearchEnd(m, s, t);
  }
}

bool CutRunner::dwell(MissionState& m, const Segment& s, double t, MissionSensors& sensors) {
  m.evalQuintic(t);
  // A vehicle that has not moved on along the heading since the release is still held: the
  // branch is there and the release was false (the push faded in the kerf, the saw cutting
  // ahead of the feed). Free flight with the blade in the slot fights the slot's vertical
  // hold, so the mission takes the contact back on that evidence and feeds on (the detector
  // with it: MissionOutput::assume_contact).
  // Once it has lurched it stays lurched (the free-flight loop may bring it back to the stop).
  if ((sensors.p_E - dwell_p_E_).dot(heading_E_) >= kLurch) dwell_lurched_ = true;
  if (!sensors.contact && !sensors.contact_exact && !dwell_lurched_ && t - t_dwell_ > kHeldDwell) {
    sensors.contact = true;
    m.out.assume_contact = true;
  } else if (!sensors.contact && t - t_dwell_ > kLostDwell) {
    // Not back: creep on along the heading from where the vehicle is (never behind it, which
    // would drag a blade still in the slot backwards). A branch that swung away and returns
    // meets the blade there and the detector's re-entry test finds it (MissionOutput::reentry);
    // a branch that is gone is not found within the search (onSearchEnd: the stop after a lost
    // kerf).
    if (m.retries >= s.retries) {
      m.fail("the blade lost the kerf");
      return false;
    }
    ++m.retries;
    const double ahead = (sensors.p_E - m.out.ref.p_E).dot(heading_E_);  // m
    if (ahead > 0.0) m.out.ref.p_E += ahead * heading_E_;
    startCreep(m, t);
    // Past the branch's far side (from the first contact, as the lurch test in feed()) there is
    // nothing left to find.
    const double far_side = m.nominal->branch.diameter + kThroughMargin;  // m
    creep_limit_ = std::max(0.0, far_side - (m.out.ref.p_E - contact_p_E_).dot(heading_E_));
  }
  return true;
}

void CutRunner::creepReference(MissionState& m, const Segment& s, double t) {
  double f, fd, fdd;
  creepProfile(t - t_creep_, s.creep_speed, kCreepRamp, f, fd, fdd);
  const double limit = creep_limit_ >= 0.0 ? std::min(creep_limit_, s.search_distance) : s.search_distance;
  if (f >= limit) {
    f = limit;
    fd = fdd = 0.0;
    if (t_searched_ < 0.0) t_searched_ = t;
  }
  Reference& r = m.out.ref;
  r.p_E = creep_start_E_ + f * heading_E_;
  r.v_E = fd * heading_E_;
  r.a_E = fdd * heading_E_;
  r.psi_dot = r.psi_ddot = 0.0;
  m.out.reentry = creep_limit_ >= 0.0;  // creeping on after a lost kerf
}

void CutRunner::onContact(MissionState& m, const Segment& s, double t, const MissionSensors& sensors) {
  stage_ = Stage::Feed;
  if (!had_contact_) {
    m.t_contact = t;
    contact_p_E_ = sensors.p_E;
    contact_tip_z_ = tipHeight(m, sensors);
  }
  had_contact_ = true;
  t_feed_ = t;
  m.out.mode = FlightMode::Cutting;
  // Stop where the saw met the bark: along the heading at the vehicle's own (estimated)
  // position, which a controller with a tracking error reaches ahead of or behind its
  // reference; the feed adds to it.
  const Reference r = m.out.ref;
  Vec3 at_bark = Vec3::Zero();  // aim: from the reference
  if (s.approach == ApproachKind::Creep) {
    const Vec3 e_E = sensors.p_E - r.p_E;
    at_bark = e_E.dot(heading_E_) * heading_E_ + Vec3(0.0, 0.0, e_E.z());
  }
  const Vec3 p1 = r.p_E + at_bark + 0.5 * s.stop_duration * r.v_E;
  m.q = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1, r.psi, s.stop_duration);
  m.evalQuintic(t);
}

void CutRunner::onSearchEnd(MissionState& m, const Segment& s, double t) {
  if (had_contact_) {
    // A lost kerf, searched again and not found: the branch is gone (it broke off).
    m.t_release = t;
    stage_ = Stage::Stop;
    stopReference(m, t, s.stop_duration);
    m.out.phase = MissionPhase::Flight;
    return;
  }
  if (m.retries >= s.retries) {
    m.fail("no contact with the branch");
    return;
  }
  ++m.retries;
  // A miss: the branch is beside the blade (position and heading errors, the branch's own
  // uncertainty). Back to the centre line's start, shifted sideways: +1, -1, +2, -2, ... steps.
  ++misses_;
  const int k = (misses_ + 1) / 2;
  const double side = (misses_ % 2 == 1) ? 1.0 : -1.0;
  const Vec3 lateral_E(-heading_E_.y(), heading_E_.x(), 0.0);
  // Straight back along the creep's own line first (a sideways move near the branch would
  // sweep the blade into it from the side), then sideways.
  shift_to_E_ = line_start_E_ + side * k * s.sweep_step * lateral_E;
  shift_pending_ = true;
  backOff(m, t, creep_start_E_, kBackOffTime);
}

void CutRunner::feed(MissionState& m, const Segment& s, double t, const MissionSensors& sensors) {
  // Feed along the heading at the planned speed, ramped in smoothly (continuous acceleration).
  m.out.phase = MissionPhase::Cutting;
  m.evalQuintic(t);
  const double tau = t - t_feed_, R = std::max(s.ramp, 1e-3) * 0.25;
  double f, fd, fdd;
  creepProfile(tau, feed_speed_, R, f, fd, fdd);
  if (f > feed_max_) { f = feed_max_; fd = fdd = 0.0; }
  m.out.ref.p_E += f * heading_E_;
  m.out.ref.v_E += fd * heading_E_;
  m.out.ref.a_E += fdd * heading_E_;
  const bool lurched = (sensors.p_E - contact_p_E_).dot(heading_E_) > m.nominal->branch.diameter + kThroughMargin;
  const bool fell_out = std::fabs(tipHeight(m, sensors) - contact_tip_z_) > kKerfHeightError;
  if (sensors.contact && !lurched && !fell_out) {
    if (t - t_feed_ > s.timeout) m.fail("the cut did not finish");
    return;
  }
  if (sensors.contact) {
    await_release_ = true;
    m.out.rebase_detector = true;
  }
  cut_time_ += t - t_feed_;
  m.out.mode = FlightMode::FreeFlight;
  if (lurched || (!fell_out && cut_time_ >= kThroughShare * t_cut_)) {
    // Through: the branch has fallen away. Smooth stop from the current reference (Recovery).
    m.t_release = t;
    stage_ = Stage::Stop;
    stopReference(m, t, s.stop_duration);
    m.out.phase = MissionPhase::Recovery;
  } else if (!fell_out) {
    // Too early for the cut to be through, the blade still at the kerf's height: stop and wait
    // for the contact to come back (dwell) before creeping on.
    stage_ = Stage::Dwell;
    t_dwell_ = t;
    dwell_p_E_ = sensors.p_E;
    dwell_lurched_ = false;
    stopReference(m, t, s.stop_duration);
    m.out.phase = MissionPhase::Approach;
  } else {
    lostKerf(m, s, t);
  }
}

}  // namespace

SegmentKind cut() {
  return {"cut",
          "approach the branch along the heading, cut through it, stop after the release",
          {{"approach",
            SpecChoice<Segment>{{"aim", "creep"},
                                [](Segment& s, int i) { s.approach = i == 0 ? ApproachKind::Aim : ApproachKind::Creep; }}},
           {"approach_duration", &Segment::approach_duration, open(0.0, 600.0), "s"},
           {"standoff", &Segment::standoff, closed(0.0, 2.0), "m"},
           {"creep_speed", &Segment::creep_speed, closed(0.001, 1.0), "m/s"},
           {"search_distance", &Segment::search_distance, closed(0.01, 5.0), "m"},
           {"retries", &Segment::retries, closed(0.0, 20.0), "-"},
           {"sweep_step", &Segment::sweep_step, closed(0.0, 1.0), "m"},
           {"backoff_distance", &Segment::backoff_distance, closed(0.0, 2.0), "m"},
           {"feed_factor", &Segment::feed_factor, closed(0.1, 2.0), "-"},
           {"timeout", &Segment::timeout, open(0.0, 3600.0), "s"},
           {"stop_duration", &Segment::stop_duration, open(0.0, 60.0), "s"},
           {"ramp", &Segment::ramp, open(0.0, 60.0), "s"}},
          // It ends on the release event (or its timeout); `duration` is not used.
          [](Segment& s) { s.duration = 0.0; },
          // Every wait at its limit: the approach, the search up to the timeout, the cut up to
          // the timeout, the stop.
          [](const Segment& s) { return s.approach_duration + 2.0 * s.timeout + s.stop_duration; },
          // Under the nominal parameters the two timeouts give way to the expected cut time
          // K kerf (pi D^2 / 4) / P_c (eq 28).
          [](const Segment& s, const PlantParams& p) {
            const BranchParams& b = p.branch;
            const double t_cut = b.wood_constant * p.saw.kerf * kPi * 0.25 * b.diameter * b.diameter / p.saw.cutting_power;
            return 2.0 * s.timeout - t_cut;
          },
          true,
          [] { return std::make_unique<CutRunner>(); }};
}

}  // namespace amfce::segments
