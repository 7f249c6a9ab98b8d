#include "amfce/sim/mission.hpp"

#include <algorithm>
#include <cmath>

namespace amfce {
namespace {

constexpr double kRecoveryWindow = 5.0;  // s after release counted as the recovery phase
// s: a hold (or the hold after a step) brings the reference to rest on a quintic of at most this
// length and then stays. A segment starts from the reference of the last update, whose velocity
// and acceleration are small but not zero; a quintic of length T that must return to its start
// turns them into excursions growing like T^2 (a 3600 s hold after a take-off went 40 m down).
constexpr double kSettleMax = 10.0;
constexpr double kIntoBark = 0.03;       // m, an `aim` approach aims this far into the bark (stopped at contact)
constexpr double kLandSink = 0.05;       // m, the landing reference ends below the resting height

/// Smoothstep velocity ramp: s(x) = 3x^2 - 2x^3; position integral and derivative.
double rampPos(double x) { return x * x * x - 0.5 * x * x * x * x; }
double rampVel(double x) { return 3.0 * x * x - 2.0 * x * x * x; }
double rampAcc(double x) { return 6.0 * x - 6.0 * x * x; }

}  // namespace

const char* segmentTypeName(SegmentType t) {
  switch (t) {
    case SegmentType::Takeoff: return "takeoff";
    case SegmentType::Hold: return "hold";
    case SegmentType::Goto: return "goto";
    case SegmentType::Step: return "step";
    case SegmentType::Circle: return "circle";
    case SegmentType::Saw: return "saw";
    case SegmentType::Cut: return "cut";
    case SegmentType::Land: return "land";
  }
  return "?";
}

const char* missionPhaseName(MissionPhase p) {
  switch (p) {
    case MissionPhase::Takeoff: return "takeoff";
    case MissionPhase::Flight: return "free_flight";
    case MissionPhase::Approach: return "approach";
    case MissionPhase::Cutting: return "cutting";
    case MissionPhase::Recovery: return "recovery";
    case MissionPhase::Landing: return "landing";
    case MissionPhase::Done: return "done";
  }
  return "?";
}

Mission::Mission(const MissionSpec& spec, const PlantParams& nominal) : spec_(spec), nominal_(nominal) {}

double Mission::plannedDuration() const {
  double T = 0.0;
  for (const Segment& s : spec_.segments) {
    switch (s.type) {
      case SegmentType::Circle:
        T += 2.0 * kPi * s.laps * s.radius / s.speed + s.ramp;
        break;
      case SegmentType::Cut:
        T += s.approach_duration + 2.0 * s.timeout + s.stop_duration;
        break;
      case SegmentType::Land:
        T += s.duration + 1.0;
        break;
      case SegmentType::Saw:
        break;
      default:
        T += s.duration;
    }
  }
  return T;
}

void Mission::start(double t) {
  index_ = 0;
  out_ = MissionOutput{};
  out_.ref.p_E = spec_.start_position;
  out_.ref.psi = spec_.start_yaw;
  saw_ = false;
  t_contact_ = t_release_ = -1.0;
  beginSegment(t);
}

void Mission::fail(const char* reason) {
  out_.failed = true;
  out_.done = true;
  out_.reason = reason;
}

void Mission::setQuintic(double t, const Vec3& p1, double psi1, double T) {
  const Reference& r = out_.ref;
  q_ = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1, psi1, T);
}

void Mission::evalQuintic(double t) {
  const double tau = t - q_.t0;
  const Pva x = q_.x.at(tau), y = q_.y.at(tau), z = q_.z.at(tau), s = q_.psi.at(tau);
  Reference& r = out_.ref;
  r.p_E = Vec3(x.p, y.p, z.p);
  r.v_E = Vec3(x.v, y.v, z.v);
  r.a_E = Vec3(x.a, y.a, z.a);
  r.psi = wrapAngleFast(s.p);
  r.psi_dot = s.v;
  r.psi_ddot = s.a;
}

