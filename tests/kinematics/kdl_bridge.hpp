// The same serial chain in orocos KDL, for cross-checks (tests) and side-by-side benchmarks.
// Frame i of a capstep tree is parent_from_i = offset_i * Rot(axis_i, q): in KDL that is a
// segment whose joint sits at offset_i's translation turning about offset_i.rotation * axis_i
// (KDL joints are expressed in the segment's parent frame), with f_tip = offset_i: KDL's f_tip is
// the tip at q = 0 in the segment's base frame (it stores joint.pose(0)^-1 f_tip internally).
#pragma once

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

#include <capstep/kinematics/tree.hpp>

namespace capstep_test {

inline KDL::Vector to_kdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

inline KDL::Rotation to_kdl(const Eigen::Matrix3d& R) {
  return KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}

/// The serial chain from the root to `tip` of a (double) tree, as a KDL chain.
template <int N, int F>
KDL::Chain to_kdl_chain(const capstep::kinematics::KinematicTree<double, N, F>& tree, int tip) {
  int path[F];
  int n = 0;
  for (int i = tip; i > 0; i = tree.frame(i).parent) path[n++] = i;
  KDL::Chain chain;
  for (int k = n - 1; k >= 0; --k) {
    const auto& f = tree.frame(path[k]);
    const auto& X = f.parent_from_frame_at_zero;
    if (f.joint >= 0) {
      chain.addSegment(
          KDL::Segment(KDL::Joint(to_kdl(X.translation),
                                  to_kdl(Eigen::Vector3d(X.rotation * f.axis_in_frame)), KDL::Joint::RotAxis),
                       KDL::Frame(to_kdl(X.rotation), to_kdl(X.translation))));
    } else {
      chain.addSegment(
          KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame(to_kdl(X.rotation), to_kdl(X.translation))));
    }
  }
  return chain;
}

}  // namespace capstep_test
