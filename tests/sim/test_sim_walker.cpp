// capstep's walker (include/capstep/gait/walker.hpp) driving the MuJoCo models: short versions of
// the runs (the long ones and the push sweep are in the closing note, from capstep_sim).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "alloc_counter.hpp"

#include "robot.hpp"
#include "simulation.hpp"
#include "walker_source.hpp"

using namespace capstep_sim;

namespace {

Robot load(const char* file, const std::array<std::string, kLegJoints>& names) {
  Robot robot;
  std::string error;
  const bool ok = robot.load(std::string(CAPSTEP_SIM_MODEL_DIR) + "/" + file, names, error);
  INFO(error);
  REQUIRE(ok);
  return robot;
}

Robot darwin() { return load("darwin_class.xml", default_leg_joint_names()); }

Robot other() {
  return load("other_humanoid.xml", {"LeftHipYaw", "LeftHipRoll", "LeftHipPitch", "LeftKnee",
                                     "LeftAnklePitch", "LeftAnkleRoll", "RightHipYaw", "RightHipRoll",
                                     "RightHipPitch", "RightKnee", "RightAnklePitch", "RightAnkleRoll"});
}

Robot maker() {
  return load("maker_convention.xml",
              {"l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ank_pitch", "l_ank_roll", "r_hip_yaw",
               "r_hip_roll", "r_hip_pitch", "r_knee", "r_ank_pitch", "r_ank_roll"});
}

/// One run of the walker from standing; metrics are means over the second half (simulation.hpp).
Metrics walk(Robot& robot, Command command, double duration, bool balance = true,
             std::vector<Push> pushes = {}) {
  WalkerSource source(robot, walker_params_for(robot, balance));
  SimConfig config;
  config.duration = duration;
  config.record = false;
  config.command = command;
  config.pushes = std::move(pushes);
  return run_simulation(robot, source, config).metrics;
}

/// |measured - commanded| within 15% of the command (the tracking requirement).
bool within_15_percent(double measured, double commanded) {
  return std::abs(measured - commanded) <= 0.15 * std::abs(commanded);
}

/// One of the runs: walks `command` for `duration` s from standing and checks no fall,
/// each commanded component within 15%, the others small: walking in place drifts back at about
/// 0.02 m/s (bound 0.04 m/s), and at 0.3 m/s the heading drifts by up to 0.04 rad/s (bound
/// 0.05 rad/s, an eighth of the turning command).
void check_walk(Robot& robot, Command command, double duration) {
  const Metrics m = walk(robot, command, duration);
  CAPTURE(command.vx, command.vy, command.vyaw, m.time_to_fall, m.mean_vx, m.mean_vy, m.mean_vyaw,
          m.foot_slip);
  CHECK_FALSE(m.fell);
  const double measured[3] = {m.mean_vx, m.mean_vy, m.mean_vyaw};
  const double commanded[3] = {command.vx, command.vy, command.vyaw};
  const double idle[3] = {0.04, 0.04, 0.05};
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    if (commanded[k] != 0) {
      CHECK(within_15_percent(measured[k], commanded[k]));
    } else {
      CHECK(std::abs(measured[k]) < idle[k]);
    }
  }
}

}  // namespace

TEST_CASE("walker: darwin_class walks in place for 10 s", "[sim]") {
  Robot robot = darwin();
  const Metrics m = walk(robot, {}, 10);
  CAPTURE(m.time_to_fall, m.footsteps, m.mean_vx, m.mean_vy, m.foot_slip);
  CHECK_FALSE(m.fell);
  CHECK(m.footsteps >= 30);
  CHECK(std::abs(m.mean_vx) < 0.03);
  CHECK(std::abs(m.mean_vy) < 0.03);
}

// The runs (the 30 s numbers are in the README). Means are over the second half of a
// run; the sideways walk and 0.3 m/s run the full 30 s (0.048 and 0.328 at 20 s).
TEST_CASE("walker: darwin_class walks forward at 0.2 m/s for 15 s within 15%", "[sim]") {
  Robot robot = darwin();
  check_walk(robot, {0.2, 0.0, 0.0}, 15);
}