void Mission::beginSegment(double t) {
  t_seg_ = t;
  if (index_ >= spec_.segments.size()) {
    out_.done = true;
    out_.phase = MissionPhase::Done;
    return;
  }
  const Segment& s = spec_.segments[index_];
  const Reference r = out_.ref;
  switch (s.type) {
    case SegmentType::Takeoff:
      setQuintic(t, Vec3(r.p_E.x(), r.p_E.y(), -s.altitude), r.psi, s.duration);
      break;
    case SegmentType::Hold:
    case SegmentType::Saw:
      setQuintic(t, r.p_E, r.psi, std::min(s.duration, kSettleMax));
      if (s.type == SegmentType::Saw) saw_ = s.saw_on;
      break;
    case SegmentType::Goto:
      setQuintic(t, s.position, s.yaw, s.duration);
      break;
    case SegmentType::Step: {
      // A true step of the reference (for step-response metrics), then a hold.
      out_.ref.p_E += s.offset;
      out_.ref.psi = wrapAngle(out_.ref.psi + s.yaw);
      out_.ref.v_E.setZero();
      out_.ref.a_E.setZero();
      out_.ref.psi_dot = out_.ref.psi_ddot = 0.0;
      setQuintic(t, out_.ref.p_E, out_.ref.psi, std::min(s.duration, kSettleMax));
      break;
    }
    case SegmentType::Circle: {
      const Vec3 d = r.p_E - s.center;
      circle_angle0_ = std::atan2(d.y(), d.x());
      circle_z_ = r.p_E.z();
      circle_omega_ = s.speed / s.radius;
      circle_T_ = 2.0 * kPi * s.laps / circle_omega_ + s.ramp;
      break;
    }
    case SegmentType::Cut: {
      // Approach along the current heading (Section 4.4): to `standoff` before the nominal bark,
      // then a creep at creep_speed until the contact detector fires (updateCut).
      heading_E_ = Vec3(std::cos(r.psi), std::sin(r.psi), 0.0);
      const Mat3 R_yaw = Eigen::AngleAxisd(r.psi, Vec3::UnitZ()).toRotationMatrix();
      const Vec3 tip_E = r.p_E + R_yaw * (nominal_.saw.tip_position - nominal_.vehicle.com_offset);
      const Vec3 axis(nominal_.branch.base.x(), nominal_.branch.base.y(), tip_E.z());
      const Vec3 to_axis = axis - tip_E;
      const double along = to_axis.dot(heading_E_);
      const double rho = 0.5 * nominal_.branch.diameter;
      if (!nominal_.branch.present || along <= rho) {
        fail("the branch is not ahead of the saw along the heading");
        return;
      }
      // Aim the tip at the line through the axis along the heading (removes a lateral offset
      // between the hover point and the branch); stop short of the bark by at most `standoff`
      // (a hover point already closer creeps from where it is).
      const double gap = along - rho;
      // aim: 3 cm into the bark (stopped at contact); creep: `standoff` short of it.
      const Vec3 tip_target = s.approach == ApproachKind::Aim ? Vec3(axis - (rho - kIntoBark) * heading_E_)
                                                              : Vec3(axis - (rho + std::min(s.standoff, gap)) * heading_E_);
      setQuintic(t, r.p_E + (tip_target - tip_E), r.psi, s.approach_duration);
      cut_stage_ = CutStage::Approach;
      attempts_ = 0;
      misses_ = 0;
      line_set_ = false;
      shift_pending_ = false;
      had_contact_ = false;
      await_release_ = false;
      cut_time_ = 0.0;
      t_searched_ = -1.0;
      // Planned feed: the expected cut time K kerf (pi D^2/4) / P_c (eq 28), shortened by feed_factor.
      const double area = kPi * rho * rho;
      t_cut_ = nominal_.branch.wood_constant * nominal_.saw.kerf * area / nominal_.saw.cutting_power;
      feed_speed_ = nominal_.branch.diameter / (s.feed_factor * t_cut_);
      feed_max_ = nominal_.branch.diameter + 0.005;
      break;
    }
    case SegmentType::Land:
      setQuintic(t, Vec3(r.p_E.x(), r.p_E.y(), spec_.start_position.z() + kLandSink), r.psi, s.duration);
      break;
  }
}

