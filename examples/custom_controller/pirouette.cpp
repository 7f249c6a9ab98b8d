// A segment type of one's own: `pirouette`, a turn in place about the vertical by `yaw_deg`
// (default one full turn) in `duration`, on a quintic (rest to rest, continuous acceleration).
// Registered at start-up: any scenario file this program reads may then say
//   - {type: pirouette, yaw_deg: 360, duration: 8}
// and `list` names it with its keys (docs/api.md, "Where extensions go").
#include <memory>

#include <amfce/sim/segment.hpp>

namespace {

class PirouetteRunner final : public amfce::SegmentRunner {
 public:
  void begin(amfce::MissionState& m, const amfce::Segment& s, double t) override {
    // From the reference the previous segment left: same place, the yaw turned by s.yaw.
    m.setQuintic(t, m.out.ref.p_E, m.out.ref.psi + s.yaw, s.duration);
  }
  double end(const amfce::MissionState& m, const amfce::Segment& s) const override { return m.t_seg + s.duration; }
  void update(amfce::MissionState& m, const amfce::Segment&, double t, const amfce::MissionSensors&) override {
    m.evalQuintic(t);
  }
};

amfce::SegmentKind pirouette() {
  amfce::SegmentKind k;
  k.name = "pirouette";
  k.summary = "turn in place by `yaw_deg` in `duration`";
  k.fields = {{"yaw_deg", &amfce::Segment::yaw, amfce::closed(-720.0, 720.0), "deg", true},
              {"duration", &amfce::Segment::duration, amfce::open(0.0, 600.0), "s"}};
  k.defaults = [](amfce::Segment& s) {
    s.yaw = 2.0 * amfce::kPi;
    s.duration = 8.0;
  };
  k.planned_duration = [](const amfce::Segment& s) { return s.duration; };
  k.make = [] { return std::make_unique<PirouetteRunner>(); };
  return k;
}

}  // namespace

AMFCE_REGISTER_SEGMENT(pirouette, pirouette());
