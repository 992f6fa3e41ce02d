// A fixed-capacity line buffer for the firmware's output (no printf: newlib's pulls in the heap).
#pragma once

#include <cstddef>
#include <cstdint>

namespace capstep_fw {

class Line {
 public:
  Line& text(const char* s) noexcept;
  Line& number(std::uint64_t value) noexcept;
  Line& signed_number(std::int64_t value) noexcept;
  /// value with `decimals` digits after the point (|value| < 1e9), e.g. 0.013.
  Line& fixed(float value, int decimals) noexcept;
  /// value as d.dddddde+XX (any finite float; "nan"/"inf" otherwise).
  Line& scientific(float value) noexcept;
  /// Pads with spaces to `column`; right() writes `value` right-aligned in `width` columns.
  Line& pad_to(std::size_t column) noexcept;
  Line& right(std::size_t width, std::uint64_t value) noexcept;
  /// Writes the line and a newline through semihosting, then clears it.
  void print() noexcept;

 private:
  void put(char c) noexcept {
    if (length_ + 2 < sizeof(buffer_)) buffer_[length_++] = c;  // room for '\n' and NUL
  }
  char buffer_[192] = {};
  std::size_t length_ = 0;
};

}  // namespace capstep_fw
