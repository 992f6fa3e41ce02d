// Independent oracles for the codec tests: a bitwise CRC-16 (no table) and a byte-stuffing
// reference written as "search FF FF FD, insert FD" over a std::vector.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace capstep_dxl_test {

inline std::uint16_t crc16_bitwise(const std::uint8_t* bytes, std::size_t n) {
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int bit = 7; bit >= 0; --bit) {
      const bool in = ((bytes[i] >> bit) & 1u) != 0;
      const bool top = (crc & 0x8000u) != 0;
      crc = static_cast<std::uint16_t>(crc << 1);
      if (in != top) crc ^= 0x8005u;
    }
  }
  return crc;
}

/// Stuffs a Protocol 2.0 region (INST..last parameter).
inline std::vector<std::uint8_t> stuff_reference(const std::vector<std::uint8_t>& region) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < region.size(); ++i) {
    out.push_back(region[i]);
    if (i >= 2 && region[i] == 0xFD && region[i - 1] == 0xFF && region[i - 2] == 0xFF) {
      out.push_back(0xFD);
    }
  }
  return out;
}

/// Whole Protocol 2.0 packet from the reference pieces.
inline std::vector<std::uint8_t> packet_reference(std::uint8_t id, const std::vector<std::uint8_t>& region) {
  const std::vector<std::uint8_t> stuffed = stuff_reference(region);
  std::vector<std::uint8_t> p = {0xFF,
                                 0xFF,
                                 0xFD,
                                 0x00,
                                 id,
                                 static_cast<std::uint8_t>((stuffed.size() + 2) & 0xFF),
                                 static_cast<std::uint8_t>((stuffed.size() + 2) >> 8)};
  p.insert(p.end(), stuffed.begin(), stuffed.end());
  const std::uint16_t crc = crc16_bitwise(p.data(), p.size());
  p.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  p.push_back(static_cast<std::uint8_t>(crc >> 8));
  return p;
}

/// True if `needle` occurs in `hay`.
inline bool contains(const std::vector<std::uint8_t>& hay, const std::uint8_t* needle, std::size_t n) {
  if (n == 0 || n > hay.size()) return n == 0;
  for (std::size_t i = 0; i + n <= hay.size(); ++i) {
    std::size_t k = 0;
    while (k < n && hay[i + k] == needle[k]) ++k;
    if (k == n) return true;
  }
  return false;
}

}  // namespace capstep_dxl_test
