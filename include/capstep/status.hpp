// capstep::Status: the one result code every fallible capstep function returns (no exceptions).
#pragma once

#include <cstdint>

namespace capstep {

/// Outcome of a fallible call. `ok` is the only success value; every other value still comes
/// with finite, documented outputs (see each function), so a caller can log and carry on. The
/// codes are the math's; the Dynamixel driver in examples/ has its own (dxl/status.hpp).
enum class [[nodiscard]] Status : std::uint8_t{
    ok = 0,
    invalid_input,      ///< a NaN or Inf in the input state, target or time
    invalid_parameter,  ///< a parameter out of its domain (e.g. CoM height <= 0, gravity <= 0)
    never_reached,      ///< the pendulum never reaches the requested position / velocity
    overflow,           ///< the result would not be finite in this Scalar (e.g. C*t too large)
    not_converged,      ///< a bounded iteration (fixed point, IK) hit its bound first
    step_overdue,       ///< the nominal step time is used up (remaining time <= 0)
    not_capturable,     ///< the state cannot be captured within the step limits
    unreachable,        ///< a kinematic target is out of reach; the closest pose is returned
};

/// A short, stable name for logs and JSON ("ok", "invalid_input", ...).
constexpr const char* to_string(Status status) noexcept {
  switch (status) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid_input";
    case Status::invalid_parameter: return "invalid_parameter";
    case Status::never_reached: return "never_reached";
    case Status::overflow: return "overflow";
    case Status::not_converged: return "not_converged";
    case Status::step_overdue: return "step_overdue";
    case Status::not_capturable: return "not_capturable";
    case Status::unreachable: return "unreachable";
  }
  return "unknown";
}

constexpr bool is_ok(Status status) noexcept { return status == Status::ok; }

}  // namespace capstep
