// The reference walker (include/capstep/gait/walker.hpp) on a kinematic robot: perfect servos
// (the measured angles are last cycle's targets) and an upright IMU. The physics runs are in
// test_sim (MuJoCo).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

#include "alloc_counter.hpp"
#include "sag_servo.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"

using namespace capstep;
using namespace capstep::gait;

namespace {

/// The library's DARwIn-OP-class body and gait limits (gait/darwin_op.hpp).
template <typename S = double>
BodyModel<S> darwin_body() {
  BodyModel<S> body = darwin_op_body<S>();
  REQUIRE(body.status == Status::ok);
  return body;
}

template <typename S = double>
WalkerParams<S> darwin_params() {
  return darwin_op_walker_params<S>();
}

struct KinematicRun {
  int exchanges = 0;
  int supports_seen[2] = {0, 0};
  double max_swing_height = 0;
  bool finite = true;
  Status worst = Status::ok;
};

KinematicRun run_kinematic(Walkerd& walker, const BodyModel<double>& body, int cycles, bool walk) {
  KinematicRun r;
  WalkerInput<double> in;
  in.walk_in_place = walk;
  for (int k = 0; k < cycles; ++k) {
    const WalkerOutput<double> out = walker.update(in);
    in.joint_position = out.joint_target;  // perfect servos
    r.finite = r.finite && out.joint_target.allFinite();
    if (out.status != Status::ok) r.worst = out.status;
    if (out.exchanged) ++r.exchanges;
    ++r.supports_seen[index(out.support)];
    kinematics::FramePoses<double, walker_frames> poses;
    REQUIRE(kinematics::forward_kinematics(body.tree, out.joint_target, poses) == Status::ok);
    const double z_left = poses.root_from_frame[body.frames[0].sole].translation.z();
    const double z_right = poses.root_from_frame[body.frames[1].sole].translation.z();
    r.max_swing_height = std::max(r.max_swing_height, std::abs(z_left - z_right));
  }
  return r;
}

}  // namespace

