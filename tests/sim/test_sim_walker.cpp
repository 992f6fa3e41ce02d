// capstep's walker (include/capstep/gait/walker.hpp) driving the MuJoCo models: short versions of
// the runs (the long ones and the push sweep are in the closing note, from capstep_sim).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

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
  return load("other_humanoid.xml",
              {"LeftHipYaw", "LeftHipRoll", "LeftHipPitch", "LeftKnee", "LeftAnklePitch", "LeftAnkleRoll",
               "RightHipYaw", "RightHipRoll", "RightHipPitch", "RightKnee", "RightAnklePitch", "RightAnkleRoll"});
}

Metrics walk(Robot& robot, double vx, double duration, bool balance = true, std::vector<Push> pushes = {}) {
  WalkerSource source(robot, walker_params_for(robot, balance));
  SimConfig config;
  config.duration = duration;
  config.record = false;
  config.command.vx = vx;
  config.pushes = std::move(pushes);
  return run_simulation(robot, source, config).metrics;
}

}  // namespace

TEST_CASE("walker: darwin_class walks in place for 10 s", "[sim]") {
  Robot robot = darwin();
  const Metrics m = walk(robot, 0.0, 10);
  CAPTURE(m.time_to_fall, m.footsteps, m.mean_vx, m.mean_vy, m.foot_slip);
  CHECK_FALSE(m.fell);
  CHECK(m.footsteps >= 30);
  CHECK(std::abs(m.mean_vx) < 0.03);
  CHECK(std::abs(m.mean_vy) < 0.03);
}

TEST_CASE("walker: darwin_class walks forward at 0.1 m/s within 30% of the command", "[sim]") {
  Robot robot = darwin();
  const Metrics m = walk(robot, 0.1, 10);
  CAPTURE(m.time_to_fall, m.mean_vx, m.mean_vy, m.foot_slip, m.saturation);
  CHECK_FALSE(m.fell);
  CHECK(m.mean_vx > 0.07);
  CHECK(m.mean_vx < 0.13);
}

TEST_CASE("walker: the same walker, unchanged, walks other_humanoid given its joint names", "[sim]") {
  Robot robot = other();
  const Metrics still = walk(robot, 0.0, 10);
  CAPTURE(still.time_to_fall, still.footsteps);
  CHECK_FALSE(still.fell);
  CHECK(still.footsteps >= 30);
  const Metrics forward = walk(robot, 0.1, 10);
  CAPTURE(forward.time_to_fall, forward.mean_vx);
  CHECK_FALSE(forward.fell);
  CHECK(forward.mean_vx > 0.03);
}

TEST_CASE("walker: with balance on it takes a 0.5 N*s side push while walking in place", "[sim]") {
  Robot robot = darwin();
  const Metrics pushed = walk(robot, 0.0, 6, true, {Push{3.0, 0.0, 5.0, 0.1}});
  CAPTURE(pushed.time_to_fall);
  CHECK_FALSE(pushed.fell);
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
