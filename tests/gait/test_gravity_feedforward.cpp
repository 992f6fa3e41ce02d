// Gravity-load feed-forward (include/capstep/gait/gravity_feedforward.hpp). Oracles: the static
// torques against central differences of the potential energy with the sole held still (FK and
// the CoM only, not the subtree moments), and the feed-forward against a sagging servo model
// q_actual = q_target - tau(q_actual) / kp solved by fixed-point iteration.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "random.hpp"
#include "sag_servo.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/gravity_feedforward.hpp"
#include "capstep/kinematics/com.hpp"

using namespace capstep;
using namespace capstep::gait;

namespace {

using Poses = kinematics::FramePoses<double, walker_frames>;

Poses fk(const BodyModel<double>& body, const JointVector<double>& q) {
  Poses poses;
  REQUIRE(kinematics::forward_kinematics(body.tree, q, poses) == Status::ok);
  return poses;
}

/// Potential energy [J] at q with the sole `sole` held where it is at q0 and gravity along
/// -up_in_root(q0): everything is expressed in that sole's frame, which does not move.
double potential(const BodyModel<double>& body, const JointVector<double>& q, int sole,
                 const Eigen::Vector3d& up_in_sole, double g) {
  const Poses poses = fk(body, q);
  const auto com = kinematics::center_of_mass(body.tree, poses, sole);
  REQUIRE(com.status == Status::ok);
  return com.mass * g * up_in_sole.dot(com.com_in_reference);
}

/// A crouched walking-like pose with random perturbations [rad].
JointVector<double> random_pose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> d(-0.25, 0.25);
  JointVector<double> q;
  for (int side = 0; side < 2; ++side) {
    const double base[6] = {0.0, 0.0, -0.5, 1.0, -0.5, 0.0};  // hip pitch, knee, ankle pitch bent
    for (int k = 0; k < 6; ++k) q[6 * side + k] = base[k] + d(rng);
  }
  return q;
}

Eigen::Vector3d random_up(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> d(-0.3, 0.3);
  return Eigen::Vector3d(d(rng), d(rng), 1.0).normalized();
}

}  // namespace

TEST_CASE("gravity feed-forward: static torques are the gradient of the potential energy with the sole fixed",
          "[gait]") {
  const BodyModel<double> body = darwin_op_body<double>();
  REQUIRE(body.status == Status::ok);
  auto rng = capstep_test::seeded_rng(51);
  const double g = 9.81, h = 1e-5;
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector<double> q0 = random_pose(rng);
    const Eigen::Vector3d up_in_root = random_up(rng);
    const Poses poses = fk(body, q0);
    for (int side = 0; side < 2; ++side) {
      const int sole = body.frames[side].sole;
      const auto tau = static_joint_torques(body.tree, poses, sole, up_in_root, g);
      REQUIRE(tau.status == Status::ok);
      const Eigen::Vector3d up_in_sole = poses.root_from_frame[sole].rotation.transpose() * up_in_root;
      for (int j = 0; j < walker_joints; ++j) {
        JointVector<double> qp = q0, qm = q0;
        qp[j] += h;
        qm[j] -= h;
        const double fd =
            (potential(body, qp, sole, up_in_sole, g) - potential(body, qm, sole, up_in_sole, g)) / (2 * h);
        CAPTURE(trial, side, j, fd, tau.torque[j]);
        // Central differences of a smooth function: truncation ~h^2 |V'''|, rounding ~1e-16 |V| / h.
        CHECK(std::abs(tau.torque[j] - fd) < 1e-7);
      }
    }
  }
}

