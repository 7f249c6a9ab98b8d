#include "amfce/sim/mission.hpp"

#include <stdexcept>

namespace amfce {
namespace {

constexpr double kRecoveryWindow = 5.0;  // s after release counted as the recovery phase
constexpr int kMaxSegmentsPerStep = 64;  // segments that may end within one control period (zero-length ones)

}  // namespace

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

Mission::Mission(const MissionSpec& spec, const PlantParams& nominal) : spec_(spec), nominal_(nominal) {
  for (std::size_t i = 0; i < spec_.segments.size(); ++i) {
    const Segment& s = spec_.segments[i];
    const SegmentKind* k = findSegmentKind(s.type);
    if (k == nullptr)
      throw std::invalid_argument("mission segment " + std::to_string(i) + ": type '" + s.type + "' is not registered");
    kinds_.push_back(k);
    runners_.push_back(k->make());
  }
  m_.spec = &spec_;
  m_.nominal = &nominal_;
}

double Mission::plannedDuration() const {
  double T = 0.0;
  for (std::size_t i = 0; i < spec_.segments.size(); ++i) T += kinds_[i]->planned_duration(spec_.segments[i]);
  return T;
}

void Mission::start(double t) {
  index_ = 0;
  m_.out = MissionOutput{};
  m_.out.ref.p_E = spec_.start_position;
  m_.out.ref.psi = spec_.start_yaw;
  m_.saw = false;
  m_.t_contact = m_.t_release = -1.0;
  m_.retries = 0;
  beginSegment(t);
}

void Mission::beginSegment(double t) {
  m_.t_seg = t;
  if (index_ >= spec_.segments.size()) {
    m_.out.done = true;
    m_.out.phase = MissionPhase::Done;
    return;
  }
  runners_[index_]->begin(m_, spec_.segments[index_], t);
}

const MissionOutput& Mission::update(double t, const MissionSensors& sensors) {
  MissionOutput& out = m_.out;
  if (out.done) return out;
  // Advance past finished segments (zero-length ones such as `saw` finish at once).
  for (int guard = 0; guard < kMaxSegmentsPerStep && index_ < spec_.segments.size(); ++guard) {
    const double end = runners_[index_]->end(m_, spec_.segments[index_]);
    if (t < end) break;
    ++index_;
    beginSegment(end);
    if (out.done) return out;
  }
  if (index_ >= spec_.segments.size()) {
    out.done = true;
    out.phase = MissionPhase::Done;
    return out;
  }
  out.phase = MissionPhase::Flight;
  out.rebase_detector = false;
  out.assume_contact = false;
  out.reentry = false;
  runners_[index_]->update(m_, spec_.segments[index_], t, sensors);
  if (m_.t_release >= 0.0 && t - m_.t_release <= kRecoveryWindow && out.phase != MissionPhase::Landing)
    out.phase = MissionPhase::Recovery;
  out.saw_on = m_.saw;
  return out;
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
  auto seg = [](const char* type, double d) { Segment s = makeSegment(type); s.duration = d; return s; };
  Segment to = seg("takeoff", 5.0);
  to.altitude = 2.0;
  m.segments.push_back(to);
  m.segments.push_back(seg("hold", 5.0));
  for (const Vec3& d : {Vec3(0.5, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, -0.5)}) {
    Segment st = seg("step", 6.0);
    st.offset = d;
    m.segments.push_back(st);
  }
  Segment yaw = seg("step", 6.0);
  yaw.yaw = 30.0 / kDegPerRad;
  m.segments.push_back(yaw);
  m.segments.push_back(seg("land", 5.0));
  return m;
}

MissionSpec circleMission() {
  MissionSpec m;
  m.start_position = Vec3(-4.0, 0.0, -0.35);
  m.start_yaw = 0.0;  // nose at the tree at the origin
  auto seg = [](const char* type, double d) { Segment s = makeSegment(type); s.duration = d; return s; };
  Segment to = seg("takeoff", 6.0);
  to.altitude = 3.0;
  m.segments.push_back(to);
  m.segments.push_back(seg("hold", 3.0));
  Segment c = seg("circle", 0.0);
  c.center = Vec3::Zero();
  c.radius = 4.0;
  c.speed = 0.6;
  c.laps = 1.0;
  c.ramp = 4.0;
  m.segments.push_back(c);
  m.segments.push_back(seg("hold", 3.0));
  m.segments.push_back(seg("land", 6.0));
  return m;
}

MissionSpec cutMission() {
  // The cut of cutIdealMission() with the vehicle's own contact detection: the approach creeps
  // along the heading from 8 cm short of the nominal bark until the detector fires, with a search.
  MissionSpec m = cutIdealMission();
  for (Segment& g : m.segments)
    if (findSegmentKind(g.type)->cuts) {
      g.approach = ApproachKind::Creep;
      g.approach_duration = 3.0;
    }
  return m;
}

MissionSpec cutIdealMission() {
  // Timeline of Section 4.4: free flight 0-29 s, contact near 30 s, cut ~4 s, recovery after 34 s.
  MissionSpec m;
  auto seg = [](const char* type, double d) { Segment s = makeSegment(type); s.duration = d; return s; };
  Segment to = seg("takeoff", 6.0);
  to.altitude = 2.1;  // CoM 2.1 m, saw tip 2.0 m above the ground
  m.segments.push_back(to);
  m.segments.push_back(seg("hold", 2.0));
  Segment go = seg("goto", 14.0);
  go.position = Vec3(3.6, 0.0, -2.1);  // 0.385 m between the saw tip and the bark
  m.segments.push_back(go);
  m.segments.push_back(seg("hold", 1.0));
  Segment saw = seg("saw", 0.0);
  saw.saw_on = true;
  m.segments.push_back(saw);
  m.segments.push_back(seg("hold", 2.0));  // blade spin-up
  Segment cut = seg("cut", 0.0);
  cut.approach_duration = 5.0;
  m.segments.push_back(cut);
  m.segments.push_back(seg("hold", 2.0));
  Segment off = seg("saw", 0.0);
  off.saw_on = false;
  m.segments.push_back(off);
  Segment back = seg("goto", 4.0);
  back.position = Vec3(2.6, 0.0, -2.1);
  m.segments.push_back(back);
  m.segments.push_back(seg("hold", 2.0));
  m.segments.push_back(seg("land", 6.0));
  return m;
}

}  // namespace amfce
