// The native engine: RK4 of the AMFCE plant's full model (Sections 2.3-2.6, model/plant_model.hpp).
//
// Rigid body (13 states) with the full Euler equation, 4 main rotors and 2 front ducts with
// first-order speed lag (exact discretisation), gyroscopic and spin-up torques of every
// spinning part, the saw blade's speed dynamics and reaction torque, the branch with its
// cutting force and cut progress (model/cut_model.hpp), the saw-tip contact that holds the tip
// in the kerf, ground contact for take-off and landing, aerodynamic drag, and a hook for
// external wrenches. The simplifications of eq 9 (R = I, J theta_ddot) belong to the
// controller, not here.
#pragma once

#include "amfce/model/airframe.hpp"
#include "amfce/model/engine.hpp"
#include "amfce/model/params.hpp"
#include "amfce/model/plant_model.hpp"
#include "amfce/model/plant_types.hpp"
#include "amfce/model/state.hpp"

namespace amfce {

class Plant final : public Engine {
 public:
  explicit Plant(const PlantParams& params);

  const char* name() const override { return "native"; }

  /// Places the vehicle at s0 with rotor speeds w0 (a stuck rotor's at 0), saw stopped, branch intact.
  void reset(const RigidBodyState& s0, const RotorVec& w0, double t0 = 0.0) override;

  /// Advances by params.integrator.dt with RK4 (substeps allowed), commands held constant; the
  /// hybrid cut state after each substep.
  PlantStatus step(const PlantInput& u) override;

  double time() const override { return d_.t; }
  double dt() const override { return m_.dt; }
  const PlantState& state() const override { return d_.x; }
  PlantState& mutableState() { return d_.x; }
  const ForceBreakdown& forces() const override { return d_.forces; }
  const Airframe& airframe() const override { return m_.airframe; }
  const PlantParams& params() const override { return m_.params; }
  void setExternalWrench(const ExternalWrenchSource* src) override { d_.external = src; }
  void setFaults(const PlantFaults& f) override;
  const char* nonFiniteQuantity() const override { return d_.non_finite.text.data(); }
  /// The faults in force (break_branch is never kept).
  const PlantFaults& faults() const { return d_.faults.faults; }

  const PlantModel& model() const { return m_; }
  double substep() const { return m_.h; }
  /// Saw-tip position in E (m).
  Vec3 sawTipE() const { return m_.sawTipE(d_.x.body); }
  /// Hover speed of each main rotor (rad/s).
  double hoverSpeed() const { return m_.hoverSpeed(); }

 private:
  /// The hybrid cut state after a substep of h (s): the native bark test, the kerf entry and
  /// exit, the implicit cut advance against the kerf bottom's spring.
  void updateCut(double h);

  const PlantModel m_;
  PlantData d_;
};

}  // namespace amfce