TEST_CASE(
    "gravity feed-forward: double-support torques are the gradient of the potential of gravity and the two "
    "sole reactions",
    "[gait]") {
  // Oracle: with the torso held still, constant forces F_s = w_s M g up at points fixed in each
  // sole (the file comment's a', b', placed at q0) add -F_s . P_s(q) to the potential; central
  // differences of M g up . c(q) - sum_s F_s . P_s(q) give the torques (FK and the CoM only).
  const BodyModel<double> body = darwin_op_body<double>();
  auto rng = capstep_test::seeded_rng(54);
  std::uniform_real_distribution<double> share_of(0.0, 1.0);
  const double g = 9.81, h = 1e-5;
  const int sole[2] = {body.frames[0].sole, body.frames[1].sole};
  for (int trial = 0; trial < 40; ++trial) {
    const JointVector<double> q0 = random_pose(rng);
    const Eigen::Vector3d up = random_up(rng);
    const double w = trial == 0 ? 0.5 : share_of(rng);
    const Poses poses = fk(body, q0);
    const auto com0 = kinematics::center_of_mass(body.tree, poses, 0);
    const Eigen::Vector3d a = poses.root_from_frame[sole[0]].translation,
                          b = poses.root_from_frame[sole[1]].translation;
    const Eigen::Vector3d cop[2] = {com0.com_in_reference + (1 - w) * (a - b),
                                    com0.com_in_reference - w * (a - b)};
    const double share[2] = {w, 1 - w};
    Eigen::Vector3d cop_in_sole[2];
    for (int s = 0; s < 2; ++s) cop_in_sole[s] = poses.root_from_frame[sole[s]].inverse().apply(cop[s]);
    auto potential_with_reactions = [&](const JointVector<double>& q) {
      const Poses p = fk(body, q);
      const auto com = kinematics::center_of_mass(body.tree, p, 0);
      double V = com.mass * g * up.dot(com.com_in_reference);
      for (int s = 0; s < 2; ++s)
        V -= share[s] * com.mass * g * up.dot(p.root_from_frame[sole[s]].apply(cop_in_sole[s]));
      return V;
    };
    const auto tau = static_joint_torques(body.tree, poses, sole[0], sole[1], w, up, g);
    REQUIRE(tau.status == Status::ok);
    for (int j = 0; j < walker_joints; ++j) {
      JointVector<double> qp = q0, qm = q0;
      qp[j] += h;
      qm[j] -= h;
      const double fd = (potential_with_reactions(qp) - potential_with_reactions(qm)) / (2 * h);
      CAPTURE(trial, w, j, fd, tau.torque[j]);
      CHECK(std::abs(fd - tau.torque[j]) < 1e-6);
    }
  }
}

TEST_CASE("gravity feed-forward: standing on both soles, the ankle rolls carry no weight", "[gait]") {
  // Massless feet, a symmetric pose with each sole under its ankle, the CoM midway across:
  // sharing the weight equally puts each reaction straight under its ankle across (shifted only
  // fore and aft), so neither ankle roll holds a moment. The blend of the two single-sole
  // solutions puts the whole weight on each foot beside it: its ankle rolls carry M g times half
  // the stance width.
  BodyModel<double> body = darwin_op_body<double>();
  for (int side = 0; side < 2; ++side) {
    for (int k = 4; k < 6; ++k) {
      REQUIRE(body.tree.set_mass(body.frames[side].joint_frame[k], 0.0, Eigen::Vector3d::Zero()) ==
              Status::ok);
    }
  }
  JointVector<double> q = JointVector<double>::Zero();
  q[2] = q[8] = -0.5;
  q[3] = q[9] = 1.0;
  q[4] = q[10] = -0.5;
  const Poses poses = fk(body, q);
  const int left = body.frames[0].sole, right = body.frames[1].sole;
  const Eigen::Vector3d up = poses.root_from_frame[left].rotation.col(2);
  const auto shared = static_joint_torques(body.tree, poses, left, right, 0.5, up);
  REQUIRE(shared.status == Status::ok);
  // The CoM is midway between the soles laterally but not exactly above them fore and aft (by
  // dx): the reactions shift by dx, so the ankle pitches hold half the weight times dx.
  const double M = body.tree.total_mass();
  const double dx = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference.x() -
                    poses.root_from_frame[left].translation.x();
  CAPTURE(shared.torque[5], shared.torque[11], shared.torque[4], shared.torque[10], dx);
  CHECK(std::abs(shared.torque[5]) < 1e-12);   // left ankle roll
  CHECK(std::abs(shared.torque[11]) < 1e-12);  // right ankle roll
  CHECK(std::abs(shared.torque[4]) == Approx(0.5 * M * 9.81 * std::abs(dx)).epsilon(1e-9));
  CHECK(shared.torque[10] == Approx(shared.torque[4]).epsilon(1e-9));
  const auto on_left = static_joint_torques(body.tree, poses, left, up);
  const auto on_right = static_joint_torques(body.tree, poses, right, up);
  const double blend_ankle_roll = std::abs(0.5 * on_left.torque[5] + 0.5 * on_right.torque[5]);
  const double half_width =
      0.5 * (poses.root_from_frame[left].translation - poses.root_from_frame[right].translation).norm();
  CAPTURE(blend_ankle_roll, half_width, M);
  CHECK(blend_ankle_roll == Approx(0.5 * M * 9.81 * half_width).epsilon(1e-9));
}

