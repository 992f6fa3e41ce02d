// The walker's stages alone: the CoM estimate (com_estimator.hpp), the joint readings
// (joint_readings.hpp), the leg IK stage (leg_solver.hpp), the stride feedbacks
// (stride_feedback.hpp) and the swing leg's speed limit (joint_speed_limit.hpp). Seeded random
// cases; a failing case prints its input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "axis_legs.hpp"

#include "capstep/gait/com_estimator.hpp"
#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/joint_readings.hpp"
#include "capstep/gait/joint_speed_limit.hpp"
#include "capstep/gait/leg_solver.hpp"
#include "capstep/gait/stride_feedback.hpp"
#include "capstep/kinematics/forward.hpp"

using namespace capstep;
using namespace capstep::gait;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

namespace {

constexpr double pi = 3.14159265358979323846;

double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Both soles flat and parallel to the torso at these positions in the torso frame (leg::leg_ik).
JointVector<double> soles_at(const BodyModel<double>& body, const V3& left, const V3& right) {
  JointVector<double> q;
  const V3 at[2] = {left, right};
  for (int side = 0; side < 2; ++side) {
    const leg::LegIkResult<double> ik = leg::leg_ik(body.leg, side == 0 ? leg::Side::left : leg::Side::right,
                                                    kinematics::translation<double>(at[side]));
    REQUIRE(ik.status == Status::ok);
    q.segment<6>(6 * side) = ik.q;
  }
  return q;
}

/// The whole-body CoM in the torso frame, summed link by link from the tree's masses and the FK
/// poses (the test's own weighted mean, not kinematics::center_of_mass).
V3 com_by_links(const BodyModel<double>& body, const JointVector<double>& q) {
  kinematics::FramePoses<double, walker_frames> poses;
  REQUIRE(kinematics::forward_kinematics(body.tree, q, poses) == Status::ok);
  V3 sum = V3::Zero();
  double mass = 0;
  for (int f = 0; f < body.tree.frame_count(); ++f) {
    const kinematics::TreeFrame<double>& frame = body.tree.frame(f);
    const kinematics::Transform<double>& pose = poses.root_from_frame[f];
    sum += frame.mass * (pose.rotation * frame.com_in_frame + pose.translation);
    mass += frame.mass;
  }
  return sum / mass;
}

}  // namespace

TEST_CASE("estimate_com: the CoM over the support sole in its level frame, for any IMU yaw, roll and pitch",
          "[gait][stages]") {
  const BodyModel<double> body = darwin_op_body<double>();
  REQUIRE(body.status == Status::ok);
  std::mt19937 rng(20261217);
  for (int n = 0; n < 2000; ++n) {
    // Soles flat under the hips, lowered and moved a little; the torso tilted and turned by the IMU.
    const V3 left = body.leg.hip_for(leg::Side::left) + body.leg.sole_for(leg::Side::left) +
                    V3(uniform(rng, -0.04, 0.04), uniform(rng, -0.01, 0.02), -uniform(rng, 0.15, 0.18));
    const V3 right = body.leg.hip_for(leg::Side::right) + body.leg.sole_for(leg::Side::right) +
                     V3(uniform(rng, -0.04, 0.04), uniform(rng, -0.02, 0.01), -uniform(rng, 0.15, 0.18));
    const double roll = uniform(rng, -0.5, 0.5), pitch = uniform(rng, -0.5, 0.5),
                 yaw = uniform(rng, -3.1, 3.1);
    const Side support = side_from_index(n % 2);
    INFO("case " << n << ": left sole " << left.transpose() << ", right sole " << right.transpose()
                 << ", rpy " << roll << " " << pitch << " " << yaw << ", support " << index(support));
    const JointVector<double> q = soles_at(body, left, right);
    const M3 world_from_torso = kinematics::rotation_rpy(roll, pitch, yaw);
    ComEstimate<double> e;
    CHECK(capstep_test::count_allocations([&] { e = estimate_com(body, q, world_from_torso, support); }) ==
          0);
    REQUIRE(e.status == Status::ok);
    // The soles are parallel to the torso: each sole's heading is the IMU's yaw, and the torso's
    // tilt in that heading's level frame is the IMU's roll and pitch.
    for (const double heading : e.sole_heading) CHECK(std::abs(heading - yaw) < 1e-9);
    CHECK(std::abs(e.torso_tilt.x() - roll) < 1e-9);
    CHECK(std::abs(e.torso_tilt.y() - pitch) < 1e-9);
    // The CoM: the world offset from each sole with the yaw taken out.
    const V3 sole = support == Side::left ? left : right, other = support == Side::left ? right : left;
    const V3 expected = kinematics::rotation_z(-yaw) * (world_from_torso * (com_by_links(body, q) - sole));
    CHECK((e.com_in_support - expected.head<2>()).norm() < 1e-9);
    const V3 expected_other =
        kinematics::rotation_z(-yaw) * (world_from_torso * (com_by_links(body, q) - other));
    CHECK((e.com_in_other - expected_other.head<2>()).norm() < 1e-9);
    // Each sole from the other, both parallel to the torso.
    CHECK((e.support_sole_in_other - (sole - other).head<2>()).norm() < 1e-9);
    CHECK((e.other_sole_in_support - (other - sole).head<2>()).norm() < 1e-9);
  }
}

