// The walker's state machine, the one owner of its states: standing, starting (the CoM shifts to
// the first step's lateral apex), walking, stopping (walking in place), settling (the CoM shifts
// back between the feet), fallen, joint_fault (a leg joint's reading has been missing too long:
// the targets are held); plus the "frozen" flag of the thesis' motion process (4.2.2: a flag
// under which nothing moves; hold the current posture, ignore commands). Thesis 4.2.2 calls the
// motion process a state machine but lists no states; these are capstep's.
//
//   standing --walk request--> starting --shift_time--> walking (stopping without a request)
//   walking --no request--> stopping --stop_steps exchanges--> settling --shift_time--> standing
//   stopping --walk request--> walking
//   any --torso tilt > fall_tilt--> fallen --reset with tilt < upright_tilt--> settling
//   any but fallen --joint fault--> joint_fault --reset, no fault, tilt < upright_tilt--> settling
// A shift (starting, settling) runs to its end whatever the request; it ends on the update after
// the one that reached shift_time (StateUpdate::shift_done), so the walker takes that update's
// last shift step first. One transition per update. While frozen the state does not change,
// except that a fall or a joint fault is still detected (facts, not commands; a fall first). An
// unknown (NaN/Inf) tilt decides nothing about falls for that cycle: one bad IMU sample must not
// stop the walk.
#pragma once

#include <cmath>
#include <cstdint>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// The values of the first six are those of earlier releases.
enum class WalkerState : std::uint8_t {
  standing,
  walking,
  stopping,
  fallen,
  starting,
  settling,
  joint_fault
};

constexpr const char* to_string(WalkerState state) noexcept {
  switch (state) {
    case WalkerState::standing: return "standing";
    case WalkerState::walking: return "walking";
    case WalkerState::stopping: return "stopping";
    case WalkerState::fallen: return "fallen";
    case WalkerState::starting: return "starting";
    case WalkerState::settling: return "settling";
    case WalkerState::joint_fault: return "joint_fault";
  }
  return "unknown";
}

template <typename Scalar>
struct StateMachineParams {
  Scalar fall_tilt = Scalar(0.6);     ///< torso tilt from vertical that means fallen [rad]
  Scalar upright_tilt = Scalar(0.2);  ///< a reset leaves `fallen` only below this tilt [rad]
  int stop_steps = 2;                 ///< support exchanges from stopping to settling
  Scalar shift_time = Scalar(0.8);    ///< [s] the CoM shifts of starting and settling

  bool valid() const noexcept {
    return capstep::detail::all_finite(fall_tilt, upright_tilt, shift_time) && fall_tilt > Scalar(0) &&
           upright_tilt > Scalar(0) && upright_tilt <= fall_tilt && stop_steps >= 0 &&
           shift_time >= Scalar(0);
  }
};

/// What the state machine sees each cycle.
template <typename Scalar>
struct StateInput {
  Scalar dt = Scalar(0);           ///< [s] since the last update (times the shifts)
  bool walk_request = false;       ///< a non-zero command, or an explicit "walk in place"
  bool support_exchanged = false;  ///< a step ended this cycle
  Scalar torso_tilt = Scalar(0);   ///< angle between torso z axis and the vertical [rad]
  bool frozen = false;             ///< hold posture, ignore commands
  bool joint_fault = false;        ///< a leg joint's reading is missing beyond its bound
  bool reset = false;              ///< leave `fallen` or `joint_fault` (when upright again)
};

/// Result of WalkerStateMachine::update().
struct StateUpdate {
  WalkerState state;
  bool changed;     ///< the state changed this cycle
  bool shift_done;  ///< starting or settling reached shift_time this cycle (and ends next cycle)
  Status status;    ///< ok; invalid_input (NaN/Inf tilt: no fall decision this cycle); invalid_parameter
};

template <typename Scalar>
class WalkerStateMachine {
 public:
  StateMachineParams<Scalar> params{};

  WalkerState state() const noexcept { return state_; }
  bool frozen() const noexcept { return frozen_; }