TEST_CASE("gravity feed-forward: the lever rule's share balances the CoM between the soles", "[gait]") {
  // Property: for a CoM on the segment a-b the reactions w at a and 1 - w at b have their centre
  // at the CoM; off the segment the share is that of the CoM's projection, clamped to [0, 1].
  auto rng = capstep_test::seeded_rng(55);
  std::uniform_real_distribution<double> d(-0.3, 0.3), t_of(-0.5, 1.5);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d a(d(rng), d(rng)), b(d(rng), d(rng));
    if ((b - a).norm() < 1e-3) continue;
    const double t = t_of(rng);
    const Eigen::Vector2d across = Eigen::Vector2d(-(b - a).y(), (b - a).x()) * d(rng);
    const Eigen::Vector2d on_line = a + t * (b - a);
    const double w = lever_rule_share<double>(on_line + across, a, b);
    CAPTURE(trial, a.transpose(), b.transpose(), t, w);
    CHECK(w == Approx(std::min(1.0, std::max(0.0, 1.0 - t))).margin(1e-12));
    if (t >= 0 && t <= 1) CHECK((w * a + (1 - w) * b - on_line).norm() < 1e-12);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(lever_rule_share<double>(Eigen::Vector2d(0, 0), Eigen::Vector2d(0.1, 0), Eigen::Vector2d(0.1, 0)) ==
        0.5);
  CHECK(lever_rule_share<double>(Eigen::Vector2d(nan, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(0.1, 0)) ==
        0.5);
}

TEST_CASE(
    "gravity feed-forward: the loaded support leg carries the body weight and the swing leg only itself",
    "[gait]") {
  const BodyModel<double> body = darwin_op_body<double>();
  JointVector<double> q = JointVector<double>::Zero();
  const Poses poses = fk(body, q);
  const Eigen::Vector3d up(0, 0, 1);
  const auto tau = static_joint_torques(body.tree, poses, body.frames[1].sole, up);
  REQUIRE(tau.status == Status::ok);
  // Right sole fixed, legs straight: the right hip roll holds everything not in the right leg
  // below it about an axis through the hip; the torso CoM and the left leg are on the left of it
  // (+y), so the torque is the moment of that weight, nonzero and the same sign as M g y.
  const double right_hip_roll = tau.torque[7];
  const double left_hip_roll = tau.torque[1];
  CHECK(std::abs(right_hip_roll) > 0.3);   // > 2.5 kg * 9.81 m/s^2 * ~0.02 m
  CHECK(std::abs(left_hip_roll) < 1e-12);  // a hanging straight leg: its CoM under its hip
  // Straight legs in the vertical: no yaw torque anywhere.
  CHECK(std::abs(tau.torque[0]) < 1e-12);
  CHECK(std::abs(tau.torque[6]) < 1e-12);
}

TEST_CASE(
    "gravity feed-forward: sagging servos driven by the fed-forward targets settle at the intended pose",
    "[gait]") {
  const BodyModel<double> body = darwin_op_body<double>();
  auto rng = capstep_test::seeded_rng(52);
  GravityFeedforwardParamsd params;
  params.stiffness = 20;  // MX-28-like [N m/rad]
  params.max_offset = 1.0;
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector<double> intended = random_pose(rng);
    const int support = trial % 2, support_sole = body.frames[support].sole,
              other_sole = body.frames[1 - support].sole;
    const double share = trial < 10 ? 1.0 : 0.3 + 0.06 * (trial - 10);  // 0.3 .. 0.84
    const Poses poses = fk(body, intended);
    const Eigen::Vector3d up = poses.root_from_frame[support_sole].rotation.col(2);  // support sole flat
    const auto ff =
        gravity_feedforward(params, body.tree, poses, intended, up, support_sole, other_sole, share);
    REQUIRE(ff.status == Status::ok);
    const JointVector<double> q =
        capstep_test::sagged_pose(body, ff.target, support_sole, other_sole, share, 20.0);
    CAPTURE(trial, share);
    CHECK((q - intended).cwiseAbs().maxCoeff() < 1e-10);
    // Without the feed-forward the same servos sag visibly (so the check above is not vacuous).
    const JointVector<double> plain =
        capstep_test::sagged_pose(body, intended, support_sole, other_sole, share, 20.0);
    CHECK((plain - intended).cwiseAbs().maxCoeff() > 0.01);
  }
}