const MissionOutput& Mission::update(double t, const MissionSensors& sensors) {
  if (out_.done) return out_;
  // Advance past finished segments (zero-length ones such as `saw` finish at once).
  for (int guard = 0; guard < 64 && index_ < spec_.segments.size(); ++guard) {
    const Segment& s = spec_.segments[index_];
    double end = t_seg_ + s.duration;
    if (s.type == SegmentType::Saw) end = t_seg_;
    if (s.type == SegmentType::Circle) end = t_seg_ + circle_T_;
    if (s.type == SegmentType::Land) end = t_seg_ + s.duration + 1.0;
    if (s.type == SegmentType::Cut) end = (cut_stage_ == CutStage::Stop) ? q_.t0 + q_.x.duration() : 1e300;
    if (t < end) break;
    ++index_;
    beginSegment(end);
    if (out_.done) return out_;
  }
  if (index_ >= spec_.segments.size()) {
    out_.done = true;
    out_.phase = MissionPhase::Done;
    return out_;
  }
  const Segment& s = spec_.segments[index_];
  out_.phase = MissionPhase::Flight;
  out_.rebase_detector = false;
  out_.assume_contact = false;
  out_.reentry = false;
  switch (s.type) {
    case SegmentType::Circle: {
      const double tau = clamp(t - t_seg_, 0.0, circle_T_);
      const double R = s.ramp, w = circle_omega_;
      double ang, angd, angdd;
      if (tau < R) {
        ang = w * R * rampPos(tau / R);
        angd = w * rampVel(tau / R);
        angdd = w * rampAcc(tau / R) / R;
      } else if (tau > circle_T_ - R) {
        const double x = (circle_T_ - tau) / R;
        ang = w * (circle_T_ - R) - w * R * rampPos(x);
        angd = w * rampVel(x);
        angdd = -w * rampAcc(x) / R;
      } else {
        ang = w * R * 0.5 + w * (tau - R);
        angd = w;
        angdd = 0.0;
      }
      const double th = circle_angle0_ + ang;
      const Vec3 er(std::cos(th), std::sin(th), 0.0), et(-std::sin(th), std::cos(th), 0.0);
      Reference& r = out_.ref;
      r.p_E = s.center + s.radius * er;
      r.p_E.z() = circle_z_;
      r.v_E = s.radius * angd * et;
      r.a_E = s.radius * angdd * et - s.radius * angd * angd * er;
      r.psi = wrapAngleFast(th + kPi);  // nose at the tree
      r.psi_dot = angd;
      r.psi_ddot = angdd;
      break;
    }
    case SegmentType::Cut:
      updateCut(t, sensors, s);
      break;
    case SegmentType::Takeoff:
      evalQuintic(t);
      out_.phase = MissionPhase::Takeoff;
      break;
    case SegmentType::Land:
      evalQuintic(t);
      out_.phase = MissionPhase::Landing;
      break;
    default:
      evalQuintic(t);
  }
  if (t_release_ >= 0.0 && t - t_release_ <= kRecoveryWindow && out_.phase != MissionPhase::Landing)
    out_.phase = MissionPhase::Recovery;
  out_.saw_on = saw_;
  return out_;
}

namespace {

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

}  // namespace

double Mission::tipHeight(const MissionSensors& sensors) const {
  return (sensors.p_E + sensors.q_EB * (nominal_.saw.tip_position - nominal_.vehicle.com_offset)).z();
}

void Mission::startCreep(double t) {
  cut_stage_ = CutStage::Creep;
  t_creep_ = t;
  t_searched_ = -1.0;
  creep_start_E_ = out_.ref.p_E;
  creep_limit_ = -1.0;
  if (!line_set_) {
    line_start_E_ = creep_start_E_;
    line_set_ = true;
  }
  q_ = PoseQuintic(t, out_.ref.p_E, Vec3::Zero(), Vec3::Zero(), out_.ref.psi, 0.0, out_.ref.p_E, out_.ref.psi, 1e-3);
}

void Mission::backOff(double t, const Vec3& p1, double T) {
  cut_stage_ = CutStage::BackOff;
  setQuintic(t, p1, out_.ref.psi, T);
  evalQuintic(t);
}

void Mission::stopReference(double t, double T) {
  // A smooth stop from the current reference: it comes to rest half its speed x T further on.
  const Reference r = out_.ref;
  const Vec3 p1 = r.p_E + 0.5 * T * r.v_E;
  q_ = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1, r.psi, T);
  evalQuintic(t);
}

