// What a servo checks in an instruction's parameters before it carries it out, for the bus
// simulator (and its tests): the parameter count and layout each instruction takes, its fixed
// values (factory reset mode, Clear's P1 and fixed bytes) and zero lengths. Addresses against
// the control table are the simulator's to check, where it touches the table.
//
// The answer is a Protocol 2.0 error number (e-manual): data length error for a parameter
// count or layout the instruction does not take, data range error for a value it does not
// accept, instruction error for an instruction the protocol (or model) does not have.
// Protocol 1.0 has error bits instead: p1_error_bits() maps the number.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/packet.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {
namespace sim {

namespace detail {
/// ADDR LEN (`head` bytes: 2 + 2 in 2.0, 1 + 1 in 1.0), then one or more blocks of `block`
/// bytes (the ID), each followed by LEN data bytes when `data_per_id` (sync write), nothing
/// left over.
inline std::uint8_t check_sync(const Packet& p, std::size_t head, std::size_t block,
                               bool data_per_id) noexcept {
  const std::size_t n = p.param_count;
  if (n < head + block) return error_number_p2::data_length;
  const std::size_t length = read_le(p.params + head / 2, head / 2);
  if (length == 0) return error_number_p2::data_range;
  const std::size_t stride = block + (data_per_id ? length : 0);
  if ((n - head) % stride != 0) return error_number_p2::data_length;
  return error_number_p2::none;
}

/// 2.0 bulk read: blocks of ID ADDR_L ADDR_H LEN_L LEN_H; bulk write: the same plus LEN data.
inline std::uint8_t check_bulk_p2(const Packet& p, bool with_data) noexcept {
  const std::size_t n = p.param_count;
  if (n == 0) return error_number_p2::data_length;
  std::size_t at = 0;
  while (at < n) {
    if (at + 5 > n) return error_number_p2::data_length;
    const std::size_t length = read_le(p.params + at + 3, 2);
    if (length == 0) return error_number_p2::data_range;
    at += 5 + (with_data ? length : 0);
  }
  return at == n ? error_number_p2::none : error_number_p2::data_length;
}

/// Address then at least one data byte (write, reg write).
inline std::uint8_t check_address_data(const Packet& p, std::size_t address_bytes) noexcept {
  return p.param_count > address_bytes ? error_number_p2::none : error_number_p2::data_length;
}

inline std::uint8_t check_count(const Packet& p, std::size_t count) noexcept {
  return p.param_count == count ? error_number_p2::none : error_number_p2::data_length;
}

inline std::uint8_t check_read(const Packet& p, std::size_t field_bytes) noexcept {
  if (p.param_count != 2 * field_bytes) return error_number_p2::data_length;
  return read_le(p.params + field_bytes, field_bytes) == 0 ? error_number_p2::data_range
                                                           : error_number_p2::none;
}
}  // namespace detail

/// Whether Protocol 1.0 (MX series) has the instruction: no reboot, clear, sync read, bulk
/// write or fast reads.
constexpr bool in_protocol1(std::uint8_t inst) noexcept {
  return inst == instruction::ping || inst == instruction::read || inst == instruction::write ||
         inst == instruction::reg_write || inst == instruction::action ||
         inst == instruction::factory_reset || inst == instruction::sync_write ||
         inst == instruction::bulk_read;
}

namespace detail {
/// 2.0 factory reset: one mode byte, FF (all), 01 (all but ID) or 02 (all but ID and baud).
inline std::uint8_t check_factory_reset_p2(const Packet& p) noexcept {
  if (p.param_count != 1) return error_number_p2::data_length;
  const std::uint8_t mode = p.params[0];
  return mode == 0xFF || mode == 0x01 || mode == 0x02 ? error_number_p2::none : error_number_p2::data_range;
}

/// Clear: P1 then that kind's fixed four bytes.
inline std::uint8_t check_clear(const Packet& p) noexcept {
  if (p.param_count != 1 + p2::clear_key_bytes) return error_number_p2::data_length;
  const std::uint8_t* key = p2::clear_key(p.params[0]);
  if (key == nullptr) return error_number_p2::data_range;
  for (std::size_t i = 0; i < p2::clear_key_bytes; ++i) {
    if (p.params[1 + i] != key[i]) return error_number_p2::data_range;
  }
  return error_number_p2::none;
}

/// 1.0 bulk read (MX): 00, then LEN ID ADDR per servo.
inline std::uint8_t check_bulk_read_p1(const Packet& p) noexcept {
  const std::size_t n = p.param_count;
  if (n < 4 || (n - 1) % 3 != 0) return error_number_p2::data_length;
  if (p.params[0] != 0x00) return error_number_p2::data_range;
  for (std::size_t at = 1; at < n; at += 3) {
    if (p.params[at] == 0) return error_number_p2::data_range;  // LEN
  }
  return error_number_p2::none;
}
}  // namespace detail

/// The error number (Protocol 2.0 numbering) a servo answers `p` with before carrying it out;
/// 0: accepted. Addresses and lengths are 2 bytes in 2.0, 1 in 1.0.
inline std::uint8_t check_instruction(Protocol protocol, const Packet& p) noexcept {
  const bool v2 = protocol == Protocol::v2;
  if (!v2 && !in_protocol1(p.instruction)) return error_number_p2::instruction;
  const std::size_t field = v2 ? 2 : 1;
  switch (p.instruction) {
    case instruction::ping:
    case instruction::action:
    case instruction::reboot: return detail::check_count(p, 0);
    case instruction::read: return detail::check_read(p, field);
    case instruction::write:
    case instruction::reg_write: return detail::check_address_data(p, field);
    case instruction::factory_reset:  // 1.0's takes no mode
      return v2 ? detail::check_factory_reset_p2(p) : detail::check_count(p, 0);
    case instruction::clear: return detail::check_clear(p);
    case instruction::sync_read:
    case instruction::fast_sync_read: return detail::check_sync(p, 2 * field, 1, false);
    case instruction::sync_write: return detail::check_sync(p, 2 * field, 1, true);
    case instruction::bulk_read: return v2 ? detail::check_bulk_p2(p, false) : detail::check_bulk_read_p1(p);
    case instruction::fast_bulk_read: return detail::check_bulk_p2(p, false);
    case instruction::bulk_write: return detail::check_bulk_p2(p, true);
    default: return error_number_p2::instruction;
  }
}

/// Protocol 1.0 has no error numbers: a value out of range sets the range bit, everything
/// else the instruction bit (e-manual: "undefined instruction", e.g. a wrong layout).
constexpr std::uint8_t p1_error_bits(std::uint8_t number_p2) noexcept {
  if (number_p2 == error_number_p2::none) return 0;
  return number_p2 == error_number_p2::data_range || number_p2 == error_number_p2::data_limit
             ? error_bit_p1::range
             : error_bit_p1::instruction;
}

}  // namespace sim
}  // namespace dxl
}  // namespace capstep
