// Physical parameters of the AMFCE plant, with in-code defaults.
// Values marked "Table 1" are the paper's; every other value is an assumption,
// justified in one line here and in docs/model.md (section "Assumed parameters").
#pragma once

#include "amfce/core/math.hpp"
#include "amfce/core/reflect.hpp"
#include "amfce/model/sensing_params.hpp"

namespace amfce {

struct VehicleParams {
  double mass = 19.12;                          // kg, Table 1
  Vec3 inertia{0.79, 5.79, 5.47};               // kg m^2, (J_x, J_y, J_z) about the CoM in B, Table 1
  Vec3 inertia_products{0.0, 0.0, 0.0};         // kg m^2, (J_xy, J_xz, J_yz); assumption: symmetric body
  Vec3 com_offset{0.0, 0.0, 0.0};               // m, CoM relative to the geometric centre, in B
  double arm_length = 1.37;                     // m, d, Table 1
  double y_l = 1.54;                            // m, Table 1
  double y_r = 1.54;                            // m, assumption (M14): symmetric, = y_l
  Vec3 drag_coefficient{0.35, 0.35, 0.60};      // N s^2/m^2, quadratic drag along B axes; assumption
  Vec3 gear_half_extent{0.45, 0.45, 0.35};      // m, landing-gear contact points (+-x, +-y, +z) from CoM

  template <class V>
  void visit(V& v) {
    v.field("mass", mass, {positive(), "kg", "Table 1"});
    v.field("inertia", inertia, {positive(), "kg m^2", "Table 1"});
    v.field("inertia_products", inertia_products, {finite(), "kg m^2", "assumption"});
    v.field("com_offset", com_offset, {closed(-0.5, 0.5), "m", "assumption"});
    v.field("arm_length", arm_length, {positive(), "m", "Table 1"});
    v.field("y_l", y_l, {positive(), "m", "Table 1"});
    v.field("y_r", y_r, {positive(), "m", "assumption (M14)"});
    v.field("drag_coefficient", drag_coefficient, {nonNegative(), "N s^2/m^2", "assumption"});
    v.field("gear_half_extent", gear_half_extent, {positive(), "m", "assumption"});
  }
  void check(ProblemList& p, const std::string& prefix) const;
};

/// A group of identical rotors with first-order speed dynamics (T_r, Table 1).
struct RotorParams {
  double thrust_coefficient = 1.435e-5;  // N s^2/rad^2, C_T, Table 1
  double drag_coefficient = 2.16e-7;     // N m s^2/rad^2, C_M, Table 1
  double time_constant = 0.064;          // s, T_r, Table 1
  double speed_min = 150.0;              // rad/s, idle
  double speed_max = 2400.0;             // rad/s
  double spin_inertia = 6.0e-5;          // kg m^2, J_R, rotor + motor bell
  // Where the coefficients and the time constant come from (not parameters): Table 1 gives the
  // main rotors' only.
  const char* coefficient_source = "Table 1";
  const char* time_constant_source = "Table 1";

  template <class V>
  void visit(V& v) {
    v.field("thrust_coefficient", thrust_coefficient, {positive(), "N s^2/rad^2", coefficient_source});
    v.field("drag_coefficient", drag_coefficient, {positive(), "N m s^2/rad^2", coefficient_source});
    v.field("time_constant", time_constant, {positive(), "s", time_constant_source});
    v.field("speed_min", speed_min, {nonNegative(), "rad/s", "assumption"});
    v.field("speed_max", speed_max, {positive(), "rad/s", "assumption"});
    v.field("spin_inertia", spin_inertia, {nonNegative(), "kg m^2", "assumption"});
  }
  void check(ProblemList& p, const std::string& prefix) const;
};

/// Main rotors: Table 1 values; speed limits give thrust-to-weight 1.76 (hover 1808 rad/s).
inline RotorParams defaultMainRotors() { return RotorParams{}; }

/// Front ducted rotors (C_T,h etc. not in the paper): 25 N each at 2500 rad/s.
inline RotorParams defaultDucts() {
  RotorParams r;
  r.thrust_coefficient = 4.0e-6;
  r.drag_coefficient = 6.0e-8;
  r.time_constant = 0.064;
  r.speed_min = 0.0;  // ducts may stop: free flight needs F_h = 0 (eq 47)
  r.speed_max = 2500.0;
  r.spin_inertia = 3.0e-5;
  r.coefficient_source = "assumption: 25 N per duct at 2500 rad/s, 0.015 N m of drag per N of thrust as the main rotors (docs/model.md)";
  r.time_constant_source = "assumption: Table 1's T_r of the main motors";
  return r;
}

struct SawParams {
  Vec3 tip_position{2.0, 0.0, 0.10};  // m, front-most blade point in B (l_s = 2.0 m along X_B)
  double blade_radius = 0.10;          // m; hub at tip - radius X_B
  double kerf = 0.002;                 // m, cut width (blade thickness)
  double spin_inertia = 2.5e-3;        // kg m^2, J_C: 2 mm steel disc r = 0.1 m (0.49 kg) + rotor
  double speed_ref = 300.0;            // rad/s, blade speed held by the saw's own controller (v = 30 m/s)
  double torque_max = 0.5;             // N m, saw motor torque limit (spin-up 0 -> 300 rad/s in ~1.7 s)
  double speed_gain = 0.05;            // N m s/rad, saw speed loop (Assumption 3: separate controller)
  double no_load_torque = 0.05;        // N m, T_0 (P_0 = 15 W at 300 rad/s)
  double cutting_power = 18.0;         // W, P_c while the blade is engaged (eq 28-29)

