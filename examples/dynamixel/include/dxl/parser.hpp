// Incremental packet parser: fed arbitrary byte chunks (split anywhere, garbage before a header,
// several packets in one chunk), it yields whole packets that passed their CRC/checksum.
//
// Resynchronisation: bytes before a header are discarded; a candidate header whose LEN is
// impossible, whose CRC fails or whose stuffing is wrong is rejected by dropping its first byte
// only, so a real packet starting inside the rejected candidate is still found. Storage is one
// fixed array of `Capacity` bytes; every access is bounds-checked against the bytes held.
// Progress is guaranteed: a candidate is at most max_packet_bytes long, so with
// Capacity >= max_packet_bytes a full buffer always holds a complete candidate or garbage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "dxl/packet.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {

/// What Parser::next() found.
enum class ParseEvent : std::uint8_t {
  need_more,  ///< no complete packet in the buffer; push more bytes
  packet,     ///< `out` holds a valid packet
  rejected,   ///< a candidate was dropped (see last_reject()); call next() again
};

/// Counters since construction or reset_stats().
struct ParserStats {
  std::uint32_t packets = 0;
  std::uint32_t bytes_discarded = 0;  ///< garbage skipped while hunting for a header
  std::uint32_t crc_errors = 0;
  std::uint32_t length_errors = 0;
  std::uint32_t stuffing_errors = 0;
};

/// The candidate behind the last ParseEvent::rejected.
struct Rejection {
  std::uint8_t id;  ///< the candidate's ID byte (may itself be corrupt)
  p2::DecodeError reason;
};

template <std::size_t Capacity = 2 * max_packet_bytes>
class Parser {
  static_assert(Capacity >= max_packet_bytes, "the buffer must hold the longest packet");

 public:
  /// `as_status` only matters for Protocol 1.0 (whose status and instruction packets differ
  /// only in meaning): true to parse replies, false to parse requests (the simulator).
  explicit Parser(Protocol protocol, bool as_status = true) noexcept
      : protocol_(protocol), as_status_(as_status) {}

  /// Copies up to `size` bytes in; returns how many were taken (fewer only when the buffer is
  /// full: call next() until need_more, then push the rest).
  std::size_t push(const std::uint8_t* bytes, std::size_t size) noexcept {
    if (bytes == nullptr || size == 0) return 0;
    if (begin_ > 0 && end_ + size > Capacity) {
      std::memmove(buffer_, buffer_ + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    const std::size_t room = Capacity - end_;
    const std::size_t n = size < room ? size : room;
    std::memcpy(buffer_ + end_, bytes, n);
    end_ += n;
    return n;
  }

  /// Extracts the next packet into `out`.
  ParseEvent next(Packet& out) noexcept {
    for (;;) {
      skip_to_header();
      const std::size_t available = end_ - begin_;
      const std::uint8_t* at = buffer_ + begin_;
      const p2::Decoded d = protocol_ == Protocol::v2 ? p2::decode(at, available, out)
                                                      : p1::decode(at, available, as_status_, out);
      switch (d.error) {
        case p2::DecodeError::none:
          begin_ += d.size;
          ++stats_.packets;
          return ParseEvent::packet;
        case p2::DecodeError::truncated: return ParseEvent::need_more;
        case p2::DecodeError::bad_header:  // e.g. ID 0xFD: not a header after all
          drop_one();
          continue;
        case p2::DecodeError::bad_length: ++stats_.length_errors; break;
        case p2::DecodeError::bad_crc: ++stats_.crc_errors; break;
        case p2::DecodeError::bad_stuffing: ++stats_.stuffing_errors; break;
        case p2::DecodeError::trailing: break;
      }
      last_reject_ = {at[protocol_ == Protocol::v2 ? 4 : 2], d.error};
      drop_one();
      return ParseEvent::rejected;
    }
  }

  /// Gives up on an incomplete candidate (call when no more bytes can arrive in time, e.g. at a
  /// transaction's deadline): drops its first byte so next() rescans what follows it; a corrupt
  /// LEN then cannot hide the packets behind it. Returns false when nothing is buffered.
  bool resync() noexcept {
    if (begin_ == end_) return false;
    drop_one();
    return true;
  }

  /// Forgets buffered bytes (e.g. before a new transaction: stale bytes are from an old one).
  void clear() noexcept { begin_ = end_ = 0; }
  std::size_t buffered() const noexcept { return end_ - begin_; }
  const ParserStats& stats() const noexcept { return stats_; }
  void reset_stats() noexcept { stats_ = ParserStats{}; }
  Rejection last_reject() const noexcept { return last_reject_; }

 private:
  void drop_one() noexcept {
    if (begin_ < end_) {
      ++begin_;
      ++stats_.bytes_discarded;
    }
  }

  /// Advances begin_ to the first possible header start; keeps a trailing partial header.
  void skip_to_header() noexcept {
    const std::size_t need = protocol_ == Protocol::v2 ? 4 : 2;
    static constexpr std::uint8_t header[4] = {0xFF, 0xFF, 0xFD, 0x00};
    while (begin_ < end_) {
      std::size_t matched = 0;
      while (matched < need && begin_ + matched < end_ && buffer_[begin_ + matched] == header[matched]) {
        ++matched;
      }
      if (matched == need || begin_ + matched == end_) break;  // header, or partial at the end
      ++begin_;
      ++stats_.bytes_discarded;
    }
    if (begin_ == end_) begin_ = end_ = 0;
  }

  Protocol protocol_;
  bool as_status_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  ParserStats stats_{};
  Rejection last_reject_{0, p2::DecodeError::none};
  std::uint8_t buffer_[Capacity] = {};
};

}  // namespace dxl
}  // namespace capstep
