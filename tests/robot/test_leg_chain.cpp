// Legs whose hip joints are mounted in another order than capstep's canonical one (robot/
// leg_chain.hpp): a kid-size pitch -> roll -> yaw leg laid out like Booster T1's (the hip pitch
// line above the roll line, the yaw line below both, the knee behind the hip line, the ankle axes
// apart). Checked against an independent forward kinematics written here as a product of
// rotations about the axis lines in chain order (p -> a + R(u, q) (p - a), torso frame):
//   T_sole(q) = S_1(q_{c_1}) ... S_6(q_{c_6}) T_sole(0),   c = the chain order        (1)
// the sole poses, the whole-body CoM, the numeric IK, D1's stance pose and the walker on it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>

#include "axis_legs.hpp"
#include "kinematic_walk.hpp"
#include "random.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"
#include "capstep/gait/leg_solver.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/robot/leg_chain.hpp"
#include "capstep/robot/leg_geometry.hpp"

using namespace capstep;
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

namespace {

/// A rigid motion as (R, t): p -> R p + t.
struct Motion {
  M3 R = M3::Identity();
  V3 t = V3::Zero();
  Motion then(const Motion& inner) const { return {R * inner.R, R * inner.t + t}; }
  V3 apply(const V3& p) const { return R * p + t; }
};

/// The rotation by q about the line through `anchor` along `axis` (any length), torso frame.
Motion about_line(const robot::AxisLine<double>& line, double q) {
  const M3 R = Eigen::AngleAxisd(q, line.axis.normalized()).toRotationMatrix();
  return {R, line.anchor - R * line.anchor};
}

/// (1): the motion of the link joint `upto` turns (the leg's whole chain down to and with it;
/// -1: down to the ankle roll, for the sole), for canonical angles q of one leg.
Motion chain_motion(const robot::LegAxes<double>& axes, const robot::LegChainOrder& chain,
                    const Eigen::Matrix<double, 6, 1>& q, int upto = -1) {
  Motion m;
  for (int n = 0; n < 6; ++n) {
    const int k = chain.joint[n];
    m = m.then(about_line(axes.joint[k], q[k]));
    if (k == upto) break;
  }
  return m;
}

/// A kid-size leg mounted hip pitch -> roll -> yaw (the left one; the right mirrors y), laid out
/// like Booster T1's: the pitch line 10 mm above the roll line, the yaw line through both 30 mm
/// below, the knee and ankle 6 mm behind the hip (the shin straight below the knee, so the zero
/// pose is the stretched leg, not a hyperextended one), the ankle roll line 5 mm below the ankle
/// pitch line, the sole centre 6 mm ahead of the ankle. `ankle_x` moves the ankle lines fore and
/// aft (ahead of -0.006: the zero pose is hyperextended, the knee behind the hip-ankle line).
robot::LegAxes<double> pitch_roll_yaw_axes(double lateral_sign, double ankle_x = -0.006) {
  const double y = lateral_sign * 0.037;
  robot::LegAxes<double> a;
  a.joint[leg::hip_pitch] = {V3(0, y + lateral_sign * 0.01, 0.01), V3::UnitY()};
  a.joint[leg::hip_roll] = {V3(0.02, y, 0), V3::UnitX()};
  a.joint[leg::hip_yaw] = {V3(0, y, -0.03), V3::UnitZ()};
  a.joint[leg::knee] = {V3(-0.006, y, -0.093), V3::UnitY()};
  a.joint[leg::ankle_pitch] = {V3(ankle_x, y, -0.186), V3::UnitY()};
  a.joint[leg::ankle_roll] = {V3(ankle_x, y, -0.191), V3::UnitX()};
  return a;
}

V3 pitch_roll_yaw_sole(double lateral_sign, double ankle_x = -0.006) {
  return V3(ankle_x + 0.006, lateral_sign * 0.037, -0.191 - 0.0335);
}

/// The DARwIn-OP-class description (servos, masses, foot) with pitch -> roll -> yaw legs given by
/// their axes; `leg` measured from the left leg's axes as the MJCF loader does (hip centre, knee
/// below it, ankle centre, sole offset).
robot::RobotDescription<double> pitch_roll_yaw_robot(double ankle_x = -0.006) {
  robot::RobotDescription<double> d = gait::darwin_op_description<double>();
  d.has_leg_axes = true;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    d.leg_axes[side] = pitch_roll_yaw_axes(sign, ankle_x);
    d.sole_in_torso[side] = pitch_roll_yaw_sole(sign, ankle_x);
    d.leg_chain[side] = robot::hip_pitch_roll_yaw_chain;
  }
  const robot::LegGeometryCheck<double> g = robot::check_leg_geometry(d.leg_axes[0]);
  d.leg.hip_in_root = g.hip_centre;
  d.leg.thigh_length = g.thigh;
  d.leg.shin_length = g.shin;
  d.leg.sole_in_ankle = d.sole_in_torso[0] - g.ankle_centre;
  return d;
}

