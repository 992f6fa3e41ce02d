// A robot description: what a firmware team writes down from its CAD or servo setup, as plain
// data. For each of the 12 leg joints (left hip yaw, hip roll, hip pitch, knee, ankle pitch,
// ankle roll, then the right leg) how its servo is mounted against capstep's canonical axes
// (yaw +z, roll +x, pitch +y; leg_model.hpp), its zero offset, limits, stiffness and speed; the leg
// geometry (leg::LegParameters, the left leg; the right mirrors y); the link masses; the sole.
//
// The walker, the leg IK and the feed-forward work in the canonical joint space. The servo angle
// theta and the canonical angle q of one joint are related by (s = axis_sign, theta0 = zero_offset)
//   theta = s q + theta0,   q = s (theta - theta0)                                          (1)
// and limits apply in servo space: theta in [lower, upper]. The mapping lives here only.
//
// The joints are always given in that canonical order, however the leg mounts them: a leg whose
// hip servos come in another order from the torso down (pitch -> roll -> yaw on Booster T1,
// ToddlerBot, Unitree G1) says so in leg_chain (leg_chain.hpp) and gives its axis lines
// (has_leg_axes); the walker then models it from its axes and solves it with the numeric IK.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/robot/leg_chain.hpp"
#include "capstep/robot/leg_geometry.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace robot {

inline constexpr int leg_joint_count = 12;  ///< left hip yaw .. ankle roll, then the right leg

template <typename Scalar>
using LegJointVector = Eigen::Matrix<Scalar, leg_joint_count, 1>;

/// One servo as mounted: equation (1) and its limits.
template <typename Scalar>
struct ServoJoint {
  int axis_sign = 1;               ///< +1: turns about the canonical axis, -1: about its opposite
  Scalar zero_offset = Scalar(0);  ///< [rad] servo angle at the canonical zero pose
  Scalar lower = -std::numeric_limits<Scalar>::infinity();  ///< [rad] servo-space limit
  Scalar upper = std::numeric_limits<Scalar>::infinity();   ///< [rad] servo-space limit
  Scalar stiffness = Scalar(0);                             ///< [N*m/rad] position gain kp; 0: not known
  /// [rad/s] no-load speed (a datasheet's, or stall torque over damping); 0: not known
  Scalar max_speed = Scalar(0);

  bool valid() const noexcept {
    return (axis_sign == 1 || axis_sign == -1) && std::isfinite(zero_offset) && !std::isnan(lower) &&
           !std::isnan(upper) && lower <= upper && std::isfinite(stiffness) && stiffness >= Scalar(0) &&
           std::isfinite(max_speed) && max_speed >= Scalar(0);
  }
  /// Canonical angle [rad] of a servo angle, (1) right.
  Scalar to_canonical(Scalar servo) const noexcept { return Scalar(axis_sign) * (servo - zero_offset); }
  /// Servo target [rad] of a canonical angle, (1) left, clamped to [lower, upper].
  /// ok; unreachable (clamped); invalid_input (non-finite: `servo` is left as it was).
  Status to_servo(Scalar canonical, Scalar& servo) const noexcept {
    if (!std::isfinite(canonical)) return Status::invalid_input;
    const Scalar theta = Scalar(axis_sign) * canonical + zero_offset;
    servo = theta < lower ? lower : (theta > upper ? upper : theta);
    return servo == theta ? Status::ok : Status::unreachable;
  }
};

/// A link's mass [kg] and centre of mass [m] in the frame its joint turns (the torso frame for
/// the torso); those frames are aligned with the torso at the zero pose (leg_model.hpp).
template <typename Scalar>
struct LinkMass {
  Scalar mass = Scalar(0);
  kinematics::Vector3<Scalar> com = kinematics::Vector3<Scalar>::Zero();
};

template <typename Scalar>
struct RobotDescription {
  ServoJoint<Scalar> joints[leg_joint_count]{};  ///< left hip yaw .. ankle roll, then right
  leg::LegParameters<Scalar> leg{};              ///< left leg at the zero pose; right mirrors y
  LinkMass<Scalar> links[leg_joint_count]{};     ///< the link each joint turns
  LinkMass<Scalar> torso{};                      ///< everything above the hips (arms, head)
  /// Sole length (x) and width (y) [m], centred at leg.sole_in_ankle.
  Eigen::Matrix<Scalar, 2, 1> foot_size{Scalar(0.104), Scalar(0.066)};
  /// Optional: each leg's joint axis lines as mounted ([0] left, [1] right; torso frame, zero
  /// pose; each axis along the joint's canonical direction, the servo's axis times axis_sign) and
  /// its sole centre. With them, a leg the closed form does not fit (check_leg_geometry fails:
  /// axes that miss by more than 1 mm, a knee offset, tilted axes) is modelled from its axes and
  /// solved by the numeric IK (gait/body_model.hpp); `leg` then describes it approximately (for
  /// the gait limits, and as the frame origins the link centres are given from).
  bool has_leg_axes = false;
  LegAxes<Scalar> leg_axes[2]{};
  kinematics::Vector3<Scalar> sole_in_torso[2] = {kinematics::Vector3<Scalar>::Zero(),
                                                  kinematics::Vector3<Scalar>::Zero()};
  /// Each leg's joints in the order they are mounted from the torso down ([0] left, [1] right;
  /// leg_chain.hpp). Any order but the canonical one needs has_leg_axes (the closed form has one
  /// chain) and never takes the closed form. joints, links and leg_axes stay in canonical order;
  /// links[i] is still the link joint i turns (for a pitch -> roll -> yaw hip, the hip yaw's is
  /// the thigh).
  LegChainOrder leg_chain[2] = {canonical_leg_chain, canonical_leg_chain};

