#include <deque>
#include <mutex>
#include <stdexcept>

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

bool validName(const std::string& name) {
  if (name.empty()) return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

class Registry {
 public:
  Registry() {
    for (SegmentKind k : {segments::takeoff(), segments::hold(), segments::goTo(), segments::step(),
                          segments::circle(), segments::saw(), segments::cut(), segments::land()})
      add(std::move(k));
  }

  void add(SegmentKind k) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const std::string what = "segment type '" + k.name + "'";
    if (!validName(k.name)) throw std::invalid_argument(what + ": a name must be non-empty and of [a-z0-9_] only");
    for (const SegmentKind& x : kinds_)
      if (x.name == k.name) throw std::invalid_argument(what + ": already registered");
    if (!k.planned_duration) throw std::invalid_argument(what + ": planned_duration is empty");
    if (!k.make) throw std::invalid_argument(what + ": the runner factory is empty");
    for (std::size_t i = 0; i < k.fields.size(); ++i) {
      const std::string& key = k.fields[i].key;
      if (key == "type" || !validName(key))
        throw std::invalid_argument(what + ", field '" + key + "': a key must be of [a-z0-9_] and not 'type'");
      for (std::size_t j = 0; j < i; ++j)
        if (k.fields[j].key == key) throw std::invalid_argument(what + ", field '" + key + "': declared twice");
    }
    kinds_.push_back(std::move(k));
  }

  const SegmentKind* find(std::string_view name) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const SegmentKind& k : kinds_)
      if (k.name == name) return &k;
    return nullptr;
  }

  std::vector<std::string> names() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> v;
    for (const SegmentKind& k : kinds_) v.push_back(k.name);
    return v;
  }

 private:
  mutable std::mutex mutex_;
  std::deque<SegmentKind> kinds_;  // a deque: entries never move (findSegmentKind's pointers)
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerSegmentKind(SegmentKind kind) { registry().add(std::move(kind)); }
const SegmentKind* findSegmentKind(std::string_view name) { return registry().find(name); }
std::vector<std::string> segmentKindNames() { return registry().names(); }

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
