// capstep::Status: the one result code every fallible capstep function returns (no exceptions).
#pragma once

#include <cstdint>

namespace capstep {

/// Outcome of a fallible call. `ok` is the only success value; every other value still comes
/// with finite, documented outputs (see each function), so a caller can log and carry on.
enum class [[nodiscard]] Status : std::uint8_t {
  ok = 0,
  invalid_input,       ///< a NaN or Inf in the input state, target or time
  invalid_parameter,   ///< a parameter out of its domain (e.g. CoM height <= 0, gravity <= 0)
  never_reached,       ///< the pendulum never reaches the requested position / velocity
  overflow,            ///< the result would not be finite in this Scalar (e.g. C*t too large)
  not_converged,       ///< a bounded iteration stopped before its tolerance
  step_overdue,        ///< the nominal step time is used up (remaining time <= 0)
  not_capturable,      ///< the state cannot be captured within the step limits
  unreachable,         ///< a kinematic target is out of reach; the closest pose is returned
  max_iterations,      ///< an iterative solver hit its iteration bound
  invalid_packet,      ///< corrupt or truncated data (bad CRC, impossible length)
  timeout,             ///< an operation ran out of time
  io_error,            ///< a system call on a device failed (open, read, write, ioctl)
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
    case Status::max_iterations: return "max_iterations";
    case Status::invalid_packet: return "invalid_packet";
    case Status::timeout: return "timeout";
    case Status::io_error: return "io_error";
  }
  return "unknown";
}

constexpr bool is_ok(Status status) noexcept { return status == Status::ok; }

}  // namespace capstep
