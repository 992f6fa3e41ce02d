// Kinematics: transforms, FK, relative poses, Jacobians (vs central finite differences, also at
// the stretched knee), centre of mass, bad input, allocations.
#include <catch2/catch.hpp>
#include <rapidcheck/catch.h>

#include <Eigen/Geometry>

#include <capstep/kinematics/com.hpp>
#include <capstep/kinematics/forward.hpp>
#include <capstep/kinematics/jacobian.hpp>
#include <capstep/kinematics/transform.hpp>
#include <capstep/kinematics/tree.hpp>

#include "alloc_counter.hpp"
#include "fixtures.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
using capstep::Status;
using namespace capstep_test;

namespace {

/// Independent FK oracle: 4x4 homogeneous matrices with Eigen's AngleAxis, walking from the root.
template <typename Scalar, int N, int F>
Eigen::Matrix<Scalar, 4, 4> homogeneous_fk(const kin::KinematicTree<Scalar, N, F>& tree,
                                           const Eigen::Matrix<Scalar, N, 1>& q, int frame) {
  Eigen::Matrix<Scalar, 4, 4> T = Eigen::Matrix<Scalar, 4, 4>::Identity();
  for (int i = frame; i > 0; i = tree.frame(i).parent) {
    const auto& f = tree.frame(i);
    Eigen::Matrix<Scalar, 4, 4> offset = Eigen::Matrix<Scalar, 4, 4>::Identity();
    offset.template topLeftCorner<3, 3>() = f.parent_from_frame_at_zero.rotation;
    offset.template topRightCorner<3, 1>() = f.parent_from_frame_at_zero.translation;
    Eigen::Matrix<Scalar, 4, 4> joint = Eigen::Matrix<Scalar, 4, 4>::Identity();
    if (f.joint >= 0) {
      joint.template topLeftCorner<3, 3>() =
          Eigen::AngleAxis<Scalar>(q[f.joint], f.axis_in_frame).toRotationMatrix();
    }
    T = offset * joint * T;
  }
  return T;
}

}  // namespace

TEMPLATE_TEST_CASE("transform: inverse, composition and elementary rotations", "[kinematics]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(101);
  const S tol = S(50) * std::numeric_limits<S>::epsilon();
  for (int n = 0; n < 200; ++n) {
    const kin::Transform<S> A = random_transform<S>(rng), B = random_transform<S>(rng),
                            C = random_transform<S>(rng);
    const kin::Vector3<S> p = random_vector<S>(rng, -1, 1);
    const S angle = uniform<S>(rng, -4, 4);
    INFO("case " << n << " angle " << angle);
    CHECK(((A * A.inverse()).rotation - kin::Matrix3<S>::Identity()).cwiseAbs().maxCoeff() < tol);
    CHECK((A * A.inverse()).translation.norm() < tol);
    CHECK(((A * B) * C).apply(p).isApprox((A * (B * C)).apply(p), tol));
    CHECK((A * B).apply(p).isApprox(A.apply(B.apply(p)), tol));
    CHECK(kin::rotation_x(angle).isApprox(kin::rotation_about<S>(kin::Vector3<S>::UnitX(), angle), tol));
    CHECK(kin::rotation_y(angle).isApprox(kin::rotation_about<S>(kin::Vector3<S>::UnitY(), angle), tol));
    CHECK(kin::rotation_z(angle).isApprox(kin::rotation_about<S>(kin::Vector3<S>::UnitZ(), angle), tol));
    const kin::Vector3<S> axis = random_unit<S>(rng);
    CHECK(
        kin::rotation_about(axis, angle).isApprox(Eigen::AngleAxis<S>(angle, axis).toRotationMatrix(), tol));
    // Active, right-handed: rotating x by +90 deg about z gives y.
    CHECK((kin::rotation_z(S(1.5707963267948966)) * kin::Vector3<S>::UnitX() - kin::Vector3<S>::UnitY())
              .norm() < tol);
  }
}

TEMPLATE_TEST_CASE("transform: rotation_log inverts rotation_about, also near 0 and pi", "[kinematics]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(102);
  const S pi = S(3.14159265358979323846);
  const S tol = std::is_same<S, float>::value ? S(2e-3) : S(1e-7);
  for (int n = 0; n < 600; ++n) {
    const kin::Vector3<S> axis = random_unit<S>(rng);
    S angle;
    switch (n % 3) {
      case 0: angle = uniform<S>(rng, 0, pi); break;
      case 1: angle = S(std::pow(10.0, uniform<double>(rng, -9, -1))); break;
      default: angle = pi - S(std::pow(10.0, uniform<double>(rng, -6, -1))); break;
    }
    const kin::Vector3<S> log = kin::rotation_log<S>(kin::rotation_about(axis, angle));
    INFO("angle " << angle << " axis " << axis.transpose() << " log " << log.transpose());
    CHECK((log - angle * axis).norm() <= tol * (S(1) + angle));
    REQUIRE(log.allFinite());
  }
  const kin::Matrix3<S> nan_R = kin::Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  CHECK(kin::rotation_log<S>(nan_R) == kin::Vector3<S>::Zero());
}

