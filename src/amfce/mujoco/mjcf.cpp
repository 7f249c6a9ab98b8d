#include "amfce/mujoco/mjcf.hpp"

#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <string>

#include <Eigen/LU>
#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "amfce/model/airframe.hpp"

namespace amfce::mj {
namespace {

/// Shortest decimal text that reads back to the same double.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  // Prefer the shortest form that round-trips.
  for (int prec = 6; prec < 17; ++prec) {
    char b[32];
    std::snprintf(b, sizeof(b), "%.*g", prec, v);
    if (std::strtod(b, nullptr) == v) return b;
  }
  return buf;
}
std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

/// What the parts of the scene share: the airframe, the contact parameters and the collision
/// classes (built once by buildMjcf).
struct Scene {
  const PlantParams& p;
  const MjcfOptions& o;
  Airframe af;
  std::string solref, solref_feed;        // across the feed (the tip's mass), along it (the vehicle's)
  std::string veh_contact, static_contact;  // contype / conaffinity of the vehicle's and the static geoms
};

Scene makeScene(const PlantParams& p, const MjcfOptions& o) {
  Scene sc{p, o, makeAirframe(p), "", "", "", ""};
  const Airframe& af = sc.af;
  const Mat3& J = af.inertia_B;
  // Contact parameters from the native contact's stiffness k and damping c (mjcf.hpp): for the
  // mass m_eff a contact moves, omega = sqrt(k / m_eff) and zeta = c / (2 sqrt(k m_eff)); MuJoCo's
  // solref (tau, zeta) gives omega = 1 / (0.95 tau zeta) and damping 2 / (0.95 tau) per unit
  // mass (0.95: its default impedance), so tau = 2 m_eff / (0.95 c).
  const double k = p.contact.stiffness, c = std::max(p.contact.damping, 1e-6);
  const Vec3 tip_B = af.saw_tip_B;
  const double r2 = tip_B.x() * tip_B.x() + tip_B.y() * tip_B.y();
  auto solrefFor = [&](double m_eff) {
    return num(2.0 * m_eff / (0.95 * c)) + " " + num(c / (2.0 * std::sqrt(k * m_eff)));
  };
  // Across the feed (kerf walls) the tip's effective mass; along it (kerf bottom, and the bark,
  // whose normal is the approach direction) the vehicle's.
  sc.solref = solrefFor(1.0 / (1.0 / af.mass + r2 / J(2, 2)));
  sc.solref_feed = solrefFor(af.mass);
  sc.veh_contact = " contype=\"" + std::to_string(kBitVehicle) + "\" conaffinity=\"" + std::to_string(kBitStatic) + "\"";
  sc.static_contact =
      " contype=\"" + std::to_string(kBitStatic) + "\" conaffinity=\"" + std::to_string(kBitVehicle | kBitCrown) + "\"";
  return sc;
}

/// The header comment, options, assets, defaults, light and ground.
void appendWorld(const Scene& sc, std::string& x) {
  const PlantParams& p = sc.p;
  const MjcfOptions& o = sc.o;
  const std::string& static_contact = sc.static_contact;
  x += "<!-- AMFCE scene generated from the parameter tree by amfce export-mjcf; do not edit by hand.\n"
       "     World frame: x north, y west, z up (NED turned by pi about x). Vehicle body frame: FRD\n"
       "     (the paper's B), origin at the CoM. The amfce engine applies the rotor, duct and saw\n"
       "     wrenches through xfrc_applied (its controls stay 0). For a plain viewer (MuJoCo's simulate)\n"
       "     the actuators below do the same by hand: rotor1..4 and duct5..6 take the thrust in N\n"
       "     (C_T w^2; the drag torque C_M / C_T per N comes with it), saw the motor torque in N m\n"
       "     (its reaction on the vehicle). hover_thrust lists the four main rotors' thrusts that hold\n"
       "     the vehicle still. -->\n";
  x += "<mujoco model=\"amfce\">\n";
  x += "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  x += "  <option timestep=\"" + num(o.timestep) + "\" integrator=\"" + o.integrator + "\" gravity=\"0 0 " +
       num(-p.environment.gravity) + "\"/>\n";
  x += "  <size nstack=\"200000\"/>\n";
  x += "  <visual>\n    <global offwidth=\"" + std::to_string(o.render_width) + "\" offheight=\"" +
       std::to_string(o.render_height) + "\"/>\n    <quality shadowsize=\"4096\"/>\n  </visual>\n";
  x += "  <asset>\n"
       "    <texture name=\"sky\" type=\"skybox\" builtin=\"gradient\" rgb1=\"0.55 0.7 0.9\" rgb2=\"0.95 0.97 1\" width=\"256\" height=\"256\"/>\n"
       "    <texture name=\"grass\" type=\"2d\" builtin=\"checker\" rgb1=\"0.36 0.5 0.28\" rgb2=\"0.4 0.55 0.31\" width=\"512\" height=\"512\"/>\n"
       "    <material name=\"ground\" texture=\"grass\" texrepeat=\"40 40\" reflectance=\"0\"/>\n"
       "    <material name=\"frame\" rgba=\"0.15 0.15 0.17 1\"/>\n"
       "    <material name=\"rotor\" rgba=\"0.2 0.45 0.85 0.45\"/>\n"
       "    <material name=\"duct\" rgba=\"0.9 0.5 0.1 1\"/>\n"
       "    <material name=\"steel\" rgba=\"0.75 0.75 0.78 1\" specular=\"0.8\" shininess=\"0.8\"/>\n"
       "    <material name=\"bark\" rgba=\"0.42 0.3 0.18 1\"/>\n"
       "  </asset>\n";
  x += "  <default>\n    <geom contype=\"0\" conaffinity=\"0\"/>\n  </default>\n";
  x += "  <worldbody>\n";
  x += "    <light name=\"sun\" pos=\"0 0 30\" dir=\"0.3 0.2 -1\" directional=\"true\" castshadow=\"true\" diffuse=\"0.8 0.8 0.8\"/>\n";
  x += "    <geom name=\"ground\" type=\"plane\" size=\"60 60 0.1\" material=\"ground\"" + static_contact + "/>\n";
}

/// The branch: the stem, the kinematic kerf body and the parked crown.
void appendBranch(const Scene& sc, std::string& x) {
  const PlantParams& p = sc.p;
  const MjcfOptions& o = sc.o;
  const BranchParams& br = p.branch;
  const double rho = 0.5 * br.diameter;
  const std::string &solref = sc.solref, &solref_feed = sc.solref_feed, &static_contact = sc.static_contact;
  const Vec3 base_W = toWorld(Vec3(br.base.x(), br.base.y(), 0.0));
  // The stem: static, full height until the cut is through, then the stump (the engine resizes it).
  x += "    <geom name=\"" + std::string(kStemGeom) + "\" type=\"cylinder\" size=\"" + num(rho) + " " +
       num(0.5 * br.height) + "\" pos=\"" + vec(base_W + Vec3(0, 0, 0.5 * br.height)) + "\" material=\"bark\" solref=\"" +
       solref_feed + "\" solmix=\"1e6\"" + static_contact + "/>\n";
  // The kerf: a body the engine drives kinematically (pose and velocity set every step, its
  // 1e6 kg not moved by the contact within a step, its weight cancelled) at the kerf bottom,
  // x along the feed, z up. Unlike a mocap body its velocity, the cut's advance, is seen by
  // the contact, which therefore does not damp the tip's following of the advancing bottom. Its
  // boxes collide only with the saw tip and only while the blade is in the kerf: the bottom
  // ahead of the tip (unilateral along the feed), the roof and floor of the slot and its two
  // sides (which hold the tip across the feed). Frictionless (condim 1), as the native kerf; the
  // physical kerf's lateral friction is applied by the engine (MujocoEngine::applyKerfFriction).
  {
    const double r = 0.5 * p.saw.kerf, a = 0.005, L = o.kerf_slot_length;
    const std::string kc = " contype=\"" + std::to_string(kBitKerf) + "\" conaffinity=\"0\" condim=\"1\" rgba=\"0.9 0.2 0.2 0\"";
    x += "    <body name=\"" + std::string(kKerfBody) + "\" pos=\"" + vec(base_W) + "\">\n";
    x += "      <freejoint name=\"kerf_root\"/>\n";
    x += "      <inertial pos=\"0 0 0\" mass=\"" + num(kKerfMass) + "\" diaginertia=\"" + num(kKerfMass) + " " +
         num(kKerfMass) + " " + num(kKerfMass) + "\"/>\n";
    const Vec3 pos[5] = {Vec3(r + a, 0, 0), Vec3(-0.5 * L, 0, r + a), Vec3(-0.5 * L, 0, -r - a),
                         Vec3(-0.5 * L, r + a, 0), Vec3(-0.5 * L, -r - a, 0)};
    const Vec3 size[5] = {Vec3(a, 0.05, 0.05), Vec3(0.5 * L + 2 * a, 0.05, a), Vec3(0.5 * L + 2 * a, 0.05, a),
                          Vec3(0.5 * L + 2 * a, a, r), Vec3(0.5 * L + 2 * a, a, r)};
    // The physical kerf (contact.kerf_model) has no sides: its two side boxes are kept, inert.
    bool physical = false;
    p.contact.kerfModelKind(physical);
    const std::string inert = " contype=\"0\" conaffinity=\"0\" condim=\"1\" rgba=\"0.9 0.2 0.2 0\"";
    for (int k = 0; k < 5; ++k) {
          // The bottom's solref wins the mix with the tip's (solmix), the walls take the tip's.
      x += "      <geom name=\"" + std::string(kKerfGeoms[k]) + "\" type=\"box\" pos=\"" + vec(pos[k]) + "\" size=\"" +
           vec(size[k]) + "\"" + (physical && k >= 3 ? inert : kc) + (k == 0 ? " solref=\"" + solref_feed + "\" solmix=\"1e6\"" : " solref=\"" + solref + "\"") +
           "/>\n";
    }
    x += "    </body>\n";
  }
  // The crown: the part above the kerf, parked (welded, hidden, no contacts) until it is cut free.
  const double L = 0.5 * br.height;
  const double m_c = o.wood_density * kPi * rho * rho * L;
  const double Jt = m_c * (3.0 * rho * rho + L * L) / 12.0, Ja = 0.5 * m_c * rho * rho;
  x += "    <body name=\"" + std::string(kCrownBody) + "\" pos=\"" + vec(base_W + Vec3(0, 0, 1.5 * L)) + "\">\n";
  x += "      <freejoint name=\"crown_root\"/>\n";
  x += "      <inertial pos=\"0 0 0\" mass=\"" + num(m_c) + "\" diaginertia=\"" + num(Jt) + " " + num(Jt) + " " +
       num(Ja) + "\"/>\n";
  x += "      <geom name=\"" + std::string(kCrownGeom) + "\" type=\"cylinder\" size=\"" + num(rho) + " " +
       num(0.5 * L) + "\" material=\"bark\" rgba=\"0.42 0.3 0.18 0\"/>\n";
  x += "    </body>\n";
}

/// The vehicle's body: frame, arms, rotors, ducts, saw, landing gear (frame B, origin at the CoM).
void appendVehicle(const Scene& sc, std::string& x) {
  const PlantParams& p = sc.p;
  const Airframe& af = sc.af;
  const Mat3& J = af.inertia_B;
  const std::string &solref = sc.solref, &veh_contact = sc.veh_contact;
  x += "    <body name=\"" + std::string(kVehicleBody) + "\" pos=\"0 0 1\" quat=\"0 1 0 0\">\n";
  x += "      <freejoint name=\"amfce_root\"/>\n";
  x += "      <inertial pos=\"0 0 0\" mass=\"" + num(af.mass) + "\" fullinertia=\"" + num(J(0, 0)) + " " +
       num(J(1, 1)) + " " + num(J(2, 2)) + " " + num(J(0, 1)) + " " + num(J(0, 2)) + " " + num(J(1, 2)) + "\"/>\n";
  const Vec3 o_B = -p.vehicle.com_offset;  // geometric centre from the CoM
  x += "      <geom name=\"frame\" type=\"box\" size=\"0.3 0.22 0.08\" pos=\"" + vec(o_B) + "\" material=\"frame\"/>\n";
  for (int k = 0; k < kMainRotors; ++k) {
    const SpinningPart& r = af.rotors[k];
    x += "      <geom name=\"arm" + std::to_string(k + 1) + "\" type=\"capsule\" size=\"0.025\" fromto=\"" + vec(o_B) +
         " " + vec(r.position_B) + "\" material=\"frame\"/>\n";
    x += "      <geom name=\"rotor" + std::to_string(k + 1) + "\" type=\"cylinder\" size=\"0.36 0.006\" pos=\"" +
         vec(r.position_B - Vec3(0, 0, 0.08)) + "\" material=\"rotor\"/>\n";
    x += "      <site name=\"rotor" + std::to_string(k + 1) + "\" pos=\"" + vec(r.position_B) + "\" size=\"0.02\"/>\n";
  }
  for (int j = 0; j < kDucts; ++j) {
    const SpinningPart& r = af.rotors[kMainRotors + j];
    const std::string id = std::to_string(kMainRotors + j + 1);
    x += "      <geom name=\"duct_arm" + id + "\" type=\"capsule\" size=\"0.02\" fromto=\"" + vec(o_B) + " " +
         vec(r.position_B) + "\" material=\"frame\"/>\n";
    x += "      <geom name=\"duct" + id + "\" type=\"cylinder\" size=\"0.1 0.08\" fromto=\"" +
         vec(r.position_B - Vec3(0.08, 0, 0)) + " " + vec(r.position_B + Vec3(0.08, 0, 0)) + "\" material=\"duct\"/>\n";
    x += "      <site name=\"duct" + id + "\" pos=\"" + vec(r.position_B) + "\" size=\"0.02\"/>\n";
  }
  // Saw: boom from the frame to the hub, horizontal blade about -Z_B, tip sphere (the contact;
  // frictionless, condim 1, as the native bark and kerf).
  x += "      <geom name=\"saw_boom\" type=\"capsule\" size=\"0.03\" fromto=\"" + vec(o_B) + " " +
       vec(af.saw_hub_B) + "\" material=\"frame\"/>\n";
  x += "      <geom name=\"blade\" type=\"cylinder\" size=\"" + num(p.saw.blade_radius) + " " + num(0.5 * p.saw.kerf) +
       "\" pos=\"" + vec(af.saw_hub_B) + "\" material=\"steel\"/>\n";
  x += "      <geom name=\"" + std::string(kSawTipGeom) + "\" type=\"sphere\" size=\"" + num(0.5 * p.saw.kerf) +
       "\" pos=\"" + vec(af.saw_tip_B) + "\" material=\"steel\" condim=\"1\" solref=\"" + solref + "\"" + veh_contact + "/>\n";
  x += "      <site name=\"saw_tip\" pos=\"" + vec(af.saw_tip_B) + "\" size=\"0.01\"/>\n";
  x += "      <site name=\"saw_hub\" pos=\"" + vec(af.saw_hub_B) + "\" size=\"0.01\"/>\n";
  // Landing gear: spheres whose lowest point is the gear point.
  constexpr double kGearRadius = 0.02;
  for (int k = 0; k < 4; ++k) {
    x += "      <geom name=\"gear" + std::to_string(k + 1) + "\" type=\"sphere\" size=\"" + num(kGearRadius) +
         "\" pos=\"" + vec(af.gear_B[k] - Vec3(0, 0, kGearRadius)) + "\" material=\"frame\"" + veh_contact + "/>\n";
    x += "      <geom name=\"leg" + std::to_string(k + 1) + "\" type=\"capsule\" size=\"0.015\" fromto=\"" +
         vec(Vec3(0.5 * af.gear_B[k].x(), 0.5 * af.gear_B[k].y(), 0.0) + o_B) + " " +
         vec(af.gear_B[k] - Vec3(0, 0, kGearRadius)) + "\" material=\"frame\"/>\n";
  }
  x += "    </body>\n";
}

/// The actuators for a plain viewer, the hover thrusts and the crown's weld.
void appendActuators(const Scene& sc, std::string& x) {
  const PlantParams& p = sc.p;
  const Airframe& af = sc.af;
  const BranchParams& br = p.branch;
  // Actuators for a plain viewer: at each rotor's site (its frame is B) the thrust along its axis
  // and the drag reaction -C_M s per C_T of thrust (airframe.cpp's effectiveness, per N); at the
  // saw's hub the reaction of its motor's torque. The amfce engine never sets their controls.
  x += "  <actuator>\n";
  for (int k = 0; k < kRotors; ++k) {
    const SpinningPart& r = af.rotors[k];
    const Vec3 torque = -(r.drag_coefficient / r.thrust_coefficient) * r.spin_axis_B;  // N m per N
    const double f_max = r.thrust_coefficient * af.speed_max[k] * af.speed_max[k];
    std::string name = k < kMainRotors ? "rotor" : "duct";
    name += std::to_string(k + 1);
    x += "    <general name=\"" + name + "\" site=\"" + name + "\" gear=\"" + vec(r.thrust_dir_B) + " " + vec(torque) +
         "\" ctrllimited=\"true\" ctrlrange=\"0 " + num(f_max) + "\"/>\n";
  }
  x += "    <general name=\"saw\" site=\"saw_hub\" gear=\"0 0 0 " + vec(-af.saw.spin_axis_B) +
       "\" ctrllimited=\"true\" ctrlrange=\"0 " + num(p.saw.torque_max) + "\"/>\n";
  x += "  </actuator>\n";
  // The main rotors' thrusts (N) that hold the vehicle still (zero torque about the CoM), for
  // simulate's control sliders.
  {
    const Mat<6, kRotors> E = effectivenessMatrix(af);
    Mat<4, 4> A;
    for (int k = 0; k < kMainRotors; ++k) A.col(k) = Vec<4>(E(2, k), E(3, k), E(4, k), E(5, k));
    const Vec<4> w2 = A.fullPivLu().solve(Vec<4>(-af.mass * p.environment.gravity, 0.0, 0.0, 0.0));
    x += "  <custom>\n    <numeric name=\"hover_thrust\" data=\"";
    for (int k = 0; k < kMainRotors; ++k) {
      if (k) x += ' ';
      x += num(af.rotors[k].thrust_coefficient * w2[k]);
    }
    x += "\"/>\n  </custom>\n";
  }
  x += "  <equality>\n";
  if (br.present) {
    x += "    <weld name=\"" + std::string(kCrownPark) + "\" body1=\"" + kCrownBody + "\" active=\"true\"/>\n";
  }
  x += "  </equality>\n";
  x += "</mujoco>\n";
}

}  // namespace

