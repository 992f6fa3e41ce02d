// The full control cycle as a robot runs it every tick: capstep's reference walker
// (capstep::gait::Walker::update) on the DARwIn-OP-class body (capstep/gait/darwin_op.hpp):
// command filter and state machine, CoM from the measured joint angles by FK and the mass model,
// the capture-step controller (observer + balance + support exchange), motion generation (swing
// foot and CoM along the curves), the closed-form IK of both legs and the gravity-load
// feed-forward (as the simulation runs it) -> 12 joint targets.
//
// Inputs: the velocity command (vx, vy [m/s], vyaw [rad/s]) and a number of cycles (96..120) the
// walker ran before, untimed, at 100 Hz from standing with perfect servos (measured = last
// target); the timed call is the next cycle, a walking one. Outputs: the 12 joint targets [rad], the walker
// state, the support leg, the exchange flag and the status.
// Tolerance: the walker's own pendulum and controller carry ~1e-6 m of float rounding per cycle
// where well-conditioned (capture_step.hpp), accumulated over <= 120 cycles of a contracting
// closed loop (the measured CoM is blended in at 5% per cycle) and mapped to angles over ~0.1 m
// lever arms: ~1e-4 rad; the host's conditioning filter drops cases next to a support exchange
// or a state change, where float and double may decide on different cycles.
#pragma once

#include <capstep/gait/darwin_op.hpp>
#include <capstep/gait/walker.hpp>

#include "case_support.hpp"

namespace capstep_fw {

struct WalkerCycle {
  static constexpr const char* name = "walker_cycle";
  static constexpr int inputs = 4;
  static constexpr int outputs = 16;
  static constexpr int cases = 64;
  static constexpr Tolerance angle{1e-4f, 0.0f};
  static constexpr Tolerance tolerance[outputs] = {angle, angle, angle, angle, angle, angle, angle, angle,
                                                   angle, angle, angle, angle, exact, exact, exact, exact};

  /// The DARwIn-OP-class gait limits with the gravity-load feed-forward on (MX-28-like kp).
  template <typename S>
  static capstep::gait::WalkerParams<S> params() noexcept {
    capstep::gait::WalkerParams<S> p = capstep::gait::darwin_op_walker_params<S>();
    p.gravity_feedforward = true;
    p.gravity.stiffness = S(20);
    return p;
  }

  template <typename S>
  struct State {
    capstep::gait::Walker<S> walker{capstep::gait::darwin_op_body<S>(), params<S>()};
    capstep::gait::WalkerInput<S> input{};
  };

  template <typename S>
  static capstep::gait::WalkerInput<S> input_for(const S* in) noexcept {
    capstep::gait::WalkerInput<S> input;
    input.dt = S(0.01);
    input.command = capstep::gait::VelocityCommand<S>{in[0], in[1], in[2]};
    return input;
  }

  template <typename S>
  static void prepare(const S* in, State<S>& state) noexcept {
    state.walker = capstep::gait::Walker<S>(capstep::gait::darwin_op_body<S>(), params<S>());
    state.input = input_for(in);
    const int cycles = static_cast<int>(in[3]);
    for (int k = 0; k < cycles; ++k) {
      state.input.joint_position = state.walker.update(state.input).joint_target;  // perfect servos
    }
  }

  template <typename S>
  static void run(State<S>& state, const S*, S* out) noexcept {
    const capstep::gait::WalkerOutput<S> o = state.walker.update(state.input);
    for (int k = 0; k < capstep::gait::walker_joints; ++k) out[k] = o.joint_target(k);
    out[12] = static_cast<S>(static_cast<int>(o.state));
    out[13] = static_cast<S>(capstep::index(o.support));
    out[14] = flag<S>(o.exchanged);
    out[15] = code<S>(o.status);
  }

  static bool draw(Rng& rng, double* in) noexcept {
    in[0] = rng.uniform(-0.1, 0.25);
    in[1] = rng.uniform(-0.04, 0.04);
    in[2] = rng.uniform(-0.3, 0.3);
    // x.5 cycles: the int conversion is robust to the conditioning filter's input perturbation.
    // 96..120: past the CoM shift before the first step (StateMachineParams::shift_time, 0.8 s),
    // so every timed cycle is a walking one, over one whole step (2 tau ~ 0.22 s) of phases.
    in[3] = 96.5 + static_cast<double>(static_cast<int>(rng.uniform(0.0, 24.999)));
    return true;
  }
};

}  // namespace capstep_fw
