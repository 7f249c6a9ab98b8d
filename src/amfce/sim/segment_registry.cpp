#include <stdexcept>

#include "amfce/core/named_registry.hpp"
#include "amfce/sim/segment.hpp"
#include "amfce/sim/segments/builtin.hpp"

namespace amfce {

void MissionState::setQuintic(double t, const Vec3& p1_E, double psi1, double T) {
  const Reference& r = out.ref;
  q = PoseQuintic(t, r.p_E, r.v_E, r.a_E, r.psi, r.psi_dot, p1_E, psi1, T);
}

void MissionState::evalQuintic(double t) {
  const double tau = t - q.t0;
  const Pva x = q.x.at(tau), y = q.y.at(tau), z = q.z.at(tau), s = q.psi.at(tau);
  Reference& r = out.ref;
  r.p_E = Vec3(x.p, y.p, z.p);
  r.v_E = Vec3(x.v, y.v, z.v);
  r.a_E = Vec3(x.a, y.a, z.a);
  r.psi = wrapAngleFast(s.p);
  r.psi_dot = s.v;
  r.psi_ddot = s.a;
}

void MissionState::fail(const char* reason) {
  out.failed = true;
  out.done = true;
  out.reason = reason;
}

namespace {

/// The built-ins, then the types registered by a user.
class Registry {
 public:
  Registry() {
    for (SegmentKind k : {segments::takeoff(), segments::hold(), segments::goTo(), segments::step(),
                          segments::circle(), segments::saw(), segments::cut(), segments::land()})
      add(std::move(k));
  }

  void add(SegmentKind k) {
    const std::string what = "segment type '" + k.name + "'";
    kinds_.add(std::move(k), what, [&what](const SegmentKind& e) {
      if (!e.planned_duration) throw std::invalid_argument(what + ": planned_duration is empty");
      if (!e.make) throw std::invalid_argument(what + ": the runner factory is empty");
      checkSpecFields(what, e.fields, {"type"});
    });
  }

  const NamedRegistry<SegmentKind>& kinds() const { return kinds_; }

 private:
  NamedRegistry<SegmentKind> kinds_;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerSegmentKind(SegmentKind kind) { registry().add(std::move(kind)); }
const SegmentKind* findSegmentKind(std::string_view name) { return registry().kinds().find(name); }
std::vector<std::string> segmentKindNames() { return registry().kinds().names(); }

Segment makeSegment(const std::string& type) {
  const SegmentKind* k = findSegmentKind(type);
  if (k == nullptr) throw std::invalid_argument("segment type '" + type + "': not registered");
  Segment s;
  s.type = type;
  if (k->defaults) k->defaults(s);
  return s;
}

bool missionCuts(const MissionSpec& mission) {
  for (const Segment& s : mission.segments) {
    const SegmentKind* k = findSegmentKind(s.type);
    if (k != nullptr && k->cuts) return true;
  }
  return false;
}

}  // namespace amfce
