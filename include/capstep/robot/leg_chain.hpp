// The order in which one leg's six joints are mounted along its chain, from the torso down.
//
// capstep indexes a leg's joints canonically (leg::LegJoint: hip yaw, hip roll, hip pitch, knee,
// ankle pitch, ankle roll), and the walker, the servo mapping (description.hpp) and the closed-
// form leg (leg_model.hpp) work in that index space. Makers mount the hip's three servos in other
// orders: Booster T1, ToddlerBot and Unitree G1 go hip pitch -> roll -> yaw. The angles mean the
// same (each turns its own axis), but the leg's kinematics differ: the thigh turns by
//   R = R_pitch(q_2) R_roll(q_1) R_yaw(q_0)   instead of   R = R_yaw(q_0) R_roll(q_1) R_pitch(q_2),
// so such a leg is never the closed form; it is modelled from its axis lines and solved by the
// numeric IK (gait/body_model.hpp). Only the hip may be reordered: every published leg has the
// knee below the hip and the ankle pitch above the ankle roll, and the knee's [0, pi] limit and
// the sole below the ankle roll rely on it.
#pragma once

#include "capstep/leg/leg_model.hpp"

namespace capstep {
namespace robot {

/// One leg's joints in chain order: joint[n] is the leg::LegJoint mounted n-th from the torso.
struct LegChainOrder {
  int joint[6] = {leg::hip_yaw, leg::hip_roll, leg::hip_pitch, leg::knee, leg::ankle_pitch, leg::ankle_roll};

  /// A permutation of the three hip joints, then the knee, ankle pitch and ankle roll in place.
  constexpr bool valid() const noexcept {
    bool seen[3] = {false, false, false};
    for (int n = 0; n < 3; ++n) {
      const int k = joint[n];
      if (k < leg::hip_yaw || k > leg::hip_pitch || seen[k]) return false;
      seen[k] = true;
    }
    return joint[3] == leg::knee && joint[4] == leg::ankle_pitch && joint[5] == leg::ankle_roll;
  }
  /// hip yaw -> roll -> pitch -> knee -> ankle pitch -> roll: the closed-form leg's order.
  constexpr bool canonical() const noexcept {
    for (int n = 0; n < 6; ++n) {
      if (joint[n] != n) return false;
    }
    return true;
  }
};

/// hip yaw, roll, pitch, knee, ankle pitch, roll (DARwIn-OP, OP3, capstep's closed-form leg).
inline constexpr LegChainOrder canonical_leg_chain{};
/// hip pitch, roll, yaw, knee, ankle pitch, roll (Booster T1, ToddlerBot, Unitree G1).
inline constexpr LegChainOrder hip_pitch_roll_yaw_chain{
    {leg::hip_pitch, leg::hip_roll, leg::hip_yaw, leg::knee, leg::ankle_pitch, leg::ankle_roll}};

}  // namespace robot
}  // namespace capstep
