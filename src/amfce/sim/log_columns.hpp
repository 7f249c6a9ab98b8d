// The columns of log.csv: one table gives each column's name, unit, frame, meaning, the values
// of an enumerated column and how its value is taken from a control step. The CSV header
// (logColumns()) and the rows (fillLogRow) both read it; the column count is its size.
#pragma once

#include <array>
#include <iterator>

#include "amfce/control/contact_detector.hpp"
#include "amfce/control/controller.hpp"
#include "amfce/model/engine.hpp"
#include "amfce/sensing/pipeline.hpp"
#include "amfce/sim/mission.hpp"

namespace amfce {

/// What one log row is taken from: the true state after a control period and what produced it.
struct LogInputs {
  double t;                  // s, engine time after the period
  const PlantState& x;       // the truth after the period
  const Euler& e;            // rad, its attitude (ZYX Euler angles of R_EB)
  const ForceBreakdown& F;   // forces at the start of the engine's last substep
  double branch_area;        // m^2, cross-section of the branch
  const MissionOutput& mo;   // this period's mission output
  const ControlOutput& co;   // the command applied
  const ChannelVec& d;       // true lumped disturbance over the period, in the observers' units
  const RigidBodyState& est;        // the estimate the controller read this period
  const EstimatedState* sensed;     // the sensing layer's full estimate; null without sensors
  const ContactDetector& detector;  // the contact detector after this period's update
};

struct LogColumn {
  const char* name;
  const char* unit;     // SI; "-" for a ratio, a flag or an enumeration
  const char* frame;    // E, B, or "-" (scalars, Euler angles, observer channels)
  const char* meaning;
  const char* values;   // enumerated columns: "value name, ..."; "" otherwise
  double (*value)(const LogInputs& in);
};

namespace log_detail {
using In = const LogInputs&;
inline double contact(In i) {
  return i.x.cut.phase == ContactPhase::InKerf ? 1.0 : (i.x.cut.phase == ContactPhase::Touching ? 0.5 : 0.0);
}
inline double cutProgress(In i) { return i.branch_area > 0.0 ? i.x.cut.cut_area / i.branch_area : 0.0; }
inline Euler estEuler(In i) { return eulerFromQuaternion(i.est.q_EB); }
inline double gyroBias(In i, int k) { return i.sensed != nullptr ? i.sensed->gyro_bias[k] : 0.0; }
inline double accelBias(In i, int k) { return i.sensed != nullptr ? i.sensed->accel_bias[k] : 0.0; }
}  // namespace log_detail

// clang-format off
inline constexpr LogColumn kLogTable[] = {
  {"t", "s", "-", "simulation time at the end of the control period", "", [](log_detail::In i) { return i.t; }},
  {"x", "m", "E", "CoM position, north", "", [](log_detail::In i) { return i.x.body.p_EB_E[0]; }},
  {"y", "m", "E", "CoM position, east", "", [](log_detail::In i) { return i.x.body.p_EB_E[1]; }},
  {"z", "m", "E", "CoM position, down", "", [](log_detail::In i) { return i.x.body.p_EB_E[2]; }},
  {"vx", "m/s", "E", "CoM velocity, north", "", [](log_detail::In i) { return i.x.body.v_EB_E[0]; }},
  {"vy", "m/s", "E", "CoM velocity, east", "", [](log_detail::In i) { return i.x.body.v_EB_E[1]; }},
  {"vz", "m/s", "E", "CoM velocity, down", "", [](log_detail::In i) { return i.x.body.v_EB_E[2]; }},
  {"phi", "rad", "-", "roll (ZYX Euler angle of R_EB)", "", [](log_detail::In i) { return i.e.phi; }},
  {"theta", "rad", "-", "pitch (ZYX Euler angle of R_EB)", "", [](log_detail::In i) { return i.e.theta; }},
  {"psi", "rad", "-", "yaw (ZYX Euler angle of R_EB)", "", [](log_detail::In i) { return i.e.psi; }},
  {"p", "rad/s", "B", "body rate about X_B", "", [](log_detail::In i) { return i.x.body.omega_B[0]; }},
  {"q", "rad/s", "B", "body rate about Y_B", "", [](log_detail::In i) { return i.x.body.omega_B[1]; }},
  {"r", "rad/s", "B", "body rate about Z_B", "", [](log_detail::In i) { return i.x.body.omega_B[2]; }},
  {"x_ref", "m", "E", "position reference, north", "", [](log_detail::In i) { return i.mo.ref.p_E[0]; }},
  {"y_ref", "m", "E", "position reference, east", "", [](log_detail::In i) { return i.mo.ref.p_E[1]; }},
  {"z_ref", "m", "E", "position reference, down", "", [](log_detail::In i) { return i.mo.ref.p_E[2]; }},
  {"phi_ref", "rad", "-", "roll reference of the inner loop", "", [](log_detail::In i) { return i.co.att_ref.phi; }},
  {"theta_ref", "rad", "-", "pitch reference of the inner loop", "",
   [](log_detail::In i) { return i.co.att_ref.theta; }},
  {"psi_ref", "rad", "-", "yaw reference of the inner loop", "", [](log_detail::In i) { return i.co.att_ref.psi; }},
  {"w1", "rad/s", "-", "speed of main rotor 1", "", [](log_detail::In i) { return i.x.w[0]; }},
  {"w2", "rad/s", "-", "speed of main rotor 2", "", [](log_detail::In i) { return i.x.w[1]; }},
  {"w3", "rad/s", "-", "speed of main rotor 3", "", [](log_detail::In i) { return i.x.w[2]; }},
  {"w4", "rad/s", "-", "speed of main rotor 4", "", [](log_detail::In i) { return i.x.w[3]; }},
  {"w5", "rad/s", "-", "speed of front duct 5", "", [](log_detail::In i) { return i.x.w[4]; }},
  {"w6", "rad/s", "-", "speed of front duct 6", "", [](log_detail::In i) { return i.x.w[5]; }},
  {"Ft", "N", "B", "main-rotor lift demanded of the allocator, along -Z_B (eq 18)", "",
   [](log_detail::In i) { return i.co.demand.F_t; }},
  {"Fh", "N", "B", "duct thrust demanded of the allocator, along +X_B (eq 18)", "",
   [](log_detail::In i) { return i.co.demand.F_h; }},
  {"Ux", "N m", "B", "torque demanded of the allocator, about X_B", "",
   [](log_detail::In i) { return i.co.demand.U_B[0]; }},
  {"Uy", "N m", "B", "torque demanded of the allocator, about Y_B", "",
   [](log_detail::In i) { return i.co.demand.U_B[1]; }},
  {"Uz", "N m", "B", "torque demanded of the allocator, about Z_B", "",
   [](log_detail::In i) { return i.co.demand.U_B[2]; }},
  {"mode", "-", "-", "controller operating mode", "0 free_flight, 1 cutting",
   [](log_detail::In i) { return static_cast<double>(i.co.mode); }},
  {"contact", "-", "-", "saw-branch contact phase", "0 none, 0.5 touching, 1 in_kerf", log_detail::contact},
  {"saw_speed", "rad/s", "-", "blade speed Omega_c", "", [](log_detail::In i) { return i.x.saw_speed; }},
  {"cut_progress", "-", "-", "removed cross-section / branch cross-section", "", log_detail::cutProgress},
  {"F_cut", "N", "-", "main cutting force F_x at the tip (eq 26-28)", "",
   [](log_detail::In i) { return i.F.cutting_force; }},
  {"fb_x", "N", "B", "total force on the body, X_B", "", [](log_detail::In i) { return i.F.total.force_B[0]; }},
  {"fb_y", "N", "B", "total force on the body, Y_B", "", [](log_detail::In i) { return i.F.total.force_B[1]; }},
  {"fb_z", "N", "B", "total force on the body, Z_B", "", [](log_detail::In i) { return i.F.total.force_B[2]; }},
  {"mb_x", "N m", "B", "total torque about the CoM, X_B", "", [](log_detail::In i) { return i.F.total.torque_B[0]; }},
  {"mb_y", "N m", "B", "total torque about the CoM, Y_B", "", [](log_detail::In i) { return i.F.total.torque_B[1]; }},
  {"mb_z", "N m", "B", "total torque about the CoM, Z_B", "", [](log_detail::In i) { return i.F.total.torque_B[2]; }},
  {"d_phi", "N m", "-", "true lumped disturbance of the roll channel (errata N4)", "",
   [](log_detail::In i) { return i.d[kRoll]; }},
  {"d_theta", "N m", "-", "true lumped disturbance of the pitch channel", "",
   [](log_detail::In i) { return i.d[kPitch]; }},
  {"d_psi", "N m", "-", "true lumped disturbance of the yaw channel", "", [](log_detail::In i) { return i.d[kYaw]; }},
  {"d_x", "N", "E", "true lumped disturbance of the x channel", "", [](log_detail::In i) { return i.d[kX]; }},
  {"d_y", "N", "E", "true lumped disturbance of the y channel", "", [](log_detail::In i) { return i.d[kY]; }},
  {"d_z", "N", "E", "true lumped disturbance of the z channel", "", [](log_detail::In i) { return i.d[kZ]; }},
  {"dhat_phi", "N m", "-", "observer estimate of d_phi", "", [](log_detail::In i) { return i.co.d_hat[kRoll]; }},
  {"dhat_theta", "N m", "-", "observer estimate of d_theta", "", [](log_detail::In i) { return i.co.d_hat[kPitch]; }},
  {"dhat_psi", "N m", "-", "observer estimate of d_psi", "", [](log_detail::In i) { return i.co.d_hat[kYaw]; }},
  {"dhat_x", "N", "E", "observer estimate of d_x", "", [](log_detail::In i) { return i.co.d_hat[kX]; }},
  {"dhat_y", "N", "E", "observer estimate of d_y", "", [](log_detail::In i) { return i.co.d_hat[kY]; }},
  {"dhat_z", "N", "E", "observer estimate of d_z", "", [](log_detail::In i) { return i.co.d_hat[kZ]; }},
  {"phase", "-", "-", "mission phase",
   "0 takeoff, 1 free_flight, 2 approach, 3 cutting, 4 recovery, 5 landing, 6 done",
   [](log_detail::In i) { return static_cast<double>(i.mo.phase); }},
  {"saw_on", "-", "-", "saw command", "0 off, 1 on", [](log_detail::In i) { return i.mo.saw_on ? 1.0 : 0.0; }},
  {"saturation", "-", "-", "allocation shortfall |x_demand - x_achieved| / |x_demand|, 0 when feasible", "",
   [](log_detail::In i) { return i.co.allocation.saturation; }},
  {"Fc_x", "N", "E", "contact reaction on the vehicle at the tip, north", "",
   [](log_detail::In i) { return i.F.contact_force_E[0]; }},
  {"Fc_y", "N", "E", "contact reaction on the vehicle at the tip, east", "",
   [](log_detail::In i) { return i.F.contact_force_E[1]; }},
  {"Fc_z", "N", "E", "contact reaction on the vehicle at the tip, down", "",
   [](log_detail::In i) { return i.F.contact_force_E[2]; }},
  {"vx_ref", "m/s", "E", "velocity reference, north", "", [](log_detail::In i) { return i.mo.ref.v_E[0]; }},
  {"vy_ref", "m/s", "E", "velocity reference, east", "", [](log_detail::In i) { return i.mo.ref.v_E[1]; }},
  {"vz_ref", "m/s", "E", "velocity reference, down", "", [](log_detail::In i) { return i.mo.ref.v_E[2]; }},
  {"cut_depth", "m", "-", "kerf depth along the feed direction", "", [](log_detail::In i) { return i.x.cut.depth; }},
  {"engaged", "-", "-", "blade removing wood this step", "0 no, 1 yes",
   [](log_detail::In i) { return i.x.cut.engaged ? 1.0 : 0.0; }},
  {"x_est", "m", "E", "estimated CoM position, north (the truth when sensing is ideal)", "",
   [](log_detail::In i) { return i.est.p_EB_E[0]; }},
  {"y_est", "m", "E", "estimated CoM position, east", "", [](log_detail::In i) { return i.est.p_EB_E[1]; }},
  {"z_est", "m", "E", "estimated CoM position, down", "", [](log_detail::In i) { return i.est.p_EB_E[2]; }},
  {"vx_est", "m/s", "E", "estimated CoM velocity, north", "", [](log_detail::In i) { return i.est.v_EB_E[0]; }},
  {"vy_est", "m/s", "E", "estimated CoM velocity, east", "", [](log_detail::In i) { return i.est.v_EB_E[1]; }},
  {"vz_est", "m/s", "E", "estimated CoM velocity, down", "", [](log_detail::In i) { return i.est.v_EB_E[2]; }},
  {"phi_est", "rad", "-", "estimated roll", "", [](log_detail::In i) { return log_detail::estEuler(i).phi; }},
  {"theta_est", "rad", "-", "estimated pitch", "", [](log_detail::In i) { return log_detail::estEuler(i).theta; }},
  {"psi_est", "rad", "-", "estimated yaw", "", [](log_detail::In i) { return log_detail::estEuler(i).psi; }},
  {"p_est", "rad/s", "B", "body rate about X_B the inner loop read (bias removed, filtered)", "",
   [](log_detail::In i) { return i.est.omega_B[0]; }},
  {"q_est", "rad/s", "B", "body rate about Y_B the inner loop read", "", [](log_detail::In i) { return i.est.omega_B[1]; }},
  {"r_est", "rad/s", "B", "body rate about Z_B the inner loop read", "", [](log_detail::In i) { return i.est.omega_B[2]; }},
  {"bg_x", "rad/s", "B", "estimated gyro bias, X_B (0 without sensors)", "",
   [](log_detail::In i) { return log_detail::gyroBias(i, 0); }},
  {"bg_y", "rad/s", "B", "estimated gyro bias, Y_B", "", [](log_detail::In i) { return log_detail::gyroBias(i, 1); }},
  {"bg_z", "rad/s", "B", "estimated gyro bias, Z_B", "", [](log_detail::In i) { return log_detail::gyroBias(i, 2); }},
  {"ba_x", "m/s^2", "B", "estimated accelerometer bias, X_B (0 without sensors)", "",
   [](log_detail::In i) { return log_detail::accelBias(i, 0); }},
  {"ba_y", "m/s^2", "B", "estimated accelerometer bias, Y_B", "",
   [](log_detail::In i) { return log_detail::accelBias(i, 1); }},
  {"ba_z", "m/s^2", "B", "estimated accelerometer bias, Z_B", "",
   [](log_detail::In i) { return log_detail::accelBias(i, 2); }},
  {"saw_speed_esc", "rad/s", "-", "the saw ESC's speed reading (the true speed without sensors)", "",
   [](log_detail::In i) { return i.sensed != nullptr ? i.sensed->saw_speed : i.x.saw_speed; }},
  {"contact_detected", "-", "-", "the contact detector's decision: the saw is in the cut", "0 no, 1 yes",
   [](log_detail::In i) { return i.detector.inContact() ? 1.0 : 0.0; }},
  {"feed_push", "N", "B", "the detector's push along -X_B (external force, baseline removed)", "",
   [](log_detail::In i) { return i.detector.push(); }},
  {"fsaw_x", "N", "B", "the branch's force on the vehicle at the saw (bark or kerf reaction + cutting force F_x), X_B", "",
   [](log_detail::In i) { return i.F.contact.force_B[0] + i.F.cutting.force_B[0]; }},
  {"fsaw_y", "N", "B", "the same, Y_B", "", [](log_detail::In i) { return i.F.contact.force_B[1] + i.F.cutting.force_B[1]; }},
  {"fsaw_z", "N", "B", "the same, Z_B", "", [](log_detail::In i) { return i.F.contact.force_B[2] + i.F.cutting.force_B[2]; }},
};
// clang-format on

/// One row of log.csv (SI units), in kLogTable's order.
inline constexpr int kLogColumns = static_cast<int>(std::size(kLogTable));
using LogRow = std::array<double, kLogColumns>;

/// The column names of kLogTable, for the CSV header.
const std::array<const char*, kLogColumns>& logColumns();
/// Index of the column named `name`; -1 if there is none.
int logColumnIndex(const char* name);
/// Every column's value of one row, by kLogTable.
void fillLogRow(LogRow& r, const LogInputs& in);

}  // namespace amfce