void Mission::lostKerf(double t, const Segment& s) {
  if (attempts_ >= s.retries) {
    fail("the blade lost the kerf");
    return;
  }
  // The blade lost the kerf: back off and creep again.
  ++attempts_;
  const Reference r = out_.ref;
  q_ = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, r.p_E - s.backoff_distance * heading_E_, r.psi,
                   kLostBackOffTime);
  cut_stage_ = CutStage::BackOff;
  evalQuintic(t);
  out_.phase = MissionPhase::Approach;
}

void Mission::updateCut(double t, const MissionSensors& sensed, const Segment& s) {
  out_.phase = MissionPhase::Approach;
  // After the mission itself decided the blade is out of the kerf (it fell out of it, below), the
  // detector's contact that it has not released yet is the old one: a new contact needs a release
  // first.
  MissionSensors sensors = sensed;
  if (await_release_) {
    if (!sensed.contact) await_release_ = false;
    sensors.contact = false;
  }
  if (cut_stage_ == CutStage::Stop) {
    evalQuintic(t);
    out_.phase = MissionPhase::Flight;
    return;
  }
  if (cut_stage_ == CutStage::Approach) {
    evalQuintic(t);
    if (s.approach == ApproachKind::Aim) {
      if (!sensors.contact && t - t_seg_ > s.approach_duration + s.timeout) {
        fail("no contact with the branch");
        return;
      }
    } else if (t >= q_.t0 + q_.x.duration() && !sensors.contact) {
      startCreep(t);
    }
  }
  if (cut_stage_ == CutStage::BackOff) {
    evalQuintic(t);
    if (t < q_.t0 + q_.x.duration()) return;
    if (shift_pending_) {  // clear of the branch: now sideways to the next line
      shift_pending_ = false;
      backOff(t, shift_to_E_, kShiftTime);
      return;
    }
    startCreep(t);
  }
  if (cut_stage_ == CutStage::Creep || cut_stage_ == CutStage::Approach || cut_stage_ == CutStage::Dwell) {
    if (cut_stage_ == CutStage::Dwell) {
      evalQuintic(t);
      // A vehicle that has not moved on along the heading since the release is still held: the
      // branch is there and the release was false (the push faded in the kerf, the saw cutting
      // ahead of the feed). Free flight with the blade in the slot fights the slot's vertical
      // hold, so the mission takes the contact back on that evidence and feeds on (the detector
      // with it: MissionOutput::assume_contact).
      // Once it has lurched it stays lurched (the free-flight loop may bring it back to the stop).
      if ((sensors.p_E - dwell_p_E_).dot(heading_E_) >= kLurch) dwell_lurched_ = true;
      if (!sensors.contact && !sensors.contact_exact && !dwell_lurched_ && t - t_dwell_ > kHeldDwell) {
        sensors.contact = true;
        out_.assume_contact = true;
      } else if (!sensors.contact && t - t_dwell_ > kLostDwell) {
        // Not back: creep on along the heading from where the vehicle is (never behind it, which
        // would drag a blade still in the slot backwards). A branch that swung away and returns
        // meets the blade there and the detector's re-entry test finds it (MissionOutput::reentry);
        // a branch that is gone is not found within the search (below: the stop after a lost kerf).
        if (attempts_ >= s.retries) {
          fail("the blade lost the kerf");
          return;
        }
        ++attempts_;
        const double ahead = (sensors.p_E - out_.ref.p_E).dot(heading_E_);  // m
        if (ahead > 0.0) out_.ref.p_E += ahead * heading_E_;
        startCreep(t);
        // Past the branch's far side (from the first contact, as the lurch test below) there is
        // nothing left to find.
        const double far_side = nominal_.branch.diameter + kThroughMargin;  // m
        creep_limit_ = std::max(0.0, far_side - (out_.ref.p_E - contact_p_E_).dot(heading_E_));
      }
    }
    if (cut_stage_ == CutStage::Creep) {
      double f, fd, fdd;
      creepProfile(t - t_creep_, s.creep_speed, kCreepRamp, f, fd, fdd);
      const double limit = creep_limit_ >= 0.0 ? std::min(creep_limit_, s.search_distance) : s.search_distance;
      if (f >= limit) {
        f = limit;
        fd = fdd = 0.0;
        if (t_searched_ < 0.0) t_searched_ = t;
      }
      out_.ref.p_E = creep_start_E_ + f * heading_E_;
      out_.ref.v_E = fd * heading_E_;
      out_.ref.a_E = fdd * heading_E_;
      out_.ref.psi_dot = out_.ref.psi_ddot = 0.0;
      out_.reentry = creep_limit_ >= 0.0;  // creeping on after a lost kerf
    }
    if (sensors.contact) {
      cut_stage_ = CutStage::Feed;
      if (!had_contact_) {
        t_contact_ = t;
        contact_p_E_ = sensors.p_E;
        contact_tip_z_ = tipHeight(sensors);
      }
      had_contact_ = true;
      t_feed_ = t;
      out_.mode = FlightMode::Cutting;
      // Stop where the saw met the bark: along the heading at the vehicle's own (estimated)
      // position, which a controller with a tracking error reaches ahead of or behind its
      // reference; the feed adds to it.
      const Reference r = out_.ref;
      Vec3 at_bark = Vec3::Zero();  // aim: from the reference
      if (s.approach == ApproachKind::Creep) {
        const Vec3 e_E = sensors.p_E - r.p_E;
        at_bark = e_E.dot(heading_E_) * heading_E_ + Vec3(0.0, 0.0, e_E.z());
      }
      const Vec3 p1 = r.p_E + at_bark + 0.5 * s.stop_duration * r.v_E;
      q_ = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1, r.psi, s.stop_duration);
      evalQuintic(t);
    } else if (cut_stage_ != CutStage::Dwell && t_searched_ >= 0.0 && t - t_searched_ > kSearchDwell) {
      if (had_contact_) {
        // A lost kerf, searched again and not found: the branch is gone (it broke off).
        t_release_ = t;
        cut_stage_ = CutStage::Stop;
        stopReference(t, s.stop_duration);
        out_.phase = MissionPhase::Flight;
        return;
      }
      if (attempts_ >= s.retries) {
        fail("no contact with the branch");
        return;
      }
      ++attempts_;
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
      backOff(t, creep_start_E_, kBackOffTime);
    }
    return;
  }
  // Feed along the heading at the planned speed, ramped in smoothly (continuous acceleration).
  out_.phase = MissionPhase::Cutting;
  evalQuintic(t);
  const double tau = t - t_feed_, R = std::max(s.ramp, 1e-3) * 0.25;
  double f, fd, fdd;
  creepProfile(tau, feed_speed_, R, f, fd, fdd);
  if (f > feed_max_) { f = feed_max_; fd = fdd = 0.0; }
  out_.ref.p_E += f * heading_E_;
  out_.ref.v_E += fd * heading_E_;
  out_.ref.a_E += fdd * heading_E_;
  const bool lurched = (sensors.p_E - contact_p_E_).dot(heading_E_) > nominal_.branch.diameter + kThroughMargin;
  const bool fell_out = std::fabs(tipHeight(sensors) - contact_tip_z_) > kKerfHeightError;
  if (!sensors.contact || lurched || fell_out) {
    if (sensors.contact) {
      await_release_ = true;
      out_.rebase_detector = true;
    }
    cut_time_ += t - t_feed_;
    out_.mode = FlightMode::FreeFlight;
    if (lurched || (!fell_out && cut_time_ >= kThroughShare * t_cut_)) {
      // Through: the branch has fallen away. Smooth stop from the current reference (Recovery).
      t_release_ = t;
      cut_stage_ = CutStage::Stop;
      stopReference(t, s.stop_duration);
      out_.phase = MissionPhase::Recovery;
    } else if (!fell_out) {
      // Too early for the cut to be through, the blade still at the kerf's height: stop and wait
      // for the contact to come back (above) before creeping on.
      cut_stage_ = CutStage::Dwell;
      t_dwell_ = t;
      dwell_p_E_ = sensors.p_E;
      dwell_lurched_ = false;
      stopReference(t, s.stop_duration);
      out_.phase = MissionPhase::Approach;
    } else {
      lostKerf(t, s);
    }
  } else if (t - t_feed_ > s.timeout) {
    fail("the cut did not finish");
  }
}

