// Monotonic time for the transport: every timeout is a deadline on CLOCK_MONOTONIC, never on the
// wall clock (which NTP or a user may step), and wire time follows from the baud rate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ctime>

namespace capstep {
namespace dxl {

/// Nanoseconds on CLOCK_MONOTONIC.
inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

/// Time [ns] to send `bytes` at `baud` with 10 bits per byte (start, 8 data, stop); 0 baud
/// counts as 1 so the result stays finite.
constexpr std::int64_t wire_time_ns(std::size_t bytes, std::uint32_t baud) noexcept {
  const std::uint64_t b = baud == 0 ? 1 : baud;
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(bytes) * 10u * 1000000000u) / b);
}

}  // namespace dxl
}  // namespace capstep
