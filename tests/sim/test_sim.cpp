// The MuJoCo harness (examples/sim): model loading and kinematic extraction, the closed-form leg
// geometry of the placeholder sources against MuJoCo's forward kinematics, standing and
// open-loop stepping runs, fall detection, the GIF encoder against an independent decoder, and the
// plot's top-view window.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "alloc_counter.hpp"
#include "capstep/gait/body_model.hpp"
#include "capstep/kinematics/forward.hpp"
#include "random.hpp"

#include "../plot_layout.hpp"
#include "gif.hpp"
#include "joint_sources.hpp"
#include "leg_geometry.hpp"
#include "outputs.hpp"
#include "robot.hpp"
#include "simulation.hpp"
#include "walker_source.hpp"

using namespace capstep_sim;

namespace {

const std::string kModelDir = CAPSTEP_SIM_MODEL_DIR;

// Published DARwIn-OP figures (the model is written from them): leg dimensions [m] and mass [kg].
constexpr double kDarwinHip = 0.037, kDarwinThigh = 0.093, kDarwinShin = 0.093, kDarwinAnkleToSole = 0.0335;
constexpr double kDarwinMass = 2.9;

// The second model's figures, as written in other_humanoid.xml.
constexpr double kOtherHip = 0.045, kOtherThigh = 0.110, kOtherShin = 0.105, kOtherAnkleToSole = 0.040;

std::array<std::string, kLegJoints> other_leg_joint_names() {
  return {"LeftHipYaw",  "LeftHipRoll",  "LeftHipPitch",  "LeftKnee",  "LeftAnklePitch",  "LeftAnkleRoll",
          "RightHipYaw", "RightHipRoll", "RightHipPitch", "RightKnee", "RightAnklePitch", "RightAnkleRoll"};
}

struct ModelCase {
  const char* file;
  std::array<std::string, kLegJoints> names;
};

const ModelCase kModels[] = {{"darwin_class.xml", default_leg_joint_names()},
                             {"other_humanoid.xml", other_leg_joint_names()}};

Robot load_robot(const ModelCase& model) {
  Robot robot;
  std::string error;
  const bool ok = robot.load(kModelDir + "/" + model.file, model.names, error);
  INFO(error);
  REQUIRE(ok);
  return robot;
}

LegLayout dims(const Robot& robot) { return leg_layout(robot); }

double stand_height(const LegDimensions& d) { return 0.95 * (d.thigh + d.shin) + d.ankle_to_sole; }

}  // namespace

TEST_CASE("darwin_class model: mass and leg dimensions read back from the MJCF", "[sim]") {
  const Robot robot = load_robot(kModels[0]);
  CHECK(robot.total_mass == Approx(kDarwinMass).margin(0.1));
  for (int side = 0; side < 2; ++side) {
    const LegDimensions& d = robot.legs[side].dimensions;
    CAPTURE(side);
    CHECK(d.closed_form_layout);
    CHECK(d.hip_in_torso.y() == Approx(side == left ? kDarwinHip : -kDarwinHip).margin(1e-12));
    CHECK(d.thigh == Approx(kDarwinThigh).margin(1e-12));
    CHECK(d.shin == Approx(kDarwinShin).margin(1e-12));
    CHECK(d.ankle_to_sole == Approx(kDarwinAnkleToSole).margin(1e-12));
    CHECK(robot.legs[side].sole.half_size.x() > robot.legs[side].sole.half_size.y());
    for (const JointInfo& j : robot.legs[side].joints) {
      CHECK(j.force_limit == Approx(2.5));
      CHECK(j.mass > 0);
    }
  }
  CHECK(robot.gyro_adr >= 0);
  CHECK(robot.accel_adr >= 0);
  CHECK(robot.quat_adr >= 0);
}

TEST_CASE("other_humanoid model: found by its own joint names, its own dimensions", "[sim]") {
  const Robot robot = load_robot(kModels[1]);
  for (int side = 0; side < 2; ++side) {
    const LegDimensions& d = robot.legs[side].dimensions;
    CAPTURE(side);
    CHECK(d.closed_form_layout);
    CHECK(std::fabs(d.hip_in_torso.y()) == Approx(kOtherHip).margin(1e-12));
    CHECK(d.thigh == Approx(kOtherThigh).margin(1e-12));
    CHECK(d.shin == Approx(kOtherShin).margin(1e-12));
    CHECK(d.ankle_to_sole == Approx(kOtherAnkleToSole).margin(1e-12));
    CHECK(d.sole_in_ankle.x() == Approx(0.008).margin(1e-12));  // the sole sits ahead of the ankle
  }
  // The darwin names are not in this model: loading must fail with a message, not crash.
  Robot wrong;
  std::string error;
  CHECK_FALSE(wrong.load(kModelDir + "/other_humanoid.xml", default_leg_joint_names(), error));
  CHECK(error.find("l_hip_yaw") != std::string::npos);
}

