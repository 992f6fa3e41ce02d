// The reply to a Protocol 2.0 fast sync read / fast bulk read (X-series firmware 45+).
//
// One status packet from ID 0xFE, not stuffed:
//   FF FF FD 00 FE LEN_L LEN_H 55 | ERR ID data CRC | ERR ID data CRC | ...
// where each block's CRC is the CRC-16 of every byte from the first FF through that block's
// data (so it covers the earlier blocks' CRC bytes too) and the last block's CRC is the packet
// CRC; LEN = 1 + sum(data_i + 4). Each servo appends its block on the bus, so when one servo is
// silent its block is missing, the packet ends short of LEN, and the blocks after the gap carry
// CRCs of the bytes really sent. The scanner below therefore takes each block's ID from the
// block, checks its running CRC, and never needs the packet to be complete: one missing or
// corrupt servo costs its own data only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dxl/status.hpp"
#include "dxl/crc.hpp"
#include "dxl/packet.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {
namespace fast {

inline constexpr std::size_t header_bytes = 8;    ///< FF FF FD 00 FE LEN_L LEN_H 55
inline constexpr std::size_t block_overhead = 4;  ///< ERR ID ... CRC_L CRC_H

/// Total reply bytes for the given data lengths.
inline std::size_t reply_bytes(const std::uint16_t* lengths, std::size_t count) noexcept {
  std::size_t total = header_bytes;
  for (std::size_t i = 0; i < count; ++i) total += lengths[i] + block_overhead;
  return total;
}

/// Builds a fast reply block by block (the simulator's side, and the tests').
class ReplyBuilder {
 public:
  /// `total_data` is sum(data_i) over every servo asked, which fixes LEN.
  ReplyBuilder(std::uint8_t* out, std::size_t capacity, std::size_t servo_count,
               std::size_t total_data) noexcept
      : out_(out), capacity_(capacity) {
    const std::size_t len = 1 + total_data + block_overhead * servo_count;
    const std::uint8_t head[header_bytes] = {0xFF,
                                             0xFF,
                                             0xFD,
                                             0x00,
                                             broadcast_id_p2,
                                             static_cast<std::uint8_t>(len & 0xFF),
                                             static_cast<std::uint8_t>((len >> 8) & 0xFF),
                                             instruction::status};
    for (std::uint8_t b : head) put(b);
  }
  /// Appends ERR ID data and the running CRC; returns the offset of the block's first byte.
  std::size_t add_block(std::uint8_t error, std::uint8_t id, const std::uint8_t* data,
                        std::size_t size) noexcept {
    const std::size_t at = size_;
    put(error);
    put(id);
    for (std::size_t i = 0; i < size; ++i) put(data[i]);
    const std::uint16_t crc = crc16(out_, size_ < capacity_ ? size_ : capacity_);
    put(static_cast<std::uint8_t>(crc & 0xFF));
    put(static_cast<std::uint8_t>(crc >> 8));
    return at;
  }
  /// Bytes written, or invalid_parameter if the buffer was too small.
  Encoded result() const noexcept {
    return overflow_ ? Encoded{0, Status::invalid_parameter} : Encoded{size_, Status::ok};
  }

 private:
  void put(std::uint8_t b) noexcept {
    if (size_ < capacity_) {
      out_[size_++] = b;
    } else {
      overflow_ = true;
    }
  }
  std::uint8_t* out_;
  std::size_t capacity_;
  std::size_t size_ = 0;
  bool overflow_ = false;
};

/// What scan() found about one servo of the request.
enum class BlockState : std::uint8_t {
  missing = 0,  ///< no block for this servo in the bytes given
  ok,           ///< block present, running CRC correct
  bad_crc,      ///< block present at its place, running CRC wrong
};

/// Result of scan(): how many bytes of the packet were accounted for and whether it is whole.
struct ScanResult {
  std::size_t consumed;  ///< bytes up to the end of the last block that fitted
  bool complete;         ///< every servo's block seen and the packet is LEN long
  bool header_ok;        ///< bytes start with the fast-reply header and LEN is as expected
};

/// Scans `bytes[0..available)` (which start at the reply's first FF) for the blocks of the
/// servos `ids[0..count)` with data lengths `lengths[0..count)`, in request order. For each
/// block found, calls on_block(index, error, data_pointer) when its CRC is right and records
/// states[index]. Reads nothing outside the given bytes.
template <typename OnBlock>
ScanResult scan(const std::uint8_t* bytes, std::size_t available, const std::uint8_t* ids,
                const std::uint16_t* lengths, std::size_t count, BlockState* states,
                OnBlock&& on_block) noexcept {
  for (std::size_t i = 0; i < count; ++i) states[i] = BlockState::missing;
  if (available < header_bytes) return {0, false, false};
  const std::size_t expected_len = reply_bytes(lengths, count) - p2::header_bytes;
  const std::size_t len = static_cast<std::size_t>(bytes[5]) | (std::size_t{bytes[6]} << 8);
  if (bytes[0] != 0xFF || bytes[1] != 0xFF || bytes[2] != 0xFD || bytes[3] != 0x00 ||
      bytes[4] != broadcast_id_p2 || bytes[7] != instruction::status || len != expected_len) {
    return {0, false, false};
  }
  std::uint16_t crc = crc16(bytes, header_bytes);
  std::size_t at = header_bytes;
  std::size_t next_index = 0;
  std::size_t seen = 0;
  while (next_index < count && at + 2 <= available) {
    const std::uint8_t id = bytes[at + 1];
    std::size_t index = next_index;
    while (index < count && ids[index] != id) ++index;  // servos before it stayed silent
    if (index == count) break;  // not a servo we asked (corrupt ID): cannot find the next block
    const std::size_t end = at + 2 + lengths[index];
    if (end + 2 > available) break;
    crc = crc16_update(crc, bytes + at, end - at);
    const std::uint16_t sent = static_cast<std::uint16_t>(bytes[end] | (bytes[end + 1] << 8));
    if (crc == sent) {
      states[index] = BlockState::ok;
      on_block(index, bytes[at], bytes + at + 2);
    } else {
      states[index] = BlockState::bad_crc;
    }
    ++seen;
    crc = crc16_update(crc, bytes + end, 2);
    at = end + 2;
    next_index = index + 1;
  }
  const bool complete = seen == count && at == p2::header_bytes + len;
  return {at, complete, true};
}

}  // namespace fast
}  // namespace dxl
}  // namespace capstep
