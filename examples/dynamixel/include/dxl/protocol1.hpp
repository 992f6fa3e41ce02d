// Dynamixel Protocol 1.0 encoding and whole-packet decoding (MX-28 with 1.0 firmware).
//
// Wire format: FF FF | ID | LEN | INST or ERR | params | CHK, LEN = params + 2,
// CHK = ~(ID + LEN + INST + sum of params) & 0xFF. No stuffing. A status packet carries ERR
// (a bitmask, packet.hpp error_bit_p1) where an instruction carries INST, so the decoder must
// be told which one it expects. Bulk read (0x92, MX series): params 00, then LEN ID ADDR per
// servo; addresses and lengths are one byte.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/status.hpp"
#include "dxl/crc.hpp"
#include "dxl/packet.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {
namespace p1 {

inline constexpr std::size_t header_bytes = 4;  ///< FF FF ID LEN
inline constexpr std::size_t max_params = 253;  ///< LEN is one byte: params <= 255 - 2

namespace detail {
constexpr bool valid_target(std::uint8_t id) noexcept {
  return id <= max_servo_id_p1 || id == broadcast_id_p1;
}
inline constexpr Encoded bad{0, Status::invalid_parameter};

/// Writes FF FF ID LEN CODE params CHK for a parameter list given as up to three pieces.
struct Piece {
  const std::uint8_t* data;
  std::size_t size;
};
/// FF FF FE LEN INST for a broadcast with `params` parameter bytes; returns 5.
inline std::size_t broadcast_head(std::uint8_t inst, std::size_t params, std::uint8_t* out) noexcept {
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = broadcast_id_p1;
  out[3] = static_cast<std::uint8_t>(params + 2);
  out[4] = inst;
  return 5;
}

inline Encoded emit(std::uint8_t id, std::uint8_t code, const Piece* pieces, std::size_t n, std::uint8_t* out,
                    std::size_t capacity) noexcept {
  std::size_t params = 0;
  for (std::size_t i = 0; i < n; ++i) params += pieces[i].size;
  if (!valid_target(id) || params > max_params) return bad;
  const std::size_t total = header_bytes + 1 + params + 1;
  if (out == nullptr || total > capacity) return bad;
  std::size_t k = 0;
  out[k++] = 0xFF;
  out[k++] = 0xFF;
  out[k++] = id;
  out[k++] = static_cast<std::uint8_t>(params + 2);
  out[k++] = code;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < pieces[i].size; ++j) out[k++] = pieces[i].data[j];
  }
  out[k] = checksum_p1(out + 2, k - 2);
  return {k + 1, Status::ok};
}
}  // namespace detail

inline Encoded encode_instruction(std::uint8_t id, std::uint8_t inst, const std::uint8_t* params,
                                  std::size_t param_count, std::uint8_t* out, std::size_t capacity) noexcept {
  if (param_count > 0 && params == nullptr) return detail::bad;
  const detail::Piece piece{params, param_count};
  return detail::emit(id, inst, &piece, 1, out, capacity);
}

/// A status packet: ERR bitmask then parameters.
inline Encoded encode_status(std::uint8_t id, std::uint8_t error, const std::uint8_t* params,
                             std::size_t param_count, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, error, params, param_count, out, capacity);
}

inline Encoded encode_ping(std::uint8_t id, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, instruction::ping, nullptr, 0, out, capacity);
}

inline Encoded encode_read(std::uint8_t id, std::uint8_t address, std::uint8_t length, std::uint8_t* out,
                           std::size_t capacity) noexcept {
  if (id > max_servo_id_p1 || length == 0) return detail::bad;
  const std::uint8_t params[2] = {address, length};
  return encode_instruction(id, instruction::read, params, 2, out, capacity);
}

inline Encoded encode_write(std::uint8_t id, std::uint8_t address, const std::uint8_t* data, std::size_t size,
                            std::uint8_t* out, std::size_t capacity) noexcept {
  if (size == 0 || data == nullptr) return detail::bad;
  const detail::Piece pieces[2] = {{&address, 1}, {data, size}};
  return detail::emit(id, instruction::write, pieces, 2, out, capacity);
}