TEMPLATE_TEST_CASE("fk: every frame equals a 4x4 homogeneous product with AngleAxis", "[kinematics]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(103);
  const S tol = std::is_same<S, float>::value ? S(2e-5) : S(1e-12);
  for (int n = 0; n < 50; ++n) {
    RandomTree<S> tree;
    const RandomTreeFrames f = build_random_tree(rng, tree);
    REQUIRE(tree.complete());
    const auto q = random_q<S, kTreeJoints>(rng);
    kin::FramePoses<S, kTreeFrames> poses;
    REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
    for (int i = 0; i < kTreeFrames; ++i) {
      const Eigen::Matrix<S, 4, 4> T = homogeneous_fk(tree, q, i);
      INFO("case " << n << " frame " << i << " q " << q.transpose());
      CHECK((poses.root_from_frame[i].rotation - T.template topLeftCorner<3, 3>()).cwiseAbs().maxCoeff() <
            tol);
      CHECK((poses.root_from_frame[i].translation - T.template topRightCorner<3, 1>()).cwiseAbs().maxCoeff() <
            tol);
    }
    // Across chains: tip_b seen from tip_a, against the oracle.
    const Eigen::Matrix<S, 4, 4> a = homogeneous_fk(tree, q, f.tip_a), b = homogeneous_fk(tree, q, f.tip_b);
    const Eigen::Matrix<S, 4, 4> a_from_b = a.inverse() * b;
    const auto rel = kin::relative_pose(poses, f.tip_a, f.tip_b);
    REQUIRE(rel.status == Status::ok);
    CHECK((rel.a_from_b.translation - a_from_b.template topRightCorner<3, 1>()).cwiseAbs().maxCoeff() < tol);
    CHECK((rel.a_from_b.rotation - a_from_b.template topLeftCorner<3, 3>()).cwiseAbs().maxCoeff() < tol);
  }
}

namespace {

template <typename S, int N, int F>
void check_all_jacobians(const kin::KinematicTree<S, N, F>& tree, const Eigen::Matrix<S, N, 1>& q, int frame,
                         int reference, const kin::detail::nondeduced<kin::Vector3<S>>& point) {
  kin::FramePoses<S, F> poses;
  REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
  const Eigen::Matrix<S, 6, N> J_fd = fd_pose_jacobian(tree, q, frame, reference, point);
  const S tol = FdTolerance<S>::tol;
  INFO("frame " << frame << " reference " << reference << " q " << q.transpose());
  kin::PoseJacobian<S, N> J_pose_q;
  REQUIRE(kin::jacobian_pose(tree, poses, frame, reference, point, J_pose_q) == Status::ok);
  CAPTURE(J_pose_q, J_fd);
  CHECK((J_pose_q - J_fd).cwiseAbs().maxCoeff() < tol);
  kin::Jacobian3<S, N> J_pos_q, J_rot_q, J_axis_q;
  REQUIRE(kin::jacobian_position(tree, poses, frame, reference, point, J_pos_q) == Status::ok);
  REQUIRE(kin::jacobian_orientation(tree, poses, frame, reference, J_rot_q) == Status::ok);
  CHECK((J_pos_q - J_fd.template topRows<3>()).cwiseAbs().maxCoeff() < tol);
  CHECK((J_rot_q - J_fd.template bottomRows<3>()).cwiseAbs().maxCoeff() < tol);
  // Axis direction: FD of R_ref^T R_frame u.
  const kin::Vector3<S> u = kin::Vector3<S>(S(0.3), S(-0.5), S(0.81)).normalized();
  REQUIRE(kin::jacobian_axis(tree, poses, frame, reference, u, J_axis_q) == Status::ok);
  const S h = FdTolerance<S>::step;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<S, N, 1> qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    kin::FramePoses<S, F> pp, pm;
    (void)kin::forward_kinematics(tree, qp, pp);
    (void)kin::forward_kinematics(tree, qm, pm);
    const kin::Vector3<S> dp = kin::relative_pose(pp, reference, frame).a_from_b.rotation * u;
    const kin::Vector3<S> dm = kin::relative_pose(pm, reference, frame).a_from_b.rotation * u;
    CHECK(((dp - dm) / (S(2) * h) - J_axis_q.col(j)).cwiseAbs().maxCoeff() < tol);
  }
}

}  // namespace