TEST_CASE("walker: each model walks its derived V_x^max and V_y^max from standing within 15%", "[sim]") {
  // D21 and D22 (derive_params.hpp): the limits a user may command must walk. darwin_class's
  // V_x^max comes from its servos' speed (0.273), maker_convention's from its leg (0.369). With
  // the swing at its servos' speed (D18) a start straight to V_x^max at the filter's former
  // 0.4 m/s^2 fell at 1.6-1.9 s; at the derived 0.1 (D20) it walks.
  Robot robots[] = {darwin(), other(), maker()};
  for (Robot& robot : robots) {
    const capstep::capture_step::Limitsd limits = walker_params_for(robot, true).limits;
    check_walk(robot, {limits.max_velocity_x, 0.0, 0.0}, 25);
    check_walk(robot, {0.0, -limits.max_velocity_y, 0.0}, 25);
  }
}

TEST_CASE("walker: the walk table walks sideways at 0.05 m/s, or 0.03 where V_y^max is lower", "[sim]") {
  auto lateral = [](double vy_max) {
    const std::array<Command, 9> commands = walk_table_commands(vy_max);
    double vy = 0;
    int rows = 0;
    for (const Command& c : commands) {
      if (c.vy == 0) continue;
      CHECK(c.vx == 0);
      CHECK(c.vyaw == 0);
      CHECK(std::abs(c.vy) <= vy_max);  // never a command the walker clamps
      vy = std::max(vy, c.vy);
      ++rows;
      CHECK(std::count_if(commands.begin(), commands.end(),
                          [&](const Command& o) { return o.vy == -c.vy; }) == 1);
    }
    CHECK(rows == 2);
    return vy;
  };
  Robot robots[] = {darwin(), other(), maker()};
  for (Robot& robot : robots) {  // each repository model's derived V_y^max is above 0.05 (D22)
    const double vy_max = walker_params_for(robot, true).limits.max_velocity_y;
    CAPTURE(vy_max);
    CHECK(lateral(vy_max) == 0.05);
  }
  CHECK(lateral(0.05) == 0.05);
  CHECK(lateral(0.049) == 0.03);
  CHECK(lateral(0.03) == 0.03);
  CHECK(lateral(0.02) == 0.02);
}

TEST_CASE("walker: darwin_class speeds up from 0.2 m/s to its V_x^max while walking, within 15%", "[sim]") {
  Robot robot = darwin();
  const capstep::gait::WalkerParamsd params = walker_params_for(robot, true);
  const double vmax = params.limits.max_velocity_x;
  WalkerSource source(robot, params);
  SimConfig config;
  config.duration = 30;
  config.record = false;
  config.schedule = {{0.0, {0.2, 0.0, 0.0}}, {5.0, {vmax, 0.0, 0.0}}};
  const Metrics m = run_simulation(robot, source, config).metrics;
  CAPTURE(m.time_to_fall, vmax);
  CHECK_FALSE(m.fell);
  REQUIRE(m.segments.size() == 2);
  const SegmentMetrics& fast = m.segments[1];
  CAPTURE(fast.mean_vx, fast.mean_vy, fast.mean_vyaw);
  CHECK(within_15_percent(fast.mean_vx, vmax));
  CHECK(std::abs(fast.mean_vy) < 0.04);
  CHECK(std::abs(fast.mean_vyaw) < 0.05);
}

TEST_CASE("walker: darwin_class stops from V_x^max and reverses to -0.15 m/s within a step or two (D24)",
          "[sim]") {
  // At D20's 0.1 m/s^2 the second segments' means were 0.020 and -0.082 m/s (a 3 s stop, a
  // 4.5 s reversal); the walker brakes at 0.5 (derive_params.hpp, D24).
  Robot robot = darwin();
  const capstep::gait::WalkerParamsd params = walker_params_for(robot, true);
  const double vmax = params.limits.max_velocity_x;
  const double after[2] = {0.0, -0.15};
  for (double v2 : after) {
    WalkerSource source(robot, params);
    SimConfig config;
    config.duration = 20;
    config.record = false;
    config.schedule = {{0.0, {vmax, 0.0, 0.0}}, {10.0, {v2, 0.0, 0.0}}};
    const Metrics m = run_simulation(robot, source, config).metrics;
    CAPTURE(v2, m.time_to_fall);
    CHECK_FALSE(m.fell);
    REQUIRE(m.segments.size() == 2);
    const SegmentMetrics& s = m.segments[1];
    CAPTURE(s.mean_vx, s.mean_vy, s.mean_vyaw);
    if (v2 == 0.0) {
      CHECK(std::abs(s.mean_vx) < 0.01);
    } else {
      CHECK(within_15_percent(s.mean_vx, v2));
    }
  }
}