std::array<std::string, kLegJoints> maker_leg_joint_names() {
  return {"l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ank_pitch", "l_ank_roll",
          "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ank_pitch", "r_ank_roll"};
}

TEST_CASE("maker_convention model: loads with only its joint names, signs and offsets found", "[sim]") {
  const Robot robot = load_robot({"maker_convention.xml", maker_leg_joint_names()});
  // As written in the model: the right leg's yaw -z, roll -x, pitch joints -y; the left ankle
  // roll -x; the left knee reads 0.1 and the right hip pitch -0.05 at the zero pose.
  const int signs[kLegJoints] = {1, 1, 1, 1, 1, -1, -1, -1, -1, -1, -1, 1};
  for (int i = 0; i < kLegJoints; ++i) {
    CAPTURE(i);
    CHECK(robot.description.joints[i].axis_sign == signs[i]);
    CHECK(robot.description.joints[i].stiffness == 21.0);
    CHECK(robot.joint(i).force_limit == 5.0);
    const double offset = i == knee ? 0.1 : (i == kJointsPerLeg + hip_pitch ? -0.05 : 0.0);
    CHECK(robot.description.joints[i].zero_offset == offset);
  }
  // Servo-space limits: the right knee's range is mirrored with its axis.
  CHECK(robot.description.joints[kJointsPerLeg + knee].lower == -2.4);
  CHECK(robot.description.joints[kJointsPerLeg + knee].upper == 0.1);
  // The left hip roll line passes 3 mm outward of the yaw line: that leg is not the closed form
  // (the walker models both legs from their axes); the right one is.
  CHECK_FALSE(robot.legs[left].dimensions.closed_form_layout);
  CHECK(describe_geometry_issue(left, robot.legs[left].dimensions.geometry) ==
        "left hip_roll axis misses the left hip_yaw axis by 3.00 mm (tolerance 1 mm)");
  CHECK(robot.legs[right].dimensions.closed_form_layout);
  CHECK(robot.description.has_leg_axes);
  CHECK_FALSE(capstep::gait::make_body_model(robot.description).closed_form_legs);
  for (int side = 0; side < 2; ++side) {
    const LegDimensions& d = robot.legs[side].dimensions;
    CAPTURE(side);
    INFO(describe_geometry_issue(side, d.geometry));
    // The hip centre from the axis lines, not the anchors (hip pitch 19 mm outward, roll 22 mm
    // behind); on the left the least-squares point of three lines that miss by 3 mm.
    const Eigen::Vector3d hip(0.005, side == left ? 0.052 : -0.052, -0.03);
    CHECK((d.hip_in_torso - hip).norm() < (side == left ? 3e-3 : 1e-12));
    CHECK(d.thigh == Approx(0.128).margin(1e-12));
    CHECK(d.shin == Approx(0.122).margin(1e-12));
    CHECK(d.ankle_to_sole == Approx(0.038).margin(1e-12));
  }
  CHECK(robot.description.leg.thigh_length == Approx(0.128).margin(1e-12));
  CHECK(robot.description.total_mass() == Approx(robot.total_mass).epsilon(1e-12));
  CHECK(robot.description.foot_size.x() == Approx(0.13));
}