/// Factory reset: Protocol 1.0's has no parameters (no mode: everything is reset, ID too).
inline Encoded encode_factory_reset(std::uint8_t id, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, instruction::factory_reset, nullptr, 0, out, capacity);
}

/// Sync write: params ADDR LEN then ID data per servo; `data` holds count * length bytes.
inline Encoded encode_sync_write(std::uint8_t address, std::uint8_t length, const std::uint8_t* ids,
                                 const std::uint8_t* data, std::size_t count, std::uint8_t* out,
                                 std::size_t capacity) noexcept {
  if (count == 0 || ids == nullptr || data == nullptr || length == 0) return detail::bad;
  const std::size_t params = 2 + count * (1 + std::size_t{length});
  if (params > max_params) return detail::bad;
  const std::size_t total = header_bytes + 1 + params + 1;
  if (out == nullptr || total > capacity) return detail::bad;
  std::size_t k = detail::broadcast_head(instruction::sync_write, params, out);
  out[k++] = address;
  out[k++] = length;
  for (std::size_t i = 0; i < count; ++i) {
    if (ids[i] > max_servo_id_p1) return detail::bad;
    out[k++] = ids[i];
    for (std::size_t j = 0; j < length; ++j) out[k++] = data[i * length + j];
  }
  out[k] = checksum_p1(out + 2, k - 2);
  return {k + 1, Status::ok};
}

/// Bulk read (MX series): params 00, then LEN ID ADDR per item (address and length < 256).
inline Encoded encode_bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* out,
                                std::size_t capacity) noexcept {
  if (count == 0 || items == nullptr) return detail::bad;
  const std::size_t params = 1 + 3 * count;
  if (params > max_params) return detail::bad;
  const std::size_t total = header_bytes + 1 + params + 1;
  if (out == nullptr || total > capacity) return detail::bad;
  std::size_t k = detail::broadcast_head(instruction::bulk_read, params, out);
  out[k++] = 0x00;
  for (std::size_t i = 0; i < count; ++i) {
    const BulkReadItem& item = items[i];
    if (item.id > max_servo_id_p1 || item.length == 0 || item.length > 255 || item.address > 255) {
      return detail::bad;
    }
    out[k++] = static_cast<std::uint8_t>(item.length);
    out[k++] = item.id;
    out[k++] = static_cast<std::uint8_t>(item.address);
  }
  out[k] = checksum_p1(out + 2, k - 2);
  return {k + 1, Status::ok};
}

/// Decodes the packet at bytes[0..available) as a status (`as_status`) or an instruction.
inline p2::Decoded decode(const std::uint8_t* bytes, std::size_t available, bool as_status,
                          Packet& out) noexcept {
  using p2::DecodeError;
  if (available < header_bytes) return {DecodeError::truncated, header_bytes};
  if (bytes[0] != 0xFF || bytes[1] != 0xFF || bytes[2] == 0xFF) return {DecodeError::bad_header, 0};
  const std::size_t len = bytes[3];
  if (len < 2) return {DecodeError::bad_length, 0};
  const std::size_t total = header_bytes + len;
  if (available < total) return {DecodeError::truncated, total};
  if (checksum_p1(bytes + 2, total - 3) != bytes[total - 1]) return {DecodeError::bad_crc, 0};
  out.protocol = Protocol::v1;
  out.is_status = as_status;
  out.id = bytes[2];
  out.instruction = as_status ? instruction::status : bytes[4];
  out.error = as_status ? bytes[4] : 0;
  out.param_count = static_cast<std::uint16_t>(len - 2);
  for (std::size_t i = 0; i < len - 2; ++i) out.params[i] = bytes[5 + i];
  return {DecodeError::none, total};
}

inline p2::Decoded decode_exact(const std::uint8_t* bytes, std::size_t size, bool as_status,
                                Packet& out) noexcept {
  const p2::Decoded d = decode(bytes, size, as_status, out);
  if (d.error == p2::DecodeError::none && d.size != size) return {p2::DecodeError::trailing, 0};
  return d;
}

}  // namespace p1
}  // namespace dxl
}  // namespace capstep
