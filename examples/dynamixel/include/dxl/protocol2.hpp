// Dynamixel Protocol 2.0 encoding (with byte stuffing) and whole-packet decoding.
//
// Wire format: FF FF FD 00 | ID | LEN_L LEN_H | INST | params | CRC_L CRC_H, where LEN counts
// INST + (stuffed) params + 2, and the CRC covers everything from the first FF through the last
// stuffed parameter. Stuffing: in the region INST..last parameter, after every FF FF FD one FD
// is inserted; a receiver drops the FD that follows each FF FF FD in that region. Decoding is
// strict: an FF FF FD in the region that is not followed by FD is a header inside a packet and
// the packet is rejected, so decode(bytes) = p implies encode(p) = bytes.
//
// Exception (e-manual, fast sync/bulk read): the status packet with ID 0xFE that answers a fast
// read is not stuffed, so it is encoded and decoded without stuffing.
//
// Every encoder writes into a caller buffer and returns the byte count with a Status:
// invalid_parameter for a bad ID, an empty group, or a buffer (or max_packet_bytes) too small.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/status.hpp"
#include "dxl/crc.hpp"
#include "dxl/packet.hpp"

namespace capstep {
namespace dxl {

/// Bytes written by an encoder; size 0 unless status == ok.
struct Encoded {
  std::size_t size;
  Status status;
};

/// One servo of a bulk read / fast bulk read.
struct BulkReadItem {
  std::uint8_t id;
  std::uint16_t address;
  std::uint16_t length;
};

/// One servo of a bulk write: `length` bytes at `data`.
struct BulkWriteItem {
  std::uint8_t id;
  std::uint16_t address;
  std::uint16_t length;
  const std::uint8_t* data;
};

namespace p2 {

inline constexpr std::size_t header_bytes = 7;     ///< FF FF FD 00 ID LEN_L LEN_H
inline constexpr std::size_t overhead_bytes = 10;  ///< header + INST + CRC (no params)

/// Builds one packet in place: header, then bytes appended with on-the-fly stuffing, then
/// finish() writes LEN and the CRC. Never writes past `capacity`.
class PacketBuilder {
 public:
  PacketBuilder(std::uint8_t* out, std::size_t capacity, std::uint8_t id, std::uint8_t inst,
                bool stuffing = true) noexcept
      : out_(out), capacity_(capacity < max_packet_bytes ? capacity : max_packet_bytes), stuffing_(stuffing) {
    const std::uint8_t head[header_bytes] = {0xFF, 0xFF, 0xFD, 0x00, id, 0, 0};
    for (std::uint8_t b : head) raw(b);
    append(inst);
  }
  void append(std::uint8_t byte) noexcept {
    raw(byte);
    if (!stuffing_) return;
    if (byte == 0xFD && ff_run_ >= 2) {
      raw(0xFD);
      ff_run_ = 0;
    } else {
      ff_run_ = byte == 0xFF ? ff_run_ + 1 : 0;
    }
  }
  void append(const std::uint8_t* bytes, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) append(bytes[i]);
  }
  void append_le(std::uint32_t value, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) append(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  /// Writes LEN and CRC; returns the packet size or invalid_parameter on overflow.
  Encoded finish() noexcept {
    const std::size_t len = size_ - header_bytes + 2;
    if (overflow_ || size_ + 2 > capacity_) return {0, Status::invalid_parameter};
    out_[5] = static_cast<std::uint8_t>(len & 0xFF);
    out_[6] = static_cast<std::uint8_t>(len >> 8);
    const std::uint16_t crc = crc16(out_, size_);
    out_[size_++] = static_cast<std::uint8_t>(crc & 0xFF);
    out_[size_++] = static_cast<std::uint8_t>(crc >> 8);
    return {size_, Status::ok};
  }

 private:
  void raw(std::uint8_t byte) noexcept {
    if (size_ < capacity_) {
      out_[size_++] = byte;
    } else {
      overflow_ = true;
    }
  }
  std::uint8_t* out_;
  std::size_t capacity_;
  std::size_t size_ = 0;
  int ff_run_ = 0;
  bool stuffing_;
  bool overflow_ = false;
};

namespace detail {
constexpr bool valid_target(std::uint8_t id) noexcept {
  return id <= max_servo_id_p2 || id == broadcast_id_p2;
}
constexpr bool valid_servo(std::uint8_t id) noexcept { return id <= max_servo_id_p2; }
inline constexpr Encoded bad{0, Status::invalid_parameter};
}  // namespace detail

/// Any instruction with raw parameters (stuffed as needed).
inline Encoded encode_instruction(std::uint8_t id, std::uint8_t inst, const std::uint8_t* params,
                                  std::size_t param_count, std::uint8_t* out, std::size_t capacity) noexcept {
  if (!detail::valid_target(id) || (param_count > 0 && params == nullptr)) return detail::bad;
  PacketBuilder b(out, capacity, id, inst);
  b.append(params, param_count);
  return b.finish();
}

/// A status packet (what a servo sends): ERR then parameters. `stuffing` false only for the
/// reply to a fast sync/bulk read.
inline Encoded encode_status(std::uint8_t id, std::uint8_t error, const std::uint8_t* params,
                             std::size_t param_count, std::uint8_t* out, std::size_t capacity,
                             bool stuffing = true) noexcept {
  if (!detail::valid_target(id) || (param_count > 0 && params == nullptr)) return detail::bad;
  PacketBuilder b(out, capacity, id, instruction::status, stuffing);
  b.append(error);
  b.append(params, param_count);
  return b.finish();
}

inline Encoded encode_ping(std::uint8_t id, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, instruction::ping, nullptr, 0, out, capacity);
}

inline Encoded encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length, std::uint8_t* out,
                           std::size_t capacity) noexcept {
  if (!detail::valid_servo(id)) return detail::bad;
  PacketBuilder b(out, capacity, id, instruction::read);
  b.append_le(address, 2);
  b.append_le(length, 2);
  return b.finish();
}

namespace detail {
inline Encoded encode_address_data(std::uint8_t id, std::uint8_t inst, std::uint16_t address,
                                   const std::uint8_t* data, std::size_t size, std::uint8_t* out,
                                   std::size_t capacity) noexcept {
  if (!valid_target(id) || size == 0 || data == nullptr) return bad;
  PacketBuilder b(out, capacity, id, inst);
  b.append_le(address, 2);
  b.append(data, size);
  return b.finish();
}
}  // namespace detail

inline Encoded encode_write(std::uint8_t id, std::uint16_t address, const std::uint8_t* data,
                            std::size_t size, std::uint8_t* out, std::size_t capacity) noexcept {
  return detail::encode_address_data(id, instruction::write, address, data, size, out, capacity);
}

inline Encoded encode_reg_write(std::uint8_t id, std::uint16_t address, const std::uint8_t* data,
                                std::size_t size, std::uint8_t* out, std::size_t capacity) noexcept {
  return detail::encode_address_data(id, instruction::reg_write, address, data, size, out, capacity);
}

inline Encoded encode_action(std::uint8_t id, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, instruction::action, nullptr, 0, out, capacity);
}

