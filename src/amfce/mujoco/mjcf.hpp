// MJCF (MuJoCo's XML model format) generated from the parameter tree: the vehicle, its rotor,
// duct and saw sites, the branch (a static stem, a crown that falls away when cut through) and
// the ground. Never maintained by hand: `amfce export-mjcf` prints this text.
//
// Frames. MuJoCo's world W is the paper's NED frame E turned by pi about its x axis (x north,
// y west, z up), so that viewers show the ground below and the sky above: v_W = T v_E with
// T = diag(1, -1, -1). The vehicle body's frame is the paper's FRD body frame B itself, with
// its origin at the CoM, so every body-frame quantity (inertia, sites, forces) is written
// unchanged. Free-joint coordinates: position p_W = T p_E, quaternion q_WB = q_T (x) q_EB with
// q_T = (0, 1, 0, 0), linear velocity T v_E, angular velocity omega_B (MuJoCo keeps a free
// joint's angular velocity in the body frame).
#pragma once

#include <string>

#include "amfce/core/math.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/state.hpp"

struct mjModel_;

namespace amfce::mj {

/// Names the engine and the renderer look up in the compiled model.
inline constexpr const char* kVehicleBody = "amfce";
inline constexpr const char* kSawTipGeom = "saw_tip";
inline constexpr const char* kStemGeom = "stem";
inline constexpr const char* kCrownBody = "crown";
inline constexpr const char* kCrownGeom = "crown";
inline constexpr const char* kKerfBody = "kerf";
inline constexpr const char* kCrownPark = "crown_park";  // weld: crown held until the cut is through
inline constexpr double kKerfMass = 1e6;  // kg, the kinematically driven kerf body (mjcf.cpp)
/// The kerf's geoms (boxes of the body "kerf", x along the feed, z up): the kerf bottom
/// ahead of the tip and the four walls of the slot around it.
inline constexpr const char* kKerfGeoms[5] = {"kerf_bottom", "kerf_roof", "kerf_floor", "kerf_left", "kerf_right"};

/// Contact bits (contype / conaffinity): ground and stem, vehicle, fallen crown.
inline constexpr int kBitStatic = 1;
inline constexpr int kBitVehicle = 2;
inline constexpr int kBitCrown = 4;
inline constexpr int kBitKerf = 8;

struct MjcfOptions {
  double timestep = 1e-3;          // s, MuJoCo's step (the engine uses integrator.dt / substeps)
  const char* integrator = "RK4";  // MuJoCo integrator name (RK4 as the native plant; or "Euler")
  double wood_density = 700.0;     // kg/m^3, green wood: mass of the crown that falls
  // The saw-branch contacts (bark, kerf) take the native contact's stiffness and damping
  // (contact.stiffness, contact.damping): MuJoCo's contacts are mass-normalised, so buildMjcf
  // converts them for the mass each contact moves: across the feed (bark, kerf walls) the tip's
  // effective mass 1 / (1/m + |tip|^2 / J_z) (1.3 kg), along the feed (kerf bottom) the vehicle's
  // (19 kg). docs/engines.md.
  double kerf_slot_length = 0.05;        // m, slot walls behind the kerf bottom (> diameter + release distance)
  int render_width = 1280;         // px, offscreen buffer
  int render_height = 720;         // px
};

/// The MJCF text of the scene for `p` (a complete <mujoco> document).
std::string buildMjcf(const PlantParams& p, const MjcfOptions& o = {});

/// MuJoCo's model compiled from MJCF text (held in a virtual file, nothing on disk); the caller
/// owns it (mj_deleteModel). Throws std::runtime_error with MuJoCo's message if it does not
/// compile. MuJoCo's global error handler is left as the caller set it.
mjModel_* compileMjcf(const std::string& xml);

inline Vec3 toWorld(const Vec3& v_E) { return Vec3(v_E.x(), -v_E.y(), -v_E.z()); }
inline Vec3 fromWorld(const Vec3& v_W) { return Vec3(v_W.x(), -v_W.y(), -v_W.z()); }
/// q_WB = q_T (x) q_EB, q_T = (0, 1, 0, 0): (w, x, y, z) -> (-x, w, -z, y).
inline Quat toWorld(const Quat& q_EB) { return Quat(-q_EB.x(), q_EB.w(), -q_EB.z(), q_EB.y()); }
/// Inverse of toWorld(Quat): q_EB = q_T^-1 (x) q_WB, q_T^-1 = (0, -1, 0, 0).
inline Quat fromWorld(const Quat& q_WB) { return Quat(q_WB.x(), -q_WB.w(), q_WB.z(), -q_WB.y()); }

}  // namespace amfce::mj
