// capstep::dxl::Status: the result code of the Dynamixel driver (packets, bus, serial port), apart
// from the math library's capstep::Status. Inside namespace capstep::dxl it is the `Status`.
#pragma once

#include <cstdint>

namespace capstep {
namespace dxl {

/// Outcome of a driver call; `ok` is the only success value.
enum class [[nodiscard]] Status : std::uint8_t{
    ok = 0,
    invalid_parameter,  ///< an argument out of its domain (an ID, address or length the wire cannot carry)
    invalid_packet,     ///< corrupt or truncated data (bad CRC, impossible length)
    timeout,            ///< no (complete) reply before the deadline
    io_error,           ///< a system call on the device failed (open, read, write, ioctl)
};

/// A short, stable name for logs and JSON ("ok", "timeout", ...).
constexpr const char* to_string(Status status) noexcept {
  switch (status) {
    case Status::ok: return "ok";
    case Status::invalid_parameter: return "invalid_parameter";
    case Status::invalid_packet: return "invalid_packet";
    case Status::timeout: return "timeout";
    case Status::io_error: return "io_error";
  }
  return "unknown";
}

}  // namespace dxl
}  // namespace capstep
