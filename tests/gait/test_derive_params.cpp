// The walker's parameters derived from a robot description (capstep/gait/derive_params.hpp), on
// random kid-size descriptions: each derived value against an independent computation from the
// description (no leg IK or FK: the stance pose by the law of cosines, the masses summed by hand), the gait it gives standing and walking in
// place on a kinematic robot, rate invariance of the CoM measurement's time constant, bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "generators.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"

using namespace capstep;
using namespace capstep::gait;
#ifdef CAPSTEP_HAVE_RAPIDCHECK
using capstep_test::gen_real;
#endif  // CAPSTEP_HAVE_RAPIDCHECK

namespace {

/// A random kid-size robot: leg lengths, hip placement, sole, masses, servo stiffness and
/// mounting (signs, offsets) drawn independently; uniform(lo, hi) draws one number.
template <typename Uniform>
robot::RobotDescription<double> random_description(Uniform&& uniform) {
  robot::RobotDescription<double> d = darwin_op_description<double>();
  d.leg.thigh_length = uniform(0.07, 0.2);
  d.leg.shin_length = uniform(0.07, 0.2);
  d.leg.hip_in_root = {uniform(-0.01, 0.01), uniform(0.025, 0.07), uniform(-0.06, 0.0)};
  d.leg.sole_in_ankle = {uniform(-0.01, 0.015), uniform(0.0, 0.008), -uniform(0.02, 0.05)};
  d.foot_size = {uniform(0.08, 0.16), uniform(0.05, 0.1)};
  const double kp = uniform(5, 60);
  for (int i = 0; i < robot::leg_joint_count; ++i) {
    d.links[i].mass *= uniform(0.5, 2.0);
    d.links[i].com += Eigen::Vector3d(uniform(-0.01, 0.01), uniform(-0.01, 0.01), uniform(-0.02, 0.02));
    d.joints[i].axis_sign = uniform(0.0, 1.0) < 0.5 ? -1 : 1;
    d.joints[i].zero_offset = uniform(-0.3, 0.3);
    d.joints[i].lower = -4;
    d.joints[i].upper = 4;
    d.joints[i].stiffness = kp;
  }
  d.torso.mass = uniform(0.8, 3.0);
  d.torso.com = {uniform(-0.02, 0.02), 0, uniform(0.03, 0.15)};
  return d;
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
robot::RobotDescription<double> random_description() {
  return random_description([](double lo, double hi) { return *gen_real<double>(lo, hi); });
}

/// D1's CoM height by hand, without leg IK or FK: in each leg's sagittal plane the ankle lies
/// D = 0.9 l straight below the hip; the law of cosines gives the thigh's forward tilt a and the
/// shin's backward tilt b (knee ahead of the hip-ankle line, canonical q_knee = a + b > 0); the
/// hip links keep their zero-pose centres, the thigh turns by R_y(-a), the shin by R_y(b), the
/// foot links stay level. z of R_y(phi) v is -sin(phi) v_x + cos(phi) v_z.
double stance_com_height(const robot::RobotDescription<double>& d) {
  const double t = d.leg.thigh_length, s = d.leg.shin_length, D = 0.9 * (t + s);
  const double a = std::acos((t * t + D * D - s * s) / (2 * t * D));
  const double b = std::acos((s * s + D * D - t * t) / (2 * s * D));
  const double hip_z = d.leg.hip_in_root.z(), knee_z = hip_z - t * std::cos(a), ankle_z = hip_z - D;
  auto turned_z = [](double phi, const Eigen::Vector3d& v) {
    return -std::sin(phi) * v.x() + std::cos(phi) * v.z();
  };
  double mass = d.torso.mass, moment_z = d.torso.mass * d.torso.com.z();
  for (int i = 0; i < robot::leg_joint_count; ++i) {
    const Eigen::Vector3d& c = d.links[i].com;
    double z = 0;
    switch (i % 6) {
      case leg::hip_yaw:
      case leg::hip_roll: z = hip_z + c.z(); break;
      case leg::hip_pitch: z = hip_z + turned_z(-a, c); break;
      case leg::knee: z = knee_z + turned_z(b, c); break;
      default: z = ankle_z + c.z(); break;  // ankle pitch and roll: the foot, level
    }
    mass += d.links[i].mass;
    moment_z += d.links[i].mass * z;
  }
  return moment_z / mass - (ankle_z + d.leg.sole_in_ankle.z());
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

}  // namespace

TEST_CASE("derive_walker_params: the derived gait stands and walks in place on random robots", "[gait]") {
  // 12 seeded robots (a walker run costs too much for a RapidCheck property's hundreds of cases).
  for (unsigned seed = 1; seed <= 12; ++seed) {
    std::mt19937 rng(seed);
    const robot::RobotDescription<double> d = random_description(
        [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); });
    CAPTURE(seed, d.leg.thigh_length, d.leg.shin_length, d.leg.hip_in_root.transpose(), d.torso.mass);
    REQUIRE(d.validate() == Status::ok);
    const DerivedWalkerParams<double> derived = derive_walker_params(d);
    REQUIRE(derived.status == Status::ok);
    const BodyModel<double> body = make_body_model(d);
    Walkerd walker(body, derived.params);
    WalkerInput<double> in;
    WalkerOutput<double> out;
    for (int k = 0; k < 30; ++k) {  // standing (kinematic robot: perfect servos)
      out = walker.update(in);
      in.joint_position = out.joint_target;
    }
    CHECK(out.status == Status::ok);
    CHECK(out.state == WalkerState::standing);
    in.walk_in_place = true;
    int exchanges = 0;
    Status worst = Status::ok;
    bool finite = true;
    for (int k = 0; k < 300; ++k) {  // 3 s in place
      out = walker.update(in);
      in.joint_position = out.joint_target;
      finite = finite && out.joint_target.allFinite();
      if (out.status != Status::ok) worst = out.status;
      exchanges += out.exchanged ? 1 : 0;
    }
    CHECK(finite);
    CHECK(worst == Status::ok);
    CHECK(exchanges >= 4);
  }
}

TEST_CASE(
    "derive_walker_params: the rate-dependent values, the CoM measurement's time constant (D11) and "
    "the stale-reading bound (D17)",
    "[gait]") {
  const robot::RobotDescription<double> d = darwin_op_description<double>();
  for (const double rate : {20.0, 50.0, 60.0, 100.0, 200.0, 333.0, 1000.0}) {
    RobotSetup<double> setup;
    setup.control_rate = rate;
    const DerivedWalkerParams<double> derived = derive_walker_params(d, setup);
    REQUIRE(derived.status == Status::ok);
    CAPTURE(rate, derived.params.measurement_weight, derived.params.max_stale_time);
    // D11: the fraction of an initial error left after one second of updates is rate-free.
    const double left_after_1s = std::pow(1.0 - derived.params.measurement_weight, rate);
    CHECK(left_after_1s == Approx(std::pow(0.93, 100.0)).epsilon(1e-9));
    // D17: readings held 50 ms, and never for fewer than 3 cycles.
    CHECK(derived.params.max_stale_time >= 0.05);
    CHECK(derived.params.max_stale_time * rate >= 3 - 1e-12);
    CHECK(derived.params.max_stale_time == Approx(rate < 60 ? 3 / rate : 0.05));
  }
}

TEST_CASE(
    "derive_walker_params: the swing leg's speed limit is the slowest servo's (D18), the step is "
    "measured a servo lag after the exchange (D19)",
    "[gait]") {
  robot::RobotDescription<double> d = darwin_op_description<double>();
  std::mt19937 rng(18);
  for (int n = 0; n < 200; ++n) {
    double slowest = std::numeric_limits<double>::infinity();
    for (robot::ServoJoint<double>& servo : d.joints) {
      servo.max_speed = std::uniform_real_distribution<double>(1.0, 20.0)(rng);
      slowest = std::min(slowest, servo.max_speed);
    }
    const DerivedWalkerParams<double> derived = derive_walker_params(d);
    REQUIRE(derived.status == Status::ok);
    CAPTURE(n, slowest);
    CHECK(derived.params.max_joint_speed == slowest);
    CHECK(derived.params.step_measure_delay == 0.02);
  }
  // One servo's speed not known (0): no limit, rather than a guess.
  d.joints[7].max_speed = 0;
  CHECK(derive_walker_params(d).params.max_joint_speed == 0);
  // A negative or non-finite speed is a bad description.
  for (const double bad :
       {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    d.joints[7].max_speed = bad;
    CAPTURE(bad);
    CHECK_FALSE(d.joints[7].valid());
    CHECK(derive_walker_params(d).status == Status::invalid_parameter);
  }
}

TEST_CASE("derive_walker_params: the command filter speeds up at 0.1 m/s^2 (D20), stops at 0.5 (D24)",
          "[gait]") {
  const DerivedWalkerParams<double> derived = derive_walker_params(darwin_op_description<double>());
  REQUIRE(derived.status == Status::ok);
  CHECK(derived.params.command.accel_x == 0.1);
  const Walkerd walker(darwin_op_body<double>(), derived.params);
  CHECK(walker.command_limits().accel_x == 0.1);
  // The filter then takes V_x^max / 0.1 m/s^2 to reach V_x^max from standing.
  CommandFilter<double> filter;
  filter.limits = walker.command_limits();
  VelocityCommand<double> fastest;
  fastest.vx = filter.limits.max_forward;
  int cycles = 0;
  while (filter.current.vx < fastest.vx && cycles < 1000) {
    (void)filter.update(fastest, 0.01);
    ++cycles;
  }
  CHECK(cycles == Approx(filter.limits.max_forward / 0.1 / 0.01).margin(1));
  // D24: it stops at 0.5 m/s^2.
  CHECK(walker.command_limits().brake_x == 0.5);
  cycles = 0;
  while (filter.current.vx > 0 && cycles < 1000) {
    (void)filter.update(VelocityCommand<double>{}, 0.01);
    ++cycles;
  }
  CHECK(cycles == Approx(filter.limits.max_forward / 0.5 / 0.01).margin(1));
}

TEST_CASE("derive_walker_params: V_x^max from the leg and the servos (D21), V_y^max from 1.4 delta (D22)",
          "[gait]") {
  std::mt19937 rng(21);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  int servo_bound = 0, step_bound = 0;
  for (int n = 0; n < 2000; ++n) {
    robot::RobotDescription<double> d = random_description(uniform);
    const double speed = uniform(0.0, 1.0) < 0.2 ? 0.0 : uniform(2.0, 15.0);  // 0: not known
    for (robot::ServoJoint<double>& servo : d.joints) servo.max_speed = speed * uniform(1.0, 1.5);
    if (speed > 0) d.joints[n % robot::leg_joint_count].max_speed = speed;  // the slowest
    REQUIRE(d.validate() == Status::ok);
    const DerivedWalkerParams<double> derived = derive_walker_params(d);
    CAPTURE(n, speed, d.leg.thigh_length, d.leg.shin_length, d.leg.hip_in_root.y(), d.foot_size.x());
    REQUIRE(derived.status == Status::ok);
    const WalkerParamsd& p = derived.params;
    // tau by hand: apex alpha to delta, acosh(delta / alpha) / C (thesis 3.8).
    const double C = std::sqrt(p.limits.gravity / p.limits.com_height);
    const double tau = std::acosh(p.limits.lateral_offset / p.limits.apex_offset) / C;
    const double l = d.leg.thigh_length + d.leg.shin_length;
    const double by_step = 0.33 * l / (2 * tau);
    const double by_servo = speed > 0 ? 0.65 * speed * 0.9 * l * (p.motion.swing_end - p.motion.swing_begin)
                                      : std::numeric_limits<double>::infinity();
    const double vx = p.limits.max_velocity_x;
    CAPTURE(vx, by_step, by_servo);
    CHECK(vx == Approx(std::min(by_step, by_servo)).epsilon(1e-12));
    CHECK(2 * tau * vx <= 0.33 * l * (1 + 1e-12));  // the nominal step, a third of the leg
    (by_servo < by_step ? servo_bound : step_bound) += 1;
    // The gait's own fixed point (capture_step::make_params) puts V_y^max's exchange at 1.4 delta.
    const capture_step::Paramsd gait = capture_step::make_params(p.limits);
    REQUIRE(gait.status == Status::ok);
    CHECK(gait.omega == Approx(1.4 * p.limits.lateral_offset).epsilon(1e-9));
    CHECK(p.command.max_forward == vx);  // D6
    CHECK(p.command.max_lateral == p.limits.max_velocity_y);
    // Faster servos never lower V_x^max.
    for (robot::ServoJoint<double>& servo : d.joints) servo.max_speed *= 2;
    CHECK(derive_walker_params(d).params.limits.max_velocity_x >= vx);
  }
  CHECK(servo_bound > 100);  // both bounds were exercised
  CHECK(step_bound > 100);
}

TEST_CASE("derive_walker_params: the ankle check compares the ankle servos with the body's toppling (D23)",
          "[gait]") {
  std::mt19937 rng(23);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  int below_one = 0;
  for (int n = 0; n < 500; ++n) {
    robot::RobotDescription<double> d = random_description(uniform);
    d.joints[4].stiffness = uniform(1.0, 12.0);
    d.joints[10].stiffness = uniform(1.0, 12.0);
    REQUIRE(d.validate() == Status::ok);
    const DerivedWalkerParams<double> derived = derive_walker_params(d);
    REQUIRE(derived.status == Status::ok);
    // By hand: the CoM's height above the ankle axes is D1's above the soles less the sole's depth
    // below the ankle; M the whole body.
    double mass = d.torso.mass;
    for (const robot::LinkMass<double>& link : d.links) mass += link.mass;
    const double h_a = derived.params.limits.com_height + d.leg.sole_in_ankle.z();
    const double g = derived.params.limits.gravity;
    const double expected = (d.joints[4].stiffness + d.joints[10].stiffness) / (mass * g * h_a);
    CAPTURE(n, d.joints[4].stiffness, d.joints[10].stiffness, mass, h_a, derived.ankle_stiffness_margin);
    CHECK(derived.ankle_stiffness_margin == Approx(expected).epsilon(1e-9));
    below_one += derived.ankle_stiffness_margin < 1 ? 1 : 0;
    // Twice as stiff, twice the margin; an unknown kp, no check.
    robot::RobotDescription<double> stiffer = d;
    stiffer.joints[4].stiffness *= 2;
    stiffer.joints[10].stiffness *= 2;
    CHECK(derive_walker_params(stiffer).ankle_stiffness_margin ==
          Approx(2 * derived.ankle_stiffness_margin).epsilon(1e-12));
    d.joints[10].stiffness = 0;
    CHECK(derive_walker_params(d).ankle_stiffness_margin == 0);
  }
  CHECK(below_one > 10);  // both sides of 1 were drawn
  CHECK(below_one < 490);
  // The DARwIn-OP-class robot stands on its servos with a wide margin.
  CHECK(derive_walker_params(darwin_op_description<double>()).ankle_stiffness_margin > 3);
}

TEST_CASE("derive_walker_params: bad descriptions and setups are refused with finite defaults", "[gait]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  robot::RobotDescription<double> d = darwin_op_description<double>();
  REQUIRE(derive_walker_params(d).status == Status::ok);
  RobotSetup<double> setup;
  for (const double rate : {0.0, -100.0, nan, std::numeric_limits<double>::infinity()}) {
    setup.control_rate = rate;
    const DerivedWalkerParams<double> derived = derive_walker_params(d, setup);
    CAPTURE(rate);
    CHECK(derived.status == Status::invalid_parameter);
    CHECK(std::isfinite(derived.params.limits.com_height));
  }
  d.links[3].mass = nan;
  CHECK(derive_walker_params(d).status == Status::invalid_parameter);
  d = darwin_op_description<double>();
  d.leg.thigh_length = 0;
  CHECK(derive_walker_params(d).status == Status::invalid_parameter);
  d = darwin_op_description<double>();
  d.leg.hip_in_root.y() = 0;  // feet under the torso's centre: no lateral offset, no gait
  d.leg.sole_in_ankle.y() = 0;
  CHECK(derive_walker_params(d).status == Status::invalid_parameter);
}

TEST_CASE("derive_walker_params: float and double agree, and the derivation allocates nothing", "[gait]") {
  const robot::RobotDescription<double> dd = darwin_op_description<double>();
  const robot::RobotDescription<float> df = darwin_op_description<float>();
  DerivedWalkerParams<double> pd;
  const std::size_t allocations = capstep_test::count_allocations([&] { pd = derive_walker_params(dd); });
  CHECK(allocations == 0);
  const DerivedWalkerParams<float> pf = derive_walker_params(df);
  REQUIRE(pd.status == Status::ok);
  REQUIRE(pf.status == Status::ok);
  CHECK(double(pf.params.limits.com_height) == Approx(pd.params.limits.com_height).epsilon(1e-6));
  CHECK(double(pf.params.limits.zmp_x_max) == Approx(pd.params.limits.zmp_x_max).epsilon(1e-6));
  CHECK(double(pf.params.measurement_weight) == Approx(pd.params.measurement_weight).epsilon(1e-5));
  // The DARwIn-OP-class sole, 0.104 x 0.066 m: the ZMP limits of the gait that walks it (D4).
  CHECK(pd.params.limits.zmp_x_max == Approx(0.03).epsilon(1e-12));
  CHECK(pd.params.limits.zmp_y_max == Approx(0.015).epsilon(1e-12));
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEST_CASE("derive_walker_params: each value from the description (D1-D8, D11), on random robots", "[gait]") {
  rc::prop("derived limits agree with an independent computation and give a feasible gait", [] {
    const robot::RobotDescription<double> d = random_description();
    RC_PRE(d.validate() == Status::ok);
    const DerivedWalkerParams<double> derived = derive_walker_params(d);
    RC_ASSERT(derived.status == Status::ok);
    const WalkerParamsd& p = derived.params;
    const double l = d.leg.thigh_length + d.leg.shin_length;
    RC_ASSERT(std::abs(p.limits.com_height - stance_com_height(d)) < 1e-12);
    const double delta = std::abs(d.leg.hip_in_root.y() + d.leg.sole_in_ankle.y());
    RC_ASSERT(std::abs(p.limits.lateral_offset - delta) < 1e-15);
    RC_ASSERT(p.limits.apex_offset < p.limits.lateral_offset);
    RC_ASSERT(p.limits.zmp_x_max > 0.0);
    RC_ASSERT(p.limits.zmp_x_max < 0.5 * d.foot_size.x());  // the CoP stays inside the sole
    RC_ASSERT(p.limits.zmp_y_max < 0.5 * d.foot_size.y());
    RC_ASSERT(p.limits.step_x_max < l);
    RC_ASSERT(p.command.max_lateral == p.limits.max_velocity_y);  // one bound per component (D6)
    RC_ASSERT(p.command.max_forward == p.limits.max_velocity_x);
    RC_ASSERT(p.gravity_feedforward);  // kp is known
    RC_ASSERT(std::abs(p.gravity.stiffness - d.joints[0].stiffness) < 1e-12 * d.joints[0].stiffness);
    RC_ASSERT(capture_step::make_params(p.limits).status == Status::ok);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
