// Closed-form leg geometry for the placeholder joint-target sources (standing pose, open-loop
// stepping): joint angles that put a level sole at a position relative to the hip, for legs whose
// hip axes meet in one point and whose ankle axes meet in another (LegDimensions::
// closed_form_layout). Example code, checked against MuJoCo's forward kinematics in test_sim;
// capstep's own leg IK (include/capstep/kinematics, issue 4) replaces it in the walker.
//
// Derivation (torso frame, x forward, y left, z up; canonical axes: yaw +z, roll +x, pitch +y).
// The ankle target a = sole - Rz(yaw) * sole_in_ankle, relative to the hip, is first expressed in
// the yawed frame, p = Rz(-yaw) a. The hip roll phi turns the leg plane so that its "down"
// direction Rx(phi)(0,0,-1) = (0, sin phi, -cos phi) contains p: phi = atan2(p_y, -p_z). In that
// plane the hip-ankle distance is d = |p|, its forward angle beta = atan2(p_x, sqrt(p_y^2 + p_z^2)).
// Law of cosines: knee flexion kappa = pi - acos((L1^2 + L2^2 - d^2) / (2 L1 L2)), thigh-to-line
// angle a1 = acos((L1^2 + d^2 - L2^2) / (2 L1 d)). A rotation theta about +y maps (0,0,-1) to
// (-sin theta, 0, -cos theta), so the thigh points forward by beta + a1 for hip pitch
// -(beta + a1); the sole stays level for ankle pitch -(hip pitch + knee) and ankle roll -phi
// (Rz(yaw) Rx(phi) Ry(0) Rx(-phi) = Rz(yaw)).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>

#include "robot.hpp"

namespace capstep_sim {

/// Canonical joint angles of one leg [rad] (capstep's axes; the robot's description maps them to
/// its servos, capstep/robot/description.hpp), and whether the target was
/// reachable (if not, the leg is stretched toward it, stopping 1 mm short of the singularity).
struct LegAngles {
  std::array<double, kJointsPerLeg> q{};
  bool reachable = true;
};

/// Joint angles that place the sole centre at `sole_from_hip` [m] (torso axes, relative to the
/// hip pitch anchor), sole level and turned by `yaw` [rad] about the vertical.
inline LegAngles leg_angles_for_sole(const LegDimensions& dim, const Eigen::Vector3d& sole_from_hip,
                                     double yaw) noexcept {
  LegAngles out;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d offset = dim.sole_in_ankle;
  const Eigen::Vector3d offset_turned(c * offset.x() - s * offset.y(), s * offset.x() + c * offset.y(),
                                      offset.z());
  const Eigen::Vector3d a = sole_from_hip - offset_turned;
  const Eigen::Vector3d p(c * a.x() + s * a.y(), -s * a.x() + c * a.y(), a.z());
  const double L1 = dim.thigh, L2 = dim.shin;
  const double phi = std::atan2(p.y(), -p.z());
  const double down = std::sqrt(p.y() * p.y() + p.z() * p.z());
  const double beta = std::atan2(p.x(), down);
  double d = p.norm();
  const double d_max = L1 + L2 - 1e-3, d_min = std::fabs(L1 - L2) + 1e-3;
  if (d > d_max || d < d_min) {
    out.reachable = false;
    d = std::clamp(d, d_min, d_max);
  }
  const double cos_knee = std::clamp((L1 * L1 + L2 * L2 - d * d) / (2 * L1 * L2), -1.0, 1.0);
  const double cos_a1 = std::clamp((L1 * L1 + d * d - L2 * L2) / (2 * L1 * d), -1.0, 1.0);
  const double kappa = M_PI - std::acos(cos_knee);
  const double a1 = std::acos(cos_a1);
  const double hip_pitch_angle = -(beta + a1);
  out.q = {yaw, phi, hip_pitch_angle, kappa, -(hip_pitch_angle + kappa), -phi};
  return out;
}

}  // namespace capstep_sim
