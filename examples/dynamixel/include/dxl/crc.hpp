// Dynamixel integrity checks: the Protocol 2.0 CRC-16 and the Protocol 1.0 checksum.
//
// CRC-16 as the e-manual specifies it: polynomial 0x8005, initial value 0, no reflection, no
// final XOR (the CRC-16/BUYPASS parameters; check value CRC("123456789") = 0xFEE8), computed
// MSB first with a 256-entry table built at compile time. The table-free bitwise form is the
// tests' oracle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace capstep {
namespace dxl {
namespace detail {

constexpr std::array<std::uint16_t, 256> make_crc16_table() noexcept {
  std::array<std::uint16_t, 256> table{};
  for (std::uint32_t byte = 0; byte < 256; ++byte) {
    std::uint32_t crc = byte << 8;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 0x8000u) ? (crc << 1) ^ 0x8005u : crc << 1;
    table[byte] = static_cast<std::uint16_t>(crc & 0xFFFFu);
  }
  return table;
}

inline constexpr std::array<std::uint16_t, 256> crc16_table = make_crc16_table();

}  // namespace detail

/// Continues a CRC-16 over `size` more bytes (start with crc = 0).
constexpr std::uint16_t crc16_update(std::uint16_t crc, const std::uint8_t* bytes,
                                     std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) {
    const auto index = static_cast<std::uint8_t>((crc >> 8) ^ bytes[i]);
    crc = static_cast<std::uint16_t>((crc << 8) ^ detail::crc16_table[index]);
  }
  return crc;
}

/// CRC-16 of a whole buffer.
constexpr std::uint16_t crc16(const std::uint8_t* bytes, std::size_t size) noexcept {
  return crc16_update(0, bytes, size);
}

/// Protocol 1.0 checksum: ~(ID + LEN + INST/ERR + sum of parameters) & 0xFF, over the bytes
/// after the two FF header bytes and before the checksum itself.
constexpr std::uint8_t checksum_p1(const std::uint8_t* bytes, std::size_t size) noexcept {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < size; ++i) sum += bytes[i];
  return static_cast<std::uint8_t>(~sum & 0xFFu);
}

}  // namespace dxl
}  // namespace capstep