RigidBodyState startState(const MissionSpec& spec) {
  RigidBodyState s0;
  s0.p_EB_E = spec.start_position;
  s0.q_EB = quaternionFromEuler({0.0, 0.0, spec.start_yaw});
  return s0;
}

// --- Built-in scenarios (the same missions as scenarios/*.yaml) ---

MissionSpec hoverMission() {
  MissionSpec m;
  auto seg = [](SegmentType t, double d) { Segment s; s.type = t; s.duration = d; return s; };
  Segment to = seg(SegmentType::Takeoff, 5.0);
  to.altitude = 2.0;
  m.segments.push_back(to);
  m.segments.push_back(seg(SegmentType::Hold, 5.0));
  for (const Vec3& d : {Vec3(0.5, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, -0.5)}) {
    Segment st = seg(SegmentType::Step, 6.0);
    st.offset = d;
    m.segments.push_back(st);
  }
  Segment yaw = seg(SegmentType::Step, 6.0);
  yaw.yaw = 30.0 / kDegPerRad;
  m.segments.push_back(yaw);
  m.segments.push_back(seg(SegmentType::Land, 5.0));
  return m;
}

MissionSpec circleMission() {
  MissionSpec m;
  m.start_position = Vec3(-4.0, 0.0, -0.35);
  m.start_yaw = 0.0;  // nose at the tree at the origin
  auto seg = [](SegmentType t, double d) { Segment s; s.type = t; s.duration = d; return s; };
  Segment to = seg(SegmentType::Takeoff, 6.0);
  to.altitude = 3.0;
  m.segments.push_back(to);
  m.segments.push_back(seg(SegmentType::Hold, 3.0));
  Segment c = seg(SegmentType::Circle, 0.0);
  c.center = Vec3::Zero();
  c.radius = 4.0;
  c.speed = 0.6;
  c.laps = 1.0;
  c.ramp = 4.0;
  m.segments.push_back(c);
  m.segments.push_back(seg(SegmentType::Hold, 3.0));
  m.segments.push_back(seg(SegmentType::Land, 6.0));
  return m;
}