TEST_CASE(
    "estimate_com_at_support + add_other_sole: estimate_com bit for bit, the other sole's fields NaN before",
    "[gait][stages]") {
  const BodyModel<double> body = darwin_op_body<double>();
  std::mt19937 rng(20261222);
  for (int n = 0; n < 200; ++n) {
    JointVector<double> q;
    for (int k = 0; k < walker_joints; ++k) q[k] = uniform(rng, -0.6, 0.6);
    const M3 world_from_torso =
        kinematics::rotation_rpy(uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3), uniform(rng, -3.1, 3.1));
    const Side support = side_from_index(n % 2);
    MeasuredPass<double> pass_full, pass;
    const ComEstimate<double> full = estimate_com(body, q, world_from_torso, support, pass_full);
    ComEstimate<double> e = estimate_com_at_support(body, q, world_from_torso, support, pass);
    INFO("case " << n);
    REQUIRE(e.status == Status::ok);
    CHECK(std::isnan(e.com_in_other.x()));
    CHECK(std::isnan(e.other_sole_in_support.x()));
    CHECK(e.com_in_support == full.com_in_support);
    CHECK(e.support_sole_in_other == full.support_sole_in_other);
    add_other_sole(body, pass, world_from_torso, support, e);
    CHECK(e.com_in_other == full.com_in_other);
    CHECK(e.other_sole_in_support == full.other_sole_in_support);
    CHECK(e.sole_heading[0] == full.sole_heading[0]);
    CHECK(e.sole_heading[1] == full.sole_heading[1]);
    CHECK(e.torso_tilt == full.torso_tilt);
  }
}

TEST_CASE("estimate_com: invalid joints or IMU give invalid_input and NaN, no crash", "[gait][stages]") {
  const BodyModel<double> body = darwin_op_body<double>();
  const JointVector<double> q = JointVector<double>::Zero();
  const M3 upright = M3::Identity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  JointVector<double> bad_q = q;
  bad_q[3] = nan;
  M3 bad_imu = M3::Identity();
  bad_imu(1, 2) = std::numeric_limits<double>::infinity();
  const ComEstimate<double> cases[] = {estimate_com(body, bad_q, upright, Side::left),
                                       estimate_com(body, q, bad_imu, Side::right)};
  for (const ComEstimate<double>& e : cases) {
    CHECK(e.status == Status::invalid_input);
    CHECK(std::isnan(e.com_in_support.x()));
    CHECK(std::isnan(e.com_in_other.x()));
    CHECK(e.torso_tilt.allFinite());
  }
  CHECK(estimate_com(body, q, upright, Side::right).status == Status::ok);
}

