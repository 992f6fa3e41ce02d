// The common humanoid 6-DOF leg (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll)
// as parameters and as frames of a KinematicTree. Thesis 2.2.1, figure 2.3 (DARwIn-OP chains).
//
// Layout at q = 0, all frames aligned with the root (x forward, y left, z up):
//   hip_yaw     at hip_in_root,         axis z
//   hip_roll    at the same point,      axis x   (the three hip axes intersect)
//   hip_pitch   at the same point,      axis y
//   knee        at (0, 0, -thigh),      axis y
//   ankle_pitch at (0, 0, -shin),       axis y
//   ankle_roll  at the same point,      axis x   (the two ankle axes intersect)
//   sole        at sole_in_ankle (fixed)
// Positive pitch turns the leg's downward vector backwards (right-handed about +y), so the knee
// bends with q_knee > 0.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace leg {

using capstep::Side;  // side.hpp

/// Joint indices within one leg, in chain order.
enum LegJoint : int { hip_yaw = 0, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll };

/// Geometry of one leg, given for the LEFT leg; the right leg mirrors y.
/// Defaults: a DARwIn-OP-class kid-size leg.
template <typename Scalar>
struct LegParameters {
  kinematics::Vector3<Scalar> hip_in_root{Scalar(0), Scalar(0.037), Scalar(0)};  ///< hip centre [m]
  Scalar thigh_length = Scalar(0.093);                                           ///< hip centre to knee [m]
  Scalar shin_length = Scalar(0.093);                                            ///< knee to ankle centre [m]
  kinematics::Vector3<Scalar> sole_in_ankle{Scalar(0), Scalar(0), Scalar(-0.0335)};  ///< [m]

  /// hip_in_root of a side (y mirrored for the right leg).
  kinematics::Vector3<Scalar> hip_for(Side side) const noexcept {
    return {hip_in_root.x(), lateral_sign<Scalar>(side) * hip_in_root.y(), hip_in_root.z()};
  }
  /// sole_in_ankle of a side (y mirrored for the right leg).
  kinematics::Vector3<Scalar> sole_for(Side side) const noexcept {
    return {sole_in_ankle.x(), lateral_sign<Scalar>(side) * sole_in_ankle.y(), sole_in_ankle.z()};
  }
  bool valid() const noexcept {
    return capstep::detail::all_finite(hip_in_root, sole_in_ankle) && std::isfinite(thigh_length) &&
           std::isfinite(shin_length) && thigh_length > Scalar(0) && shin_length > Scalar(0);
  }
};

using LegParametersf = LegParameters<float>;
using LegParametersd = LegParameters<double>;

/// Frames added by add_leg().
struct LegFrames {
  int joint_frame[6];  ///< frames turned by hip_yaw ... ankle_roll
  int sole;            ///< the sole frame
  int first_joint;     ///< tree joint index of hip_yaw (the leg's joints are consecutive)
  Status status;       ///< ok, or invalid_parameter (tree too small, bad parameters)
};

/// Appends one leg (6 revolute frames + the sole) below `parent`; the hip sits at
/// params.hip_for(side) in `parent`. Link masses can be set afterwards with set_mass().
///
/// Default joint limits: the knee in [0, pi], the others unlimited (set the robot's own with
/// tree.set_joint_limits(first_joint + k, ...)). Why the knee: the leg length
/// |r|^2 = t^2 + s^2 + 2 t s cos q4 (leg_ik.hpp) is even in q4, so every reachable sole pose has
/// two knee solutions, +q4 and the hyper-extended mirror -q4 (with q5 and the hip angles
/// adjusted). leg_ik() returns q4 = acos(...) in [0, pi], and a numeric IK from a warm start near
/// the stretched knee (q4 = 0, where both branches meet) would otherwise cross to the mirror
/// branch, which no humanoid knee can take; q4 > pi would fold the shin through the thigh. The
/// other joints' ranges are the robot's; no geometric argument bounds them.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline LegFrames add_leg(kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                       int parent, const LegParameters<Scalar>& params, Side side) noexcept {
  using kinematics::translation;
  using V = kinematics::Vector3<Scalar>;
  LegFrames out{{-1, -1, -1, -1, -1, -1}, -1, tree.joint_count(), Status::invalid_parameter};
  if (!params.valid()) return out;
  const kinematics::Transform<Scalar> offsets[6] = {translation(params.hip_for(side)),
                                                    kinematics::Transform<Scalar>{},
                                                    kinematics::Transform<Scalar>{},
                                                    translation(Scalar(0), Scalar(0), -params.thigh_length),
                                                    translation(Scalar(0), Scalar(0), -params.shin_length),
                                                    kinematics::Transform<Scalar>{}};
  const V axes[6] = {V::UnitZ(), V::UnitX(), V::UnitY(), V::UnitY(), V::UnitY(), V::UnitX()};
  int at = parent;
  for (int k = 0; k < 6; ++k) {
    const kinematics::FrameId id = tree.add_revolute(at, offsets[k], axes[k]);
    if (id.status != Status::ok) return out;
    out.joint_frame[k] = at = id.frame;
  }
  const Scalar pi = Scalar(3.14159265358979323846);
  if (tree.set_joint_limits(out.first_joint + knee, Scalar(0), pi) != Status::ok) return out;
  const kinematics::FrameId sole = tree.add_fixed(at, translation(params.sole_for(side)));
  if (sole.status != Status::ok) return out;
  out.sole = sole.frame;
  out.status = Status::ok;
  return out;
}

}  // namespace leg
}  // namespace capstep