/// The frame origin each link centre is given from (description.hpp: the closed-form leg's).
V3 link_origin(const leg::LegParametersd& p, int side, int k) {
  V3 origin = p.hip_for(side == 0 ? leg::Side::left : leg::Side::right);
  if (k >= leg::knee) origin.z() -= p.thigh_length;
  if (k >= leg::ankle_pitch) origin.z() -= p.shin_length;
  return origin;
}

/// The whole-body CoM by (1): each link's centre moved with the chain down to its joint.
V3 com_by_chain(const robot::RobotDescription<double>& d, const gait::JointVector<double>& q) {
  double mass = d.torso.mass;
  V3 moment = d.torso.mass * d.torso.com;
  for (int i = 0; i < robot::leg_joint_count; ++i) {
    const int side = i / 6, k = i % 6;
    const Eigen::Matrix<double, 6, 1> q_leg = q.segment<6>(6 * side);
    const V3 at_zero = link_origin(d.leg, side, k) + d.links[i].com;
    moment += d.links[i].mass * chain_motion(d.leg_axes[side], d.leg_chain[side], q_leg, k).apply(at_zero);
    mass += d.links[i].mass;
  }
  return moment / mass;
}

Eigen::Matrix<double, 6, 1> random_leg_angles(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix<double, 6, 1> q;
  q << 0.5 * u(rng), 0.3 * u(rng), -0.25 + 0.55 * u(rng), 1.0 + 0.8 * u(rng), -0.4 + 0.4 * u(rng),
      0.3 * u(rng);
  return q;
}

}  // namespace

TEST_CASE("leg chain: the order is a permutation of the hip joints, the knee and ankles in place",
          "[robot]") {
  CHECK(robot::canonical_leg_chain.valid());
  CHECK(robot::canonical_leg_chain.canonical());
  CHECK(robot::hip_pitch_roll_yaw_chain.valid());
  CHECK_FALSE(robot::hip_pitch_roll_yaw_chain.canonical());
  int hips[3] = {leg::hip_yaw, leg::hip_roll, leg::hip_pitch};
  int permutations = 0;
  do {  // all six hip orders are valid; only one is canonical
    const robot::LegChainOrder c{{hips[0], hips[1], hips[2], leg::knee, leg::ankle_pitch, leg::ankle_roll}};
    CHECK(c.valid());
    permutations += c.canonical() ? 1 : 0;
  } while (std::next_permutation(hips, hips + 3));
  CHECK(permutations == 1);
  const robot::LegChainOrder bad[] = {
      {{leg::hip_yaw, leg::hip_yaw, leg::hip_pitch, leg::knee, leg::ankle_pitch, leg::ankle_roll}},
      {{leg::hip_yaw, leg::hip_roll, leg::knee, leg::hip_pitch, leg::ankle_pitch, leg::ankle_roll}},
      {{leg::hip_yaw, leg::hip_roll, leg::hip_pitch, leg::knee, leg::ankle_roll, leg::ankle_pitch}},
      {{leg::hip_yaw, leg::hip_roll, leg::hip_pitch, leg::knee, leg::ankle_pitch, 6}},
      {{-1, leg::hip_roll, leg::hip_pitch, leg::knee, leg::ankle_pitch, leg::ankle_roll}}};
  for (const robot::LegChainOrder& c : bad) {
    CAPTURE(c.joint[0], c.joint[1], c.joint[2], c.joint[3], c.joint[4], c.joint[5]);
    CHECK_FALSE(c.valid());
  }
}

