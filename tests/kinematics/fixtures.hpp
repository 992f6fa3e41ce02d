// Shared fixtures for the kinematics, IK and stability tests: a random two-chain tree, the
// DARwIn-OP-class leg, finite-difference Jacobians (the oracle for the analytic ones).
#pragma once

#include <random>

#include <Eigen/Core>

#include <capstep/kinematics/forward.hpp>
#include <capstep/kinematics/transform.hpp>
#include <capstep/kinematics/tree.hpp>
#include <capstep/leg/leg_model.hpp>

namespace capstep_test {

namespace kin = capstep::kinematics;

template <typename Scalar>
Scalar uniform(std::mt19937_64& rng, double lo, double hi) {
  return Scalar(std::uniform_real_distribution<double>(lo, hi)(rng));
}

template <typename Scalar>
kin::Vector3<Scalar> random_vector(std::mt19937_64& rng, double lo, double hi) {
  return {uniform<Scalar>(rng, lo, hi), uniform<Scalar>(rng, lo, hi), uniform<Scalar>(rng, lo, hi)};
}

template <typename Scalar>
kin::Vector3<Scalar> random_unit(std::mt19937_64& rng) {
  for (;;) {
    const kin::Vector3<Scalar> v = random_vector<Scalar>(rng, -1, 1);
    if (v.norm() > Scalar(0.2)) return v.normalized();
  }
}

template <typename Scalar>
kin::Matrix3<Scalar> random_rotation(std::mt19937_64& rng, double max_angle = 3.14159) {
  return kin::rotation_about(random_unit<Scalar>(rng), uniform<Scalar>(rng, -max_angle, max_angle));
}

template <typename Scalar>
kin::Transform<Scalar> random_transform(std::mt19937_64& rng, double reach = 0.1) {
  return {random_rotation<Scalar>(rng), random_vector<Scalar>(rng, -reach, reach)};
}

/// Random tree: root; chain A = 4 revolute frames, a fixed frame between joints 2 and 3, a fixed
/// tip; chain B = 3 revolute frames and a fixed tip. Random axes, offsets, masses, CoMs.
constexpr int kTreeJoints = 7;
constexpr int kTreeFrames = 11;
struct RandomTreeFrames {
  int tip_a, tip_b, mid_a, mid_b;
};

template <typename Scalar>
using RandomTree = kin::KinematicTree<Scalar, kTreeJoints, kTreeFrames>;

template <typename Scalar>
RandomTreeFrames build_random_tree(std::mt19937_64& rng, RandomTree<Scalar>& tree) {
  auto mass = [&] { return uniform<Scalar>(rng, 0.05, 1.0); };
  auto com = [&] { return random_vector<Scalar>(rng, -0.05, 0.05); };
  (void)tree.set_mass(0, mass(), com());
  RandomTreeFrames f{};
  int at = 0;
  for (int k = 0; k < 4; ++k) {
    at = tree.add_revolute(at, random_transform<Scalar>(rng), random_unit<Scalar>(rng), mass(), com()).frame;
    if (k == 1) at = tree.add_fixed(at, random_transform<Scalar>(rng), mass(), com()).frame;
    if (k == 2) f.mid_a = at;
  }
  f.tip_a = tree.add_fixed(at, random_transform<Scalar>(rng)).frame;
  at = 0;
  for (int k = 0; k < 3; ++k) {
    at = tree.add_revolute(at, random_transform<Scalar>(rng), random_unit<Scalar>(rng), mass(), com()).frame;
    if (k == 1) f.mid_b = at;
  }
  f.tip_b = tree.add_fixed(at, random_transform<Scalar>(rng)).frame;
  return f;
}

template <typename Scalar, int N>
Eigen::Matrix<Scalar, N, 1> random_q(std::mt19937_64& rng, double range = 3.14159) {
  Eigen::Matrix<Scalar, N, 1> q;
  for (int j = 0; j < N; ++j) q[j] = uniform<Scalar>(rng, -range, range);
  return q;
}

/// One DARwIn-OP-class leg hanging from the root: 6 joints, frames root + 6 + sole.
template <typename Scalar>
using LegTree = kin::KinematicTree<Scalar, 6, 8>;

template <typename Scalar>
capstep::leg::LegFrames build_leg(LegTree<Scalar>& tree, capstep::leg::Side side,
                                  const capstep::leg::LegParameters<Scalar>& params = {}) {
  return capstep::leg::add_leg(tree, 0, params, side);
}

/// Random leg angles in a human-like range; knee in [knee_lo, knee_hi].
template <typename Scalar>
Eigen::Matrix<Scalar, 6, 1> random_leg_q(std::mt19937_64& rng, double knee_lo = 0.0, double knee_hi = 2.0) {
  Eigen::Matrix<Scalar, 6, 1> q;
  q << uniform<Scalar>(rng, -0.8, 0.8), uniform<Scalar>(rng, -0.5, 0.5), uniform<Scalar>(rng, -1.2, 0.8),
      uniform<Scalar>(rng, knee_lo, knee_hi), uniform<Scalar>(rng, -1.0, 1.0),
      uniform<Scalar>(rng, -0.5, 0.5);
  return q;
}

/// Finite-difference step and comparison tolerance per Scalar (central differences: truncation
/// ~h^2, rounding ~eps/h).
template <typename Scalar>
struct FdTolerance;
template <>
struct FdTolerance<double> {
  static constexpr double step = 1e-6;
  static constexpr double tol = 1e-7;
};
template <>
struct FdTolerance<float> {
  static constexpr float step = 1e-2f;
  static constexpr float tol = 1e-4f;
};

/// Central-difference 6 x N Jacobian of (point on `frame` seen from `reference`; rotation
/// vector of reference_from_frame, via log(R(q+h) R(q-h)^T) / 2h).
template <typename Scalar, int N, int F>
Eigen::Matrix<Scalar, 6, N> fd_pose_jacobian(const kin::KinematicTree<Scalar, N, F>& tree,
                                             const Eigen::Matrix<Scalar, N, 1>& q, int frame, int reference,
                                             const kin::Vector3<Scalar>& point) {
  const Scalar h = FdTolerance<Scalar>::step;
  Eigen::Matrix<Scalar, 6, N> J;
  kin::FramePoses<Scalar, F> plus, minus;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<Scalar, N, 1> qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    (void)kin::forward_kinematics(tree, qp, plus);
    (void)kin::forward_kinematics(tree, qm, minus);
    const kin::Transform<Scalar> Xp = kin::relative_pose(plus, reference, frame).a_from_b;
    const kin::Transform<Scalar> Xm = kin::relative_pose(minus, reference, frame).a_from_b;
    J.template block<3, 1>(0, j) = (Xp.apply(point) - Xm.apply(point)) / (Scalar(2) * h);
    J.template block<3, 1>(3, j) =
        kin::rotation_log<Scalar>(Xp.rotation * Xm.rotation.transpose()) / (Scalar(2) * h);
  }
  return J;
}

}  // namespace capstep_test