  /// true when both legs are mounted in the canonical order.
  bool canonical_chains() const noexcept { return leg_chain[0].canonical() && leg_chain[1].canonical(); }

  /// ok, or invalid_parameter (a bad servo, leg, mass or foot size; a chain order that is not a
  /// permutation of the hip joints followed by the knee and ankles, or one that is not canonical
  /// without has_leg_axes).
  Status validate() const noexcept {
    bool ok = leg.valid() && capstep::detail::all_finite(foot_size) && foot_size.minCoeff() > Scalar(0) &&
              std::isfinite(torso.mass) && torso.mass >= Scalar(0) && capstep::detail::all_finite(torso.com);
    for (const LegChainOrder& chain : leg_chain)
      ok = ok && chain.valid() && (has_leg_axes || chain.canonical());
    for (int i = 0; i < leg_joint_count; ++i) {
      ok = ok && joints[i].valid() && std::isfinite(links[i].mass) && links[i].mass >= Scalar(0) &&
           capstep::detail::all_finite(links[i].com);
      const AxisLine<Scalar>& line = leg_axes[i / 6].joint[i % 6];
      ok = ok &&
           (!has_leg_axes || (capstep::detail::all_finite(line.anchor, line.axis, sole_in_torso[i / 6]) &&
                              line.axis.norm() > Scalar(0)));
    }
    return ok ? Status::ok : Status::invalid_parameter;
  }
  /// Total mass [kg].
  Scalar total_mass() const noexcept {
    Scalar m = torso.mass;
    for (const LinkMass<Scalar>& l : links) m += l.mass;
    return m;
  }
};

/// Per-joint outcome of a whole-vector mapping: bit i set for joint i.
struct JointMapStatus {
  Status status = Status::ok;    ///< invalid_input if any input was non-finite, else unreachable
                                 ///< if any target was clamped, else ok
  std::uint32_t clamped = 0;     ///< targets clamped to the servo limits
  std::uint32_t non_finite = 0;  ///< inputs that were NaN/Inf (their outputs left as they were)
};

namespace detail {

/// Collects the per-joint statuses of `map_joint(i)` (ok, unreachable, invalid_input).
template <typename MapJoint>
JointMapStatus map_joints(MapJoint&& map_joint) noexcept {
  JointMapStatus out;
  for (int i = 0; i < leg_joint_count; ++i) {
    const Status s = map_joint(i);
    if (s == Status::invalid_input) out.non_finite |= std::uint32_t(1) << i;
    if (s == Status::unreachable) out.clamped |= std::uint32_t(1) << i;
  }
  out.status =
      out.non_finite != 0 ? Status::invalid_input : (out.clamped != 0 ? Status::unreachable : Status::ok);
  return out;
}

}  // namespace detail

/// Measured servo angles -> canonical angles, (1) right. Non-finite inputs (a servo that did not
/// answer) leave that entry of `canonical` as it was and are reported.
template <typename Scalar>
[[nodiscard]] inline JointMapStatus servo_to_canonical(const RobotDescription<Scalar>& description,
                                                       const LegJointVector<Scalar>& servo,
                                                       LegJointVector<Scalar>& canonical) noexcept {
  return detail::map_joints([&](int i) {
    if (!std::isfinite(servo[i])) return Status::invalid_input;
    canonical[i] = description.joints[i].to_canonical(servo[i]);
    return Status::ok;
  });
}

/// Canonical targets -> servo targets, (1) left, clamped to each servo's limits.
template <typename Scalar>
[[nodiscard]] inline JointMapStatus canonical_to_servo(const RobotDescription<Scalar>& description,
                                                       const LegJointVector<Scalar>& canonical,
                                                       LegJointVector<Scalar>& servo) noexcept {
  return detail::map_joints([&](int i) { return description.joints[i].to_servo(canonical[i], servo[i]); });
}

}  // namespace robot
}  // namespace capstep
