// The paper's controller (Section 3): NDO + NFTSM per channel, cascaded.
//
// Outer loop (position, rate_outer): altitude in mass form (eq 41-44, C3) gives F_t; the two
// horizontal channels run in E (C6) and are rotated into the yaw frame K (eq 39) to give
// (u1, u2) of eq 45, mapped to (phi_des, theta_des, F_h) by eq 47 in free flight and eq 46
// while cutting (labels per C4). Inner loop (attitude, rate_inner): eq 38 for roll, pitch and
// yaw; in cutting mode the inertia is J' about the contact point (eq 30, M11), the allocation
// is eq 31, and the gravity moment about O_C is a known term. Observers (eq 36-37, 43, 50,
// PAPER_NOTES 4) see the force and torque actually applied: the allocation's saturated output
// passed through a model of the rotor lag (T_r, Table 1).
#pragma once

#include "amfce/control/controller.hpp"
#include "amfce/control/controller_params.hpp"
#include "amfce/control/ndo.hpp"
#include "amfce/control/nftsm.hpp"
#include "amfce/model/params.hpp"

namespace amfce {

/// Outputs of the horizontal channels (eq 46, 47): attitude reference and duct thrust.
struct HorizontalCommand {
  double phi_des = 0.0;    // rad
  double theta_des = 0.0;  // rad
  double F_h = 0.0;        // N, front duct thrust along +X_B
};

/// eq 47 (free flight, labels per PAPER_NOTES C4): (u1, u2) in K (m/s^2) -> roll, pitch, F_h = 0.
HorizontalCommand freeFlightMap(double u1, double u2, double F_t, double m, double tilt_max);
/// eq 46 (cutting): theta_des = 0 and F_h = m (u1 + c(phi) s(theta) F_t / m) / c(theta) + feed_force,
/// clamped to [0, F_h_max]; (phi, theta) the current attitude (rad).
HorizontalCommand cuttingMap(double u1, double u2, double F_t, double m, double phi, double theta, double feed_force,
                             double F_h_max, double cut_pitch_max, double tilt_max);

/// Second-order critically damped prefilter: gives x, x_dot, x_ddot of a step-wise input.
struct RefFilter {
  double x = 0.0, xd = 0.0, xdd = 0.0;
  void reset(double x0) { x = x0; xd = 0.0; xdd = 0.0; }
  void update(double target, double wn, double dt);
};

class NdoNftsmController final : public Controller {
 public:
  /// `nominal` is the controller's model of the vehicle (the plant may differ from it).
  NdoNftsmController(const ControllerParams& params, const PlantParams& nominal);

  const char* name() const override { return params_.observer ? "ndo_nftsm" : "nftsm"; }
  void reset(const RigidBodyState& s, const RotorVec& w) override;
  void setMode(FlightMode mode) override;
  const ControlOutput& update(const RigidBodyState& estimate, const Reference& ref) override;

  double dt() const { return dt_; }

 private:
  void outerLoop(const RigidBodyState& s, const Euler& e, const Reference& ref);
  Vec3 gravityMomentAboutContact(const Mat3& R_EB) const;
  /// Observer estimate of a translational channel (N, E axes); held while cutting.
  double translationalEstimate(int axis, double v_E) const;
  /// Observer bandwidth of attitude channel i while cutting (1/s).
  double cuttingBandwidth(int i) const;

  ControllerParams params_;
  PlantParams nominal_;
  Airframe airframe_;
  Allocator allocator_;
  double dt_ = 1e-3;       // s, inner period
  int outer_every_ = 1;    // inner steps per outer step
  int step_ = 0;
  double mass_ = 0.0;
  Vec3 J_free_ = Vec3::Zero();  // kg m^2, diagonal about the CoM
  Vec3 J_cut_ = Vec3::Zero();   // kg m^2, diagonal about O_C (eq 30)
  Vec3 r_C_B_ = Vec3::Zero();   // m, contact point from the CoM
  std::array<Nftsm, kChannels> law_{};
  std::array<Ndo, kChannels> ndo_{};
  ChannelVec base_L_{};  // 1/s, observer bandwidths of Table 2 layout (free flight)
  NdoDiscretisation disc_ = NdoDiscretisation::euler;
  RefFilter phi_f_, theta_f_;
  RotorVec w_model_ = RotorVec::Zero();   // rad/s, the controller's model of the rotor speeds
  RotorVec lag_half_ = RotorVec::Zero();  // exp(-dt / 2 T_r)
  RotorVec lag_full_ = RotorVec::Zero();  // exp(-dt / T_r)
  FlightMode mode_ = FlightMode::FreeFlight;
  bool switch_pending_ = false;
  ChannelVec saved_dhat_{};  // estimates saved at contact (attitude: free flight; translation: held)
  // Outer-loop outputs held between outer steps.
  double F_t_ = 0.0, F_h_ = 0.0, phi_des_ = 0.0, theta_des_ = 0.0;
  std::array<double, 4> blend_from_{};  // phi_des, theta_des, F_t, F_h at the last mode switch
  double blend_elapsed_ = 1e9;           // s since the last mode switch
  bool hold_valid_ = false;  // cutting: lift and roll held from the contact instant
  double hold_F_t_ = 0.0, hold_phi_ = 0.0;
  ControlOutput out_{};
};

}  // namespace amfce
