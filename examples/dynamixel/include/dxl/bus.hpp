// Group operations on one Dynamixel bus, with per-servo status and statistics and a retry
// policy, over any Port with SerialPort's read_some / write_all / discard_input.
//
// Budget: every transaction waits at most until a deadline computed from the wire time of the
// request and of every expected reply at the port's baud, each servo's return delay, and a fixed
// turnaround margin (USB frames, scheduling). Group reads never give up on the group: replies
// are matched by ID, a silent or corrupt servo costs its own data only (reported per servo), and
// the retry policy then re-reads only the servos that failed, one by one. Replies to a sync or
// bulk read come in request order, so once the last servo has answered nothing else will: the
// read ends there instead of at the deadline. After a transaction with missing replies the next
// one first waits for a quiet line (bounded), so a late reply is never taken for a fresh one.
// Nothing here allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "capstep/status.hpp"
#include "dxl/clock.hpp"
#include "dxl/fast_reply.hpp"
#include "dxl/packet.hpp"
#include "dxl/parser.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"

namespace capstep {
namespace dxl {

/// Outcome for one servo of a transaction.
struct ServoReply {
  Status status = Status::timeout;  ///< ok (it answered), timeout, or invalid_packet (bad CRC/size)
  std::uint8_t error = 0;           ///< the status packet's ERR byte (valid when status == ok);
                                    ///< check data_ok(): an error reply carries no data
  /// The servo answered and its data is usable: 2.0 error number 0 (the alert bit only says
  /// "read Hardware Error Status"); 1.0: no bit other than overheating/overload/voltage.
  bool data_ok(Protocol protocol) const noexcept {
    if (status != Status::ok) return false;
    return protocol == Protocol::v2 ? (error & 0x7Fu) == 0 : (error & 0x58u) == 0;
  }
  bool alert(Protocol protocol) const noexcept {
    return status == Status::ok &&
           (protocol == Protocol::v2 ? (error & 0x80u) != 0 : (error & 0x25u) != 0);
  }
};

/// Per-servo counters (indexed by ID).
struct ServoStats {
  std::uint32_t requests = 0;      ///< replies expected from this servo
  std::uint32_t ok = 0;
  std::uint32_t timeouts = 0;
  std::uint32_t crc_errors = 0;    ///< replies rejected by CRC/checksum, length or stuffing
  std::uint32_t alerts = 0;        ///< replies with the hardware-error alert
  std::uint32_t error_replies = 0; ///< replies with an error number (1.0: instruction/range/checksum bits)
  std::uint32_t retries = 0;       ///< individual re-reads after a failed group read
};

struct RetryPolicy {
  std::uint8_t max_retries = 1;  ///< individual re-reads per failed servo and group read (0: none)
};

struct BusConfig {
  Protocol protocol = Protocol::v2;
  std::uint32_t baud = 1000000;
  std::uint32_t return_delay_us = 500;  ///< the servos' Return Delay Time (e-manual default 500 us)
  std::uint32_t turnaround_us = 3000;   ///< margin per transaction (USB latency, scheduling)
  RetryPolicy retry{};
};

/// Summary of a group read.
struct GroupResult {
  Status status;          ///< ok if every servo answered (after retries), else timeout/invalid_packet
  std::uint16_t ok_count;  ///< servos whose data is usable (ServoReply::data_ok)
  std::uint16_t retried;   ///< individual re-reads made
};

struct PingResult {
  ServoReply reply;
  std::uint16_t model_number;
  std::uint8_t firmware;  ///< 2.0 only
};

template <typename Port, std::size_t MaxServos = 64>
class Bus {
 public:
  Bus(Port& port, const BusConfig& config) noexcept
      : port_(port), config_(config), parser_(config.protocol, true) {}

  const BusConfig& config() const noexcept { return config_; }
  void set_config(const BusConfig& config) noexcept {
    config_ = config;
    parser_ = Parser<>(config.protocol, true);
  }
  const ServoStats& stats(std::uint8_t id) const noexcept { return stats_[id]; }
  void reset_stats() noexcept {
    for (auto& s : stats_) s = ServoStats{};
  }
  const ParserStats& parser_stats() const noexcept { return parser_.stats(); }