inline Encoded encode_reboot(std::uint8_t id, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_instruction(id, instruction::reboot, nullptr, 0, out, capacity);
}

/// Factory reset; mode 0xFF resets everything, 0x01 all but ID, 0x02 all but ID and baud rate.
inline Encoded encode_factory_reset(std::uint8_t id, std::uint8_t mode, std::uint8_t* out,
                                    std::size_t capacity) noexcept {
  if (mode != 0xFF && mode != 0x01 && mode != 0x02) return detail::bad;
  return encode_instruction(id, instruction::factory_reset, &mode, 1, out, capacity);
}

/// What Clear (0x10) resets: its P1. Each kind must be followed by its fixed four bytes, so a
/// stray byte cannot clear anything.
enum class ClearKind : std::uint8_t {
  multi_turn = 0x01,  ///< present position back into one turn (0-4095); only while stopped
  error = 0x02,       ///< error clear
};
inline constexpr std::size_t clear_key_bytes = 4;
inline constexpr std::uint8_t clear_multi_turn_key[clear_key_bytes] = {0x44, 0x58, 0x4C, 0x22};
inline constexpr std::uint8_t clear_error_key[clear_key_bytes] = {0x45, 0x52, 0x43, 0x4C};

/// The fixed bytes that follow Clear's P1, nullptr for a P1 that is no ClearKind.
constexpr const std::uint8_t* clear_key(std::uint8_t p1) noexcept {
  return p1 == static_cast<std::uint8_t>(ClearKind::multi_turn) ? clear_multi_turn_key
         : p1 == static_cast<std::uint8_t>(ClearKind::error)    ? clear_error_key
                                                                : nullptr;
}