TEMPLATE_TEST_CASE(
    "JointReadings: a missing reading is held for the bound, then faulted, and a fresh one resets it",
    "[gait][stages]", float, double) {
  using S = TestType;
  const JointVector<S> initial = JointVector<S>::Constant(S(0.25));
  JointReadings<S> r(initial);
  const S dt = S(0.01), bound = S(0.05);  // five cycles
  const S nan = std::numeric_limits<S>::quiet_NaN();
  JointVector<S> q = JointVector<S>::LinSpaced(S(-1), S(1));
  // Joint 2 never answers (its bit clear, its slot garbage): the initial angle stands in.
  // Joint 7 answers with NaN from the second cycle on: its first reading stands in.
  for (int k = 1; k <= 7; ++k) {
    CAPTURE(k);
    JointVector<S> measured = q;
    measured[2] = S(1e6);
    if (k >= 2) measured[7] = nan;
    const JointReadingsUpdate u = r.update(measured, all_joints_valid & ~(1u << 2), dt, bound);
    const std::uint32_t stale = (1u << 2) | (k >= 2 ? 1u << 7 : 0u);
    CHECK(u.stale == stale);
    const std::uint32_t faulted = (k >= 6 ? 1u << 2 : 0u) | (k >= 7 ? 1u << 7 : 0u);
    CHECK(u.faulted == faulted);
    CHECK(r.readings()[2] == initial[2]);
    CHECK(r.readings()[7] == q[7]);
    CHECK(r.readings()[0] == q[0]);
  }
  // A fresh reading clears both at once.
  const JointReadingsUpdate back = r.update(q, all_joints_valid, dt, bound);
  CHECK(back.stale == 0u);
  CHECK(back.faulted == 0u);
  CHECK(r.readings() == q);
  // No bound (NaN) holds nothing: faulted on the first miss. A zero or NaN dt does not age a hold.
  CHECK(r.update(q, all_joints_valid & ~1u, dt, nan).faulted == 1u);
  JointReadings<S> aging(initial);
  for (int k = 0; k < 100; ++k) CHECK(aging.update(q, 0u, k % 2 == 0 ? S(0) : nan, bound).faulted == 0u);
}

TEMPLATE_TEST_CASE("JointReadings: update allocates nothing, fresh, held or faulted", "[gait][stages][alloc]",
                   float, double) {
  using S = TestType;
  JointReadings<S> r(JointVector<S>::Zero());
  const JointVector<S> q = JointVector<S>::LinSpaced(S(-1), S(1));
  JointVector<S> garbled = q;
  garbled[3] = std::numeric_limits<S>::quiet_NaN();
  // Joint 3 reads NaN two cycles in three (held, never beyond the bound); joint 5 never answers
  // (faulted from the sixth cycle).
  std::uint32_t stale = 0, faulted = 0;
  const std::size_t allocations = capstep_test::count_allocations([&] {
    for (int k = 0; k < 30; ++k) {
      const JointReadingsUpdate u =
          r.update(k % 3 == 2 ? q : garbled, all_joints_valid & ~(1u << 5), S(0.01), S(0.05));
      stale |= u.stale;
      faulted |= u.faulted;
    }
  });
  CHECK(allocations == 0);
  // The block took every path of update: fresh, held and faulted readings.
  CHECK(stale == ((1u << 3) | (1u << 5)));
  CHECK(faulted == (1u << 5));
  CHECK(r.readings()[3] == q[3]);
}