TEMPLATE_TEST_CASE("jacobian: pose, position, orientation, axis match central FD, across chains",
                   "[kinematics]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(104);
  for (int n = 0; n < 40; ++n) {
    RandomTree<S> tree;
    const RandomTreeFrames f = build_random_tree(rng, tree);
    const auto q = random_q<S, kTreeJoints>(rng);
    const kin::Vector3<S> point = random_vector<S>(rng, -0.1, 0.1);
    INFO("case " << n);
    check_all_jacobians(tree, q, f.tip_a, 0, point);        // tip in the root
    check_all_jacobians(tree, q, f.tip_a, f.tip_b, point);  // foot to foot, across chains
    check_all_jacobians(tree, q, 0, f.tip_b, point);        // root seen from a tip (inverted chain)
    check_all_jacobians(tree, q, f.tip_a, f.mid_a, point);  // within one chain
    check_all_jacobians(tree, q, f.mid_b, f.tip_a, point);
    check_all_jacobians(tree, q, f.tip_a, f.tip_a, point);  // itself: zero
  }
}

TEMPLATE_TEST_CASE("jacobian: matches FD at and near the stretched knee", "[kinematics]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(105);
  for (int n = 0; n < 60; ++n) {
    LegTree<S> tree;
    const auto leg = build_leg(tree, n % 2 ? capstep::leg::Side::left : capstep::leg::Side::right);
    REQUIRE(leg.status == Status::ok);
    auto q = random_leg_q<S>(rng, 0.0, 1e-3);
    if (n % 5 == 0) q[capstep::leg::knee] = S(0);
    INFO("case " << n);
    check_all_jacobians(tree, q, leg.sole, 0, kin::Vector3<S>::Zero());
    check_all_jacobians(tree, q, 0, leg.sole, kin::Vector3<S>::Zero());  // root from the foot
  }
}

TEMPLATE_TEST_CASE("com: centre of mass and its Jacobian match the definition and FD in any frame",
                   "[kinematics]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(106);
  const S tol = FdTolerance<S>::tol;
  for (int n = 0; n < 40; ++n) {
    RandomTree<S> tree;
    const RandomTreeFrames f = build_random_tree(rng, tree);
    const auto q = random_q<S, kTreeJoints>(rng);
    kin::FramePoses<S, kTreeFrames> poses;
    REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
    for (int reference : {0, f.tip_a, f.mid_b}) {
      INFO("case " << n << " reference " << reference);
      // Definition: sum m_i c_i / M, each c_i through the homogeneous oracle.
      kin::Vector3<S> moment = kin::Vector3<S>::Zero();
      S M = 0;
      for (int i = 0; i < kTreeFrames; ++i) {
        const Eigen::Matrix<S, 4, 4> T =
            homogeneous_fk(tree, q, reference).inverse() * homogeneous_fk(tree, q, i);
        moment += tree.frame(i).mass * (T.template topLeftCorner<3, 3>() * tree.frame(i).com_in_frame +
                                        T.template topRightCorner<3, 1>());
        M += tree.frame(i).mass;
      }
      const auto com = kin::center_of_mass(tree, poses, reference);
      REQUIRE(com.status == Status::ok);
      CHECK((com.com_in_reference - moment / M).norm() < S(20) * tol);
      kin::Jacobian3<S, kTreeJoints> J_com_q;
      REQUIRE(kin::jacobian_com(tree, poses, reference, J_com_q) == Status::ok);
      const S h = FdTolerance<S>::step;
      for (int j = 0; j < kTreeJoints; ++j) {
        Eigen::Matrix<S, kTreeJoints, 1> qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        kin::FramePoses<S, kTreeFrames> pp, pm;
        (void)kin::forward_kinematics(tree, qp, pp);
        (void)kin::forward_kinematics(tree, qm, pm);
        const kin::Vector3<S> fd = (kin::center_of_mass(tree, pp, reference).com_in_reference -
                                    kin::center_of_mass(tree, pm, reference).com_in_reference) /
                                   (S(2) * h);
        CAPTURE(j, fd.transpose(), J_com_q.col(j).transpose());
        CHECK((fd - J_com_q.col(j)).cwiseAbs().maxCoeff() < tol);
      }
    }
  }
}