  PingResult ping(std::uint8_t id) noexcept {
    PingResult result{ServoReply{}, 0, 0};
    const Encoded e = v2() ? p2::encode_ping(id, tx_, sizeof tx_) : p1::encode_ping(id, tx_, sizeof tx_);
    const std::size_t reply = v2() ? 14 : 6;
    std::uint8_t data[3] = {};
    std::uint16_t len = v2() ? 3 : 0;
    result.reply = single(e, id, len, data, reply);
    if (result.reply.status == Status::ok && v2()) {
      result.model_number = static_cast<std::uint16_t>(read_le(data, 2));
      result.firmware = data[2];
    }
    return result;
  }

  /// Reads `length` bytes at `address` of one servo into `out`.
  ServoReply read(std::uint8_t id, std::uint16_t address, std::uint16_t length,
                  std::uint8_t* out) noexcept {
    if (length == 0 || length > 255 || out == nullptr) return {Status::invalid_parameter, 0};
    const Encoded e = v2() ? p2::encode_read(id, address, length, tx_, sizeof tx_)
                           : (address > 255 ? Encoded{0, Status::invalid_parameter}
                                            : p1::encode_read(id, static_cast<std::uint8_t>(address),
                                                              static_cast<std::uint8_t>(length), tx_,
                                                              sizeof tx_));
    return single(e, id, length, out, status_bytes(length));
  }

  /// Writes `size` bytes at `address` and waits for the servo's status.
  ServoReply write(std::uint8_t id, std::uint16_t address, const std::uint8_t* data,
                   std::size_t size) noexcept {
    const Encoded e = v2() ? p2::encode_write(id, address, data, size, tx_, sizeof tx_)
                           : (address > 255 ? Encoded{0, Status::invalid_parameter}
                                            : p1::encode_write(id, static_cast<std::uint8_t>(address),
                                                               data, size, tx_, sizeof tx_));
    return single(e, id, 0, nullptr, status_bytes(0));
  }

  /// Sync write (no replies): servo ids[i] gets data[i * length .. (i + 1) * length).
  Status sync_write(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                    std::size_t count, const std::uint8_t* data) noexcept {
    const Encoded e =
        v2() ? p2::encode_sync_write(address, length, ids, data, count, tx_, sizeof tx_)
             : ((address > 255 || length > 255)
                    ? Encoded{0, Status::invalid_parameter}
                    : p1::encode_sync_write(static_cast<std::uint8_t>(address),
                                            static_cast<std::uint8_t>(length), ids, data, count,
                                            tx_, sizeof tx_));
    if (e.status != Status::ok) return e.status;
    const std::int64_t deadline = monotonic_ns() + wire_time_ns(e.size, config_.baud) + margin_ns();
    return port_.write_all(tx_, e.size, deadline);
  }

  /// Sync read of `length` bytes at `address` from each servo; servo i's data goes to
  /// data_out[i * length ..], its outcome to replies[i]. Protocol 1.0 has no sync read: the
  /// same request is sent as a bulk read (MX series).
  GroupResult sync_read(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                        std::size_t count, std::uint8_t* data_out, ServoReply* replies) noexcept {
    if (!group_args_ok(ids, count, data_out, replies) || length == 0) return bad_group();
    for (std::size_t i = 0; i < count; ++i) items_[i] = {ids[i], address, length};
    if (!v2()) return bulk_read(items_, count, data_out, replies);
    const Encoded e = p2::encode_sync_read(address, length, ids, count, tx_, sizeof tx_);
    return run_group(e, items_, count, data_out, replies, false);
  }

  /// Fast sync read (2.0, X-series firmware 45+): one combined reply, see fast_reply.hpp.
  GroupResult fast_sync_read(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                             std::size_t count, std::uint8_t* data_out,
                             ServoReply* replies) noexcept {
    if (!v2() || !group_args_ok(ids, count, data_out, replies) || length == 0) return bad_group();
    for (std::size_t i = 0; i < count; ++i) items_[i] = {ids[i], address, length};
    const Encoded e = p2::encode_fast_sync_read(address, length, ids, count, tx_, sizeof tx_);
    return run_group(e, items_, count, data_out, replies, true);
  }