TEST_CASE("LegSolver: the closed form and the numeric IK both put the soles at reachable poses",
          "[gait][stages]") {
  // The DARwIn-OP-class body in closed form, and the same legs from axis lines (axis_legs.hpp).
  const BodyModel<double> closed = make_body_model(darwin_op_description<double>());
  const robot::RobotDescription<double> d = capstep_test::darwin_with_axis_legs();
  const BodyModel<double> numeric = make_body_model(d);
  REQUIRE(closed.status == Status::ok);
  REQUIRE(numeric.status == Status::ok);
  REQUIRE(closed.closed_form_legs);
  REQUIRE_FALSE(numeric.closed_form_legs);

  std::mt19937 rng(17);
  for (const BodyModel<double>* body : {&closed, &numeric}) {
    LegSolver<double> solver;
    for (int n = 0; n < 300; ++n) {
      // Targets: FK of random angles in a walking range; warm start: those angles +- 0.05 rad.
      JointVector<double> q_true;
      for (int side = 0; side < 2; ++side) {
        const double knee = uniform(rng, 0.3, 1.6);
        q_true.segment<6>(6 * side) << uniform(rng, -0.3, 0.3), uniform(rng, -0.2, 0.2),
            -knee / 2 + uniform(rng, -0.3, 0.3), knee, -knee / 2 + uniform(rng, -0.3, 0.3),
            uniform(rng, -0.2, 0.2);
      }
      kinematics::FramePoses<double, walker_frames> poses;
      REQUIRE(kinematics::forward_kinematics(body->tree, q_true, poses) == Status::ok);
      const kinematics::Transform<double> targets[2] = {poses.root_from_frame[body->frames[0].sole],
                                                        poses.root_from_frame[body->frames[1].sole]};
      JointVector<double> q = q_true;
      for (int i = 0; i < walker_joints; ++i) q[i] += uniform(rng, -0.05, 0.05);
      INFO((body->closed_form_legs ? "closed form" : "numeric")
           << " case " << n << ": q " << q_true.transpose());
      Status status = Status::invalid_input;
      CHECK(capstep_test::count_allocations([&] { status = solver.solve(*body, targets, q); }) == 0);
      REQUIRE(status == Status::ok);
      REQUIRE(kinematics::forward_kinematics(body->tree, q, poses) == Status::ok);
      for (int side = 0; side < 2; ++side) {
        const kinematics::Transform<double>& reached = poses.root_from_frame[body->frames[side].sole];
        // `ok` means within the numeric IK's tolerances (ik::SolveOptions: 1e-6 m, 1e-5 rad); the
        // closed form is exact to rounding.
        const double position_bound = body->closed_form_legs ? 1e-9 : 1e-6;
        const double orientation_bound = body->closed_form_legs ? 1e-9 : 1e-5;
        CHECK((reached.translation - targets[side].translation).norm() < position_bound);
        CHECK(kinematics::rotation_log(Eigen::Matrix3d(reached.rotation.transpose() * targets[side].rotation))
                  .norm() < orientation_bound);
      }
    }
    // A non-finite pose: that leg keeps its angles, the other is solved, the status says so.
    JointVector<double> q = JointVector<double>::Zero();
    q[3] = q[9] = 0.5;
    const JointVector<double> before = q;
    kinematics::Transform<double> bad[2] = {
        kinematics::translation<double>(V3::Constant(std::nan(""))),
        kinematics::translation<double>(d.sole_in_torso[1] + V3(0, 0, 0.02))};
    CHECK(solver.solve(*body, bad, q) == Status::invalid_input);
    CHECK(q.head<6>() == before.head<6>());
    CHECK(q.allFinite());
  }
}

namespace {

/// One step of 0.5 s under `v` (50 cycles of 10 ms), then the exchange with the FK step `measured`.
void stride_step(StrideFeedback<double>& f, const WalkerParams<double>& p, const VelocityCommand<double>& v,
                 const V2& measured, bool valid = true) {
  for (int k = 0; k < 50; ++k) (void)f.advance(p, v, 0.01, 0.5, 0.5 - k * 0.01, 0.0);
  f.exchange(p, measured, valid);
}

}  // namespace

