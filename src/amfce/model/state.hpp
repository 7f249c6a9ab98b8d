// State of the rigid body (13 states) as the plant integrates it and the controller reads it.
#pragma once

#include "amfce/core/math.hpp"

namespace amfce {

struct RigidBodyState {
  Vec3 p_EB_E = Vec3::Zero();    // m, CoM position in E (NED; z < 0 is above the ground)
  Vec3 v_EB_E = Vec3::Zero();    // m/s, CoM velocity in E
  Quat q_EB = Quat::Identity();  // unit quaternion, body -> earth (R_EB)
  Vec3 omega_B = Vec3::Zero();   // rad/s, body rates (p, q, r) in B
};

}  // namespace amfce