std::string buildMjcf(const PlantParams& p, const MjcfOptions& o) {
  const Scene sc = makeScene(p, o);
  std::string x;
  x.reserve(8192);
  appendWorld(sc, x);
  if (p.branch.present) appendBranch(sc, x);
  // The vehicle. Body frame = B (FRD), origin at the CoM.
  appendVehicle(sc, x);
  x += "  </worldbody>\n";
  appendActuators(sc, x);
  return x;
}

namespace {
[[noreturn]] void throwCompileError(const char* msg) { throw std::runtime_error(std::string("MuJoCo: ") + msg); }
void ignoreCompileWarning(const char*) {}
}  // namespace

mjModel* compileMjcf(const std::string& xml) {
  // MuJoCo's default handlers print, append to MUJOCO_LOG.TXT and exit on an error: while
  // compiling, an error throws and a warning is dropped; the caller's handlers come back after.
  struct Handlers {
    void (*error)(const char*) = mju_user_error;
    void (*warning)(const char*) = mju_user_warning;
    Handlers() {
      mju_user_error = throwCompileError;
      mju_user_warning = ignoreCompileWarning;
    }
    ~Handlers() {
      mju_user_error = error;
      mju_user_warning = warning;
    }
    Handlers(const Handlers&) = delete;
    Handlers& operator=(const Handlers&) = delete;
  } handlers;
  auto vfs = std::make_unique<mjVFS>();  // large: kept off the stack
  mj_defaultVFS(vfs.get());
  const char* name = "amfce.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot hold the model text in memory");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char err[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw std::runtime_error(std::string("MuJoCo could not compile the generated model: ") + err);
  return m;
}

}  // namespace amfce::mj