TEST_CASE("leg chain: a description with an invalid order is rejected with invalid_parameter", "[robot]") {
  const robot::RobotDescription<double> good = pitch_roll_yaw_robot();
  REQUIRE(good.validate() == Status::ok);
  REQUIRE(gait::make_body_model(good).status == Status::ok);
  robot::RobotDescription<double> knee_first = good;  // the knee above a hip joint
  knee_first.leg_chain[1] = {
      {leg::hip_pitch, leg::knee, leg::hip_roll, leg::hip_yaw, leg::ankle_pitch, leg::ankle_roll}};
  robot::RobotDescription<double> twice = good;  // hip roll twice, no hip yaw
  twice.leg_chain[0].joint[2] = leg::hip_roll;
  robot::RobotDescription<double> no_axes = good;  // a reordered hip has no closed form to fall back on
  no_axes.has_leg_axes = false;
  for (const robot::RobotDescription<double>* d : {&knee_first, &twice, &no_axes}) {
    CHECK(d->validate() == Status::invalid_parameter);
    CHECK(gait::make_body_model(*d).status == Status::invalid_parameter);
    CHECK(gait::derive_walker_params(*d).status == Status::invalid_parameter);
  }
  gait::LegTree<double> tree;
  CHECK(
      robot::add_leg_from_axes(tree, 0, good.leg_axes[0], good.sole_in_torso[0], twice.leg_chain[0]).status ==
      Status::invalid_parameter);
  // The tree takes each joint index once.
  kinematics::KinematicTree<double, 2, 3> two;
  CHECK(two.add_revolute_as(1, 0, kinematics::Transformd{}, V3::UnitY()).status == Status::ok);
  CHECK(two.add_revolute_as(1, 1, kinematics::Transformd{}, V3::UnitX()).status == Status::invalid_parameter);
  CHECK(two.add_revolute_as(2, 1, kinematics::Transformd{}, V3::UnitX()).status == Status::invalid_parameter);
  CHECK(two.add_revolute(1, kinematics::Transformd{}, V3::UnitX()).status == Status::invalid_parameter);
  CHECK(two.add_revolute_as(0, 1, kinematics::Transformd{}, V3::UnitX()).status == Status::ok);
  CHECK(two.complete());
}

TEST_CASE("leg chain: a pitch-roll-yaw hip whose axes meet is still never the closed form", "[robot]") {
  const double on_the_centres[6] = {0, 0, 0, 0, 0, 0};
  robot::RobotDescription<double> d = capstep_test::darwin_with_axis_legs(on_the_centres);
  d.leg_axes[0].joint[leg::hip_roll].anchor.y() -= 0.003;  // its hip axes meeting again
  REQUIRE(gait::make_body_model(d).closed_form_legs);      // the canonical chain: the closed form
  d.leg_chain[0] = d.leg_chain[1] = robot::hip_pitch_roll_yaw_chain;
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  CHECK(body.geometry[0].status == Status::ok);  // the axes alone fit the closed form ...
  CHECK_FALSE(body.closed_form_legs);            // ... the order does not
  // Yaw then roll differ from roll then yaw: the closed form's angles miss the sole.
  Eigen::Matrix<double, 6, 1> q;
  q << 0.4, 0.3, -0.5, 1.0, -0.5, -0.3;
  const Motion m = chain_motion(d.leg_axes[0], d.leg_chain[0], q);
  const leg::LegIkResult<double> ik =
      leg::leg_ik(d.leg, leg::Side::left, kinematics::Transformd{m.R, m.apply(d.sole_in_torso[0])});
  REQUIRE(ik.status == Status::ok);
  CHECK((ik.q - q).cwiseAbs().maxCoeff() > 0.05);
}

