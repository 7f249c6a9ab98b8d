// The segments that fly one quintic from the reference the previous segment left (continuous
// through acceleration): takeoff, hold, goto, step, saw, land.
#include <algorithm>

#include "amfce/sim/segments/builtin.hpp"

namespace amfce::segments {
namespace {

// s: a hold (or the hold after a step) brings the reference to rest on a quintic of at most this
// length and then stays. A segment starts from the reference of the last update, whose velocity
// and acceleration are small but not zero; a quintic of length T that must return to its start
// turns them into excursions growing like T^2 (a 3600 s hold after a take-off went 40 m down).
constexpr double kSettleMax = 10.0;
constexpr double kLandSink = 0.05;  // m, the landing reference ends below the resting height
constexpr double kLandSettle = 1.0;  // s after the landing quintic before the segment ends

constexpr Bound kDuration = closed(0.0, kMaxScenarioTime);
constexpr Bound kPositiveDuration{0.0, kMaxScenarioTime, true, false};

/// Follows the quintic its begin() set, in one phase, for `duration`.
class QuinticRunner : public SegmentRunner {
 public:
  explicit QuinticRunner(MissionPhase phase = MissionPhase::Flight) : phase_(phase) {}
  double end(const MissionState& m, const Segment& s) const override { return m.t_seg + s.duration; }
  void update(MissionState& m, const Segment&, double t, const MissionSensors&) override {
    m.evalQuintic(t);
    m.out.phase = phase_;
  }

 private:
  MissionPhase phase_;
};

class TakeoffRunner final : public QuinticRunner {
 public:
  TakeoffRunner() : QuinticRunner(MissionPhase::Takeoff) {}
  void begin(MissionState& m, const Segment& s, double t) override {
    const Reference& r = m.out.ref;
    m.setQuintic(t, Vec3(r.p_E.x(), r.p_E.y(), -s.altitude), r.psi, s.duration);
  }
};

class HoldRunner : public QuinticRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override {
    m.setQuintic(t, m.out.ref.p_E, m.out.ref.psi, std::min(s.duration, kSettleMax));
  }
};

class GotoRunner final : public QuinticRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override { m.setQuintic(t, s.position, s.yaw, s.duration); }
};

class StepRunner final : public QuinticRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override {
    // A true step of the reference (for step-response metrics), then a hold.
    Reference& r = m.out.ref;
    r.p_E += s.offset;
    r.psi = wrapAngle(r.psi + s.yaw);
    r.v_E.setZero();
    r.a_E.setZero();
    r.psi_dot = r.psi_ddot = 0.0;
    m.setQuintic(t, r.p_E, r.psi, std::min(s.duration, kSettleMax));
  }
};

/// Switches the saw and ends at once (the hold it begins is what the next segment starts from).
class SawRunner final : public HoldRunner {
 public:
  void begin(MissionState& m, const Segment& s, double t) override {
    HoldRunner::begin(m, s, t);
    m.saw = s.saw_on;
  }
  double end(const MissionState& m, const Segment&) const override { return m.t_seg; }
};

class LandRunner final : public QuinticRunner {
 public:
  LandRunner() : QuinticRunner(MissionPhase::Landing) {}
  void begin(MissionState& m, const Segment& s, double t) override {
    const Reference& r = m.out.ref;
    m.setQuintic(t, Vec3(r.p_E.x(), r.p_E.y(), m.spec->start_position.z() + kLandSink), r.psi, s.duration);
  }
  double end(const MissionState& m, const Segment& s) const override { return m.t_seg + s.duration + kLandSettle; }
};

double ownDuration(const Segment& s) { return s.duration; }

}  // namespace

SegmentKind takeoff() {
  return {"takeoff",
          "climb on a quintic to `altitude` above the start",
          {{"altitude", &Segment::altitude, open(0.0, 1000.0), "m"},
           {"duration", &Segment::duration, kPositiveDuration, "s"}},
          {},
          ownDuration,
          {},
          false,
          [] { return std::make_unique<TakeoffRunner>(); }};
}

SegmentKind hold() {
  return {"hold",
          "come to rest where the reference is and stay",
          {{"duration", &Segment::duration, kDuration, "s"}},
          {},
          ownDuration,
          {},
          false,
          [] { return std::make_unique<HoldRunner>(); }};
}

SegmentKind goTo() {
  return {"goto",
          "a quintic to `position` (m, NED) and `yaw_deg` in `duration`",
          {{"position", &Segment::position, closed(-1e4, 1e4), "m", false, "required; a goto needs [x, y, z] in m (NED)"},
           {"yaw_deg", &Segment::yaw, closed(-360.0, 360.0), "deg", true},
           {"duration", &Segment::duration, kPositiveDuration, "s"}},
          {},
          ownDuration,
          {},
          false,
          [] { return std::make_unique<GotoRunner>(); }};
}

SegmentKind step() {
  return {"step",
          "a step of the reference by `offset` (m, NED) and `yaw_deg`, then a hold for `duration`",
          {{"offset", &Segment::offset, closed(-100.0, 100.0), "m"},
           {"yaw_deg", &Segment::yaw, closed(-180.0, 180.0), "deg", true},
           {"duration", &Segment::duration, kDuration, "s"}},
          {},
          ownDuration,
          {},
          false,
          [] { return std::make_unique<StepRunner>(); }};
}

SegmentKind saw() {
  return {"saw",
          "the saw on or off (`on`); takes no time",
          {{"on", &Segment::saw_on, {}, "", false, "required; true or false"}},
          [](Segment& s) { s.duration = 0.0; },
          [](const Segment&) { return 0.0; },
          {},
          false,
          [] { return std::make_unique<SawRunner>(); }};
}

SegmentKind land() {
  return {"land",
          "descend on a quintic in `duration` to below the resting height",
          {{"duration", &Segment::duration, kPositiveDuration, "s"}},
          {},
          [](const Segment& s) { return s.duration + kLandSettle; },
          {},
          false,
          [] { return std::make_unique<LandRunner>(); }};
}

}  // namespace amfce::segments