TEST_CASE("gravity feed-forward: a load through the support ankle and the CoM asks the ankle for no torque",
          "[gait]") {
  // The walker's inertial load (WalkerParams::inertial_load): g up + a with a = C^2 (c - ZMP)
  // points from the ZMP to the CoM; with the ZMP under the ankle the ankle carries no moment.
  // Massless foot links on the support side so that the whole body moves about the ankle.
  BodyModel<double> body = darwin_op_body<double>();
  const int support = 1;
  for (int k = 4; k < 6; ++k) {
    REQUIRE(body.tree.set_mass(body.frames[support].joint_frame[k], 0.0, Eigen::Vector3d::Zero()) ==
            Status::ok);
  }
  auto rng = capstep_test::seeded_rng(53);
  for (int trial = 0; trial < 10; ++trial) {
    const JointVector<double> q = random_pose(rng);
    const Poses poses = fk(body, q);
    const Eigen::Vector3d ankle = poses.root_from_frame[body.frames[support].joint_frame[5]].translation;
    REQUIRE((poses.root_from_frame[body.frames[support].joint_frame[4]].translation - ankle).norm() < 1e-12);
    const Eigen::Vector3d com = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference;
    const Eigen::Vector3d along = (com - ankle).normalized();
    const auto through = static_joint_torques(body.tree, poses, body.frames[support].sole, along);
    const Eigen::Vector3d vertical = poses.root_from_frame[body.frames[support].sole].rotation.col(2);
    const auto upright = static_joint_torques(body.tree, poses, body.frames[support].sole, vertical);
    REQUIRE(through.status == Status::ok);
    CAPTURE(trial, upright.torque[10], upright.torque[11]);
    CHECK(std::abs(through.torque[10]) < 1e-12);  // support ankle pitch
    CHECK(std::abs(through.torque[11]) < 1e-12);  // support ankle roll
    // Under plain gravity the same pose loads the ankle (the CoM is not above it).
    CHECK(std::abs(upright.torque[10]) + std::abs(upright.torque[11]) > 0.05);
  }
}