  /// Bulk read: item i's data goes to data_out at the sum of the earlier items' lengths.
  GroupResult bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                        ServoReply* replies) noexcept {
    if (!group_args_ok(items, count, data_out, replies)) return bad_group();
    const Encoded e = v2() ? p2::encode_bulk_read(items, count, tx_, sizeof tx_)
                           : p1::encode_bulk_read(items, count, tx_, sizeof tx_);
    return run_group(e, items, count, data_out, replies, false);
  }

  /// Fast bulk read (2.0): one combined reply.
  GroupResult fast_bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                             ServoReply* replies) noexcept {
    if (!v2() || !group_args_ok(items, count, data_out, replies)) return bad_group();
    const Encoded e = p2::encode_fast_bulk_read(items, count, tx_, sizeof tx_);
    return run_group(e, items, count, data_out, replies, true);
  }

 private:
  bool v2() const noexcept { return config_.protocol == Protocol::v2; }
  std::size_t status_bytes(std::size_t data) const noexcept {
    return v2() ? p2::overhead_bytes + 1 + data : p1::header_bytes + 2 + data;
  }
  std::int64_t margin_ns() const noexcept {
    return static_cast<std::int64_t>(config_.turnaround_us) * 1000;
  }
  std::int64_t reply_time_ns(std::size_t bytes) const noexcept {
    return static_cast<std::int64_t>(config_.return_delay_us) * 1000 +
           wire_time_ns(bytes, config_.baud);
  }
  static GroupResult bad_group() noexcept { return {Status::invalid_parameter, 0, 0}; }
  static bool group_args_ok(const void* ids, std::size_t count, const void* data,
                            const ServoReply* replies) noexcept {
    return ids != nullptr && data != nullptr && replies != nullptr && count > 0 &&
           count <= MaxServos;
  }

  /// After a transaction that ended without every reply, a late reply may still be on its way
  /// (USB latency timers buffer for up to 16 ms): wait until the line has been quiet for a
  /// window (bounded) so it cannot be taken for an answer to the next request.
  void drain_late_replies() noexcept {
    std::int64_t quiet = margin_ns();  // what a late reply can lag by, as for the deadlines
    quiet = quiet < 1000000 ? 1000000 : (quiet > 20000000 ? 20000000 : quiet);
    const std::int64_t give_up = monotonic_ns() + 4 * quiet;
    while (monotonic_ns() < give_up) {
      if (port_.read_some(rx_, sizeof rx_, monotonic_ns() + quiet).status != Status::ok) break;
    }
    dirty_ = false;
  }

  /// Sends the request and starts a fresh reception (stale input dropped).
  Status send(const Encoded& e, std::int64_t& deadline, std::int64_t expected_reply_ns) noexcept {
    if (e.status != Status::ok) return e.status;
    if (dirty_) drain_late_replies();
    port_.discard_input();
    parser_.clear();
    const std::int64_t start = monotonic_ns();
    const std::int64_t tx_time = wire_time_ns(e.size, config_.baud);
    deadline = start + tx_time + expected_reply_ns + margin_ns();
    return port_.write_all(tx_, e.size, start + tx_time + margin_ns());
  }

  /// One request, one reply from `id` carrying `length` data bytes into `out`.
  ServoReply single(const Encoded& e, std::uint8_t id, std::uint16_t length, std::uint8_t* out,
                    std::size_t reply_bytes) noexcept {
    if (id == broadcast_id_p2) return {Status::invalid_parameter, 0};  // replies would collide
    const BulkReadItem item{id, 0, length};
    ServoReply reply{};
    std::int64_t deadline = 0;
    const Status s = send(e, deadline, reply_time_ns(reply_bytes));
    if (s != Status::ok) return {s, 0};
    collect(&item, 1, deadline, out, &reply);
    account(&item, &reply, 1);
    return reply;
  }