/// maker_convention.xml with its left hip roll anchor at `anchor` (a temporary copy, loaded).
Robot maker_with_hip_roll_anchor(const std::string& anchor) {
  std::ifstream in(kModelDir + "/maker_convention.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string as_written = "pos=\"-0.022 0.003 0\"";
  const std::size_t at = xml.find(as_written);
  REQUIRE(at != std::string::npos);
  xml.replace(at, as_written.size(), "pos=\"" + anchor + "\"");
  const std::string path = "/tmp/capstep_test_maker_convention_" + std::to_string(::getpid()) + ".xml";
  {
    std::ofstream out(path);
    out << xml;
  }
  Robot robot;
  std::string error;
  const bool loaded = robot.load(path, maker_leg_joint_names(), error);
  std::remove(path.c_str());
  INFO(error);
  REQUIRE(loaded);
  return robot;
}

TEST_CASE("maker_convention model: the standing pose holds 5 s through the description's mapping", "[sim]") {
  // The closed-form placeholder needs hip axes that meet: the left roll anchor 0.3 mm outward.
  Robot robot = maker_with_hip_roll_anchor("-0.022 0.0003 0");
  REQUIRE(robot.legs[left].dimensions.closed_form_layout);
  StandingSource source(dims(robot), stand_height(robot.legs[left].dimensions));
  SimConfig config;
  config.duration = 5;
  const SimResult r = run_simulation(robot, source, config);
  CHECK_FALSE(r.metrics.fell);
  CHECK(r.metrics.com_height_max - r.metrics.com_height_min < 2e-3);
}

TEST_CASE("a leg whose hip axes miss by 5 mm fails the closed-form check, naming the joints and the miss",
          "[sim]") {
  const Robot robot = maker_with_hip_roll_anchor("-0.022 0.005 0");
  const LegDimensions& d = robot.legs[left].dimensions;
  CHECK_FALSE(d.closed_form_layout);
  CHECK(robot.legs[right].dimensions.closed_form_layout);
  CHECK(describe_geometry_issue(left, d.geometry) ==
        "left hip_roll axis misses the left hip_yaw axis by 5.00 mm (tolerance 1 mm)");
}

/// darwin_class.xml with each leg's hip yaw and hip pitch joints swapped in the body tree: the
/// hip mounted pitch -> roll -> yaw from the torso (the same axes, meeting in the hip centre);
/// `one_body`: the three on the first hip body, in that order (its other two bodies rigid).
/// Loaded from a temporary copy with `names`; false and `error` when it does not load.
bool load_pitch_roll_yaw_darwin(const std::array<std::string, kLegJoints>& names, Robot& robot,
                                std::string& error, bool one_body = false) {
  std::ifstream in(kModelDir + "/darwin_class.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* side : {"l", "r"}) {
    const std::string yaw =
        std::string("<joint name=\"") + side + "_hip_yaw\" axis=\"0 0 1\" range=\"-1.2 1.2\"/>";
    const std::string pitch =
        std::string("<joint name=\"") + side + "_hip_pitch\" axis=\"0 1 0\" range=\"-1.8 1.2\"/>";
    const std::size_t at_yaw = xml.find(yaw);
    REQUIRE(at_yaw != std::string::npos);
    xml.replace(at_yaw, yaw.size(), pitch);
    const std::size_t at_pitch = xml.find(pitch, at_yaw + pitch.size());
    REQUIRE(at_pitch != std::string::npos);
    xml.replace(at_pitch, pitch.size(), yaw);
    if (!one_body) continue;
    const std::string roll =
        std::string("<joint name=\"") + side + "_hip_roll\" axis=\"1 0 0\" range=\"-1.0 1.0\"/>";
    for (const std::string* joint : {&yaw, &roll}) {  // yaw last, roll before it: after the pitch
      const std::size_t at = xml.find(*joint);
      REQUIRE(at != std::string::npos);
      xml.erase(at, joint->size());
      xml.insert(at_yaw + pitch.size(), *joint);
    }
  }
  const std::string path = "/tmp/capstep_test_pitch_roll_yaw_" + std::to_string(::getpid()) + ".xml";
  {
    std::ofstream out(path);
    out << xml;
  }
  const bool loaded = robot.load(path, names, error);
  std::remove(path.c_str());
  return loaded;
}

/// 500 seeded random canonical angles through the description's servo mapping into MuJoCo: the
/// largest difference [m, and of the rotation matrices] between each sole's pose in the torso
/// frame by MuJoCo's FK and by `body`'s (make_body_model(robot.description)).
double worst_sole_miss_against_mujoco(Robot& robot, const capstep::gait::BodyModel<double>& body,
                                      std::uint64_t salt) {
  mjModel* m = robot.model;
  mjData* data = robot.data;
  std::mt19937_64 rng = capstep_test::seeded_rng(salt);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  double worst = 0;
  for (int trial = 0; trial < 500; ++trial) {
    capstep::gait::JointVector<double> q;
    for (int i = 0; i < kLegJoints; ++i) q[i] = u(rng) + (i % kJointsPerLeg == knee ? 0.8 : 0.0);
    mju_copy(data->qpos, robot.qpos_initial.data(), m->nq);
    for (int i = 0; i < kLegJoints; ++i) {
      double servo = 0;
      REQUIRE(robot.description.joints[i].to_servo(q[i], servo) == capstep::Status::ok);
      data->qpos[robot.joint(i).qpos_adr] = servo;
    }
    for (int k = 0; k < 7; ++k) data->qpos[robot.torso_qpos_adr + k] = k == 3 ? 1.0 : 0.0;
    mj_kinematics(m, data);
    capstep::kinematics::FramePoses<double, capstep::gait::walker_frames> poses;
    REQUIRE(capstep::kinematics::forward_kinematics(body.tree, q, poses) == capstep::Status::ok);
    const Eigen::Vector3d torso = to_vec3(data->xpos + 3 * robot.torso_body);
    for (int side = 0; side < 2; ++side) {
      const Sole& sole = robot.legs[side].sole;
      const Eigen::Matrix3d foot = to_mat3(data->xmat + 9 * sole.foot_body_id);
      const Eigen::Vector3d at =
          to_vec3(data->xpos + 3 * sole.foot_body_id) + foot * sole.centre_in_foot - torso;
      const capstep::kinematics::Transformd& x = poses.root_from_frame[body.frames[side].sole];
      worst =
          std::max({worst, (x.translation - at).norm(), (x.rotation - foot * sole.foot_from_sole).norm()});
    }
  }
  return worst;
}

TEST_CASE("a hip mounted pitch, roll, yaw loads with its chain order, its FK the MJCF's", "[sim]") {
  Robot robot;
  std::string error;
  REQUIRE(load_pitch_roll_yaw_darwin(default_leg_joint_names(), robot, error));
  for (int side = 0; side < 2; ++side) {
    CAPTURE(side);
    const LegDimensions& d = robot.legs[side].dimensions;
    for (int n = 0; n < kJointsPerLeg; ++n) {
      CHECK(d.chain.joint[n] == capstep::robot::hip_pitch_roll_yaw_chain.joint[n]);
      CHECK(robot.description.leg_chain[side].joint[n] == d.chain.joint[n]);
    }
    CHECK(d.geometry.status == capstep::Status::ok);  // the axes meet as the closed form's ...
    CHECK_FALSE(d.closed_form_layout);                // ... the order does not fit it
    // Each body's mass on the deepest joint above it in chain order: the thigh on the hip yaw.
    CHECK(robot.description.links[side * kJointsPerLeg + hip_yaw].mass == Approx(0.119));
    CHECK(robot.description.links[side * kJointsPerLeg + hip_pitch].mass == Approx(0.027));
  }
  CHECK(
      describe_leg_layout(left, robot.legs[left].dimensions) ==
      "left hip joints mounted pitch -> roll -> yaw from the torso (the closed form's order: yaw -> roll -> "
      "pitch)");
  const capstep::gait::BodyModel<double> body = capstep::gait::make_body_model(robot.description);
  REQUIRE(body.status == capstep::Status::ok);
  REQUIRE_FALSE(body.closed_form_legs);
  CHECK(worst_sole_miss_against_mujoco(robot, body, 0x11c4a3) < 1e-9);
}

TEST_CASE("three hip joints on one body in the order pitch, roll, yaw: the same chain, the MJCF's FK",
          "[sim]") {
  Robot robot;
  std::string error;
  REQUIRE(load_pitch_roll_yaw_darwin(default_leg_joint_names(), robot, error, true));
  for (int side = 0; side < 2; ++side) {
    CAPTURE(side);
    for (int n = 0; n < kJointsPerLeg; ++n)
      CHECK(robot.legs[side].dimensions.chain.joint[n] == capstep::robot::hip_pitch_roll_yaw_chain.joint[n]);
    // The hip's three bodies all on its last joint, the yaw.
    CHECK(robot.description.links[side * kJointsPerLeg + hip_yaw].mass == Approx(0.027 + 0.167 + 0.119));
    CHECK(robot.description.links[side * kJointsPerLeg + hip_roll].mass == 0.0);
    CHECK(robot.description.links[side * kJointsPerLeg + hip_pitch].mass == 0.0);
  }
  const capstep::gait::BodyModel<double> body = capstep::gait::make_body_model(robot.description);
  REQUIRE(body.status == capstep::Status::ok);
  CHECK(worst_sole_miss_against_mujoco(robot, body, 0x11c4a4) < 1e-9);
}

TEST_CASE("a leg joint that is not below the one before it still stops the load, naming both", "[sim]") {
  std::array<std::string, kLegJoints> names = default_leg_joint_names();
  std::swap(names[knee], names[ankle_pitch]);  // the ankle pitch given as the knee and back
  Robot robot;
  std::string error;
  CHECK_FALSE(load_pitch_roll_yaw_darwin(names, robot, error));
  CHECK(error == "leg joints out of order: 'l_knee' is not below 'l_ankle_pitch'");
  Robot other;
  names = default_leg_joint_names();
  std::swap(names[kJointsPerLeg + hip_roll], names[kJointsPerLeg + knee]);  // a knee among the hip joints
  CHECK_FALSE(load_pitch_roll_yaw_darwin(names, other, error));
  CHECK(error == "leg joints out of order: 'r_hip_roll' is not below 'r_knee'");
}

TEST_CASE("the walker walks in place 5 s on the hip mounted pitch, roll, yaw", "[sim]") {
  Robot robot;
  std::string error;
  REQUIRE(load_pitch_roll_yaw_darwin(default_leg_joint_names(), robot, error));
  WalkerSource source(robot, walker_params_for(robot, true));
  SimConfig config;
  config.duration = 5;
  config.record = false;
  const SimResult r = run_simulation(robot, source, config);
  CAPTURE(r.metrics.time_to_fall, r.metrics.mean_vx, r.metrics.mean_vy, r.metrics.footsteps);
  CHECK_FALSE(r.metrics.fell);
  CHECK(r.metrics.footsteps >= 10);
}

TEST_CASE("closed-form leg geometry puts the sole where MuJoCo's FK finds it", "[sim]") {
  auto rng = capstep_test::seeded_rng(501);
  for (const ModelCase& model : kModels) {
    Robot robot = load_robot(model);
    mjModel* m = robot.model;
    mjData* d = robot.data;
    std::uniform_real_distribution<double> unit(-1, 1);
    int checked = 0;
    for (int trial = 0; trial < 300; ++trial) {
      const int side = trial % 2;
      const LegDimensions& dim = robot.legs[side].dimensions;
      const double leg = dim.thigh + dim.shin;
      // Reachable targets: ankle within 55%..98% of the leg length, yaw up to 0.5 rad.
      const double yaw = 0.5 * unit(rng);
      const Eigen::Vector3d sole_from_hip(0.06 * unit(rng), 0.05 * unit(rng),
                                          -(dim.ankle_to_sole + leg * (0.76 + 0.2 * unit(rng))));
      const LegAngles angles = leg_angles_for_sole(dim, sole_from_hip, yaw);
      CAPTURE(model.file, side, yaw, sole_from_hip.transpose());
      if (!angles.reachable) continue;  // a corner of the box beyond the stretched leg
      mju_copy(d->qpos, m->qpos0, m->nq);
      for (int i = 0; i < 7; ++i) d->qpos[robot.torso_qpos_adr + i] = (i == 3 ? 1.0 : 0.0);
      bool within_limits = true;
      for (int k = 0; k < kJointsPerLeg; ++k) {  // canonical -> servo, the description's mapping
        const auto& servo = robot.description.joints[side * kJointsPerLeg + k];
        within_limits =
            within_limits &&
            servo.to_servo(angles.q[k], d->qpos[robot.legs[side].joints[k].qpos_adr]) == capstep::Status::ok;
      }
      if (!within_limits) continue;
      ++checked;
      mj_kinematics(m, d);
      const Sole& sole = robot.legs[side].sole;
      const Eigen::Matrix3d R_torso = to_mat3(d->xmat + 9 * robot.torso_body);
      const Eigen::Vector3d torso(d->xpos[3 * robot.torso_body], d->xpos[3 * robot.torso_body + 1],
                                  d->xpos[3 * robot.torso_body + 2]);
      const Eigen::Matrix3d R_foot = to_mat3(d->xmat + 9 * sole.foot_body_id);
      const Eigen::Vector3d foot(d->xpos[3 * sole.foot_body_id], d->xpos[3 * sole.foot_body_id + 1],
                                 d->xpos[3 * sole.foot_body_id + 2]);
      const Eigen::Vector3d sole_in_torso =
          R_torso.transpose() * (foot + R_foot * sole.centre_in_foot - torso);
      const Eigen::Vector3d reached = sole_in_torso - dim.hip_in_torso;
      CHECK((reached - sole_from_hip).norm() < 1e-9);
      const Eigen::Matrix3d sole_rot = R_torso.transpose() * R_foot * sole.foot_from_sole;
      const Eigen::Matrix3d expected = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      CHECK((sole_rot - expected).norm() < 1e-9);
    }
    CHECK(checked > 250);
  }
}

TEST_CASE("unreachable sole targets stretch the leg and say so", "[sim]") {
  const Robot robot = load_robot(kModels[0]);
  const LegDimensions& dim = robot.legs[left].dimensions;
  const LegAngles far = leg_angles_for_sole(dim, Eigen::Vector3d(0, 0, -0.5), 0);
  CHECK_FALSE(far.reachable);
  // Stretched to 1 mm short of the singularity: the law of cosines gives the hip-ankle distance.
  const double L1 = dim.thigh, L2 = dim.shin, d = L1 + L2 - 1e-3;
  CHECK(L1 * L1 + L2 * L2 + 2 * L1 * L2 * std::cos(far.q[knee]) == Approx(d * d).epsilon(1e-12));
  CHECK(far.q[knee] > 0);
  for (double q : far.q) CHECK(std::isfinite(q));
}

TEST_CASE("standing pose: 10 s without falling, CoM height stable", "[sim]") {
  for (const ModelCase& model : kModels) {
    Robot robot = load_robot(model);
    StandingSource source(dims(robot), stand_height(robot.legs[left].dimensions));
    SimConfig config;
    config.duration = 10;
    config.record = false;
    const Metrics m = run_simulation(robot, source, config).metrics;
    CAPTURE(model.file, m.com_height_min, m.com_height_max, m.distance_x, m.distance_y);
    CHECK_FALSE(m.fell);
    CHECK(m.simulated == Approx(10).margin(1e-6));
    CHECK(m.com_height_max - m.com_height_min < 1e-3);  // [m] over the second half
    CHECK(std::hypot(m.distance_x, m.distance_y) < 0.01);
    CHECK(m.saturation == 0);
  }
}

TEST_CASE("open-loop stepping in place: stays up, feet grip, servos mostly within torque", "[sim]") {
  for (const ModelCase& model : kModels) {
    Robot robot = load_robot(model);
    OpenLoopGait source(dims(robot), OpenLoopGaitParams{});
    SimConfig config;
    config.duration = 10;
    config.record = false;
    const Metrics m = run_simulation(robot, source, config).metrics;
    CAPTURE(model.file, m.foot_slip, m.saturation, m.footsteps, m.distance_x, m.distance_y);
    CHECK_FALSE(m.fell);
    CHECK(m.footsteps >= 25);    // it really steps: ~33 steps of 0.3 s in 10 s
    CHECK(m.foot_slip < 0.02);   // [m/s] of a loaded foot: the feet grip
    CHECK(m.saturation < 0.05);  // servos at their torque limit in under 5% of samples
    CHECK(std::hypot(m.distance_x, m.distance_y) < 0.3);
  }
}

TEST_CASE("open-loop stepping forward moves the robot forward", "[sim]") {
  Robot robot = load_robot(kModels[0]);
  OpenLoopGait source(dims(robot), OpenLoopGaitParams{});
  SimConfig config;
  config.duration = 10;
  config.record = false;
  config.command.vx = 0.1;
  const Metrics m = run_simulation(robot, source, config).metrics;
  CAPTURE(m.mean_vx, m.mean_vy, m.distance_x, m.foot_slip);
  CHECK_FALSE(m.fell);
  // Open loop, no velocity feedback: only the direction and rough size are a property here.
  CHECK(m.mean_vx > 0.05);
  CHECK(m.mean_vx < 0.2);
  CHECK(std::fabs(m.mean_vy) < 0.03);
}

TEST_CASE("servo correction (thesis 5.3.2) lowers the tracking error of the same gait", "[sim]") {
  Robot robot = load_robot(kModels[0]);
  SimConfig config;
  config.duration = 10;
  config.record = false;
  config.command.vx = 0.1;
  OpenLoopGait plain(dims(robot), OpenLoopGaitParams{});
  const Metrics off = run_simulation(robot, plain, config).metrics;
  OpenLoopGait inner(dims(robot), OpenLoopGaitParams{});
  ServoCorrected corrected(inner, capstep::gait::ServoCorrectionParamsd{});
  const Metrics on = run_simulation(robot, corrected, config).metrics;
  CAPTURE(off.tracking_rms, on.tracking_rms, off.saturation, on.saturation);
  CHECK_FALSE(off.fell);
  CHECK_FALSE(on.fell);
  CHECK(on.tracking_rms < 0.9 * off.tracking_rms);  // measured: about 20% lower
}

TEST_CASE("a hard push is detected as a fall, at the push, and outputs stay finite", "[sim]") {
  Robot robot = load_robot(kModels[0]);
  StandingSource source(dims(robot), stand_height(robot.legs[left].dimensions));
  SimConfig config;
  config.duration = 4;
  config.pushes = {Push{1.0, 0, 15, 0.2}};  // 3 N*s sideways (1 m/s): topples a standing robot
  const SimResult r = run_simulation(robot, source, config);
  const Metrics& m = r.metrics;
  CHECK(m.fell);
  CHECK(m.time_to_fall > 1.0);
  CHECK(m.time_to_fall < 3.0);
  CHECK(m.simulated < m.time_to_fall + config.after_fall + 0.02);  // stops after the fall
  CHECK(std::isfinite(m.mean_vx));
  REQUIRE(!r.samples.empty());
  CHECK(r.samples.back().com.z() < 0.15);                  // lying, not flying
  CHECK(std::fabs(r.samples.back().torso_rpy.x()) > 1.0);  // on its side
  // The push is in the samples for its duration.
  int pushed = 0;
  for (const Sample& s : r.samples) pushed += s.push.y() == 15 ? 1 : 0;
  CHECK(pushed == 20);
}

TEST_CASE("the per-cycle updates of the joint-target sources allocate nothing", "[sim]") {
  Robot robot = load_robot(kModels[0]);
  StandingSource standing(dims(robot), stand_height(robot.legs[left].dimensions));
  OpenLoopGait gait(dims(robot), OpenLoopGaitParams{});
  const SensorFrame sensors;
  const Command command{0.1, 0.02, 0.1};
  JointVector a{}, b{};
  const std::size_t n = capstep_test::count_allocations([&] {
    for (int i = 0; i < 200; ++i) {
      standing.update(0.01, sensors, command, a);
      gait.update(0.01, sensors, command, b);
    }
  });
  CHECK(n == 0);
  for (double q : b) CHECK(std::isfinite(q));
}

namespace {

// An LZW decoder for GIF written from the format description, independent of giflib (which
// writes the file): the decoder builds its table one code behind the encoder and widens codes
// when its next free entry reaches 2^width.
std::vector<std::uint8_t> lzw_decode(const std::vector<std::uint8_t>& bytes, int min_code_size) {
  const int clear = 1 << min_code_size, end = clear + 1;
  std::vector<std::vector<std::uint8_t>> table;
  auto reset = [&] {
    table.assign(static_cast<std::size_t>(end + 1), {});
    for (int i = 0; i < clear; ++i) table[i] = {static_cast<std::uint8_t>(i)};
  };
  reset();
  std::vector<std::uint8_t> out;
  int width = min_code_size + 1, previous = -1;
  std::size_t bit = 0;
  while (bit + width <= 8 * bytes.size()) {
    int code = 0;
    for (int k = 0; k < width; ++k, ++bit) code |= ((bytes[bit / 8] >> (bit % 8)) & 1) << k;
    if (code == clear) {
      reset();
      width = min_code_size + 1;
      previous = -1;
      continue;
    }
    if (code == end) break;
    std::vector<std::uint8_t> entry;
    if (code < static_cast<int>(table.size())) {
      entry = table[code];
    } else {
      REQUIRE(previous >= 0);  // the KwKwK case
      entry = table[previous];
      entry.push_back(table[previous][0]);
    }
    out.insert(out.end(), entry.begin(), entry.end());
    if (previous >= 0 && table.size() < 4096) {
      std::vector<std::uint8_t> added = table[previous];
      added.push_back(entry[0]);
      table.push_back(added);
      if (table.size() == (1u << width) && width < 12) ++width;
    }
    previous = code;
  }
  return out;
}

}  // namespace

TEST_CASE("GIF file (giflib): header, looping, delays, frames and trailer", "[sim]") {
  const std::string path = "test_sim_frames.gif";
  GifWriter gif;
  const std::vector<GifWriter::Colour> palette = {{0, 0, 0}, {255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  REQUIRE(gif.open(path, 16, 8, palette));
  std::vector<Canvas> frames;
  for (int f = 0; f < 3; ++f) {
    Canvas c(16, 8, 0);
    c.line(0, f, 15, 7 - f, static_cast<std::uint8_t>(1 + f), 1);
    REQUIRE(gif.add_frame(c, 4));
    frames.push_back(c);
  }
  CHECK_FALSE(gif.add_frame(Canvas(8, 8, 0), 4));  // wrong size refused
  REQUIRE(gif.close());
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  std::remove(path.c_str());
  REQUIRE(bytes.size() > 13 + 12);
  CHECK(std::string(bytes.begin(), bytes.begin() + 6) == "GIF89a");
  CHECK((bytes[6] | bytes[7] << 8) == 16);
  CHECK((bytes[8] | bytes[9] << 8) == 8);
  CHECK(bytes.back() == 0x3B);
  // Walk the blocks: every image decodes to its frame.
  std::size_t at = 13 + 3 * palette.size();
  int images = 0, delays = 0;
  bool looping = false;
  while (at < bytes.size() && bytes[at] != 0x3B) {
    if (bytes[at] == 0x21) {
      looping = looping ||
                (bytes[at + 1] == 0xFF &&
                 std::string(bytes.begin() + at + 3, bytes.begin() + at + 14) == "NETSCAPE2.0" &&
                 bytes[at + 14] == 3 && bytes[at + 15] == 1 && bytes[at + 16] == 0 && bytes[at + 17] == 0);
      if (bytes[at + 1] == 0xF9) {
        CHECK(bytes[at + 2] == 4);
        CHECK((bytes[at + 4] | bytes[at + 5] << 8) == 4);  // the frame's delay [1/100 s]
        ++delays;
      }
      at += 2;
      while (bytes[at] != 0) at += bytes[at] + 1;
      ++at;
    } else {
      REQUIRE(bytes[at] == 0x2C);
      const int min_code_size = bytes[at + 10];
      at += 11;
      std::vector<std::uint8_t> code;
      while (bytes[at] != 0) {
        code.insert(code.end(), bytes.begin() + at + 1, bytes.begin() + at + 1 + bytes[at]);
        at += bytes[at] + 1;
      }
      ++at;
      REQUIRE(images < 3);
      CHECK(lzw_decode(code, min_code_size) == frames[images].pixels);
      ++images;
    }
  }
  CHECK(images == 3);
  CHECK(delays == 3);
  CHECK(looping);
}

TEST_CASE("plot top view: an equal-axes box over the latest stretch of CoM path", "[sim][plot]") {
  using capstep_examples::top_view_window;
  constexpr double aspect = 3, pad = 0.05;
  // A straight 3 m walk along x, the CoP 0.04 m to either side of the CoM, unknown now and then.
  std::vector<capstep_examples::TopViewPoint> walk;
  for (int k = 0; k <= 3000; ++k) {
    const double x = k * 0.001, side = k / 250 % 2 == 0 ? 1 : -1;
    walk.push_back({x, 0, x, k % 10 == 0 ? NAN : 0.04 * side});
  }
  const auto view = top_view_window(walk, 1.0, aspect, pad);
  CHECK_FALSE(view.whole_path);
  CHECK((view.x1 - view.x0) ==
        Approx(aspect * (view.y1 - view.y0)));  // the panel's shape: equal axes fill it
  CHECK(view.x1 == Approx(3 + pad).margin(0.01));
  CHECK(view.x0 == Approx(2 - pad).margin(0.01));  // the last 1 m, not the start
  CHECK(view.y0 < -0.04 - pad * 0.99);             // the CoP fits, the unknown one skipped
  CHECK(view.y1 > 0.04 + pad * 0.99);
  // A short walk: all of it.
  walk.resize(200);
  const auto short_view = top_view_window(walk, 1.0, aspect, pad);
  CHECK(short_view.whole_path);
  CHECK((short_view.x1 - short_view.x0) == Approx(aspect * (short_view.y1 - short_view.y0)));
  CHECK(short_view.x0 < -pad * 0.99);
  CHECK(short_view.x1 > 0.199 + pad * 0.99);
  CHECK(top_view_window({}, 1.0, aspect, pad).x1 == Approx(aspect * pad));
}
