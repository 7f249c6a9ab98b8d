// example_pd: a small controller written outside the amfce tree and registered by name.
//
// Position PD with an altitude integral, in the earth frame E (NED), into a lift and an attitude
// reference through the paper's output maps (eq 47 in free flight; eq 46 while cutting, where
// the ducts push the feed force and the pitch reference is 0); attitude PD on the Euler angles
// into a body torque; the allocator of eq 31-33 into rotor-speed commands. While cutting, the
// torque is taken about the saw-tree contact point with the inertia about it (eq 30), as the
// cascade model of the library gives them. About 100 lines: what a user's controller needs.
#include <algorithm>
#include <cmath>
#include <memory>

#include <amfce/control/cascade_common.hpp>
#include <amfce/control/controller_registry.hpp>

namespace {

using amfce::Vec3;

class ExamplePd final : public amfce::Controller {
 public:
  explicit ExamplePd(const amfce::ControllerContext& c)
      : params_(c.params),
        model_(c.params, c.plant),
        kp_pos_(c.own.get("kp_pos")),
        kd_pos_(c.own.get("kd_pos")),
        ki_z_(c.own.get("ki_z")),
        kp_att_(c.own.get("kp_att")),
        kd_att_(c.own.get("kd_att")),
        kp_yaw_(c.own.get("kp_yaw")),
        kd_yaw_(c.own.get("kd_yaw")) {
    lag_.configure(model_.airframe, model_.dt);
  }

  const char* name() const override { return "example_pd"; }

  void reset(const amfce::RigidBodyState&, const amfce::RotorVec& w) override {
    mode_ = amfce::FlightMode::FreeFlight;
    landed_ = false;
    z_int_ = 0.0;
    holding_ = false;
    lag_.reset(w);
    out_ = amfce::ControlOutput{};
  }
  void setMode(amfce::FlightMode mode) override { mode_ = mode; }
  void setLanded(bool landed) override { landed_ = landed; }