/// Clear: P1 = kind, then its fixed four bytes.
inline Encoded encode_clear(std::uint8_t id, ClearKind kind, std::uint8_t* out,
                            std::size_t capacity) noexcept {
  const std::uint8_t p1 = static_cast<std::uint8_t>(kind);
  const std::uint8_t* key = clear_key(p1);
  if (key == nullptr) return detail::bad;
  const std::uint8_t params[1 + clear_key_bytes] = {p1, key[0], key[1], key[2], key[3]};
  return encode_instruction(id, instruction::clear, params, sizeof params, out, capacity);
}

namespace detail {
inline Encoded encode_group_read(std::uint8_t inst, std::uint16_t address, std::uint16_t length,
                                 const std::uint8_t* ids, std::size_t count, std::uint8_t* out,
                                 std::size_t capacity) noexcept {
  if (count == 0 || ids == nullptr || length == 0) return bad;
  for (std::size_t i = 0; i < count; ++i) {
    if (!valid_servo(ids[i])) return bad;
  }
  PacketBuilder b(out, capacity, broadcast_id_p2, inst);
  b.append_le(address, 2);
  b.append_le(length, 2);
  b.append(ids, count);
  return b.finish();
}
inline Encoded encode_group_bulk_read(std::uint8_t inst, const BulkReadItem* items, std::size_t count,
                                      std::uint8_t* out, std::size_t capacity) noexcept {
  if (count == 0 || items == nullptr) return bad;
  PacketBuilder b(out, capacity, broadcast_id_p2, inst);
  for (std::size_t i = 0; i < count; ++i) {
    if (!valid_servo(items[i].id) || items[i].length == 0) return bad;
    b.append(items[i].id);
    b.append_le(items[i].address, 2);
    b.append_le(items[i].length, 2);
  }
  return b.finish();
}
}  // namespace detail

/// Sync read of `length` bytes at `address` from each of `ids` (broadcast).
inline Encoded encode_sync_read(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                                std::size_t count, std::uint8_t* out, std::size_t capacity) noexcept {
  return detail::encode_group_read(instruction::sync_read, address, length, ids, count, out, capacity);
}

/// Fast sync read: same request layout, one combined reply (see fast_reply.hpp).
inline Encoded encode_fast_sync_read(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                                     std::size_t count, std::uint8_t* out, std::size_t capacity) noexcept {
  return detail::encode_group_read(instruction::fast_sync_read, address, length, ids, count, out, capacity);
}

/// Sync write: `data` holds count * length bytes, servo i's at data + i * length.
inline Encoded encode_sync_write(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                                 const std::uint8_t* data, std::size_t count, std::uint8_t* out,
                                 std::size_t capacity) noexcept {
  if (count == 0 || ids == nullptr || data == nullptr || length == 0) return detail::bad;
  PacketBuilder b(out, capacity, broadcast_id_p2, instruction::sync_write);
  b.append_le(address, 2);
  b.append_le(length, 2);
  for (std::size_t i = 0; i < count; ++i) {
    if (!detail::valid_servo(ids[i])) return detail::bad;
    b.append(ids[i]);
    b.append(data + i * length, length);
  }
  return b.finish();
}

inline Encoded encode_bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* out,
                                std::size_t capacity) noexcept {
  return detail::encode_group_bulk_read(instruction::bulk_read, items, count, out, capacity);
}

inline Encoded encode_fast_bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* out,
                                     std::size_t capacity) noexcept {
  return detail::encode_group_bulk_read(instruction::fast_bulk_read, items, count, out, capacity);
}

inline Encoded encode_bulk_write(const BulkWriteItem* items, std::size_t count, std::uint8_t* out,
                                 std::size_t capacity) noexcept {
  if (count == 0 || items == nullptr) return detail::bad;
  PacketBuilder b(out, capacity, broadcast_id_p2, instruction::bulk_write);
  for (std::size_t i = 0; i < count; ++i) {
    const BulkWriteItem& item = items[i];
    if (!detail::valid_servo(item.id) || item.length == 0 || item.data == nullptr) {
      return detail::bad;
    }
    b.append(item.id);
    b.append_le(item.address, 2);
    b.append_le(item.length, 2);
    b.append(item.data, item.length);
  }
  return b.finish();
}

