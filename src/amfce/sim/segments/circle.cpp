// The circle segment: `laps` around `center` at `radius` and `speed`, the nose at the centre,
// the speed ramped in and out over `ramp` (the free-flight experiment around the tree, Section 4.3).
#include <cmath>

#include "amfce/sim/segments/builtin.hpp"

namespace amfce::segments {
namespace {

double circleDuration(const Segment& s) { return 2.0 * kPi * s.laps * s.radius / s.speed + s.ramp; }

class CircleRunner final : public SegmentRunner {
 public:
  void begin(MissionState& m, const Segment& s, double) override {
    const Vec3 d = m.out.ref.p_E - s.center;
    angle0_ = std::atan2(d.y(), d.x());
    z_ = m.out.ref.p_E.z();
    omega_ = s.speed / s.radius;
    T_ = 2.0 * kPi * s.laps / omega_ + s.ramp;
  }

  double end(const MissionState& m, const Segment&) const override { return m.t_seg + T_; }

  void update(MissionState& m, const Segment& s, double t, const MissionSensors&) override {
    // The angle along the circle (rad) and its rates: the speed ramped in over `ramp`, constant,
    // then ramped out over the last `ramp`.
    const double tau = clamp(t - m.t_seg, 0.0, T_);
    const double R = s.ramp, w = omega_;
    double ang, angd, angdd;
    if (tau < R) {
      ang = w * R * rampPos(tau / R);
      angd = w * rampVel(tau / R);
      angdd = w * rampAcc(tau / R) / R;
    } else if (tau > T_ - R) {
      const double x = (T_ - tau) / R;
      ang = w * (T_ - R) - w * R * rampPos(x);
      angd = w * rampVel(x);
      angdd = -w * rampAcc(x) / R;
    } else {
      ang = w * R * 0.5 + w * (tau - R);
      angd = w;
      angdd = 0.0;
    }
    const double th = angle0_ + ang;
    const Vec3 er(std::cos(th), std::sin(th), 0.0), et(-std::sin(th), std::cos(th), 0.0);
    Reference& r = m.out.ref;
    r.p_E = s.center + s.radius * er;
    r.p_E.z() = z_;
    r.v_E = s.radius * angd * et;
    r.a_E = s.radius * angdd * et - s.radius * angd * angd * er;
    r.psi = wrapAngleFast(th + kPi);  // nose at the tree
    r.psi_dot = angd;
    r.psi_ddot = angdd;
  }

 private:
  double angle0_ = 0.0;  // rad, the start's bearing from the centre
  double z_ = 0.0;       // m, E: the height flown (the start's)
  double omega_ = 0.0;   // rad/s, the angular speed between the ramps
  double T_ = 0.0;       // s, the whole circle with its ramps
};

}  // namespace

SegmentKind circle() {
  return {"circle",
          "`laps` around `center` (m, NED; x, y used) at `radius` and `speed`, nose at the centre",
          {{"center", &Segment::center, closed(-1e4, 1e4), "m"},
           {"radius", &Segment::radius, open(0.0, 1000.0), "m"},
           {"speed", &Segment::speed, open(0.0, 20.0), "m/s"},
           {"laps", &Segment::laps, open(0.0, 100.0), "-"},
           {"ramp", &Segment::ramp, open(0.0, 600.0), "s"}},
          // Its length follows from laps, radius, speed and ramp; `duration` is not used.
          [](Segment& s) { s.duration = 0.0; },
          circleDuration,
          {},
          false,
          [] { return std::make_unique<CircleRunner>(); }};
}

}  // namespace amfce::segments