  template <class V>
  void visit(V& v) {
    v.field("tip_position", tip_position, {finite(), "m", "assumption"});
    v.field("blade_radius", blade_radius, {positive(), "m", "assumption"});
    v.field("kerf", kerf, {positive(), "m", "assumption"});
    v.field("spin_inertia", spin_inertia, {positive(), "kg m^2", "assumption (J_C)"});
    v.field("speed_ref", speed_ref, {positive(), "rad/s", "assumption"});
    v.field("torque_max", torque_max, {positive(), "N m", "assumption"});
    v.field("speed_gain", speed_gain, {positive(), "N m s/rad", "assumption"});
    v.field("no_load_torque", no_load_torque, {nonNegative(), "N m", "assumption (T_0)"});
    v.field("cutting_power", cutting_power, {positive(), "W", "assumption (P_c)"});
  }
  void check(ProblemList& p, const std::string& prefix) const;
};

/// A vertical branch standing on the ground (Figure 11: "branches fixed on the ground").
struct BranchParams {
  bool present = true;
  Vec3 base{6.0, 0.0, 0.0};       // m, foot of the branch axis in E (z = 0 is the ground)
  double height = 3.0;            // m, the branch spans z in [-height, 0]
  double diameter = 0.03;         // m, 3 cm as in the paper's related work [11]
  double wood_constant = 5.0e7;   // J/m^3, K: energy per volume cut (green hardwood 3e7..8e7)

