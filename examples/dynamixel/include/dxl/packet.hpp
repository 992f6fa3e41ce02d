// Dynamixel packet vocabulary shared by both protocols: instruction codes, the decoded packet,
// status error decoding (Protocol 2.0 error number + alert bit, Protocol 1.0 bitmask).
#pragma once

#include <cstddef>
#include <cstdint>

namespace capstep {
namespace dxl {

enum class Protocol : std::uint8_t { v1 = 1, v2 = 2 };

/// Instruction codes (Protocol 2.0 numbering; 1.0 uses the same codes for the ones it has).
namespace instruction {
inline constexpr std::uint8_t ping = 0x01;
inline constexpr std::uint8_t read = 0x02;
inline constexpr std::uint8_t write = 0x03;
inline constexpr std::uint8_t reg_write = 0x04;
inline constexpr std::uint8_t action = 0x05;
inline constexpr std::uint8_t factory_reset = 0x06;
inline constexpr std::uint8_t reboot = 0x08;
inline constexpr std::uint8_t clear = 0x10;
inline constexpr std::uint8_t backup = 0x20;
inline constexpr std::uint8_t status = 0x55;
inline constexpr std::uint8_t sync_read = 0x82;
inline constexpr std::uint8_t sync_write = 0x83;
inline constexpr std::uint8_t fast_sync_read = 0x8A;
inline constexpr std::uint8_t bulk_read = 0x92;
inline constexpr std::uint8_t bulk_write = 0x93;
inline constexpr std::uint8_t fast_bulk_read = 0x9A;
}  // namespace instruction

/// A short name for an instruction code ("ping", "sync_read", ...), "unknown" otherwise.
constexpr const char* instruction_name(std::uint8_t code) noexcept {
  switch (code) {
    case instruction::ping: return "ping";
    case instruction::read: return "read";
    case instruction::write: return "write";
    case instruction::reg_write: return "reg_write";
    case instruction::action: return "action";
    case instruction::factory_reset: return "factory_reset";
    case instruction::reboot: return "reboot";
    case instruction::clear: return "clear";
    case instruction::backup: return "control_table_backup";
    case instruction::status: return "status";
    case instruction::sync_read: return "sync_read";
    case instruction::sync_write: return "sync_write";
    case instruction::fast_sync_read: return "fast_sync_read";
    case instruction::bulk_read: return "bulk_read";
    case instruction::bulk_write: return "bulk_write";
    case instruction::fast_bulk_read: return "fast_bulk_read";
    default: return "unknown";
  }
}

inline constexpr std::uint8_t broadcast_id_p2 = 0xFE;
inline constexpr std::uint8_t broadcast_id_p1 = 0xFE;
inline constexpr std::uint8_t max_servo_id_p2 = 252;  ///< 253 (0xFD) and 255 are not IDs
inline constexpr std::uint8_t max_servo_id_p1 = 253;

/// Largest packet (on the wire, stuffed) this codec handles; longer LEN fields are rejected as
/// impossible. 20 servos' sync write of 16 bytes each is 14 + 20 * 17 = 354 bytes.
inline constexpr std::size_t max_packet_bytes = 1024;

/// One decoded packet, parameters with stuffing removed. For a status packet `instruction` is
/// 0x55 (Protocol 2.0) or 0x55 by convention (Protocol 1.0, whose status has no instruction
/// byte) and `error` holds the ERR byte; for an instruction packet `error` is 0.
struct Packet {
  Protocol protocol = Protocol::v2;
  bool is_status = false;
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::uint8_t error = 0;
  std::uint16_t param_count = 0;
  std::uint8_t params[max_packet_bytes] = {};
};

/// Protocol 2.0 status ERR byte: bit 7 alert (read Hardware Error Status), bits 0-6 a number.
struct ErrorP2 {
  bool alert;
  std::uint8_t number;  ///< 0 none, 1 result fail ... 7 access error
};
constexpr ErrorP2 decode_error_p2(std::uint8_t err) noexcept {
  return {(err & 0x80u) != 0, static_cast<std::uint8_t>(err & 0x7Fu)};
}
/// Protocol 2.0 status error numbers (ERR bits 0-6).
namespace error_number_p2 {
inline constexpr std::uint8_t none = 0;
inline constexpr std::uint8_t result_fail = 1;  ///< could not carry it out (e.g. clear while moving)
inline constexpr std::uint8_t instruction = 2;  ///< undefined instruction, or action without reg write
inline constexpr std::uint8_t crc = 3;
inline constexpr std::uint8_t data_range = 4;   ///< a value (or address) outside what is allowed
inline constexpr std::uint8_t data_length = 5;  ///< fewer (or more) bytes than the instruction takes
inline constexpr std::uint8_t data_limit = 6;
inline constexpr std::uint8_t access = 7;
}  // namespace error_number_p2
constexpr const char* error_number_name_p2(std::uint8_t number) noexcept {
  switch (number) {
    case error_number_p2::none: return "none";
    case error_number_p2::result_fail: return "result_fail";
    case error_number_p2::instruction: return "instruction_error";
    case error_number_p2::crc: return "crc_error";
    case error_number_p2::data_range: return "data_range_error";
    case error_number_p2::data_length: return "data_length_error";
    case error_number_p2::data_limit: return "data_limit_error";
    case error_number_p2::access: return "access_error";
    default: return "unknown";
  }
}

/// Protocol 1.0 status ERR bits.
namespace error_bit_p1 {
inline constexpr std::uint8_t input_voltage = 1u << 0;
inline constexpr std::uint8_t angle_limit = 1u << 1;
inline constexpr std::uint8_t overheating = 1u << 2;
inline constexpr std::uint8_t range = 1u << 3;
inline constexpr std::uint8_t checksum = 1u << 4;
inline constexpr std::uint8_t overload = 1u << 5;
inline constexpr std::uint8_t instruction = 1u << 6;
}  // namespace error_bit_p1

/// Hardware Error Status bits (Protocol 2.0 firmware, address 70).
namespace hardware_error_bit {
inline constexpr std::uint8_t input_voltage = 1u << 0;
inline constexpr std::uint8_t overheating = 1u << 2;
inline constexpr std::uint8_t motor_encoder = 1u << 3;
inline constexpr std::uint8_t electrical_shock = 1u << 4;
inline constexpr std::uint8_t overload = 1u << 5;
}  // namespace hardware_error_bit

/// Little-endian helpers (Dynamixel is little-endian on the wire).
constexpr std::uint32_t read_le(const std::uint8_t* bytes, std::size_t size) noexcept {
  std::uint32_t value = 0;
  for (std::size_t i = size; i > 0; --i) value = (value << 8) | bytes[i - 1];
  return value;
}
constexpr void write_le(std::uint32_t value, std::uint8_t* bytes, std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) bytes[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
/// A `size`-byte two's-complement field as a signed value.
constexpr std::int32_t read_le_signed(const std::uint8_t* bytes, std::size_t size) noexcept {
  const std::uint32_t raw = read_le(bytes, size);
  if (size >= 4) return static_cast<std::int32_t>(raw);
  const std::uint32_t sign = 1u << (8 * size - 1);
  return static_cast<std::int32_t>(raw ^ sign) - static_cast<std::int32_t>(sign);
}

}  // namespace dxl
}  // namespace capstep
