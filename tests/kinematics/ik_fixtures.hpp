// Fixtures for the IK tests and benchmarks: the leg with hardware-like joint limits, a 7-joint
// serial arm with random axes, a biped (two legs from one torso) with link masses.
#pragma once

#include <capstep/ik/solver.hpp>
#include <capstep/leg/leg_model.hpp>

#include "fixtures.hpp"

namespace capstep_test {

/// DARwIn-OP-class joint limits [rad]: yaw, roll, pitch, knee (never hyper-extends), ankle pitch, ankle roll.
template <typename Scalar, int N, int F>
void set_leg_limits(capstep::kinematics::KinematicTree<Scalar, N, F>& tree, int first_joint) {
  const double lo[6] = {-1.2, -0.8, -1.8, 0.0, -1.4, -0.8};
  const double hi[6] = {1.2, 0.8, 1.0, 2.6, 1.4, 0.8};
  for (int k = 0; k < 6; ++k) (void)tree.set_joint_limits(first_joint + k, Scalar(lo[k]), Scalar(hi[k]));
}

/// A 7-joint serial chain with random axes and offsets, and a fixed tip.
template <typename Scalar>
using ArmTree = capstep::kinematics::KinematicTree<Scalar, 7, 9>;

template <typename Scalar>
int build_arm(std::mt19937_64& rng, ArmTree<Scalar>& tree) {
  int at = 0;
  for (int k = 0; k < 7; ++k) {
    const capstep::kinematics::Transform<Scalar> offset{random_rotation<Scalar>(rng),
                                                        random_vector<Scalar>(rng, -0.15, 0.15)};
    at = tree.add_revolute(at, offset, random_unit<Scalar>(rng), uniform<Scalar>(rng, 0.1, 1.0),
                           random_vector<Scalar>(rng, -0.05, 0.05))
             .frame;
  }
  return tree.add_fixed(at, capstep::kinematics::translation<Scalar>(0, 0, Scalar(0.1))).frame;
}

/// Two legs from the torso (the root): 12 joints, 15 frames, DARwIn-OP-class masses.
template <typename Scalar>
using BipedTree = capstep::kinematics::KinematicTree<Scalar, 12, 15>;

struct BipedFrames {
  capstep::leg::LegFrames left, right;
};

template <typename Scalar>
BipedFrames build_biped(BipedTree<Scalar>& tree) {
  namespace kin = capstep::kinematics;
  const capstep::leg::LegParameters<Scalar> params;
  BipedFrames f{capstep::leg::add_leg(tree, 0, params, capstep::leg::Side::left),
                capstep::leg::add_leg(tree, 0, params, capstep::leg::Side::right)};
  (void)tree.set_mass(0, Scalar(1.9), kin::Vector3<Scalar>(0, 0, Scalar(0.08)));  // torso, arms, head
  for (const capstep::leg::LegFrames* leg : {&f.left, &f.right}) {
    (void)tree.set_mass(leg->joint_frame[capstep::leg::hip_pitch], Scalar(0.12),
                        kin::Vector3<Scalar>(0, 0, Scalar(-0.045)));
    (void)tree.set_mass(leg->joint_frame[capstep::leg::knee], Scalar(0.07),
                        kin::Vector3<Scalar>(0, 0, Scalar(-0.045)));
    (void)tree.set_mass(leg->joint_frame[capstep::leg::ankle_roll], Scalar(0.08),
                        kin::Vector3<Scalar>(0, 0, Scalar(-0.02)));
    set_leg_limits(tree, leg->first_joint);
  }
  return f;
}

}  // namespace capstep_test
