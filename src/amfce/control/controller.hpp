// The controller interface every controller implements (NDO + NFTSM, baselines), and the
// references and outputs it exchanges with the simulator.
#pragma once

#include <array>
#include <cstdint>

#include "amfce/core/math.hpp"
#include "amfce/model/allocation.hpp"
#include "amfce/model/state.hpp"

namespace amfce {

/// The paper's two operating modes (Section 3.3, eq 46-47 as read per errata C4).
enum class FlightMode : std::uint8_t { FreeFlight = 0, Cutting = 1 };

/// Position and yaw reference, continuous through acceleration (E frame, NED).
struct Reference {
  Vec3 p_E = Vec3::Zero();  // m
  Vec3 v_E = Vec3::Zero();  // m/s
  Vec3 a_E = Vec3::Zero();  // m/s^2
  double psi = 0.0;         // rad
  double psi_dot = 0.0;     // rad/s
  double psi_ddot = 0.0;    // rad/s^2
};

/// Channel index in Table 2's column order.
enum Channel : int { kRoll = 0, kPitch = 1, kYaw = 2, kX = 3, kY = 4, kZ = 5 };
inline constexpr int kChannels = 6;
using ChannelVec = std::array<double, kChannels>;

/// One channel's model M x_ddot = -G + T + d as the controller used it in the last step:
/// lets the simulator compute the true lumped disturbance d in the observer's own units.
struct ChannelModel {
  double M = 0.0;      // kg or kg m^2
  double G = 0.0;      // N or N m, coupling term
  double T = 0.0;      // N or N m, input actually applied (after saturation, rotor lag model)
  double v = 0.0;      // m/s or rad/s, the rate the observer reads
};

struct ControlOutput {
  RotorVec w_cmd = RotorVec::Zero();  // rad/s
  AllocationInput demand{};           // [F_t, F_h, U] demanded of the allocator
  AllocationResult allocation{};
  Euler att_ref{};                    // rad, attitude reference given to the inner loop
  ChannelVec d_hat{};                 // observer estimates (N m for attitude, N for position)
  std::array<ChannelModel, kChannels> channel{};
  Vec3 thrust_applied_B = Vec3::Zero();  // N, B: the controller's model of the rotors' and ducts' force over the step
  FlightMode mode = FlightMode::FreeFlight;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual const char* name() const = 0;
  /// Starts from state s at rest on its current rotor speeds w (rad/s).
  virtual void reset(const RigidBodyState& s, const RotorVec& w) = 0;
  /// Mode switch, bumpless (the next update keeps its torque command continuous).
  virtual void setMode(FlightMode mode) = 0;
  /// Ground contact from the land detector (control/land_detector.hpp). While landed, the
  /// controller holds its observers and integrators at zero: they would integrate the ground's
  /// reaction. A controller without either may ignore it.
  virtual void setLanded(bool landed) { (void)landed; }
  /// One control period; `estimate` is the state estimate the controller reads.
  virtual const ControlOutput& update(const RigidBodyState& estimate, const Reference& ref) = 0;
};

}  // namespace amfce