TEST_CASE("StrideFeedback: a stride's velocity error scales the command, and offsets it walking in place",
          "[gait][stages]") {
  WalkerParams<double> p;
  p.stride_feedback_gain = 0.1;
  p.stride_scale_limit = 0.3;
  p.stride_offset_limit = 0.25;
  p.limits.max_velocity_x = 0.3;   // scaled from 0.03 m/s on; the offset within 0.075 m/s
  p.limits.max_velocity_y = 0.05;  // scaled from 0.005 m/s on
  StrideFeedback<double> f;
  VelocityCommand<double> v;
  v.vx = 0.1;
  v.vy = 0.04;
  // V asks (0.05, 0.02) m per step; the feet make 0.02 forward and, over two steps whose foot
  // separations (+-0.07) cancel, 0.03 sideways: a stride 0.06 m/s short forward (60% of V_x),
  // 0.01 sideways (25% of V_y).
  const double lateral[2] = {0.07 + 0.015, -0.07 + 0.015};
  for (int n = 0; n < 20; ++n) {
    stride_step(f, p, v, V2(0.02, lateral[n % 2]));
    INFO("exchange " << n);  // the first closes no stride
    CHECK(f.scale().x() == Approx(std::min(0.1 * 0.6 * n, 0.3)).margin(1e-9));
    CHECK(f.scale().y() == Approx(std::min(0.1 * 0.25 * n, 0.3)).margin(1e-9));
  }
  CHECK(f.offset() == V2::Zero());
  CHECK(f.command(v).vx == Approx(0.1 * 1.3));
  CHECK(f.command(v).vy == Approx(0.04 * 1.3));
  // A step not measured changes nothing and closes no stride with the next.
  stride_step(f, p, v, V2(0.5, 0.5), false);
  stride_step(f, p, v, V2(0.5, 0.5));
  CHECK(f.scale().x() == Approx(0.3));
  // Walking in place, feet that creep forward 0.01 m a step are taken back by the offset, 0.1 x
  // 0.02 m/s per exchange down to -0.075 m/s; the scale learnt walking stays as it was. (The
  // unmeasured step first keeps the last fast step out of the first stride.)
  v.vx = 0;
  v.vy = 0;
  stride_step(f, p, v, V2::Zero(), false);
  for (int n = 0; n < 200; ++n) stride_step(f, p, v, V2(0.01, lateral[n % 2] - 0.015));
  CHECK(f.offset().x() == Approx(-0.075));
  CHECK(f.offset().y() == Approx(0).margin(1e-12));  // no sideways progress asked or made
  CHECK(f.scale().x() == Approx(0.3));
  CHECK(f.command(v).vx == Approx(-0.075));
  // Gain 0: off.
  p.stride_feedback_gain = 0;
  StrideFeedback<double> off;
  for (int n = 0; n < 10; ++n) stride_step(off, p, v, V2(0.02, lateral[n % 2]));
  CHECK(off.scale() == V2::Zero());
  CHECK(off.offset() == V2::Zero());
}

TEMPLATE_TEST_CASE(
    "StrideFeedback: advance, exchange and the delayed measure allocate nothing, scaling, "
    "offsetting and turning",
    "[gait][stages][alloc]", float, double) {
  using S = TestType;
  using Vec2 = typename StrideFeedback<S>::Vec2;
  WalkerParams<S> p;
  p.stride_feedback_gain = S(0.1);
  p.heading_feedback = true;
  // The walker's derived delay (D19): each step is closed by measure() two cycles after its exchange.
  p.step_measure_delay = S(0.02);
  StrideFeedback<S> f;
  VelocityCommand<S> fast, in_place;
  fast.vx = S(0.5) * p.limits.max_velocity_x;
  fast.vyaw = S(0.2);
  S turn_sum = S(0);
  const auto landed = [&](int n) {  // the step FK measures once step n's foot is down
    return Vec2(n < 20 ? S(0.25) * fast.vx : S(0.005), n % 2 == 0 ? S(0.07) : S(-0.07));
  };
  const std::size_t allocations = capstep_test::count_allocations([&] {
    // 40 steps of 50 cycles: 20 fast ones whose feet make half the command (scale), then 20 in
    // place whose feet creep forward 5 mm a step (offset); the support heading lags the target.
    for (int n = 0; n < 40; ++n) {
      const VelocityCommand<S>& v = n < 20 ? fast : in_place;
      for (int k = 0; k < 50; ++k) {
        if (n > 0) f.measure(p, landed(n - 1), true);
        turn_sum += f.advance(p, v, S(0.01), S(0.5), S(0.5) - S(0.01) * S(k), S(0.1) * S(n));
      }
      f.exchange(p, Vec2(S(0), S(0)), false);  // the foot still in the air: measured later
    }
  });
  CHECK(allocations == 0);
  // The block took the scale, the offset and the heading paths.
  CHECK(f.scale().x() > S(0));
  CHECK(f.offset().x() < S(0));
  CHECK(turn_sum != S(0));
  CHECK(std::isfinite(f.heading_target()));
}

