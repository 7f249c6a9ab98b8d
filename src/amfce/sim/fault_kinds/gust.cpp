// A 1-cos gust of `speed` (peak) towards `direction_deg` for `duration` (the Monte Carlo gust
// model, sim/montecarlo.hpp GustWrench).
#include <cmath>

#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"

namespace amfce::fault_kinds {

FaultKind gust() {
  FaultKind k;
  k.name = "gust";
  k.summary = "a 1-cos gust of peak `speed` towards `direction_deg` (from North to East)";
  k.fields = {{"speed", &FaultSpec::speed, {0.0, 30.0, true, false}, "m/s"},
              {"direction_deg", &FaultSpec::direction, closed(-360.0, 360.0), "deg", true},
              {"duration", &FaultSpec::duration, {0.0, 60.0, true, false}, "s"}};
  k.defaults = [](FaultSpec& f) { f.duration = 1.0; };
  k.blows_gust = true;
  k.severity = [](const FaultSpec& f) {
    return formatNumber(f.speed) + " m/s towards " + formatNumber(std::round(f.direction * kDegPerRad)) + " deg" +
           faultDurationText(f);
  };
  k.start = [](const FaultSpec& f, FaultRun&, FaultStart& s) {
    s.gust = true;
    s.gust_speed = f.speed;
    s.gust_direction = f.direction;
    s.gust_duration = f.duration;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double u : {3.0, 6.0, 10.0}) {
      FaultSpec f = base;
      f.speed = u;
      f.duration = 1.0;
      f.direction = 0.5 * kPi;  // towards East: across the approach of the built-in missions
      rows.push_back({base.type, f});
    }
  };
  return k;
}

}  // namespace amfce::fault_kinds