/// Why a byte sequence is not one valid packet.
enum class DecodeError : std::uint8_t {
  none = 0,
  truncated,     ///< fewer bytes than the header or LEN announce
  bad_header,    ///< does not start with FF FF FD 00, or the ID is 0xFD / 0xFF
  bad_length,    ///< LEN too small for the packet kind, or above max_packet_bytes
  bad_crc,       ///< CRC over the stuffed bytes does not match
  bad_stuffing,  ///< FF FF FD inside the packet not followed by the stuffing FD
  trailing,      ///< bytes after the packet (decode_exact only)
};

constexpr const char* to_string(DecodeError e) noexcept {
  switch (e) {
    case DecodeError::none: return "none";
    case DecodeError::truncated: return "truncated";
    case DecodeError::bad_header: return "bad_header";
    case DecodeError::bad_length: return "bad_length";
    case DecodeError::bad_crc: return "bad_crc";
    case DecodeError::bad_stuffing: return "bad_stuffing";
    case DecodeError::trailing: return "trailing";
  }
  return "unknown";
}

/// Result of decoding the packet at the start of a buffer. `size` is its length on the wire
/// when ok, else the bytes needed (truncated) or 0.
struct Decoded {
  DecodeError error;
  std::size_t size;
};

/// Decodes the packet at bytes[0..available): checks header, LEN, CRC over the stuffed bytes,
/// then removes the stuffing into `out`. Reads nothing outside [bytes, bytes + available).
inline Decoded decode(const std::uint8_t* bytes, std::size_t available, Packet& out) noexcept {
  if (available < header_bytes) return {DecodeError::truncated, header_bytes};
  if (bytes[0] != 0xFF || bytes[1] != 0xFF || bytes[2] != 0xFD || bytes[3] != 0x00) {
    return {DecodeError::bad_header, 0};
  }
  const std::uint8_t id = bytes[4];
  if (!detail::valid_target(id)) return {DecodeError::bad_header, 0};
  const std::size_t len = static_cast<std::size_t>(bytes[5]) | (std::size_t{bytes[6]} << 8);
  const std::size_t total = header_bytes + len;
  if (len < 3 || total > max_packet_bytes) return {DecodeError::bad_length, 0};
  if (available < total) return {DecodeError::truncated, total};
  const std::uint8_t inst = bytes[header_bytes];
  const bool is_status = inst == instruction::status;
  if (is_status && len < 4) return {DecodeError::bad_length, 0};
  const std::uint16_t sent = static_cast<std::uint16_t>(bytes[total - 2] | (bytes[total - 1] << 8));
  if (crc16(bytes, total - 2) != sent) return {DecodeError::bad_crc, 0};
  // Unstuff INST..last parameter; the fast-read reply (status from 0xFE) is not stuffed.
  const bool stuffed = !(is_status && id == broadcast_id_p2);
  std::size_t count = 0;
  int ff_run = 0;
  std::uint8_t error = 0;
  bool have_error = !is_status;
  for (std::size_t i = header_bytes; i < total - 2; ++i) {  // from INST, as the sender stuffs
    const std::uint8_t b = bytes[i];
    if (stuffed) {
      if (ff_run >= 3) {  // the previous three bytes were FF FF FD: this must be the stuffing
        if (b != 0xFD) return {DecodeError::bad_stuffing, 0};
        ff_run = 0;
        continue;
      }
      ff_run = b == 0xFF ? (ff_run < 2 ? ff_run + 1 : 2) : (b == 0xFD && ff_run == 2 ? 3 : 0);
    }
    if (i == header_bytes) continue;  // INST
    if (!have_error) {
      error = b;
      have_error = true;
    } else {
      out.params[count++] = b;
    }
  }
  if (stuffed && ff_run >= 3) return {DecodeError::bad_stuffing, 0};  // stuffing FD missing
  out.protocol = Protocol::v2;
  out.is_status = is_status;
  out.id = id;
  out.instruction = inst;
  out.error = error;
  out.param_count = static_cast<std::uint16_t>(count);
  return {DecodeError::none, total};
}

/// decode() that also demands the buffer hold exactly one packet.
inline Decoded decode_exact(const std::uint8_t* bytes, std::size_t size, Packet& out) noexcept {
  const Decoded d = decode(bytes, size, out);
  if (d.error == DecodeError::none && d.size != size) return {DecodeError::trailing, 0};
  return d;
}

}  // namespace p2
}  // namespace dxl
}  // namespace capstep