TEST_CASE("walker: darwin_class walks sideways at 0.05 m/s for 30 s within 15%", "[sim]") {
  Robot robot = darwin();
  check_walk(robot, {0.0, 0.05, 0.0}, 30);
}

TEST_CASE("walker: darwin_class turns in place at 0.4 rad/s for 20 s within 15%", "[sim]") {
  Robot robot = darwin();
  check_walk(robot, {0.0, 0.0, 0.4}, 20);
}

TEST_CASE("walker: darwin_class walks a curve (0.15 m/s and 0.3 rad/s) for 20 s within 15%", "[sim]") {
  Robot robot = darwin();
  check_walk(robot, {0.15, 0.0, 0.3}, 20);
}

TEST_CASE("walker: darwin_class walks backward at 0.1 m/s for 20 s within 15%", "[sim]") {
  Robot robot = darwin();
  check_walk(robot, {-0.1, 0.0, 0.0},
             20);  // fell at 8.1 s before the feed-forward and the backward scheduling
}

TEST_CASE("walker: darwin_class walks backward at 0.15 m/s for 30 s within 15%", "[sim]") {
  Robot robot = darwin();
  // Its servos' 5.8 rad/s: before the swing leg's speed limit (D18) it fell at 3.6 s.
  check_walk(robot, {-0.15, 0.0, 0.0}, 30);
}

TEST_CASE("walker: the same walker walks other_humanoid given only its joint names", "[sim]") {
  Robot robot = other();
  const Metrics still = walk(robot, {}, 10);
  CAPTURE(still.time_to_fall, still.footsteps);
  CHECK_FALSE(still.fell);
  CHECK(still.footsteps >= 30);
  check_walk(robot, {0.1, 0.0, 0.0}, 30);
  check_walk(robot, {0.0, 0.0, 0.4}, 20);
}

TEST_CASE(
    "walker: maker_convention (mirrored axes, zero offsets, 3 mm hip miss: numeric IK legs) turns and "
    "side-steps",
    "[sim]") {
  Robot robot = maker();
  check_walk(robot, {0.0, 0.0, 0.4}, 20);
  check_walk(robot, {0.0, -0.05, 0.0}, 30);
}

TEST_CASE("walker: other_humanoid walks sideways at 0.05 m/s for 30 s within 15%", "[sim]") {
  Robot robot = other();
  check_walk(robot, {0.0, 0.05, 0.0}, 30);  // fell at 5.9 s before the feed-forward on its 30 N*m/rad servos
}

TEST_CASE("walker: with balance on it takes a 0.5 N*s side push while walking in place", "[sim]") {
  Robot robot = darwin();
  const Metrics pushed = walk(robot, {}, 6, true, {Push{3.0, 0.0, 5.0, 0.1}});
  CAPTURE(pushed.time_to_fall);
  CHECK_FALSE(pushed.fell);
}

TEST_CASE("walker: walking forward at 0.2 m/s it takes 0.5 N*s pushes from four sides and balance off falls",
          "[sim]") {
  Robot robot = darwin();
  for (const Push& push : {Push{10.0, 5.0, 0.0, 0.1}, Push{10.0, -5.0, 0.0, 0.1}, Push{10.0, 0.0, 5.0, 0.1},
                           Push{10.0, 0.0, -5.0, 0.1}}) {
    const Metrics m = walk(robot, {0.2, 0.0, 0.0}, 20, true, {push});
    CAPTURE(push.fx, push.fy, m.time_to_fall, m.mean_vx);
    CHECK_FALSE(m.fell);
  }
  // The controller on its reference footsteps alone (capture_step balance off) does not keep
  // the real robot up even unpushed: the push sweep's "off" column is 0 for this reason.
  const Metrics off = walk(robot, {0.2, 0.0, 0.0}, 20, false, {Push{10.0, 0.0, 5.0, 0.1}});
  CAPTURE(off.time_to_fall);
  CHECK(off.fell);
}

