// The physics engine interface: what the closed loop needs from whatever integrates the vehicle.
//
// Two engines implement it: the native plant (model/plant.hpp, RK4 of the full model) and the
// MuJoCo engine (mujoco/mujoco_engine.hpp), which integrates the rigid body and resolves the
// contacts in MuJoCo while sharing the native rotor, saw and cutting models. The controller
// never sees which one runs.
#pragma once

#include "amfce/model/airframe.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/plant_types.hpp"

namespace amfce {

class Engine {
 public:
  virtual ~Engine() = default;
  /// "native" or "mujoco".
  virtual const char* name() const = 0;
  /// Places the vehicle at s0 with rotor speeds w0, saw stopped, branch intact, at time t0 (s).
  virtual void reset(const RigidBodyState& s0, const RotorVec& w0, double t0 = 0.0) = 0;
  /// Advances by dt() with the commands held constant.
  virtual PlantStatus step(const PlantInput& u) = 0;
  virtual double time() const = 0;  // s
  virtual double dt() const = 0;    // s, one step()
  virtual const PlantState& state() const = 0;
  /// Every force and torque on the body at the start of the last step.
  virtual const ForceBreakdown& forces() const = 0;
  virtual const Airframe& airframe() const = 0;
  virtual const PlantParams& params() const = 0;
  virtual void setExternalWrench(const ExternalWrenchSource* src) = 0;
  /// Faults from now on (model/plant_types.hpp); the healthy PlantFaults{} clears them. reset()
  /// keeps them.
  virtual void setFaults(const PlantFaults& f) = 0;
  /// After a step returned NonFinite: which quantities were not finite ("velocity, position").
  virtual const char* nonFiniteQuantity() const { return "state"; }
};

}  // namespace amfce
