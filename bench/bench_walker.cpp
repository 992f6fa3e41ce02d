// The walker's per-cycle update (capture-step controller + motion generator + both legs' IK + CoM
// measurement from FK), the motion generator and the joint readings alone, float and double. The
// robot is kinematic: measured angles are the previous targets, the IMU reads small varied tilts.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <benchmark/benchmark.h>

#include "axis_legs.hpp"
#include "bench_support.hpp"
#include "capstep/gait/motion.hpp"
#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"
#include "capstep/gait/joint_readings.hpp"
#include "capstep/gait/joint_speed_limit.hpp"
#include "capstep/gait/stride_feedback.hpp"
#include "capstep/gait/walker.hpp"

namespace {

using namespace capstep;

template <typename S>
gait::BodyModel<S> bench_body() {
  gait::BodyModel<S> body = gait::make_body_model(leg::LegParameters<S>{});
  const S masses[6] = {S(0.027), S(0.167), S(0.119), S(0.070), S(0.167), S(0.079)};
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 6; ++k)
      (void)body.tree.set_mass(body.frames[side].joint_frame[k], masses[k],
                               Eigen::Matrix<S, 3, 1>(S(0), S(0), S(-0.03)));
  (void)body.tree.set_mass(0, S(1.64), Eigen::Matrix<S, 3, 1>(S(0), S(0), S(0.095)));
  return body;
}

/// The walker after 2 s of walking under `in` with perfect servos. Not inlined:
/// bench/walker_stages.sh leaves its construction and these updates out of its counts by name.
template <typename S>
[[gnu::noinline]] gait::Walker<S> warmed_up(const gait::BodyModel<S>& body,
                                            const gait::WalkerParams<S>& params, gait::WalkerInput<S>& in) {
  gait::Walker<S> walker(body, params);
  for (int k = 0; k < 200; ++k) in.joint_position = walker.update(in).joint_target;
  return walker;
}

/// The timed loop: one update per iteration, perfect servos.
template <typename S>
void timed_updates(benchmark::State& state, gait::Walker<S>& walker, gait::WalkerInput<S>& in) {
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const gait::WalkerOutput<S> out = walker.update(in);
    in.joint_position = out.joint_target;
    benchmark::DoNotOptimize(in.joint_position);
  }
  meter.report(state);
}

template <typename S>
void BM_walker_update(benchmark::State& state) {
  gait::WalkerParams<S> params;
  params.limits.com_height = S(0.2);
  params.limits.apex_offset = S(0.03);
  gait::WalkerInput<S> in;
  in.walk_in_place = true;
  in.command.vx = S(0.1);
  gait::Walker<S> walker = warmed_up(bench_body<S>(), params, in);
  capstep_bench::InputRing<Eigen::Matrix<S, 3, 3>> imu;
  for (std::size_t i = 0; i < 64; ++i) {
    const S a = S(0.02) * std::sin(S(i));
    imu.items[i] = kinematics::rotation_x(a) * kinematics::rotation_y(S(0.5) * a);
  }
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    in.world_from_torso = imu();
    const gait::WalkerOutput<S> out = walker.update(in);
    in.joint_position = out.joint_target;
    benchmark::DoNotOptimize(in.joint_position);
  }
  meter.report(state);
}
BENCHMARK(BM_walker_update<float>);
BENCHMARK(BM_walker_update<double>);

/// The Cortex-M7 harness' cycle (bench/arm/cases/walker_cycle.hpp): the DARwIn-OP-class body and
/// gait limits with the gravity-load feed-forward on (kp 20), walking forward at 0.1 m/s.
template <typename S>
void BM_walker_update_feedforward(benchmark::State& state) {
  gait::WalkerParams<S> params = gait::darwin_op_walker_params<S>();
  params.gravity_feedforward = true;
  params.gravity.stiffness = S(20);
  gait::WalkerInput<S> in;
  in.command.vx = S(0.1);
  gait::Walker<S> walker = warmed_up(gait::darwin_op_body<S>(), params, in);
  timed_updates(state, walker, in);
}
BENCHMARK(BM_walker_update_feedforward<float>);
BENCHMARK(BM_walker_update_feedforward<double>);

/// The walker a vendoring team gets: every parameter from gait::derive_walker_params of the
/// DARwIn-OP-class description (stride, tilt and gravity feedbacks on, the swing leg at the
/// MX-28's 5.76 rad/s, the step measured 0.02 s after its exchange), walking forward at 0.1 m/s.
template <typename S>
void BM_walker_update_derived(benchmark::State& state) {
  const gait::DerivedWalkerParams<S> derived = gait::derive_walker_params(gait::darwin_op_description<S>());
  if (derived.status != Status::ok) {
    state.SkipWithError("derive_walker_params failed");
    return;
  }
  gait::WalkerInput<S> in;
  in.command.vx = S(0.1);
  gait::Walker<S> walker = warmed_up(gait::darwin_op_body<S>(), derived.params, in);
  timed_updates(state, walker, in);
}
BENCHMARK(BM_walker_update_derived<float>);
BENCHMARK(BM_walker_update_derived<double>);

/// The DARwIn-OP-class body from its legs' axis lines (axis_legs.hpp), the left hip roll axis 3 mm
/// outward: the body is modelled from the axes and the walker solves the legs numerically.
template <typename S>
gait::BodyModel<S> numeric_leg_body() {
  const double at_the_crossings[6] = {};  // each anchor where its leg's axes meet
  return gait::make_body_model(capstep_test::darwin_with_axis_legs<S>(at_the_crossings));
}

