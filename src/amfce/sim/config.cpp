#include "amfce/sim/config.hpp"

#include <cmath>

#include "amfce/core/text.hpp"

namespace amfce {

void Config::check(ProblemList& p) const {
  plant.check(p);
  controller.check(p, "controller.");
  detection.check(p, "detection.");
  land_detector.check(p, "land_detector.");
  // The control period must be a whole number of plant steps.
  const double n = 1.0 / (controller.rate_inner * plant.integrator.dt);
  p.require(n >= 1.0 - 1e-9 && std::fabs(n - std::round(n)) < 1e-6, "controller.rate_inner", controller.rate_inner,
            "1 / (rate_inner * integrator.dt) must be a whole number >= 1");
  // The log writes at most one row per control step.
  p.require(simulation.log_rate <= controller.rate_inner, "simulation.log_rate", simulation.log_rate,
            "must be <= controller.rate_inner (" + formatNumber(controller.rate_inner) +
                " Hz): the log writes at most one row per control step");
}

PlantParams Config::truth() const {
  PlantParams t = plant;
  t.vehicle.mass *= uncertainty.mass_scale;
  t.vehicle.inertia = t.vehicle.inertia.cwiseProduct(uncertainty.inertia_scale);
  t.vehicle.com_offset += uncertainty.com_shift;
  return t;
}

bool idealContactSensing(const Config& cfg) {
  const std::string& m = cfg.detection.method;
  return m == "ideal" || (m == "auto" && cfg.plant.sensing.profileKind() == SensingProfile::Ideal);
}

std::vector<std::string> presetNames() { return {"default", "paper"}; }

bool applyPreset(const std::string& name, Config& cfg) {
  if (name == "default") {
    cfg.controller.gains = defaultGains();
    cfg.controller.gamma = ControllerParams{}.gamma;
    cfg.controller.observer_filter = ControllerParams{}.observer_filter;
    return true;
  }
  if (name == "paper") {
    cfg.controller.gains = paperGains();
    cfg.controller.gamma = 0.72;  // Table 1
    cfg.controller.observer_filter = 0.0;  // eq 36 as printed: the observer reads the raw rates
    return true;
  }
  return false;
}

}  // namespace amfce
