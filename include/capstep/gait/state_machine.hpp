// The walker's state machine: standing, walking, stopping, fallen, plus the "frozen" flag of the
// thesis' motion process (4.2.2: a flag under which nothing moves; hold the current posture,
// ignore commands). Thesis 4.2.2 calls the motion process a state machine but lists no states;
// these are capstep's.
//
//   standing --walk request--> walking --no request--> stopping --stop_steps exchanges--> standing
//   stopping --walk request--> walking
//   any --torso tilt > fall_tilt--> fallen --reset with tilt < upright_tilt--> standing
// While frozen the state does not change, except that a fall is still detected (a fall is a fact,
// not a command). An unknown (NaN/Inf) tilt decides nothing about falls for that cycle: one bad IMU
// sample must not stop the walk.
#pragma once

#include <cmath>
#include <cstdint>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

enum class WalkerState : std::uint8_t { standing, walking, stopping, fallen };

constexpr const char* to_string(WalkerState state) noexcept {
  switch (state) {
    case WalkerState::standing: return "standing";
    case WalkerState::walking: return "walking";
    case WalkerState::stopping: return "stopping";
    case WalkerState::fallen: return "fallen";
  }
  return "unknown";
}

template <typename Scalar>
struct StateMachineParams {
  Scalar fall_tilt = Scalar(0.6);     ///< torso tilt from vertical that means fallen [rad]
  Scalar upright_tilt = Scalar(0.2);  ///< a reset leaves `fallen` only below this tilt [rad]
  int stop_steps = 2;                 ///< support exchanges from stopping to standing

  bool valid() const noexcept {
    return capstep::detail::all_finite(fall_tilt, upright_tilt) && fall_tilt > Scalar(0) && upright_tilt > Scalar(0) &&
           upright_tilt <= fall_tilt && stop_steps >= 0;
  }
};

/// What the state machine sees each cycle.
template <typename Scalar>
struct StateInput {
  bool walk_request = false;       ///< a non-zero command, or an explicit "walk in place"
  bool support_exchanged = false;  ///< a step ended this cycle
  Scalar torso_tilt = Scalar(0);   ///< angle between torso z axis and the vertical [rad]
  bool frozen = false;             ///< hold posture, ignore commands
  bool reset = false;              ///< leave `fallen` (when upright again)
};

/// Result of WalkerStateMachine::update().
struct StateUpdate {
  WalkerState state;
  bool changed;   ///< the state changed this cycle
  Status status;  ///< ok; invalid_input (NaN/Inf tilt: no fall decision this cycle); invalid_parameter
};

template <typename Scalar>
class WalkerStateMachine {
 public:
  StateMachineParams<Scalar> params{};

  WalkerState state() const noexcept { return state_; }
  bool frozen() const noexcept { return frozen_; }

  StateUpdate update(const StateInput<Scalar>& in) noexcept {
    const WalkerState before = state_;
    if (!params.valid()) return {state_, false, Status::invalid_parameter};
    frozen_ = in.frozen;
    Status status = Status::ok;
    const bool tilt_known = std::isfinite(in.torso_tilt);
    if (!tilt_known) status = Status::invalid_input;
    const Scalar tilt = std::abs(in.torso_tilt);
    if (state_ != WalkerState::fallen && tilt_known && tilt > params.fall_tilt) {
      state_ = WalkerState::fallen;
    } else if (!frozen_) {
      switch (state_) {
        case WalkerState::fallen:
          if (in.reset && tilt_known && tilt < params.upright_tilt) state_ = WalkerState::standing;
          break;
        case WalkerState::standing:
          if (in.walk_request) state_ = WalkerState::walking;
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
            if (steps_left_ <= 0) state_ = WalkerState::standing;
          }
          break;
      }
    }
    return {state_, state_ != before, status};
  }

  /// Back to `standing`, not frozen (e.g. after the robot was put upright by hand).
  void restart() noexcept {
    state_ = WalkerState::standing;
    frozen_ = false;
    steps_left_ = 0;
  }

 private:
  WalkerState state_ = WalkerState::standing;
  bool frozen_ = false;
  int steps_left_ = 0;
};

using StateMachineParamsf = StateMachineParams<float>;
using StateMachineParamsd = StateMachineParams<double>;
using WalkerStateMachinef = WalkerStateMachine<float>;
using WalkerStateMachined = WalkerStateMachine<double>;

}  // namespace gait
}  // namespace capstep