MissionSpec cutMission() {
  // The cut of cutIdealMission() with the vehicle's own contact detection: the approach creeps
  // along the heading from 8 cm short of the nominal bark until the detector fires, with a search.
  MissionSpec m = cutIdealMission();
  for (Segment& g : m.segments)
    if (g.type == SegmentType::Cut) {
      g.approach = ApproachKind::Creep;
      g.approach_duration = 3.0;
    }
  return m;
}

MissionSpec cutIdealMission() {
  // Timeline of Section 4.4: free flight 0-29 s, contact near 30 s, cut ~4 s, recovery after 34 s.
  MissionSpec m;
  auto seg = [](SegmentType t, double d) { Segment s; s.type = t; s.duration = d; return s; };
  Segment to = seg(SegmentType::Takeoff, 6.0);
  to.altitude = 2.1;  // CoM 2.1 m, saw tip 2.0 m above the ground
  m.segments.push_back(to);
  m.segments.push_back(seg(SegmentType::Hold, 2.0));
  Segment go = seg(SegmentType::Goto, 14.0);
  go.position = Vec3(3.6, 0.0, -2.1);  // 0.385 m between the saw tip and the bark
  m.segments.push_back(go);
  m.segments.push_back(seg(SegmentType::Hold, 1.0));
  Segment saw = seg(SegmentType::Saw, 0.0);
  saw.saw_on = true;
  m.segments.push_back(saw);
  m.segments.push_back(seg(SegmentType::Hold, 2.0));  // blade spin-up
  Segment cut = seg(SegmentType::Cut, 0.0);
  cut.approach_duration = 5.0;
  m.segments.push_back(cut);
  m.segments.push_back(seg(SegmentType::Hold, 2.0));
  Segment off = seg(SegmentType::Saw, 0.0);
  off.saw_on = false;
  m.segments.push_back(off);
  Segment back = seg(SegmentType::Goto, 4.0);
  back.position = Vec3(2.6, 0.0, -2.1);
  m.segments.push_back(back);
  m.segments.push_back(seg(SegmentType::Hold, 2.0));
  m.segments.push_back(seg(SegmentType::Land, 6.0));
  return m;
}

}  // namespace amfce