// capstep_sim --schedule: walking in place, then forward at 0.2 m/s, then walking in place again
// (a zero command walks in place in the harness). Each segment's mean, after its settling window
// (kSegmentSettling), meets the acceptance of the single-command runs above: the commanded
// component within 15%, the idle ones within the walking-in-place drift bounds.
TEST_CASE("walker: a command schedule start, walk forward, stop: segment means follow the commands",
          "[sim]") {
  Robot robot = darwin();
  WalkerSource source(robot, walker_params_for(robot, true));
  SimConfig config;
  config.duration = 10;
  config.record = false;
  config.schedule = {{2.0, {0.2, 0.0, 0.0}}, {7.0, {}}};  // zero before 2 s: a segment of its own
  const Metrics m = run_simulation(robot, source, config).metrics;
  CAPTURE(m.time_to_fall);
  CHECK_FALSE(m.fell);
  REQUIRE(m.segments.size() == 3);
  const double starts[3] = {0, 2, 7}, ends[3] = {2, 7, 10}, vx[3] = {0, 0.2, 0};
  for (int k = 0; k < 3; ++k) {
    const SegmentMetrics& s = m.segments[k];
    CAPTURE(k, s.mean_vx, s.mean_vy, s.mean_vyaw, s.measured);
    CHECK(s.start == starts[k]);
    CHECK(s.end == ends[k]);
    CHECK(s.command.vx == vx[k]);
    CHECK(s.measured_from == starts[k] + kSegmentSettling);
    CHECK(s.measured == Approx(ends[k] - starts[k] - kSegmentSettling).margin(0.015));
    if (vx[k] != 0) {
      CHECK(within_15_percent(s.mean_vx, vx[k]));
    } else {
      CHECK(std::abs(s.mean_vx) < 0.04);
    }
    CHECK(std::abs(s.mean_vy) < 0.04);
    CHECK(std::abs(s.mean_vyaw) < 0.05);
  }
}

TEST_CASE("walker: a command beyond the walker's limits is reported with the limit that applies", "[sim]") {
  Robot robot = darwin();
  capstep::gait::WalkerParamsd params = walker_params_for(robot, true);
  WalkerSource source(robot, params);
  CHECK(source.command_clamps({0.2, 0.04, 0.4}).empty());
  CHECK(source.command_clamps({-0.15, -0.05, -0.8}).empty());
  auto single = [&](const Command& c, const char* component, double used, const char* limit) {
    const std::vector<CommandClamp> clamps = source.command_clamps(c);
    CAPTURE(c.vx, c.vy, c.vyaw, component);
    REQUIRE(clamps.size() == 1);
    CHECK(std::string(clamps[0].component) == component);
    CHECK(clamps[0].used == Approx(used));
    CHECK(std::string(clamps[0].limit) == limit);
  };
  // The filter's max_lateral is the gait's V_y^max (derive_walker_params, D6): the filter names it.
  const double vx_max = params.limits.max_velocity_x;
  const double vy_max = params.limits.max_velocity_y;
  single({0.0, 0.08, 0.0}, "vy", vy_max, "max_lateral");
  single({0.0, -0.2, 0.0}, "vy", -vy_max, "max_lateral");
  single({0.4, 0.0, 0.0}, "vx", vx_max, "max_forward");  // gait::CommandLimits (the filter)
  single({-0.2, 0.0, 0.0}, "vx", -0.15, "max_backward");
  single({0.0, 0.0, 1.0}, "vyaw", 0.8, "max_turn");
  // A lower V_x^max (--set max_velocity_x=0.2) is the reference's clamp.
  params.limits.max_velocity_x = 0.2;
  WalkerSource slower(robot, params);
  const std::vector<CommandClamp> clamps = slower.command_clamps({0.25, 0.0, 0.0});
  REQUIRE(clamps.size() == 1);
  CHECK(clamps[0].used == Approx(0.2));
  CHECK(std::string(clamps[0].limit) == "max_velocity_x");
}

TEST_CASE("walker: the per-cycle update allocates nothing", "[sim]") {
  Robot robot = darwin();
  WalkerSource source(robot, walker_params_for(robot, true));
  SensorFrame sensors;
  JointVector targets{};
  const Command command{0.1, 0.0, 0.0};
  const std::size_t n = capstep_test::count_allocations([&] {
    for (int k = 0; k < 200; ++k) {
      sensors.time = 0.01 * k;
      source.update(0.01, sensors, command, targets);
      sensors.joint_position = targets;
    }
  });
  CHECK(n == 0);
  for (double q : targets) CHECK(std::isfinite(q));
}