TEST_CASE("leg chain: a pitch-roll-yaw leg from its description has the sole poses of its axis lines",
          "[robot]") {
  const robot::RobotDescription<double> d = pitch_roll_yaw_robot();
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  REQUIRE_FALSE(body.closed_form_legs);
  CHECK(body.tree.total_mass() == Approx(d.total_mass()).epsilon(1e-12));
  std::mt19937_64 rng = capstep_test::seeded_rng(0x11c4a1);
  int failures = 0;
  for (int trial = 0; trial < 4000 && failures < 5; ++trial) {
    gait::JointVector<double> q;
    q << random_leg_angles(rng), random_leg_angles(rng);
    kinematics::FramePoses<double, gait::walker_frames> poses;
    REQUIRE(kinematics::forward_kinematics(body.tree, q, poses) == Status::ok);
    double worst = 0;
    for (int side = 0; side < 2; ++side) {
      const Eigen::Matrix<double, 6, 1> q_leg = q.segment<6>(6 * side);
      const Motion m = chain_motion(d.leg_axes[side], d.leg_chain[side], q_leg);
      const kinematics::Transformd& sole = poses.root_from_frame[body.frames[side].sole];
      worst = std::max(
          {worst, (sole.translation - m.apply(d.sole_in_torso[side])).norm(), (sole.rotation - m.R).norm()});
      kinematics::FramePoses<double, 8> leg_poses;  // the leg's own tree, for the numeric IK
      REQUIRE(kinematics::forward_kinematics(body.leg_trees[side], q_leg, leg_poses) == Status::ok);
      const kinematics::Transformd& alone = leg_poses.root_from_frame[body.leg_tree_frames[side].sole];
      worst = std::max(
          {worst, (alone.translation - sole.translation).norm(), (alone.rotation - sole.rotation).norm()});
    }
    const V3 com = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference;
    worst = std::max(worst, (com - com_by_chain(d, q)).norm());
    if (!(worst < 1e-12)) {
      ++failures;
      FAIL_CHECK("trial " << trial << ": miss " << worst << " at q = " << q.transpose());
    }
  }
  CHECK(failures == 0);
}

TEST_CASE("leg chain: the numeric IK reaches random reachable sole poses of a pitch-roll-yaw leg",
          "[robot]") {
  const robot::RobotDescription<double> d = pitch_roll_yaw_robot();
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  gait::LegSolver<double> solver;  // the walker's leg IK stage
  solver.max_iterations = 50;
  std::mt19937_64 rng = capstep_test::seeded_rng(0x11c4a2);
  std::uniform_real_distribution<double> nudge(-0.1, 0.1);
  int failures = 0;
  for (int trial = 0; trial < 2000 && failures < 5; ++trial) {
    gait::JointVector<double> q, warm;
    q << random_leg_angles(rng), random_leg_angles(rng);
    kinematics::Transformd target[2];
    for (int side = 0; side < 2; ++side) {
      const Motion m = chain_motion(d.leg_axes[side], d.leg_chain[side], q.segment<6>(6 * side));
      target[side] = kinematics::Transformd{m.R, m.apply(d.sole_in_torso[side])};
    }
    for (int i = 0; i < 12; ++i) warm[i] = q[i] + nudge(rng);  // the walker's warm start, a cycle old
    warm[leg::knee] = std::max(warm[leg::knee], 0.0);
    warm[6 + leg::knee] = std::max(warm[6 + leg::knee], 0.0);
    gait::JointVector<double> solved = warm;
    const Status status = solver.solve(body, target, solved);
    double position = 0, orientation = 0;  // [m], [rad]: checked by (1), not the solver's own tree
    for (int side = 0; side < 2; ++side) {
      const Motion m = chain_motion(d.leg_axes[side], d.leg_chain[side], solved.segment<6>(6 * side));
      position = std::max(position, (m.apply(d.sole_in_torso[side]) - target[side].translation).norm());
      orientation = std::max(orientation, Eigen::AngleAxisd(m.R.transpose() * target[side].rotation).angle());
    }
    if (status != Status::ok || !(position < 1e-6) || !(orientation < 1e-5)) {  // the solver's tolerances
      ++failures;
      FAIL_CHECK("trial " << trial << ": " << to_string(status) << ", misses " << position << " m, "
                          << orientation << "\n q    = " << q.transpose()
                          << "\n warm = " << warm.transpose());
    }
  }
  CHECK(failures == 0);
}