TEST_CASE("gravity feed-forward: the offset is bounded and bad input gives finite targets and a status",
          "[gait]") {
  const BodyModel<double> body = darwin_op_body<double>();
  JointVector<double> q = JointVector<double>::Zero();
  q[2] = q[8] = -0.6;
  q[3] = q[9] = 1.2;
  q[4] = q[10] = -0.6;
  const Poses poses = fk(body, q);
  const Eigen::Vector3d up(0.2, 0.0, 0.98);
  GravityFeedforwardParamsd params;
  params.max_offset = 0.01;
  const auto ff =
      gravity_feedforward(params, body.tree, poses, q, up, body.frames[0].sole, body.frames[1].sole, 1.0);
  REQUIRE(ff.status == Status::ok);
  CHECK((ff.target - q).cwiseAbs().maxCoeff() <= 0.01 + 1e-15);
  CHECK((ff.torque / params.stiffness).cwiseAbs().maxCoeff() > 0.01);  // the bound was active

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto bad_share = gravity_feedforward(GravityFeedforwardParamsd{}, body.tree, poses, q, up,
                                             body.frames[0].sole, body.frames[1].sole, nan);
  CHECK(bad_share.status == Status::invalid_input);
  CHECK(bad_share.target == q);
  JointVector<double> q_nan = q;
  q_nan[3] = nan;
  const auto bad_q = gravity_feedforward(GravityFeedforwardParamsd{}, body.tree, poses, q_nan, up,
                                         body.frames[0].sole, body.frames[1].sole, 1.0);
  CHECK(bad_q.status == Status::invalid_input);
  CHECK(bad_q.target.allFinite());
  const auto bad_up =
      gravity_feedforward(GravityFeedforwardParamsd{}, body.tree, poses, q, Eigen::Vector3d(nan, 0, 1),
                          body.frames[0].sole, body.frames[1].sole, 1.0);
  CHECK(bad_up.status == Status::invalid_input);
  CHECK(bad_up.target == q);
  GravityFeedforwardParamsd zero_kp;
  zero_kp.stiffness = 0;
  const auto bad_params =
      gravity_feedforward(zero_kp, body.tree, poses, q, up, body.frames[0].sole, body.frames[1].sole, 1.0);
  CHECK(bad_params.status == Status::invalid_parameter);
  CHECK(bad_params.target == q);
  const auto bad_frame = static_joint_torques(body.tree, poses, walker_frames + 3, up);
  CHECK(bad_frame.status == Status::invalid_parameter);
  CHECK(bad_frame.torque.isZero());
}

namespace {

std::array<capstep::detail::SineCosine<double>, walker_joints> sines_cosines(const JointVector<double>& q) {
  std::array<capstep::detail::SineCosine<double>, walker_joints> sc;
  for (int j = 0; j < walker_joints; ++j) sc[j] = capstep::detail::sin_cos(q[j]);
  return sc;
}

}  // namespace

TEST_CASE("gravity feed-forward: the local-frame recursion gives the torques of the FK pass", "[gait]") {
  // The walker's overload (no poses) against the pose overloads the oracles above check, on one
  // sole and on two, and directly against the single-sole potential's central differences.
  const BodyModel<double> body = darwin_op_body<double>();
  auto rng = capstep_test::seeded_rng(55);
  std::uniform_real_distribution<double> share_of(0.0, 1.0);
  GravityFeedforwardParamsd params;
  const double g = params.gravity, h = 1e-5;
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector<double> q0 = random_pose(rng);
    const Eigen::Vector3d up = random_up(rng);
    const Poses poses = fk(body, q0);
    const int support = trial % 2, sole = body.frames[support].sole, other = body.frames[1 - support].sole;
    const double w = share_of(rng);
    const auto local = gravity_feedforward(params, body.tree, q0, sines_cosines(q0), up, sole, other, w);
    const auto posed = gravity_feedforward(params, body.tree, poses, q0, up, sole, other, w);
    REQUIRE(local.status == Status::ok);
    CAPTURE(trial, w);
    CHECK((local.torque - posed.torque).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((local.target - posed.target).cwiseAbs().maxCoeff() < 1e-12);
    const auto alone = gravity_feedforward(params, body.tree, q0, sines_cosines(q0), up, sole, sole, w);
    const Eigen::Vector3d up_in_sole = poses.root_from_frame[sole].rotation.transpose() * up;
    auto V = [&](JointVector<double> q, int j, double dq) {
      q[j] += dq;
      return potential(body, q, sole, up_in_sole, g);
    };
    for (int j = 0; j < walker_joints; ++j) {
      const double fd = (V(q0, j, h) - V(q0, j, -h)) / (2 * h);  // as in the first test case
      CAPTURE(j, fd, alone.torque[j]);
      CHECK(std::abs(alone.torque[j] - fd) < 1e-7);
    }
  }
}

