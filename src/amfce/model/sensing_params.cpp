#include "amfce/model/sensing_params.hpp"

namespace amfce {

bool parseSensingProfile(const std::string& name, SensingProfile& out) {
  if (name == "ideal") {
    out = SensingProfile::Ideal;
  } else if (name == "rtk") {
    out = SensingProfile::Rtk;
  } else if (name == "mocap") {
    out = SensingProfile::Mocap;
  } else {
    return false;
  }
  return true;
}

SensingProfile SensingParams::profileKind() const {
  SensingProfile k = SensingProfile::Ideal;
  parseSensingProfile(profile, k);
  return k;
}

void SensingParams::check(ProblemList& p, const std::string& pre) const {
  SensingProfile k{};
  if (!parseSensingProfile(profile, k))
    p.add({pre + "profile", "\"" + profile + "\"", "must be one of ideal, rtk, mocap"});
  // Samples in flight wait in fixed rings of 64 (src/amfce/sensing/sensors.hpp).
  auto inFlight = [&](const char* group, double rate, double latency) {
    p.require(rate * latency < 60.0, pre + group + ".latency", latency,
              std::string("rate * latency must be < 60 samples in flight (") + pre + group + ".rate)");
  };
  inFlight("gnss", gnss.rate, gnss.latency);
  inFlight("heading", heading.rate, heading.latency);
  inFlight("mocap", mocap.rate, mocap.latency);
  inFlight("esc", esc.rate, esc.latency);
}

}  // namespace amfce