  /// Receives status packets for items[0..count) in order until all are in, the last one has
  /// answered, or the deadline passes.
  void collect(const BulkReadItem* items, std::size_t count, std::int64_t deadline,
               std::uint8_t* data_out, ServoReply* replies) noexcept {
    std::size_t offsets[MaxServos];
    std::size_t total = 0;
    for (std::size_t i = 0; i < count; ++i) {
      offsets[i] = total;
      total += items[i].length;
      replies[i] = ServoReply{};
    }
    std::size_t answered = 0;
    bool last_done = false;
    bool timed_out = false;
    while (answered < count && !last_done && !timed_out) {
      const auto r = port_.read_some(rx_, sizeof rx_, deadline);
      std::size_t size = r.size;
      if (r.status != Status::ok) {
        // Deadline: a candidate still waiting for bytes (e.g. a corrupt LEN) is abandoned so
        // complete replies buffered behind it are still used.
        timed_out = true;
        size = 0;
      }
      std::size_t fed = 0;
      bool drain = true;
      while (fed < size || drain) {
        drain = false;
        fed += parser_.push(rx_ + fed, size - fed);
        if (timed_out && fed == size && parser_.resync()) drain = true;
        for (;;) {
          const ParseEvent ev = parser_.next(packet_);
          if (ev == ParseEvent::need_more) break;
          const std::uint8_t id = ev == ParseEvent::packet ? packet_.id : parser_.last_reject().id;
          const std::size_t i = find_pending(items, replies, count, id);
          if (i == count) continue;  // not ours, or already answered
          if (ev == ParseEvent::packet) {
            if (!packet_.is_status || packet_.param_count != items[i].length) {
              // A servo reporting an error (e.g. data range) sends no data: it did answer.
              const ServoReply answer{Status::ok, packet_.error};
              const bool error_reply = packet_.is_status && packet_.param_count == 0 &&
                                       !answer.data_ok(config_.protocol);
              replies[i] = error_reply ? answer : ServoReply{Status::invalid_packet, packet_.error};
              if (error_reply) ++answered;
              if (error_reply && i + 1 == count) last_done = true;
              continue;
            }
            if (items[i].length > 0) std::memcpy(data_out + offsets[i], packet_.params, items[i].length);
            replies[i] = {Status::ok, packet_.error};
            ++answered;
            if (i + 1 == count) last_done = true;
          } else {
            replies[i] = {Status::invalid_packet, 0};
            if (i + 1 == count) last_done = true;
          }
        }
      }
    }
  }

