#include "text.hpp"

#include <cmath>

#include "board.hpp"

namespace capstep_fw {

Line& Line::text(const char* s) noexcept {
  while (*s) put(*s++);
  return *this;
}

Line& Line::number(std::uint64_t value) noexcept {
  char digits[20];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0);
  while (n > 0) put(digits[--n]);
  return *this;
}

Line& Line::signed_number(std::int64_t value) noexcept {
  if (value < 0) {
    put('-');
    return number(static_cast<std::uint64_t>(-(value + 1)) + 1);
  }
  return number(static_cast<std::uint64_t>(value));
}

Line& Line::fixed(float value, int decimals) noexcept {
  if (!std::isfinite(value)) return text(std::isnan(value) ? "nan" : "inf");
  if (value < 0.0f) {
    put('-');
    value = -value;
  }
  if (value >= 1e9f) return text(">1e9");
  std::uint64_t scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  const auto scaled = static_cast<std::uint64_t>(value * static_cast<float>(scale) + 0.5f);
  number(scaled / scale);
  if (decimals > 0) {
    put('.');
    std::uint64_t frac = scaled % scale;
    for (std::uint64_t digit = scale / 10; digit > 0; digit /= 10) {
      put(static_cast<char>('0' + (frac / digit) % 10));
    }
  }
  return *this;
}

Line& Line::scientific(float value) noexcept {
  if (!std::isfinite(value)) return text(std::isnan(value) ? "nan" : "inf");
  if (value < 0.0f) {
    put('-');
    value = -value;
  }
  int exponent = 0;
  if (value != 0.0f) {
    while (value >= 10.0f) {
      value /= 10.0f;
      ++exponent;
    }
    while (value < 1.0f) {
      value *= 10.0f;
      --exponent;
    }
  }
  fixed(value, 6);
  put('e');
  put(exponent < 0 ? '-' : '+');
  const int e = exponent < 0 ? -exponent : exponent;
  put(static_cast<char>('0' + e / 10));
  put(static_cast<char>('0' + e % 10));
  return *this;
}

Line& Line::pad_to(std::size_t column) noexcept {
  while (length_ < column && length_ + 2 < sizeof(buffer_)) put(' ');
  return *this;
}

Line& Line::right(std::size_t width, std::uint64_t value) noexcept {
  std::size_t digits = 1;
  for (std::uint64_t v = value; v >= 10; v /= 10) ++digits;
  for (; digits < width; ++digits) put(' ');
  return number(value);
}

void Line::print() noexcept {
  buffer_[length_++] = '\n';
  buffer_[length_] = '\0';
  write(buffer_);
  length_ = 0;
}

}  // namespace capstep_fw