TEST_CASE("gravity feed-forward: the local-frame recursion on rotated offsets and general axes", "[gait]") {
  // A torso with two 3-joint chains, offsets with rotations, axes off the unit axes, a rotated
  // massive fixed frame: the recursion's matrix turns against the pose overload.
  using Tree = kinematics::KinematicTree<double, 6, 9>;
  auto rng = capstep_test::seeded_rng(56);
  std::uniform_real_distribution<double> d(-1.0, 1.0), m(0.1, 1.0);
  auto vec = [&] { return Eigen::Vector3d(d(rng), d(rng), d(rng)); };
  auto offset = [&](bool rotated) {
    kinematics::Transformd X;
    X.translation = 0.1 * vec();
    if (rotated) X.rotation = kinematics::rotation_about(vec().normalized(), d(rng));
    return X;
  };
  for (int trial = 0; trial < 10; ++trial) {
    Tree tree;
    int end[2];
    for (int chain = 0; chain < 2; ++chain) {
      int at = 0;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d axis = k == 1 ? Eigen::Vector3d::UnitY() : vec();
        at = tree.add_revolute(at, offset(k != 2), axis, m(rng), 0.05 * vec()).frame;
      }
      end[chain] = tree.add_fixed(at, offset(chain == 0), chain == 0 ? m(rng) : 0.0, 0.05 * vec()).frame;
    }
    REQUIRE(tree.set_mass(0, m(rng), 0.05 * vec()) == Status::ok);
    REQUIRE(tree.complete());
    Eigen::Matrix<double, 6, 1> q;
    for (int j = 0; j < 6; ++j) q[j] = d(rng);
    std::array<capstep::detail::SineCosine<double>, 6> sc;
    for (int j = 0; j < 6; ++j) sc[j] = capstep::detail::sin_cos(q[j]);
    kinematics::FramePoses<double, 9> poses;
    REQUIRE(kinematics::forward_kinematics(tree, q, poses) == Status::ok);
    const Eigen::Vector3d up = random_up(rng);
    const double w = trial == 0 ? 1.0 : m(rng);
    const auto local = gravity_feedforward(GravityFeedforwardParamsd{}, tree, q, sc, up, end[0], end[1], w);
    const auto posed =
        gravity_feedforward(GravityFeedforwardParamsd{}, tree, poses, q, up, end[0], end[1], w);
    REQUIRE(local.status == Status::ok);
    CAPTURE(trial, w, local.torque.transpose(), posed.torque.transpose());
    CHECK((local.torque - posed.torque).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("gravity feed-forward: the local-frame recursion's bad input", "[gait]") {
  const BodyModel<double> body = darwin_op_body<double>();
  const JointVector<double> q = JointVector<double>::Zero();
  const auto sc = sines_cosines(q);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto bad_up =
      gravity_feedforward(GravityFeedforwardParamsd{}, body.tree, q, sc, Eigen::Vector3d(nan, 0, 1),
                          body.frames[0].sole, body.frames[1].sole, 1.0);
  CHECK(bad_up.status == Status::invalid_input);
  CHECK(bad_up.target == q);
  const auto bad_frame = gravity_feedforward(GravityFeedforwardParamsd{}, body.tree, q, sc, up,
                                             walker_frames + 3, body.frames[1].sole, 1.0);
  CHECK(bad_frame.status == Status::invalid_parameter);
  CHECK(bad_frame.torque.isZero());
}