TEST_CASE("walker standing: soles level and side by side, CoM between them at the CoM height", "[gait]") {
  const BodyModel<double> body = darwin_body();
  const WalkerParamsd params = darwin_params();
  Walkerd walker(body, params);
  WalkerInput<double> in;
  WalkerOutput<double> out;
  for (int k = 0; k < 30;
       ++k) {  // the mass model's CoM offset converges (a contraction) from the commanded pose
    out = walker.update(in);
    in.joint_position = out.joint_target;
  }
  CHECK(out.state == WalkerState::standing);
  CHECK(out.status == Status::ok);
  kinematics::FramePoses<double, walker_frames> poses;
  REQUIRE(kinematics::forward_kinematics(body.tree, out.joint_target, poses) == Status::ok);
  const auto& left_sole = poses.root_from_frame[body.frames[0].sole];
  const auto& right_sole = poses.root_from_frame[body.frames[1].sole];
  CHECK((left_sole.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  CHECK((right_sole.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  CHECK(left_sole.translation.z() == Approx(right_sole.translation.z()).margin(1e-9));
  CHECK(left_sole.translation.x() == Approx(right_sole.translation.x()).margin(1e-9));
  CHECK(left_sole.translation.y() - right_sole.translation.y() == Approx(2 * 0.037).margin(1e-9));
  const Eigen::Vector3d com = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference;
  const Eigen::Vector3d mid = 0.5 * (left_sole.translation + right_sole.translation);
  CHECK(com.x() == Approx(mid.x()).margin(1e-6));
  CHECK(com.y() == Approx(mid.y()).margin(1e-6));
  CHECK(com.z() - mid.z() == Approx(params.limits.com_height).margin(1e-6));
}

TEST_CASE("walker on a kinematic robot: walks in place, alternating support, feet lifted", "[gait]") {
  const BodyModel<double> body = darwin_body();
  Walkerd walker(body, darwin_params());
  const KinematicRun r = run_kinematic(walker, body, 500, true);  // 5 s at 100 Hz
  CHECK(r.finite);
  CHECK(r.worst == Status::ok);
  // After a 0.8 s shift, steps of about 2 tau = 2 acosh(delta/alpha)/C.
  const double C = std::sqrt(9.80665 / 0.2), tau = std::acosh(0.037 / 0.03) / C;
  const int expected = static_cast<int>((5.0 - 0.8) / (2 * tau));
  CAPTURE(r.exchanges, expected);
  CHECK(r.exchanges >= expected - 3);
  CHECK(r.exchanges <= expected + 3);
  CHECK(r.supports_seen[0] > 100);
  CHECK(r.supports_seen[1] > 100);
  CHECK(r.max_swing_height > 0.8 * MotionParamsd{}.step_height);
}

TEST_CASE("walker: fall from the IMU, frozen, bad input: targets held, finite, status", "[gait]") {
  const BodyModel<double> body = darwin_body();
  Walkerd walker(body, darwin_params());
  WalkerInput<double> in;
  in.walk_in_place = true;
  WalkerOutput<double> out;
  for (int k = 0; k < 150; ++k) {
    out = walker.update(in);
    in.joint_position = out.joint_target;
  }
  CHECK(out.state == WalkerState::walking);
  // Frozen: the same targets, whatever the command.
  in.frozen = true;
  in.command.vx = 0.3;
  const WalkerOutput<double> frozen = walker.update(in);
  CHECK(frozen.joint_target == out.joint_target);
  in.frozen = false;
  // NaN joints: finite targets and invalid_input.
  WalkerInput<double> bad = in;
  bad.joint_position[3] = std::numeric_limits<double>::quiet_NaN();
  const WalkerOutput<double> b = walker.update(bad);
  CHECK(b.joint_target.allFinite());
  CHECK(b.status == Status::invalid_input);
  // Tilted by 1 rad: fallen, targets held from then on.
  in.world_from_torso = kinematics::rotation_x(1.0);
  const WalkerOutput<double> f1 = walker.update(in);
  CHECK(f1.state == WalkerState::fallen);
  const WalkerOutput<double> f2 = walker.update(in);
  CHECK(f2.joint_target == f1.joint_target);
}

TEST_CASE(
    "walker: a missing joint reading is held for max_stale_time, then joint_fault holds the targets until a "
    "reset",
    "[gait]") {
  const BodyModel<double> body = darwin_body();
  WalkerParamsd params = darwin_params();
  params.max_stale_time = 0.05;  // five cycles at 100 Hz
  Walkerd walker(body, params);
  WalkerInput<double> in;
  in.walk_in_place = true;
  WalkerOutput<double> out;
  constexpr int knee = 3;
  double last_knee = 0;  // the knee reading of the last update
  for (int k = 0; k < 150; ++k) {
    last_knee = in.joint_position[knee];
    out = walker.update(in);
    in.joint_position = out.joint_target;
  }
  REQUIRE(out.state == WalkerState::walking);
  CHECK(out.stale_joints == 0);
  // The knee's servo stops answering: its slot holds garbage, its bit is clear. A twin walker
  // that is given the last valid knee reading as fresh must compute the same targets.
  Walkerd twin = walker;
  WalkerInput<double> twin_in = in;
  for (int k = 1; k <= 5; ++k) {
    CAPTURE(k);
    in.joint_valid = all_joints_valid & ~(std::uint32_t(1) << knee);
    in.joint_position[knee] = k % 2 == 0 ? 1e3 : std::numeric_limits<double>::quiet_NaN();
    twin_in.joint_position[knee] = last_knee;
    out = walker.update(in);
    const WalkerOutput<double> twin_out = twin.update(twin_in);
    CHECK(out.state == WalkerState::walking);
    CHECK(out.status == Status::invalid_input);  // a reading was missing this cycle
    CHECK(out.stale_joints == (std::uint32_t(1) << knee));
    CHECK(out.faulted_joints == 0);
    CHECK(out.joint_target == twin_out.joint_target);
    CHECK(twin_out.status == Status::ok);
    in.joint_position = out.joint_target;
    twin_in.joint_position = twin_out.joint_target;
    in.joint_position[knee] = twin_in.joint_position[knee] = 0;  // overwritten next cycle
  }
  // The sixth missing cycle is beyond 0.05 s: joint_fault, the last targets held from then on.
  const JointVector<double> held = out.joint_target;
  for (int k = 0; k < 20; ++k) {
    in.command.vx = 0.2;  // ignored
    in.reset = k == 10;   // ignored while the knee is missing
    out = walker.update(in);
    CHECK(out.state == WalkerState::joint_fault);
    CHECK(out.faulted_joints == (std::uint32_t(1) << knee));
    CHECK(out.joint_target == held);
  }
  // The knee answers again: still held until a reset, which settles to standing.
  in.joint_valid = all_joints_valid;
  in.joint_position = held;
  in.reset = false;
  in.command = {};
  in.walk_in_place = false;
  out = walker.update(in);
  CHECK(out.state == WalkerState::joint_fault);
  CHECK(out.status == Status::ok);
  in.reset = true;
  out = walker.update(in);
  CHECK(out.state == WalkerState::settling);
  in.reset = false;
  for (int k = 0; k < 100; ++k) {
    out = walker.update(in);
    in.joint_position = out.joint_target;
  }
  CHECK(out.state == WalkerState::standing);
  CHECK(out.joint_target.allFinite());
}

TEST_CASE("walker (float): max_stale_time 0.05 s at 100 Hz is five held cycles, as in double", "[gait]") {
  const BodyModel<float> body = darwin_op_body<float>();
  REQUIRE(body.status == Status::ok);
  WalkerParamsf params = darwin_op_walker_params<float>();
  params.max_stale_time = 0.05f;
  Walkerf walker(body, params);
  WalkerInput<float> in;
  in.joint_valid = all_joints_valid & ~std::uint32_t(1);  // the left hip yaw never answers
  for (int k = 1; k <= 6; ++k) {
    CAPTURE(k);
    const WalkerOutput<float> out = walker.update(in);
    CHECK(out.stale_joints == 1u);
    CHECK(out.faulted_joints == (k <= 5 ? 0u : 1u));
    CHECK(out.state == (k <= 5 ? WalkerState::standing : WalkerState::joint_fault));
    in.joint_position = out.joint_target;
  }
}

TEST_CASE("walker per-cycle update allocates nothing (float and double)", "[gait]") {
  const BodyModel<double> body = darwin_body();
  WalkerParamsd params = darwin_params();
  params.gravity_feedforward = true;  // and its load transfer: every branch of the update
  params.load_transfer = 0.15;
  Walkerd walker(body, params);
  WalkerInput<double> in;
  in.walk_in_place = true;
  in.command.vx = 0.1;
  double sink = 0;
  const std::size_t n = capstep_test::count_allocations([&] {
    for (int k = 0; k < 300; ++k) {
      const WalkerOutput<double> out = walker.update(in);
      in.joint_position = out.joint_target;
      sink += out.joint_target[3];
    }
  });
  CHECK(n == 0);
  CHECK(std::isfinite(sink));
  BodyModel<float> body_f = make_body_model(leg::LegParametersf{});
  REQUIRE(body_f.tree.set_mass(0, 2.9f, Eigen::Vector3f(0, 0, 0.05f)) == Status::ok);
  WalkerParamsf pf;
  pf.limits.com_height = 0.2f;
  pf.limits.apex_offset = 0.03f;
  Walkerf walker_f(body_f, pf);
  WalkerInput<float> in_f;
  in_f.walk_in_place = true;
  float sink_f = 0;
  const std::size_t nf = capstep_test::count_allocations([&] {
    for (int k = 0; k < 300; ++k) {
      const WalkerOutput<float> out = walker_f.update(in_f);
      in_f.joint_position = out.joint_target;
      sink_f += out.joint_target[3];
    }
  });
  CHECK(nf == 0);
  CHECK(std::isfinite(sink_f));
  // The derived parameters (every feedback, the swing speed limit D18, the delayed step measure
  // D19), walking forward at 0.2 m/s, where the swing asks more than the MX-28's 5.76 rad/s.
  const DerivedWalkerParams<double> derived = derive_walker_params(darwin_op_description<double>());
  REQUIRE(derived.status == Status::ok);
  REQUIRE(derived.params.max_joint_speed > 0);
  REQUIRE(derived.params.step_measure_delay > 0);
  Walkerd walker_d(darwin_op_body<double>(), derived.params);
  WalkerInput<double> in_d;
  in_d.command.vx = 0.2;
  int exchanges = 0;
  const std::size_t nd = capstep_test::count_allocations([&] {
    for (int k = 0; k < 300; ++k) {
      const WalkerOutput<double> out = walker_d.update(in_d);
      exchanges += out.exchanged ? 1 : 0;
      in_d.joint_position = out.joint_target;
    }
  });
  CHECK(nd == 0);
  CHECK(exchanges > 2);
  CHECK(in_d.joint_position.allFinite());
}

TEST_CASE("walker on a kinematic robot: stops to standing in a few steps", "[gait]") {
  const BodyModel<double> body = darwin_body();
  const WalkerParamsd params = darwin_params();
  Walkerd walker(body, params);
  (void)run_kinematic(walker, body, 300, true);
  REQUIRE(walker.state() == WalkerState::walking);
  // No request: stopping, then standing after stop_steps support exchanges, then the CoM shift.
  WalkerInput<double> in;
  int cycles_to_standing = -1, exchanges = 0, settling_cycles = 0;
  WalkerOutput<double> out;
  kinematics::FramePoses<double, walker_frames> poses;
  in.joint_position = walker.update(WalkerInput<double>{}).joint_target;  // the walk's last pose
  for (int k = 0; k < 300; ++k) {
    out = walker.update(in);
    in.joint_position = out.joint_target;
    if (out.exchanged) ++exchanges;
    if (out.state == WalkerState::settling) ++settling_cycles;
    if (cycles_to_standing < 0 && out.state == WalkerState::standing) cycles_to_standing = k;
  }
  CAPTURE(cycles_to_standing, exchanges, settling_cycles);
  CHECK(out.state == WalkerState::standing);
  CHECK(cycles_to_standing > 0);
  // The state says standing only once the CoM is back between the feet: a shift_time of settling.
  CHECK(settling_cycles == static_cast<int>(std::lround(params.states.shift_time / in.dt)));
  CHECK(exchanges >= params.states.stop_steps);
  CHECK(exchanges <= params.states.stop_steps + 1);  // the seeding cycle above may hold one
  // Both soles down and level, the CoM between them at the CoM height.
  REQUIRE(kinematics::forward_kinematics(body.tree, out.joint_target, poses) == Status::ok);
  const auto& l = poses.root_from_frame[body.frames[0].sole];
  const auto& r = poses.root_from_frame[body.frames[1].sole];
  CHECK(l.translation.z() == Approx(r.translation.z()).margin(1e-6));
  CHECK((l.rotation.col(2) - r.rotation.col(2)).norm() < 1e-6);
  const Eigen::Vector3d com = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference;
  const Eigen::Vector3d mid = 0.5 * (l.translation + r.translation);
  CHECK((com - mid).head<2>().norm() < 1e-4);
}

namespace {

template <typename S>
S yaw_of(const Eigen::Matrix<S, 3, 3>& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

/// Walks in place on a kinematic robot whose IMU reports the torso's world orientation, tracked
/// through the support feet; 3 s in, the support foot spins by `slip` on the ground. Returns the
/// torso's world heading, averaged over the last second.
template <typename S>
S heading_after_slip(bool feedback, S slip) {
  const BodyModel<S> body = darwin_body<S>();
  WalkerParams<S> p = darwin_params<S>();
  p.heading_feedback = feedback;
  Walker<S> walker(body, p);
  WalkerInput<S> in;
  in.walk_in_place = true;
  S support_yaw = S(0);  // world heading of the support sole
  Side support = Side::right;
  S heading_sum = S(0);
  int heading_samples = 0;
  for (int k = 0; k < 800; ++k) {
    kinematics::FramePoses<S, walker_frames> poses;
    REQUIRE(kinematics::forward_kinematics(body.tree, in.joint_position, poses) == Status::ok);
    const Eigen::Matrix<S, 3, 3> world_from_torso =
        kinematics::rotation_z(support_yaw) *
        poses.root_from_frame[body.frames[index(support)].sole].rotation.transpose();
    in.world_from_torso = world_from_torso;
    if (k >= 700) {
      heading_sum += yaw_of(world_from_torso);
      ++heading_samples;
    }
    const WalkerOutput<S> out = walker.update(in);
    REQUIRE(out.joint_target.allFinite());
    if (k == 300) support_yaw += slip;
    if (out.support != support) {  // the new support sole's heading, from the pose just commanded
      REQUIRE(kinematics::forward_kinematics(body.tree, out.joint_target, poses) == Status::ok);
      const auto old_from_new = poses.root_from_frame[body.frames[index(support)].sole].inverse() *
                                poses.root_from_frame[body.frames[index(out.support)].sole];
      support_yaw += yaw_of(old_from_new.rotation);
      support = out.support;
    }
    in.joint_position = out.joint_target;  // perfect servos
  }
  return heading_sum / static_cast<S>(heading_samples);
}

/// 15 s of walking at `command` on a kinematic robot with lagging servos (each cycle the joints
/// cover 30% of the way to their targets, so the feet land short of the planned steps); calls
/// on_exchange(out) at each exchange of the last 5 s and returns the cycle time [s].
template <typename S, typename OnExchange>
S walk_on_lagging_servos(const WalkerParams<S>& p, const VelocityCommand<S>& command,
                         OnExchange on_exchange) {
  Walker<S> walker(darwin_body<S>(), p);
  WalkerInput<S> in;
  in.walk_in_place = true;
  in.command = command;
  for (int k = 0; k < 1500; ++k) {
    const WalkerOutput<S> out = walker.update(in);
    REQUIRE(out.joint_target.allFinite());
    if (k >= 1000 && out.exchanged) on_exchange(k, out);
    in.joint_position += S(0.3) * (out.joint_target - in.joint_position);
  }
  return in.dt;
}

/// Progress the feet make along `axis` (0 sagittal, 1 lateral; FK of the lagging joints at the
/// exchanges, an even number of steps so that the foot separations cancel) over the commanded
/// speed times the same time, over the last 5 s walking at `speed` along it on lagging servos,
/// with the stride feedback at `gain`.
template <typename S>
S stride_tracking_with_lagging_servos(int axis, S gain, S speed) {
  WalkerParams<S> p = darwin_params<S>();
  p.stride_feedback_gain = gain;
  VelocityCommand<S> command;
  (axis == 0 ? command.vx : command.vy) = speed;
  S progress = S(0);
  S pending = S(0);
  int start = -1;
  int end = -1;
  int steps = 0;
  const S dt = walk_on_lagging_servos<S>(p, command, [&](int k, const WalkerOutput<S>& out) {
    if (start < 0) {
      start = k;
      return;
    }
    pending += out.measured_step[axis];
    if (++steps % 2 == 0) {
      progress += pending;
      pending = S(0);
      end = k;
    }
  });
  REQUIRE(steps > 10);
  return progress / (speed * dt * static_cast<S>(end - start));
}

}  // namespace

TEMPLATE_TEST_CASE("walker lateral correction: the feet make the commanded sideways speed", "[gait]", float,
                   double) {
  using S = TestType;
  const S plain = stride_tracking_with_lagging_servos<S>(1, S(0), S(0.05));
  const S corrected = stride_tracking_with_lagging_servos<S>(1, S(0.1), S(0.05));
  CAPTURE(plain, corrected);
  CHECK(std::abs(corrected - S(1)) < std::abs(plain - S(1)));
  CHECK(std::abs(corrected - S(1)) < S(0.02));  // plain overshoots by 5%
}

TEMPLATE_TEST_CASE("walker heading feedback: a yaw slip of the support foot is made up by the next steps",
                   "[gait]", float, double) {
  using S = TestType;
  const S slip = S(-0.2);
  const S with = heading_after_slip<S>(true, slip);
  const S without = heading_after_slip<S>(false, slip);
  CAPTURE(with, without);
  CHECK(std::abs(with) < S(0.02));                               // back on the commanded heading (0)
  CHECK(std::abs(without - slip) < S(0.02));                     // open loop: the slip stays
  CHECK(std::abs(heading_after_slip<S>(true, S(0))) < S(0.01));  // no slip: nothing to correct
}

TEMPLATE_TEST_CASE("walker sagittal correction: the feet make the commanded forward speed", "[gait]", float,
                   double) {
  using S = TestType;
  for (const S vx : {S(0.1), S(-0.1)}) {
    const S plain = stride_tracking_with_lagging_servos<S>(0, S(0), vx);
    const S corrected = stride_tracking_with_lagging_servos<S>(0, S(0.1), vx);
    CAPTURE(vx, plain, corrected);
    CHECK(std::abs(plain - S(1)) > S(0.03));  // the lag makes the steps miss the command
    CHECK(std::abs(corrected - S(1)) < std::abs(plain - S(1)));
    CHECK(std::abs(corrected - S(1)) < S(0.02));
  }
}

namespace {

/// Stands for 3 s on servos of stiffness 20 N m/rad that sag under their static load (both soles
/// flat, the weight shared equally, as the walker assumes while standing); returns how far the
/// measured soles are from level and the CoM height above them is from the planned one [m].
struct SaggedStance {
  double sole_tilt = 0;         ///< angle between the soles' z axes and the torso's planned vertical [rad]
  double com_height_error = 0;  ///< measured minus planned CoM height above the soles [m]
};

SaggedStance stand_on_sagging_servos(bool feedforward) {
  const BodyModel<double> body = darwin_body();
  WalkerParamsd params = darwin_params();
  params.gravity_feedforward = feedforward;
  params.gravity.stiffness = 20;
  Walkerd walker(body, params);
  WalkerInput<double> in;
  WalkerOutput<double> out;
  for (int k = 0; k < 300; ++k) {
    out = walker.update(in);
    in.joint_position = capstep_test::sagged_pose(body, out.joint_target, body.frames[1].sole,
                                                  body.frames[0].sole, 0.5, 20.0, 60);
  }
  REQUIRE(out.status == Status::ok);
  kinematics::FramePoses<double, walker_frames> poses;
  REQUIRE(kinematics::forward_kinematics(body.tree, in.joint_position, poses) == Status::ok);
  const auto& right = poses.root_from_frame[body.frames[1].sole];
  SaggedStance s;
  // The planned torso is upright (torso_pitch 0): the soles' z axes should be the torso's z.
  s.sole_tilt = std::acos(std::min(1.0, right.rotation.col(2).z()));
  const Eigen::Vector3d com =
      kinematics::center_of_mass(body.tree, poses, body.frames[1].sole).com_in_reference;
  s.com_height_error = com.z() - params.limits.com_height;
  return s;
}

}  // namespace

TEST_CASE("walker gravity feed-forward: standing on sagging servos it holds the planned pose", "[gait]") {
  const SaggedStance with = stand_on_sagging_servos(true);
  const SaggedStance without = stand_on_sagging_servos(false);
  CAPTURE(with.sole_tilt, with.com_height_error, without.sole_tilt, without.com_height_error);
  CHECK(std::abs(with.com_height_error) < 1e-6);
  CHECK(with.sole_tilt < 1e-6);
  CHECK(std::abs(without.com_height_error) > 1e-3);  // the sag the feed-forward removes
}

TEST_CASE("walker: the command filter's speed bounds are capped by the gait's V^max", "[gait]") {
  const BodyModel<double> body = darwin_body();
  WalkerParams<double> params = darwin_params();
  params.limits.max_velocity_x = 0.25;
  params.limits.max_velocity_y = 0.04;
  params.command.max_forward = 0.4;   // above V_x^max: capped
  params.command.max_backward = 0.1;  // below: kept
  params.command.max_lateral = 0.1;   // above V_y^max: capped
  const Walkerd walker(body, params);
  CHECK(walker.command_limits().max_forward == 0.25);
  CHECK(walker.command_limits().max_backward == 0.1);
  CHECK(walker.command_limits().max_lateral == 0.04);
  CHECK(walker.command_limits().max_turn == params.command.max_turn);
  // The defaults of both structs agree.
  CHECK(CommandLimits<double>{}.max_forward == capture_step::Limits<double>{}.max_velocity_x);
  CHECK(CommandLimits<double>{}.max_lateral == capture_step::Limits<double>{}.max_velocity_y);
}