  template <class V>
  void visit(V& v) {
    v.field("present", present, {});
    v.field("base", base, {finite(), "m", "scenario"});
    v.field("height", height, {positive(), "m", "scenario"});
    v.field("diameter", diameter, {open(0.0, 0.5), "m", "scenario"});
    v.field("wood_constant", wood_constant, {positive(), "J/m^3", "assumption (K)"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Saw-tip contact: a stiff spring-damper that holds the tip in the kerf (Section 2.6).
struct ContactParams {
  double stiffness = 2.0e4;        // N/m (0.5 mm per 10 N)
  double damping = 200.0;          // N s/m (damping ratio ~0.6 across the feed, 1.3 kg effective tip mass;
                                   //  ~0.16 along it, where ~18.5 kg move)
  double engage_force = 2.0;       // N, feed force at which the blade cuts at full power (linear below)
  double release_distance = 0.01;  // m, the tip leaves the kerf when pulled back this far out of the bark
  bool recut = false;              // a blade meeting the bark away from a started kerf starts a new one (false: one kerf per branch)
  std::string contact_point = "tip";  // where the blade meets the branch: tip (the paper's point, eq 30) | rim (the rim point nearest the branch, native engine)
                                   //  (the 0.2 m disc is still in the slot of a 3 cm branch until then)
  // The kerf's holding law (Section 2.6, docs/model.md "The kerf"): "universal_joint" (the
  // paper's idealisation, the tip held across the feed in every direction) or "physical" (the slot
  // holds the blade only out of its plane; in it, across the feed, only Coulomb friction).
  std::string kerf_model = "universal_joint";
  double kerf_friction = 0.35;     // -, Coulomb coefficient of the blade on the kerf walls: wood on
                                   //  steel, dry, 0.2-0.6 (Engineering ToolBox, friction coefficients)
  double kerf_slip_speed = 0.005;  // m/s, the friction's regularisation: tanh(v / kerf_slip_speed)

  template <class V>
  void visit(V& v) {
    v.field("stiffness", stiffness, {positive(), "N/m", "assumption"});
    v.field("damping", damping, {nonNegative(), "N s/m", "assumption"});
    v.field("engage_force", engage_force, {nonNegative(), "N", "assumption"});
    v.field("release_distance", release_distance, {positive(), "m", "assumption"});
    v.field("recut", recut, {});
    v.field("contact_point", contact_point, {finite(), "", "tip | rim (docs/model.md, the kerf)"});
    v.field("kerf_model", kerf_model, {finite(), "", "universal_joint | physical"});
    v.field("kerf_friction", kerf_friction, {nonNegative(), "-", "literature: wood on dry steel, 0.2-0.6"});
    v.field("kerf_slip_speed", kerf_slip_speed, {positive(), "m/s", "assumption"});
  }
  /// The holding law named by kerf_model; false when it names none.
  bool kerfModelKind(bool& physical) const {
    if (kerf_model == "universal_joint") { physical = false; return true; }
    if (kerf_model == "physical") { physical = true; return true; }
    return false;
  }
  void check(ProblemList& p, const std::string& prefix) const {
    bool physical = false;
    if (!kerfModelKind(physical))
      p.add({prefix + "kerf_model", "\"" + kerf_model + "\"", "must be one of universal_joint, physical"});
    if (contact_point != "tip" && contact_point != "rim")
      p.add({prefix + "contact_point", "\"" + contact_point + "\"", "must be one of tip, rim"});
  }
};

struct GroundParams {
  bool enabled = true;
  double stiffness = 2.0e4;  // N/m per gear point
  double damping = 1.5e3;    // N s/m per gear point
  double friction = 200.0;   // N s/m, viscous tangential friction per gear point

  template <class V>
  void visit(V& v) {
    v.field("enabled", enabled, {});
    v.field("stiffness", stiffness, {positive(), "N/m", "assumption"});
    v.field("damping", damping, {nonNegative(), "N s/m", "assumption"});
    v.field("friction", friction, {nonNegative(), "N s/m", "assumption"});
  }
  void check(ProblemList&, const std::string&) const {}
};

struct EnvironmentParams {
  double gravity = 9.81;           // m/s^2
  double air_density_ratio = 1.0;  // scales drag only
  Vec3 wind{0.0, 0.0, 0.0};        // m/s, steady wind in E

  template <class V>
  void visit(V& v) {
    v.field("gravity", gravity, {positive(), "m/s^2", "standard"});
    v.field("air_density_ratio", air_density_ratio, {nonNegative(), "-", "assumption"});
    v.field("wind", wind, {closed(-30.0, 30.0), "m/s", "scenario"});
  }
  void check(ProblemList&, const std::string&) const {}
};

struct IntegratorParams {
  double dt = 1e-3;   // s, plant step (one control period)
  int substeps = 1;   // RK4 substeps per plant step

  template <class V>
  void visit(V& v) {
    v.field("dt", dt, {open(0.0, 0.05), "s", "default"});
    v.field("substeps", substeps, {closed(1, 100), "-", "default"});
  }
  void check(ProblemList&, const std::string&) const {}
};

/// Every parameter of the plant.
struct PlantParams {
  VehicleParams vehicle{};
  RotorParams rotors = defaultMainRotors();
  RotorParams ducts = defaultDucts();
  SawParams saw{};
  BranchParams branch{};
  ContactParams contact{};
  GroundParams ground{};
  EnvironmentParams environment{};
  IntegratorParams integrator{};
  SensingParams sensing{};  // on-board sensors and state estimator (docs/sensing.md)

  template <class V>
  void visit(V& v) {
    v.group("vehicle", vehicle);
    v.group("rotors", rotors);
    v.group("ducts", ducts);
    v.group("saw", saw);
    v.group("branch", branch);
    v.group("contact", contact);
    v.group("ground", ground);
    v.group("environment", environment);
    v.group("sensing", sensing);
    v.group("integrator", integrator);
  }
  void check(ProblemList& p) const;
};

}  // namespace amfce