TEST_CASE("StrideFeedback: the swing foot lands at the commanded heading with heading feedback",
          "[gait][stages]") {
  WalkerParams<double> p;
  p.max_turn_per_step = 0.3;
  VelocityCommand<double> v;
  v.vyaw = 0.4;
  StrideFeedback<double> open, closed;
  p.heading_feedback = false;
  // Without feedback: V_theta times the step time, whatever the feet did.
  CHECK(open.advance(p, v, 0.01, 0.5, 0.2, 1.0) == Approx(0.2));
  p.heading_feedback = true;
  closed.start(0.0);
  // The support foot turned only 0.05 of the commanded 0.1: the landing yaw makes up the rest and
  // adds V_theta over the remaining time.
  for (int k = 0; k < 25; ++k) (void)closed.advance(p, v, 0.01, 0.5, 0.3, 0.0);
  const double yaw = closed.advance(p, v, 0.01, 0.5, 0.2, 0.05);
  CHECK(closed.heading_target() == Approx(0.104));
  CHECK(yaw == Approx((0.104 - 0.05) + 0.4 * 0.2));
  // An unknown heading (NaN) falls back to the open loop; a large lag is capped, without wind-up.
  CHECK(closed.advance(p, v, 0.01, 0.5, 0.2, std::nan("")) == Approx(0.2));
  const double capped = closed.advance(p, v, 0.01, 0.5, 0.0, -2.0);
  CHECK(capped == Approx(0.3));
  CHECK(closed.heading_target() == Approx(-2.0 + 0.3));
}

TEST_CASE("StrideFeedback::wrap_angle: into -pi up to pi, a multiple of 2 pi away", "[gait][stages]") {
  std::mt19937 rng(3);
  for (int n = 0; n < 10000; ++n) {
    const double a = uniform(rng, -50, 50);
    const double w = StrideFeedback<double>::wrap_angle(a);
    INFO("a = " << a);
    CHECK(w >= -pi);
    CHECK(w < pi);
    const double turns = (a - w) / (2 * pi);
    CHECK(std::abs(turns - std::round(turns)) < 1e-9);
  }
}

TEST_CASE("StrideFeedback: with a measurement delay the step is measured once its foot is down",
          "[gait][stages]") {
  WalkerParams<double> p;
  p.stride_feedback_gain = 0.1;
  p.limits.max_velocity_x = 0.3;
  p.limits.max_velocity_y = 0.05;
  VelocityCommand<double> v;
  v.vx = 0.1;
  // Each step asks 0.05 m and the foot makes it, but at the exchange it is still 0.02 m short in
  // the air; 0.03 s later (three 10 ms cycles) it is down at 0.05.
  auto walk = [&](StrideFeedback<double>& f, double delay) {
    p.step_measure_delay = delay;
    for (int n = 0; n < 10; ++n) {
      for (int k = 0; k < 50; ++k) {
        const double since = k * 0.01;  // since the exchange; this cycle's FK step
        f.measure(p, V2(since < 0.03 ? 0.03 : 0.05, 0.0), true);
        (void)f.advance(p, v, 0.01, 0.5, 0.5 - since, 0.0);
      }
      f.exchange(p, V2(0.03, 0.0), true);
    }
  };
  StrideFeedback<double> at_exchange, delayed;
  walk(at_exchange, 0.0);
  walk(delayed, 0.03);
  CHECK(at_exchange.scale().x() > 0.2);  // the short reading makes the gait step long
  CHECK(delayed.scale().x() == Approx(0).margin(1e-12));
  // A step whose measurement has not come by the next exchange closes no stride.
  StrideFeedback<double> late;
  p.step_measure_delay = 1.0;
  for (int n = 0; n < 6; ++n) {
    for (int k = 0; k < 50; ++k) {
      late.measure(p, V2(0.0, 0.0), true);
      (void)late.advance(p, v, 0.01, 0.5, 0.5 - k * 0.01, 0.0);
    }
    late.exchange(p, V2(0.0, 0.0), true);
  }
  CHECK(late.scale() == V2::Zero());
  CHECK(late.offset() == V2::Zero());
}

