// The one parameter tree: plant, controller and simulation (`amfce params` prints it).
#pragma once

#include <string>
#include <vector>

#include "amfce/control/contact_detector.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/control/land_detector.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

struct SimulationParams {
  double log_rate = 100.0;      // Hz, rows of log.csv
  double duration_max = 0.0;    // s, 0: the mission's planned duration plus 30 s
  double tilt_limit = 1.0472;   // rad, 60 deg: beyond it the run counts as crashed
  double impact_speed = 2.0;    // m/s, vertical speed at ground contact that counts as a crash
  double flight_radius = 500.0; // m, leaving this distance from the origin counts as diverged
  double speed_limit = 100.0;   // m/s, a faster vehicle is a runaway: diverged (5x its ~20 m/s)
  double rate_limit = 60.0;     // rad/s, a faster body rate is a runaway: diverged (~10 rev/s)

  template <class V>
  void visit(V& v) {
    v.field("log_rate", log_rate, {closed(1.0, 10000.0), "Hz", "default"});
    v.field("duration_max", duration_max, {closed(0.0, 86400.0), "s", "default"});
    v.field("tilt_limit", tilt_limit, {open(0.0, 1.5708), "rad", "default"});
    v.field("impact_speed", impact_speed, {positive(), "m/s", "default"});
    v.field("flight_radius", flight_radius, {positive(), "m", "default"});
    v.field("speed_limit", speed_limit, {positive(), "m/s", "default"});
    v.field("rate_limit", rate_limit, {positive(), "rad/s", "default"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// How the simulated vehicle differs from the controller's model (the plant is built from the
/// parameters with these applied; the controller keeps the nominal values). Section 3.2 (1):
/// a different saw changes mass, inertia and CoM.
struct UncertaintyParams {
  double mass_scale = 1.0;               // -, true mass / nominal mass
  Vec3 inertia_scale{1.0, 1.0, 1.0};     // -, per axis
  Vec3 com_shift{0.0, 0.0, 0.0};         // m, true CoM minus nominal CoM, in B

  template <class V>
  void visit(V& v) {
    v.field("mass_scale", mass_scale, {closed(0.5, 2.0), "-", "scenario"});
    v.field("inertia_scale", inertia_scale, {closed(0.5, 2.0), "-", "scenario"});
    v.field("com_shift", com_shift, {closed(-0.2, 0.2), "m", "scenario"});
  }
  void check(ProblemList&, const std::string&) const {}
};

struct Config {
  PlantParams plant{};
  ControllerParams controller{};
  DetectionParams detection{};
  LandDetectorParams land_detector{};
  SimulationParams simulation{};
  UncertaintyParams uncertainty{};

  template <class V>
  void visit(V& v) {
    plant.visit(v);  // vehicle, rotors, ducts, saw, branch, contact, ground, environment, integrator
    v.group("controller", controller);
    v.group("detection", detection);
    v.group("land_detector", land_detector);
    v.group("simulation", simulation);
    v.group("uncertainty", uncertainty);
  }
  void check(ProblemList& p) const;
  /// The simulated vehicle: the parameters with `uncertainty` applied.
  PlantParams truth() const;
};

/// The vehicle knows its contact from a perfect sensor: detection.method ideal, or auto with
/// sensing.profile ideal (control/contact_detector.hpp).
bool idealContactSensing(const Config& cfg);

/// Names of the gain presets: "default" and "paper" (Table 2 as printed).
std::vector<std::string> presetNames();
/// Applies a preset to the controller gains; false if the name is unknown.
bool applyPreset(const std::string& name, Config& cfg);

}  // namespace amfce