TEMPLATE_TEST_CASE("kinematics: bad input gives a status and finite outputs", "[kinematics]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(107);
  RandomTree<S> tree;
  const RandomTreeFrames f = build_random_tree(rng, tree);
  kin::FramePoses<S, kTreeFrames> poses;
  auto q = random_q<S, kTreeJoints>(rng);
  REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
  const kin::FramePoses<S, kTreeFrames> before = poses;
  q[3] = std::numeric_limits<S>::quiet_NaN();
  CHECK(kin::forward_kinematics(tree, q, poses) == Status::invalid_input);
  q[3] = std::numeric_limits<S>::infinity();
  CHECK(kin::forward_kinematics(tree, q, poses) == Status::invalid_input);
  for (int i = 0; i < kTreeFrames; ++i) {
    CHECK(poses.root_from_frame[i].rotation == before.root_from_frame[i].rotation);
    CHECK(poses.root_from_frame[i].translation == before.root_from_frame[i].translation);
  }
  kin::PoseJacobian<S, kTreeJoints> J;
  J.setConstant(S(7));
  CHECK(kin::jacobian_pose(tree, poses, kTreeFrames, 0, kin::Vector3<S>::Zero(), J) ==
        Status::invalid_parameter);
  CHECK(J.isZero());
  CHECK(kin::jacobian_pose(tree, poses, f.tip_a, -1, kin::Vector3<S>::Zero(), J) ==
        Status::invalid_parameter);
  CHECK(kin::relative_pose(poses, -1, 2).status == Status::invalid_parameter);
  // Incomplete tree, bad construction.
  RandomTree<S> partial;
  CHECK(partial.add_revolute(0, kin::Transform<S>{}, kin::Vector3<S>::Zero()).status ==
        Status::invalid_parameter);
  CHECK(partial.add_fixed(5, kin::Transform<S>{}).status == Status::invalid_parameter);
  CHECK(partial.add_fixed(0, kin::Transform<S>{}, S(-1)).status == Status::invalid_parameter);
  kin::Transform<S> nan_offset;
  nan_offset.translation.x() = std::numeric_limits<S>::quiet_NaN();
  CHECK(partial.add_fixed(0, nan_offset).status == Status::invalid_parameter);
  CHECK(!partial.complete());
  CHECK(kin::forward_kinematics(partial, random_q<S, kTreeJoints>(rng), poses) == Status::invalid_parameter);
  CHECK(partial.set_joint_limits(0, S(1), S(-1)) == Status::invalid_parameter);
  // Massless tree: CoM reports it.
  LegTree<S> leg;
  const auto lf = build_leg(leg, capstep::leg::Side::left);
  kin::FramePoses<S, 8> leg_poses;
  REQUIRE(kin::forward_kinematics(leg, Eigen::Matrix<S, 6, 1>::Zero().eval(), leg_poses) == Status::ok);
  const auto com = kin::center_of_mass(leg, leg_poses, lf.sole);
  CHECK(com.status == Status::invalid_parameter);
  CHECK(com.com_in_reference.allFinite());
}

TEMPLATE_TEST_CASE("kinematics: FK, Jacobians and CoM never allocate", "[kinematics][alloc]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(108);
  RandomTree<S> tree;
  const RandomTreeFrames f = build_random_tree(rng, tree);
  const auto q = random_q<S, kTreeJoints>(rng);
  kin::FramePoses<S, kTreeFrames> poses;
  kin::PoseJacobian<S, kTreeJoints> J6;
  kin::Jacobian3<S, kTreeJoints> J3;
  Status s[8];
  kin::CenterOfMass<S> com{};
  kin::RelativePose<S> rel{};
  const std::size_t n = count_allocations([&] {
    s[0] = kin::forward_kinematics(tree, q, poses);
    s[1] = kin::jacobian_pose(tree, poses, f.tip_a, f.tip_b, kin::Vector3<S>::Zero(), J6);
    s[2] = kin::jacobian_position(tree, poses, f.tip_a, 0, kin::Vector3<S>::Zero(), J3);
    s[3] = kin::jacobian_orientation(tree, poses, f.tip_a, f.mid_b, J3);
    s[4] = kin::jacobian_axis(tree, poses, f.tip_a, 0, kin::Vector3<S>::UnitZ(), J3);
    s[5] = kin::jacobian_com(tree, poses, f.tip_b, J3);
    com = kin::center_of_mass(tree, poses, f.tip_a);
    rel = kin::relative_pose(poses, f.tip_a, f.tip_b);
  });
  CHECK(n == 0);
  for (int i = 0; i < 6; ++i) CHECK(s[i] == Status::ok);
  CHECK(com.status == Status::ok);
  CHECK(rel.status == Status::ok);
}
