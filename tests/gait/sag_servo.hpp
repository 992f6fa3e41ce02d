// A position servo model for the gravity feed-forward tests: at rest each servo of stiffness kp
// holds its joint at q = q_target - tau(q) / kp, tau the static torque its joint needs there with
// the sole `support_sole` flat on level ground carrying `share` of the weight and `other_sole`
// the rest (gait/gravity_feedforward.hpp). Solved by fixed-point iteration (a contraction for
// kid-size loads: tau changes by far less than kp per radian).
#pragma once

#include <catch2/catch.hpp>

#include "capstep/gait/gravity_feedforward.hpp"
#include "capstep/gait/walker.hpp"

namespace capstep_test {

template <typename S>
capstep::gait::JointVector<S> sagged_pose(const capstep::gait::BodyModel<S>& body,
                                          const capstep::gait::JointVector<S>& target, int support_sole,
                                          int other_sole, S share, S kp, int iterations = 200) {
  capstep::gait::JointVector<S> q = target;
  for (int it = 0; it < iterations; ++it) {
    capstep::kinematics::FramePoses<S, capstep::gait::walker_frames> poses;
    REQUIRE(capstep::kinematics::forward_kinematics(body.tree, q, poses) == capstep::Status::ok);
    // Level ground under the support sole: the vertical is its z axis.
    const Eigen::Matrix<S, 3, 1> up = poses.root_from_frame[support_sole].rotation.col(2);
    const auto tau =
        capstep::gait::static_joint_torques(body.tree, poses, support_sole, other_sole, share, up);
    REQUIRE(tau.status == capstep::Status::ok);
    q = target - tau.torque / kp;
  }
  return q;
}

}  // namespace capstep_test