  const amfce::ControlOutput& update(const amfce::RigidBodyState& s, const amfce::Reference& ref) override {
    // The state as the cascade reads it: attitude, Euler rates (eq 8), inertia (J or J', eq 30),
    // gravity moment about the contact point while cutting.
    const amfce::CascadeFrame f = amfce::makeFrame(model_, s, mode_);
    const bool cutting = f.cutting;
    const double m = model_.mass, g = model_.gravity, dt = model_.dt;

    // Position PD (m/s^2, E) with an integral on the height error (the unmodelled payload).
    const Vec3 e_p = ref.p_E - s.p_EB_E, e_v = ref.v_E - s.v_EB_E;
    if (!landed_ && !cutting) z_int_ = std::clamp(z_int_ + ki_z_ * e_p.z() * dt, -3.0, 3.0);
    if (landed_) z_int_ = 0.0;
    const Vec3 a = ref.a_E + kp_pos_ * e_p + kd_pos_ * e_v + Vec3(0.0, 0.0, z_int_);

    // Lift for the vertical demand (N, along -Z_B), then the horizontal demand in K (eq 39).
    const double tilt = std::max(std::cos(f.e.phi) * std::cos(f.e.theta), std::cos(params_.tilt_max));
    double F_t = std::clamp(m * (g - a.z()) / tilt, 0.0, model_.F_t_max);
    // While cutting the kerf holds the saw tip's height and side: the lift and roll of the
    // contact instant are held (controller.cut_hold, as the library's controllers do), so the
    // loops do not fight the constraint.
    const bool hold = cutting && model_.cut_hold;
    if (hold && !holding_) {
      hold_F_t_ = out_.demand.F_t;
      hold_phi_ = out_.att_ref.phi;
    }
    holding_ = hold;
    if (hold) F_t = hold_F_t_;
    const double cp = std::cos(f.e.psi), sp = std::sin(f.e.psi);
    const double u1 = cp * a.x() + sp * a.y(), u2 = -sp * a.x() + cp * a.y();
    amfce::HorizontalCommand h =
        cutting ? amfce::cuttingMap(u1, u2, F_t, m, f.e.phi, f.e.theta, params_.feed_force, params_.feed_force_max,
                                    params_.cut_pitch_max, params_.tilt_max)
                : amfce::freeFlightMap(u1, u2, F_t, m, params_.tilt_max);
    if (hold) h.phi_des = hold_phi_;

    // Attitude PD on the Euler angles (rad) -> angular acceleration -> torque (N m, B).
    const Vec3 e_att(amfce::wrapAngle(h.phi_des - f.e.phi), amfce::wrapAngle(h.theta_des - f.e.theta),
                     amfce::wrapAngle(ref.psi - f.e.psi));
    const Vec3 rate_ref(0.0, 0.0, ref.psi_dot);
    // Yaw has a tenth of the roll and pitch authority (the rotors' drag torque, C_M of Table 1):
    // its own, slower gains.
    const Vec3 kp(kp_att_, kp_att_, kp_yaw_), kd(kd_att_, kd_att_, kd_yaw_);
    const Vec3 alpha = kp.cwiseProduct(e_att) + kd.cwiseProduct(rate_ref - f.rate);
    const Vec3 U = f.J.cwiseProduct(alpha) - f.tau_g;

    // Allocation (eq 31-33) and what the controller reports: the demand, the commands, its model
    // of the rotors' force (the contact detector's residual reads it) and the channel models.
    out_.demand = amfce::AllocationInput{F_t, h.F_h, U};
    out_.allocation = model_.allocator.allocate(out_.demand, f.amode);
    out_.w_cmd = out_.allocation.w_cmd;
    out_.att_ref = amfce::Euler{h.phi_des, h.theta_des, ref.psi};
    out_.mode = mode_;
    const amfce::AllocationInput applied = lag_.applied(model_.allocator, out_.w_cmd, f.amode);
    out_.thrust_applied_B = Vec3(applied.F_h, 0.0, -applied.F_t);
    const Vec3 F_E = f.R_EB * out_.thrust_applied_B;
    const Vec3 G = amfce::couplingTerms(f.rate, f.J);
    for (int i = 0; i < 3; ++i) {
      out_.channel[i] = amfce::ChannelModel{f.J[i], G[i], applied.U_B[i] + f.tau_g[i], f.rate[i]};
      out_.channel[amfce::kX + i] = amfce::ChannelModel{m, i == 2 ? -m * g : 0.0, F_E[i], s.v_EB_E[i]};
    }
    lag_.advance();
    return out_;
  }

 private:
  amfce::ControllerParams params_;
  amfce::CascadeModel model_;
  amfce::RotorLagModel lag_;
  const double kp_pos_, kd_pos_, ki_z_, kp_att_, kd_att_, kp_yaw_, kd_yaw_;
  amfce::FlightMode mode_ = amfce::FlightMode::FreeFlight;
  bool landed_ = false;
  double z_int_ = 0.0;  // m/s^2, integral of the height error
  bool holding_ = false;  // cutting with the lift and roll held
  double hold_F_t_ = 0.0, hold_phi_ = 0.0;  // N, rad: held from the contact instant
  amfce::ControlOutput out_{};
};

}  // namespace

// Registered by name when this file is linked in: `--controller example_pd`, and its own
// parameters `controller.example_pd.*` in --set, parameter files and config.yaml.
AMFCE_REGISTER_CONTROLLER(example_pd,
                          {"example_pd",
                           "example: PD position and attitude with an altitude integral (examples/custom_controller)",
                           {{"kp_pos", 2.25, amfce::positive(), "1/s^2", "omega_n 1.5 rad/s"},
                            {"kd_pos", 2.7, amfce::positive(), "1/s", "zeta 0.9"},
                            {"ki_z", 1.0, amfce::nonNegative(), "1/s^3", "hand tuned"},
                            {"kp_att", 36.0, amfce::positive(), "1/s^2", "omega_n 6 rad/s"},
                            {"kd_att", 9.6, amfce::positive(), "1/s", "zeta 0.8"},
                            {"kp_yaw", 9.0, amfce::positive(), "1/s^2", "omega_n 3 rad/s"},
                            {"kd_yaw", 5.4, amfce::positive(), "1/s", "zeta 0.9"}},
                           [](const amfce::ControllerContext& c) { return std::make_unique<ExamplePd>(c); }});
