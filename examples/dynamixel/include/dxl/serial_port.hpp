// POSIX serial port for a Dynamixel bus (Linux): raw 8N1 at any baud rate through termios2
// (BOTHER, up to 4.5 Mbps on U2D2/FTDI), the ASYNC_LOW_LATENCY flag, and a warning when an FTDI
// adapter's latency timer is above 1 ms (16 ms by default: every transaction would cost it).
// Reads wait in ppoll() (poll with a nanosecond timeout) until a monotonic deadline and then take
// every byte available in one read(): no busy loop, no byte per syscall. The implementation is
// in src/serial_port.cpp so the kernel's termios2 header stays out of users' translation units.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/status.hpp"

namespace capstep {
namespace dxl {

/// What open() learned about the device.
struct PortInfo {
  bool low_latency = false;        ///< ASYNC_LOW_LATENCY set (false on a pty: it has no serial driver)
  int ftdi_latency_timer_ms = -1;  ///< from sysfs; -1 when the device is not a usb-serial one
  bool latency_warning = false;    ///< ftdi_latency_timer_ms > 1
  std::uint32_t baud = 0;
};

/// Syscall counters, so tests can show reads are chunked and never spin.
struct PortStats {
  std::uint64_t poll_calls = 0;
  std::uint64_t read_calls = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t write_calls = 0;
  std::uint64_t bytes_written = 0;
  std::uint64_t read_timeouts = 0;
};

struct ReadResult {
  std::size_t size;  ///< bytes stored
  Status status;     ///< ok (size > 0), timeout (deadline passed, size 0) or io_error
};

class SerialPort {
 public:
  SerialPort() noexcept = default;
  ~SerialPort() noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens `path` raw 8N1 at `baud` (any value, via termios2). io_error if open or the
  /// termios2 ioctls fail; invalid_parameter for baud 0.
  Status open(const char* path, std::uint32_t baud) noexcept;
  void close() noexcept;
  bool is_open() const noexcept { return fd_ >= 0; }
  Status set_baud(std::uint32_t baud) noexcept;

  /// Writes all bytes before the deadline [monotonic ns] or returns timeout / io_error.
  Status write_all(const std::uint8_t* bytes, std::size_t size, std::int64_t deadline_ns) noexcept;
  /// Waits until bytes are available or the deadline passes, then reads all available bytes
  /// (at most `capacity`) in one call.
  ReadResult read_some(std::uint8_t* out, std::size_t capacity, std::int64_t deadline_ns) noexcept;
  /// Drops unread input (stale replies of an earlier transaction).
  void discard_input() noexcept;

  const PortInfo& info() const noexcept { return info_; }
  const PortStats& stats() const noexcept { return stats_; }
  std::uint32_t baud() const noexcept { return info_.baud; }
  int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
  PortInfo info_{};
  PortStats stats_{};
};

}  // namespace dxl
}  // namespace capstep