  static std::size_t find_pending(const BulkReadItem* items, const ServoReply* replies,
                                  std::size_t count, std::uint8_t id) noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      if (items[i].id == id && replies[i].status != Status::ok) return i;
    }
    return count;
  }

  /// Receives a fast sync/bulk read reply.
  void collect_fast(const BulkReadItem* items, std::size_t count, std::int64_t deadline,
                    std::uint8_t* data_out, ServoReply* replies) noexcept {
    std::size_t offsets[MaxServos];
    std::uint16_t lengths[MaxServos];
    std::uint8_t ids[MaxServos];
    fast::BlockState states[MaxServos];
    std::size_t total = 0;
    for (std::size_t i = 0; i < count; ++i) {
      offsets[i] = total;
      total += items[i].length;
      lengths[i] = items[i].length;
      ids[i] = items[i].id;
      replies[i] = ServoReply{};
    }
    std::size_t held = 0;
    const std::size_t expected = fast::reply_bytes(lengths, count);
    std::uint8_t errors[MaxServos] = {};
    for (;;) {
      const std::size_t room = sizeof fast_rx_ - held;
      if (room == 0) break;
      const auto r = port_.read_some(fast_rx_ + held, room, deadline);
      if (r.status != Status::ok) break;
      held += r.size;
      // Drop anything before the reply's header (FF FF FD 00 FE).
      std::size_t start = 0;
      while (start < held && !header_at(fast_rx_ + start, held - start)) ++start;
      if (start > 0) {
        std::memmove(fast_rx_, fast_rx_ + start, held - start);
        held -= start;
      }
      const fast::ScanResult scan = fast::scan(
          fast_rx_, held, ids, lengths, count, states,
          [](std::size_t, std::uint8_t, const std::uint8_t*) noexcept {});
      if (scan.complete || held >= expected || states[count - 1] != fast::BlockState::missing) break;
    }
    fast::scan(fast_rx_, held, ids, lengths, count, states,
               [&](std::size_t i, std::uint8_t error, const std::uint8_t* data) noexcept {
                 std::memcpy(data_out + offsets[i], data, lengths[i]);
                 errors[i] = error;
               });
    for (std::size_t i = 0; i < count; ++i) {
      replies[i] = states[i] == fast::BlockState::ok        ? ServoReply{Status::ok, errors[i]}
                   : states[i] == fast::BlockState::bad_crc ? ServoReply{Status::invalid_packet, 0}
                                                            : ServoReply{Status::timeout, 0};
    }
  }

  static bool header_at(const std::uint8_t* p, std::size_t n) noexcept {
    static constexpr std::uint8_t head[5] = {0xFF, 0xFF, 0xFD, 0x00, broadcast_id_p2};
    for (std::size_t k = 0; k < 5; ++k) {
      if (k == n) return true;  // a partial header at the end: keep it
      if (p[k] != head[k]) return false;
    }
    return true;
  }

  GroupResult run_group(const Encoded& e, const BulkReadItem* items, std::size_t count,
                        std::uint8_t* data_out, ServoReply* replies, bool fast_reply) noexcept {
    std::int64_t expected_ns = 0;
    for (std::size_t i = 0; i < count; ++i) {
      expected_ns += reply_time_ns(fast_reply ? items[i].length + fast::block_overhead
                                              : status_bytes(items[i].length));
    }
    if (fast_reply) expected_ns += wire_time_ns(fast::header_bytes, config_.baud);
    std::int64_t deadline = 0;
    const Status s = send(e, deadline, expected_ns);
    if (s != Status::ok) {
      for (std::size_t i = 0; i < count; ++i) replies[i] = {s, 0};
      return {s, 0, 0};
    }
    if (fast_reply) {
      collect_fast(items, count, deadline, data_out, replies);
    } else {
      collect(items, count, deadline, data_out, replies);
    }
    account(items, replies, count);
    // Retry policy: re-read only the servos that failed, one at a time.
    std::uint16_t retried = 0;
    std::size_t offset = 0;
    for (std::size_t i = 0; i < count; ++i) {
      for (std::uint8_t attempt = 0;
           replies[i].status != Status::ok && attempt < config_.retry.max_retries; ++attempt) {
        ++stats_[items[i].id].retries;
        ++retried;
        replies[i] = read(items[i].id, items[i].address, items[i].length, data_out + offset);
      }
      offset += items[i].length;
    }
    GroupResult result{Status::ok, 0, retried};
    for (std::size_t i = 0; i < count; ++i) {
      if (replies[i].data_ok(config_.protocol)) ++result.ok_count;
      if (replies[i].status == Status::ok) {
        continue;
      } else if (result.status == Status::ok || replies[i].status == Status::invalid_packet) {
        result.status = replies[i].status;
      }
    }
    return result;
  }

  void account(const BulkReadItem* items, const ServoReply* replies, std::size_t count) noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      if (replies[i].status != Status::ok) dirty_ = true;
      ServoStats& s = stats_[items[i].id];
      ++s.requests;
      switch (replies[i].status) {
        case Status::ok:
          ++s.ok;
          if (replies[i].alert(config_.protocol)) ++s.alerts;
          if (!replies[i].data_ok(config_.protocol)) ++s.error_replies;
          break;
        case Status::invalid_packet: ++s.crc_errors; break;
        default: ++s.timeouts; break;
      }
    }
  }

  Port& port_;
  BusConfig config_;
  Parser<> parser_;
  bool dirty_ = false;  ///< the last transaction ended with replies missing
  Packet packet_{};
  BulkReadItem items_[MaxServos] = {};
  ServoStats stats_[256] = {};
  std::uint8_t tx_[max_packet_bytes] = {};
  std::uint8_t rx_[512] = {};
  std::uint8_t fast_rx_[max_packet_bytes] = {};
};

}  // namespace dxl
}  // namespace capstep