TEST_CASE("leg chain: derive_walker_params on a pitch-roll-yaw robot, each sole under its hip standing",
          "[robot]") {
  const robot::RobotDescription<double> d = pitch_roll_yaw_robot();
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  const gait::DerivedWalkerParams<double> derived = gait::derive_walker_params(d);
  REQUIRE(derived.status == Status::ok);
  gait::JointVector<double> stance;
  REQUIRE(gait::derive_stance_pose(d, body, 0.9, stance) == Status::ok);
  const double leg_length = d.leg.thigh_length + d.leg.shin_length;
  double sole_z = 0;
  for (int side = 0; side < 2; ++side) {
    const leg::Side s = side == 0 ? leg::Side::left : leg::Side::right;
    const Motion m = chain_motion(d.leg_axes[side], d.leg_chain[side], stance.segment<6>(6 * side));
    const V3 sole = m.apply(d.sole_in_torso[side]);
    const V3 expected = d.leg.hip_for(s) - 0.9 * leg_length * V3::UnitZ() + d.leg.sole_for(s);
    CAPTURE(side, sole.transpose(), expected.transpose(), stance.transpose());
    CHECK((sole - expected).norm() < 1e-6);       // under the hip, at 0.9 of the leg length
    CHECK((m.R - M3::Identity()).norm() < 1e-5);  // level
    sole_z = sole.z();
    // The closed form's angles alone put this leg's sole millimetres off.
    const leg::LegIkResult<double> closed = leg::leg_ik(d.leg, s, kinematics::translation<double>(expected));
    REQUIRE(closed.status == Status::ok);
    CHECK(
        (chain_motion(d.leg_axes[side], d.leg_chain[side], closed.q).apply(d.sole_in_torso[side]) - expected)
            .norm() > 1e-3);
  }
  CHECK(derived.params.limits.com_height == Approx(com_by_chain(d, stance).z() - sole_z).margin(1e-6));
}

TEST_CASE("leg chain: the walker stands and walks in place on a pitch-roll-yaw robot", "[robot]") {
  const robot::RobotDescription<double> d = pitch_roll_yaw_robot();
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  const gait::DerivedWalkerParams<double> derived = gait::derive_walker_params(d);
  REQUIRE(derived.status == Status::ok);
  capstep_test::KinematicWalker kinematic(body, derived.params);  // stands 30 cycles
  const gait::JointVector<double>& q = kinematic.out.joint_target;
  CHECK(kinematic.out.status == Status::ok);
  CAPTURE(q.transpose());
  Motion sole[2];
  for (int side = 0; side < 2; ++side)
    sole[side] = chain_motion(d.leg_axes[side], d.leg_chain[side], q.segment<6>(6 * side))
                     .then({M3::Identity(), d.sole_in_torso[side]});
  CHECK((sole[0].R - M3::Identity()).norm() < 1e-6);  // soles flat, side by side
  CHECK((sole[1].R - M3::Identity()).norm() < 1e-6);
  CHECK(sole[0].t.z() == Approx(sole[1].t.z()).margin(1e-6));
  CHECK(sole[0].t.y() - sole[1].t.y() == Approx(2 * derived.params.limits.lateral_offset).margin(1e-6));
  CHECK(com_by_chain(d, q).z() - sole[0].t.z() == Approx(derived.params.limits.com_height).margin(1e-5));

  const capstep_test::InPlaceWalk run = kinematic.walk_in_place();
  CHECK(run.allocations == 0);
  CHECK(run.worst == Status::ok);  // the numeric IK reached both sole poses every cycle
  CHECK(run.exchanges >= 8);
}

TEST_CASE("leg chain: the walker stands on a leg whose zero pose is hyperextended", "[robot]") {
  // The ankle lines 12 mm ahead of the knee's (6 mm ahead of the hip): at the zero angles the knee
  // is behind the hip-ankle line by 0.13 rad, past the numeric IK's knee-limit escape. From there
  // the first solve used to stall on the knee limit (unreachable every cycle); the walker starts
  // it from the closed form of the leg's description instead.
  const robot::RobotDescription<double> d = pitch_roll_yaw_robot(0.006);
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  const gait::DerivedWalkerParams<double> derived = gait::derive_walker_params(d);
  REQUIRE(derived.status == Status::ok);
  capstep_test::KinematicWalker kinematic(body, derived.params);  // stands 30 cycles
  const gait::JointVector<double>& q = kinematic.out.joint_target;
  CAPTURE(q.transpose());
  CHECK(kinematic.out.status == Status::ok);
  CHECK(q[leg::knee] > 0.1);  // bent forward, not parked on its limit
  CHECK(q[6 + leg::knee] > 0.1);
  const capstep_test::InPlaceWalk run = kinematic.walk_in_place();
  CHECK(run.worst == Status::ok);
}