/// BM_walker_update on legs the closed form does not fit (numeric IK, one solve per leg).
template <typename S>
void BM_walker_update_numeric_legs(benchmark::State& state) {
  gait::WalkerParams<S> params;
  params.limits.com_height = S(0.2);
  params.limits.apex_offset = S(0.03);
  const gait::BodyModel<S> body = numeric_leg_body<S>();
  if (body.status != Status::ok || body.closed_form_legs) {
    state.SkipWithError("the body is not on the numeric-IK path");
    return;
  }
  gait::WalkerInput<S> in;
  in.walk_in_place = true;
  in.command.vx = S(0.1);
  gait::Walker<S> walker = warmed_up(body, params, in);
  timed_updates(state, walker, in);
}
BENCHMARK(BM_walker_update_numeric_legs<float>);
BENCHMARK(BM_walker_update_numeric_legs<double>);

/// The walker's first stage alone (JointReadings::update): fresh readings, now and then one
/// servo missing for a cycle (its last reading held).
template <typename S>
void BM_joint_readings_update(benchmark::State& state) {
  struct Reading {
    gait::JointVector<S> position;
    std::uint32_t valid;
  };
  capstep_bench::InputRing<Reading> inputs;
  for (std::size_t i = 0; i < 64; ++i) {
    inputs.items[i].position = gait::JointVector<S>::LinSpaced(S(-0.5), S(0.5)) * (S(1) + S(0.01) * S(i));
    inputs.items[i].valid =
        i % 8 == 0 ? gait::all_joints_valid & ~(std::uint32_t(1) << (i % 12)) : gait::all_joints_valid;
  }
  gait::JointReadings<S> readings;
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const Reading& in = inputs();
    const gait::JointReadingsUpdate out = readings.update(in.position, in.valid, S(0.01), S(0.05));
    benchmark::DoNotOptimize(out);
  }
  meter.report(state);
}
BENCHMARK(BM_joint_readings_update<float>);
BENCHMARK(BM_joint_readings_update<double>);

/// The stride feedbacks alone (StrideFeedback) as the walker runs them: a cycle's measure() and
/// advance, and every 50th cycle the support exchange; the step, which falls short of the
/// command, is measured the derived delay (D19) after it.
template <typename S>
void BM_stride_feedback_cycle(benchmark::State& state) {
  gait::WalkerParams<S> params;
  params.stride_feedback_gain = S(0.1);
  params.heading_feedback = true;
  params.step_measure_delay = S(0.02);
  gait::VelocityCommand<S> command;
  command.vx = S(0.5) * params.limits.max_velocity_x;
  command.vyaw = S(0.2);
  gait::StrideFeedback<S> feedback;
  using Vec2 = typename gait::StrideFeedback<S>::Vec2;
  int cycle = 0;
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const S remaining = S(0.5) - S(0.01) * S(cycle);
    feedback.measure(params, Vec2(S(0.2) * command.vx, S(0.07)), true);
    benchmark::DoNotOptimize(feedback.advance(params, command, S(0.01), S(0.5), remaining, S(0.1)));
    if (++cycle == 50) {
      cycle = 0;
      feedback.exchange(params, Vec2::Zero(), false);
      benchmark::DoNotOptimize(feedback.command(command));
    }
  }
  meter.report(state);
}
BENCHMARK(BM_stride_feedback_cycle<float>);
BENCHMARK(BM_stride_feedback_cycle<double>);

/// The swing leg's speed limit alone (JointSpeedLimit::update): targets that run ahead of the
/// servos' 5.76 rad/s half of the time (the swing leg scaled), the other half within reach.
template <typename S>
void BM_joint_speed_limit_update(benchmark::State& state) {
  capstep_bench::InputRing<gait::JointVector<S>> targets;
  for (std::size_t i = 0; i < 64; ++i) {
    const S reach = i % 2 == 0 ? S(0.2) : S(0.02);  // [rad] per 0.01 s cycle: 20 or 2 rad/s
    targets.items[i] = gait::JointVector<S>::LinSpaced(-reach, reach) * std::cos(S(i));
  }
  gait::JointSpeedLimit<S> limit;
  Side swing = Side::left;
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    benchmark::DoNotOptimize(limit.update(targets(), S(5.76), S(0.01), swing));
    swing = other(swing);
  }
  meter.report(state);
}
BENCHMARK(BM_joint_speed_limit_update<float>);
BENCHMARK(BM_joint_speed_limit_update<double>);

template <typename S>
void BM_motion_generate(benchmark::State& state) {
  gait::MotionParams<S> params;
  capstep_bench::InputRing<gait::MotionInput<S>> inputs;
  for (std::size_t i = 0; i < 64; ++i) {
    gait::MotionInput<S>& in = inputs.items[i];
    in.phase = S(i) / S(63);
    in.swing_start.position << S(-0.02), S(0.074);
    in.swing_target.position << S(0.03), S(0.08);
    in.swing_target.yaw = S(0.1);
    in.com << S(0.005) * S(i % 7), S(0.02);
  }
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const gait::MotionOutput<S> out = gait::generate_motion(params, inputs());
    benchmark::DoNotOptimize(out);
  }
  meter.report(state);
}
BENCHMARK(BM_motion_generate<float>);
BENCHMARK(BM_motion_generate<double>);

}  // namespace