  StateUpdate update(const StateInput<Scalar>& in) noexcept {
    const WalkerState before = state_;
    if (!params.valid()) return {state_, false, false, Status::invalid_parameter};
    frozen_ = in.frozen;
    Status status = Status::ok;
    const bool tilt_known = std::isfinite(in.torso_tilt);
    if (!tilt_known) status = Status::invalid_input;
    const Scalar tilt = std::abs(in.torso_tilt);
    const Scalar dt = std::isfinite(in.dt) && in.dt > Scalar(0) ? in.dt : Scalar(0);
    bool shift_done = false;
    // Entering a shift takes its first step in the same update.
    const auto begin_shift = [&](WalkerState shift) {
      state_ = shift;
      shift_elapsed_ = Scalar(0);
      shift_done = advance_shift(dt);
    };
    if (state_ != WalkerState::fallen && tilt_known && tilt > params.fall_tilt) {
      state_ = WalkerState::fallen;
    } else if (state_ != WalkerState::fallen && state_ != WalkerState::joint_fault && in.joint_fault) {
      state_ = WalkerState::joint_fault;
    } else if (!frozen_) {
      switch (state_) {
        case WalkerState::fallen:
        case WalkerState::joint_fault:
          if (in.reset && !in.joint_fault && tilt_known && tilt < params.upright_tilt) {
            begin_shift(WalkerState::settling);
          }
          break;
        case WalkerState::standing:
          if (in.walk_request) begin_shift(WalkerState::starting);
          break;
        case WalkerState::starting:
          if (shift_reached()) {
            state_ = in.walk_request ? WalkerState::walking : WalkerState::stopping;
            steps_left_ = params.stop_steps;
          } else {
            shift_done = advance_shift(dt);
          }
          break;
        case WalkerState::walking:
          if (!in.walk_request) {
            state_ = WalkerState::stopping;
            steps_left_ = params.stop_steps;
          }
          break;
        case WalkerState::stopping:
          if (in.walk_request) {
            state_ = WalkerState::walking;
          } else {
            if (in.support_exchanged && steps_left_ > 0) --steps_left_;
            if (steps_left_ <= 0) begin_shift(WalkerState::settling);
          }
          break;
        case WalkerState::settling:
          if (shift_reached()) {
            state_ = WalkerState::standing;
          } else {
            shift_done = advance_shift(dt);
          }
          break;
      }
    }
    return {state_, state_ != before, shift_done, status};
  }

  /// [s] time into the current shift (starting, settling), this update's step included.
  Scalar shift_elapsed() const noexcept { return shift_elapsed_; }

  /// Back to `standing`, not frozen (e.g. after the robot was put upright by hand).
  void restart() noexcept {
    state_ = WalkerState::standing;
    frozen_ = false;
    steps_left_ = 0;
    shift_elapsed_ = Scalar(0);
    shift_reached_ = false;
  }

 private:
  /// One update's step of a shift; true when it reaches shift_time. The shift ends on the update
  /// nearest to shift_time: half a step of slack, so a shift time that is a multiple of the cycle
  /// ends on the same update in float and in double (summing dt in float lands next to it).
  bool advance_shift(Scalar dt) noexcept {
    shift_elapsed_ += dt;
    shift_reached_ = shift_elapsed_ + Scalar(0.5) * dt >= params.shift_time;
    return shift_reached_;
  }
  bool shift_reached() const noexcept { return shift_reached_; }

  WalkerState state_ = WalkerState::standing;
  bool frozen_ = false;
  int steps_left_ = 0;
  Scalar shift_elapsed_ = Scalar(0);
  bool shift_reached_ = false;
};

using StateMachineParamsf = StateMachineParams<float>;
using StateMachineParamsd = StateMachineParams<double>;
using WalkerStateMachinef = WalkerStateMachine<float>;
using WalkerStateMachined = WalkerStateMachine<double>;

}  // namespace gait
}  // namespace capstep