TEST_CASE("JointSpeedLimit: the swing leg moves at most at max_speed, along its joints' straight line",
          "[gait][stages]") {
  std::mt19937 rng(19);
  for (int n = 0; n < 2000; ++n) {
    JointVector<double> start, target;
    for (int i = 0; i < walker_joints; ++i) {
      start[i] = uniform(rng, -1.5, 1.5);
      target[i] = uniform(rng, -1.5, 1.5);
    }
    const double max_speed = uniform(rng, 0.5, 20);
    const double dt = uniform(rng, 0.001, 0.02);
    const bool unlimited = n % 3 == 2;  // max_speed 0: no leg limited
    const Side swing = side_from_index(n % 2);
    CAPTURE(n, start.transpose(), target.transpose(), max_speed, dt, index(swing), unlimited);
    JointSpeedLimit<double> limit(start);
    JointVector<double> before = start;
    bool reached = false;
    for (int k = 0; k < 2000 && !reached; ++k) {
      const JointVector<double> sent = limit.update(target, unlimited ? 0.0 : max_speed, dt, swing);
      for (int leg = 0; leg < 2; ++leg) {
        const Eigen::Matrix<double, 6, 1> moved = (sent - before).segment<6>(6 * leg);
        const Eigen::Matrix<double, 6, 1> wanted = (target - before).segment<6>(6 * leg);
        if (unlimited || leg != index(swing)) {
          CHECK(sent.segment<6>(6 * leg) == target.segment<6>(6 * leg));  // the support leg: as given
          continue;
        }
        CHECK(moved.cwiseAbs().maxCoeff() <= max_speed * dt * (1 + 1e-12));
        // Along the line to the target: the step is a non-negative multiple of what is left.
        const double share = moved.dot(wanted) / wanted.squaredNorm();
        CHECK(share >= 0);
        CHECK(share <= 1 + 1e-12);
        CHECK((moved - share * wanted).cwiseAbs().maxCoeff() <= 1e-12);
      }
      reached = sent == target;
      before = sent;
    }
    // It gets there: exactly, in about the slowest joint's travel over max_speed.
    CHECK(reached);
  }
}

TEST_CASE("JointSpeedLimit: no limit passes the targets exactly, bad input moves nothing it should not",
          "[gait][stages]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const JointVector<double> start = JointVector<double>::Constant(0.2);
  const JointVector<double> target = JointVector<double>::LinSpaced(-1, 1);
  for (const double off : {0.0, -3.0, nan, std::numeric_limits<double>::infinity()}) {
    JointSpeedLimit<double> limit(start);
    CAPTURE(off);
    CHECK(limit.update(target, off, 0.01, Side::left) == target);
  }
  // dt 0 or NaN: the swing leg stays, the support leg takes its targets.
  for (const double dt : {0.0, nan}) {
    JointSpeedLimit<double> limit(start);
    const JointVector<double> sent = limit.update(target, 5.0, dt, Side::right);
    CHECK(sent.head<6>() == target.head<6>());
    CHECK(sent.tail<6>() == start.tail<6>());
  }
  // A NaN target keeps that joint and does not scale the others.
  JointSpeedLimit<double> limit(start);
  JointVector<double> garbled = start;
  garbled[2] = nan;
  garbled[3] = start[3] + 0.01;
  const JointVector<double> sent = limit.update(garbled, 5.0, 0.01, Side::left);
  CHECK(sent[2] == start[2]);
  CHECK(sent[3] == Approx(start[3] + 0.01));
  CHECK(sent.allFinite());
  // A non-finite start pose starts at 0 there, and the limit moves it from 0.
  JointVector<double> unknown = start;
  unknown[4] = nan;
  JointSpeedLimit<double> from_unknown(unknown);
  CHECK(from_unknown.targets()[4] == 0.0);
  const JointVector<double> next = from_unknown.update(start, 5.0, 0.01, Side::left);
  CHECK(next.allFinite());
  CHECK(next[4] == Approx(0.05).epsilon(1e-12));  // 5 rad/s over 0.01 s toward 0.2
}

TEMPLATE_TEST_CASE("JointSpeedLimit: update allocates nothing", "[gait][stages][alloc]", float, double) {
  using S = TestType;
  JointSpeedLimit<S> limit(JointVector<S>::Zero());
  const JointVector<S> far = JointVector<S>::Constant(S(2));
  S sum = S(0);
  const std::size_t allocations = capstep_test::count_allocations([&] {
    for (int k = 0; k < 50; ++k)
      sum += limit.update(k % 10 < 5 ? far : -far, S(5), S(0.01), side_from_index(k % 2)).sum();
  });
  CHECK(allocations == 0);
  CHECK(std::isfinite(sum));
  CHECK(limit.targets().cwiseAbs().maxCoeff() <= S(2));
}
