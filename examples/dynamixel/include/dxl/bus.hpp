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
// one first waits for a quiet line (bounded), so a late reply is never taken for a fresh one;
// a read that ended on the last servo's reply has nothing in flight and needs no such wait.
//
// Health (HealthPolicy): each group read is one control cycle. A servo silent for N cycles in a
// row is marked absent: group reads leave it out of the request and report its slot `absent`
// at no wire cost, and it is re-probed every K cycles with a short timeout (its wire time plus
// one USB frame); the servos due in a cycle share one probe request, so one short timeout. A cycle budget
// (the control period) bounds the retries and drains: what has not arrived in time is reported
// missing, and a cycle overruns its budget by at most one probe timeout.
// Nothing here allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "dxl/status.hpp"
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
  bool absent = false;              ///< not asked: marked absent by the health policy (status timeout)
  /// The servo answered and its data is usable: 2.0 error number 0 (the alert bit only says
  /// "read Hardware Error Status"); 1.0: no bit other than overheating/overload/voltage.
  bool data_ok(Protocol protocol) const noexcept {
    if (status != Status::ok) return false;
    return protocol == Protocol::v2 ? (error & 0x7Fu) == 0 : (error & 0x58u) == 0;
  }
  bool alert(Protocol protocol) const noexcept {
    return status == Status::ok && (protocol == Protocol::v2 ? (error & 0x80u) != 0 : (error & 0x25u) != 0);
  }
};

/// Per-servo counters (indexed by ID).
struct ServoStats {
  std::uint32_t requests = 0;  ///< replies expected from this servo
  std::uint32_t ok = 0;
  std::uint32_t timeouts = 0;
  std::uint32_t crc_errors = 0;     ///< replies rejected by CRC/checksum, length or stuffing
  std::uint32_t alerts = 0;         ///< replies with the hardware-error alert
  std::uint32_t error_replies = 0;  ///< replies with an error number (1.0: instruction/range/checksum bits)
  std::uint32_t retries = 0;        ///< individual re-reads after a failed group read
  std::uint32_t probes = 0;         ///< re-probes while absent
  std::uint32_t absences = 0;       ///< times marked absent
  std::uint32_t skipped = 0;        ///< group slots not asked because the servo was absent
};

/// A servo's standing in the group reads (indexed by ID).
struct ServoHealth {
  std::uint16_t consecutive_misses = 0;  ///< group read cycles in a row without a reply
  bool absent = false;
  std::uint32_t next_probe_cycle = 0;  ///< while absent: the cycle its re-probe is due
};

/// When a servo counts as absent and how it is re-probed. Defaults follow from the wire:
/// probe timeout = probe request + reply wire time + return delay + one 1 ms USB frame (an
/// adapter whose latency timer is 1 ms delivers within it); K = the cycles over which one
/// failed probe costs at most `probe_share_percent` of a cycle's wire time.
struct HealthPolicy {
  std::uint16_t absent_after_misses = 3;  ///< N: silent group cycles in a row (0: never absent)
  std::uint16_t reprobe_cycles = 0;       ///< K (0: derived as above, at least N)
  std::uint32_t probe_timeout_us = 0;     ///< 0: derived as above
  std::uint32_t usb_frame_us = 1000;      ///< the adapter's delivery latency in the derived timeout
  std::uint8_t probe_share_percent = 5;   ///< for the derived K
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
  HealthPolicy health{};
  /// Time a group read (one control cycle) may take, from its call to its return, retries and
  /// drains included (0: no budget). Set it to the control period or what the loop leaves for the bus.
  std::uint32_t cycle_budget_us = 0;
};

/// Summary of a group read.
struct GroupResult {
  Status status;             ///< ok if every servo answered (after retries), else timeout/invalid_packet
  std::uint16_t ok_count;    ///< servos whose data is usable (ServoReply::data_ok)
  std::uint16_t retried;     ///< individual re-reads made
  std::uint16_t absent = 0;  ///< slots not asked (servo marked absent)
  std::uint16_t probed = 0;  ///< absent servos re-probed (in one request: one short timeout at most)
};

struct PingResult {
  ServoReply reply;
  std::uint16_t model_number;
  std::uint8_t firmware;  ///< 2.0 only
};

template <typename Port, std::size_t MaxServos = 64>
class Bus {
  static_assert(MaxServos <= 255, "slots are indexed by one byte");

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
  ServoReply read(std::uint8_t id, std::uint16_t address, std::uint16_t length, std::uint8_t* out) noexcept {
    return read_bounded(id, address, length, out, margin_ns(), no_limit);
  }

  /// read() with the re-probe's short timeout (probe_timeout_ns): a low-rate register check
  /// inside a control cycle (e.g. one servo's Torque Enable per cycle) costs at most that.
  ServoReply read_short(std::uint8_t id, std::uint16_t address, std::uint16_t length,
                        std::uint8_t* out) noexcept {
    return read_bounded(id, address, length, out, short_margin_ns(length), no_limit);
  }

  /// Writes `size` bytes at `address` and waits for the servo's status.
  ServoReply write(std::uint8_t id, std::uint16_t address, const std::uint8_t* data,
                   std::size_t size) noexcept {
    const Encoded e = v2() ? p2::encode_write(id, address, data, size, tx_, sizeof tx_)
                           : (address > 255 ? Encoded{0, Status::invalid_parameter}
                                            : p1::encode_write(id, static_cast<std::uint8_t>(address), data,
                                                               size, tx_, sizeof tx_));
    return single(e, id, 0, nullptr, status_bytes(0));
  }

  /// Sync write (no replies): servo ids[i] gets data[i * length .. (i + 1) * length).
  Status sync_write(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids, std::size_t count,
                    const std::uint8_t* data) noexcept {
    const Encoded e =
        v2() ? p2::encode_sync_write(address, length, ids, data, count, tx_, sizeof tx_)
             : ((address > 255 || length > 255) ? Encoded{0, Status::invalid_parameter}
                                                : p1::encode_sync_write(static_cast<std::uint8_t>(address),
                                                                        static_cast<std::uint8_t>(length),
                                                                        ids, data, count, tx_, sizeof tx_));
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
    return group(v2() ? Kind::sync : Kind::bulk, items_, count, data_out, replies);
  }

  /// Fast sync read (2.0, X-series firmware 45+): one combined reply, see fast_reply.hpp.
  GroupResult fast_sync_read(std::uint16_t address, std::uint16_t length, const std::uint8_t* ids,
                             std::size_t count, std::uint8_t* data_out, ServoReply* replies) noexcept {
    if (!v2() || !group_args_ok(ids, count, data_out, replies) || length == 0) return bad_group();
    for (std::size_t i = 0; i < count; ++i) items_[i] = {ids[i], address, length};
    return group(Kind::fast_sync, items_, count, data_out, replies);
  }

  /// Bulk read: item i's data goes to data_out at the sum of the earlier items' lengths.
  GroupResult bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                        ServoReply* replies) noexcept {
    if (!group_args_ok(items, count, data_out, replies)) return bad_group();
    return group(Kind::bulk, items, count, data_out, replies);
  }

  /// Fast bulk read (2.0): one combined reply.
  GroupResult fast_bulk_read(const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                             ServoReply* replies) noexcept {
    if (!v2() || !group_args_ok(items, count, data_out, replies)) return bad_group();
    return group(Kind::fast_bulk, items, count, data_out, replies);
  }

  const ServoHealth& health(std::uint8_t id) const noexcept { return health_[id]; }
  /// Group read cycles so far (each group read is one).
  std::uint32_t cycles() const noexcept { return cycle_; }
  /// The short timeout [ns] of a re-probe reading `length` bytes (HealthPolicy).
  std::int64_t probe_timeout_ns(std::uint16_t length) const noexcept {
    if (config_.health.probe_timeout_us > 0) return std::int64_t{config_.health.probe_timeout_us} * 1000;
    return read_exchange_ns(length) + frame_ns();
  }
  /// K: cycles between two re-probes of one absent servo, for a group whose replies take
  /// `group_reply_ns` on the wire (HealthPolicy).
  std::uint32_t reprobe_cycles(std::uint16_t length, std::int64_t group_reply_ns) const noexcept {
    const HealthPolicy& h = config_.health;
    if (h.reprobe_cycles > 0) return h.reprobe_cycles;
    const std::int64_t share_ns =
        group_reply_ns * (h.probe_share_percent > 0 ? h.probe_share_percent : 1) / 100;
    std::int64_t k = share_ns > 0 ? (probe_timeout_ns(length) + share_ns - 1) / share_ns : 1000;
    if (k < h.absent_after_misses) k = h.absent_after_misses;
    return static_cast<std::uint32_t>(k < 1 ? 1 : (k > 1000 ? 1000 : k));
  }

 private:
  enum class Kind : std::uint8_t { sync, fast_sync, bulk, fast_bulk };
  static constexpr std::int64_t no_limit = INT64_MAX;

  bool v2() const noexcept { return config_.protocol == Protocol::v2; }
  std::size_t status_bytes(std::size_t data) const noexcept {
    return v2() ? p2::overhead_bytes + 1 + data : p1::header_bytes + 2 + data;
  }
  std::int64_t margin_ns() const noexcept { return static_cast<std::int64_t>(config_.turnaround_us) * 1000; }
  /// A single read of `length` bytes on the wire: request (2.0: 14 bytes, 1.0: 8), return delay, reply.
  std::int64_t read_exchange_ns(std::uint16_t length) const noexcept {
    return wire_time_ns(v2() ? 14 : 8, config_.baud) + reply_time_ns(status_bytes(length));
  }
  /// The reply margin of a short timeout: probe_timeout_ns less the exchange's own wire time.
  std::int64_t short_margin_ns(std::uint16_t length) const noexcept {
    const std::int64_t margin = probe_timeout_ns(length) - read_exchange_ns(length);
    return margin > 0 ? margin : 0;
  }
  std::int64_t frame_ns() const noexcept { return std::int64_t{config_.health.usb_frame_us} * 1000; }
  std::int64_t reply_time_ns(std::size_t bytes) const noexcept {
    return static_cast<std::int64_t>(config_.return_delay_us) * 1000 + wire_time_ns(bytes, config_.baud);
  }
  static GroupResult bad_group() noexcept { return {Status::invalid_parameter, 0, 0}; }
  static bool group_args_ok(const void* ids, std::size_t count, const void* data,
                            const ServoReply* replies) noexcept {
    return ids != nullptr && data != nullptr && replies != nullptr && count > 0 && count <= MaxServos;
  }

  /// After a transaction that ended without every reply, a late reply may still be on its way
  /// (USB latency timers buffer for up to 16 ms): wait until the line has been quiet for a
  /// window (bounded) so it cannot be taken for an answer to the next request (a late reply of
  /// the last servo would end the next read early). The window counts from the last byte or the
  /// missed deadline, so time between transactions counts; the wait ends by `limit` (the cycle's
  /// budget, less the transaction's own time) even if the window is not over, to go on next time.
  void drain_late_replies(std::int64_t limit) noexcept {
    std::int64_t quiet = margin_ns();  // what a late reply can lag by, as for the deadlines
    quiet = quiet < 1000000 ? 1000000 : (quiet > 20000000 ? 20000000 : quiet);
    std::int64_t give_up = monotonic_ns() + 4 * quiet;  // a chattering line
    const bool cut = give_up > limit;
    if (cut) give_up = limit;
    for (;;) {
      const std::int64_t quiet_end = quiet_since_ns_ + quiet;
      const std::int64_t now = monotonic_ns();
      if (now >= quiet_end) break;  // a whole quiet window
      if (now >= give_up) {
        if (cut) return;  // out of budget: drain on before the next transaction
        break;            // bounded as before: give up on a chattering line
      }
      const std::int64_t until = quiet_end < give_up ? quiet_end : give_up;
      if (port_.read_some(rx_, sizeof rx_, until).status == Status::ok) {
        quiet_since_ns_ = monotonic_ns();
      } else if (until == quiet_end) {
        break;  // quiet to the window's end
      }
    }
    dirty_ = false;
  }

  /// A transaction ended on its deadline with replies missing (a probe's miss excepted, see probe()).
  void mark_dirty() noexcept {
    if (probing_) return;
    dirty_ = true;
    quiet_since_ns_ = monotonic_ns();
  }

  /// Sends the request and starts a fresh reception (stale input dropped). The reply deadline
  /// is the wire time plus `margin`, cut to `limit` but never below the wire time plus one USB
  /// frame (less could not hold even a live servo's reply).
  Status send(const Encoded& e, std::int64_t& deadline, std::int64_t expected_reply_ns, std::int64_t margin,
              std::int64_t limit) noexcept {
    if (e.status != Status::ok) return e.status;
    const std::int64_t tx_time = wire_time_ns(e.size, config_.baud);
    // The drain leaves the time this transaction needs before `limit`.
    if (dirty_)
      drain_late_replies(limit == no_limit ? no_limit : limit - tx_time - expected_reply_ns - frame_ns());
    port_.discard_input();
    parser_.clear();
    const std::int64_t start = monotonic_ns();
    deadline = start + tx_time + expected_reply_ns + margin;
    const std::int64_t floor = start + tx_time + expected_reply_ns + frame_ns();
    if (deadline > limit) deadline = limit > floor ? limit : floor;
    return port_.write_all(tx_, e.size, start + tx_time + margin_ns());
  }

  /// One request, one reply from `id` carrying `length` data bytes into `out`.
  ServoReply single(const Encoded& e, std::uint8_t id, std::uint16_t length, std::uint8_t* out,
                    std::size_t reply_bytes, std::int64_t margin, std::int64_t limit) noexcept {
    if (id == broadcast_id_p2) return {Status::invalid_parameter, 0};  // replies would collide
    const BulkReadItem item{id, 0, length};
    const std::size_t offset = 0;
    ServoReply reply{};
    std::int64_t deadline = 0;
    const Status s = send(e, deadline, reply_time_ns(reply_bytes), margin, limit);
    if (s != Status::ok) return {s, 0};
    collect(&item, &offset, 1, deadline, out, &reply);
    account(&item, &reply, 1);
    return reply;
  }
  ServoReply single(const Encoded& e, std::uint8_t id, std::uint16_t length, std::uint8_t* out,
                    std::size_t reply_bytes) noexcept {
    return single(e, id, length, out, reply_bytes, margin_ns(), no_limit);
  }

  /// A single read with its reply margin and a limit for its deadline (retries and probes).
  ServoReply read_bounded(std::uint8_t id, std::uint16_t address, std::uint16_t length, std::uint8_t* out,
                          std::int64_t margin, std::int64_t limit) noexcept {
    if (length == 0 || length > 255 || out == nullptr) return {Status::invalid_parameter, 0};
    const Encoded e =
        v2() ? p2::encode_read(id, address, length, tx_, sizeof tx_)
             : (address > 255 ? Encoded{0, Status::invalid_parameter}
                              : p1::encode_read(id, static_cast<std::uint8_t>(address),
                                                static_cast<std::uint8_t>(length), tx_, sizeof tx_));
    return single(e, id, length, out, status_bytes(length), margin, limit);
  }
  ServoReply read_slot(const BulkReadItem& item, std::uint8_t* out, std::int64_t margin,
                       std::int64_t limit) noexcept {
    return read_bounded(item.id, item.address, item.length, out, margin, limit);
  }

  /// Receives status packets for items[0..count) in order until all are in, the last one has
  /// answered, or the deadline passes.
  void collect(const BulkReadItem* items, const std::size_t* offsets, std::size_t count,
               std::int64_t deadline, std::uint8_t* data_out, ServoReply* replies) noexcept {
    for (std::size_t i = 0; i < count; ++i) replies[i] = ServoReply{};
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
              const bool error_reply =
                  packet_.is_status && packet_.param_count == 0 && !answer.data_ok(config_.protocol);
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
    // Ended on the deadline: a late reply may still be on its way. Ended on the last servo's
    // reply: replies come in request order, so nothing else is in flight.
    if (timed_out && !last_done && answered < count) mark_dirty();
  }

  static std::size_t find_pending(const BulkReadItem* items, const ServoReply* replies, std::size_t count,
                                  std::uint8_t id) noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      if (items[i].id == id && replies[i].status != Status::ok) return i;
    }
    return count;
  }

  /// Receives a fast sync/bulk read reply.
  void collect_fast(const BulkReadItem* items, const std::size_t* offsets, std::size_t count,
                    std::int64_t deadline, std::uint8_t* data_out, ServoReply* replies) noexcept {
    std::uint16_t lengths[MaxServos];
    std::uint8_t ids[MaxServos];
    fast::BlockState states[MaxServos];
    for (std::size_t i = 0; i < count; ++i) {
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
      if (r.status != Status::ok) {
        mark_dirty();  // ended on the deadline: the rest may still come
        break;
      }
      held += r.size;
      // Drop anything before the reply's header (FF FF FD 00 FE).
      std::size_t start = 0;
      while (start < held && !header_at(fast_rx_ + start, held - start)) ++start;
      if (start > 0) {
        std::memmove(fast_rx_, fast_rx_ + start, held - start);
        held -= start;
      }
      const fast::ScanResult scan =
          fast::scan(fast_rx_, held, ids, lengths, count, states,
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

  /// One control cycle: the group read of the present servos, retries within the budget,
  /// health, and at most one re-probe of an absent servo.
  GroupResult group(Kind kind, const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                    ServoReply* replies) noexcept {
    const std::int64_t cycle_start = monotonic_ns();
    const std::int64_t cycle_end =
        config_.cycle_budget_us > 0 ? cycle_start + std::int64_t{config_.cycle_budget_us} * 1000 : no_limit;
    ++cycle_;
    GroupResult result{Status::ok, 0, 0};
    std::int64_t all_replies_ns = 0;  // the group's reply wire time, absent servos included
    std::size_t offset = 0, asked = 0;
    for (std::size_t i = 0; i < count; ++i) {
      all_replies_ns += reply_time_ns(status_bytes(items[i].length));
      offsets_[i] = offset;
      offset += items[i].length;
      if (health_[items[i].id].absent) {
        replies[i] = ServoReply{Status::timeout, 0, true};
        ++stats_[items[i].id].skipped;
        ++result.absent;
        continue;
      }
      asked_[asked] = items[i];
      asked_offsets_[asked] = offsets_[i];
      asked_index_[asked] = static_cast<std::uint8_t>(i);
      ++asked;
    }
    if (asked > 0) {
      read_asked(kind, asked, cycle_end, data_out, margin_ns());
      for (std::size_t j = 0; j < asked; ++j) {
        // Retry policy: re-read only the servos that failed, one at a time, while a short
        // timeout still fits in the cycle.
        for (std::uint8_t attempt = 0;
             asked_replies_[j].status != Status::ok && attempt < config_.retry.max_retries &&
             monotonic_ns() + probe_timeout_ns(asked_[j].length) <= cycle_end;
             ++attempt) {
          ++stats_[asked_[j].id].retries;
          ++result.retried;
          asked_replies_[j] = read_slot(asked_[j], data_out + asked_offsets_[j], margin_ns(), cycle_end);
        }
        replies[asked_index_[j]] = asked_replies_[j];
        note_cycle(asked_[j].id, asked_replies_[j], reprobe_cycles(asked_[j].length, all_replies_ns));
      }
    }
    result.probed = probe(kind, items, count, data_out, replies, all_replies_ns, cycle_end);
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

  /// The group request for the asked servos, replies into asked_replies_.
  void read_asked(Kind kind, std::size_t asked, std::int64_t cycle_end, std::uint8_t* data_out,
                  std::int64_t margin) noexcept {
    const bool fast_reply = kind == Kind::fast_sync || kind == Kind::fast_bulk;
    std::int64_t expected_ns = 0;
    for (std::size_t j = 0; j < asked; ++j) {
      expected_ns += reply_time_ns(fast_reply ? asked_[j].length + fast::block_overhead
                                              : status_bytes(asked_[j].length));
    }
    if (fast_reply) expected_ns += wire_time_ns(fast::header_bytes, config_.baud);
    std::int64_t deadline = 0;
    const Status s = send(encode_group(kind, asked), deadline, expected_ns, margin, cycle_end);
    if (s != Status::ok) {
      for (std::size_t j = 0; j < asked; ++j) asked_replies_[j] = {s, 0};
      return;
    }
    if (fast_reply) {
      collect_fast(asked_, asked_offsets_, asked, deadline, data_out, asked_replies_);
    } else {
      collect(asked_, asked_offsets_, asked, deadline, data_out, asked_replies_);
    }
    account(asked_, asked_replies_, asked);
  }

  Encoded encode_group(Kind kind, std::size_t asked) noexcept {
    for (std::size_t j = 0; j < asked; ++j) asked_ids_[j] = asked_[j].id;
    switch (kind) {
      case Kind::sync:
        return p2::encode_sync_read(asked_[0].address, asked_[0].length, asked_ids_, asked, tx_, sizeof tx_);
      case Kind::fast_sync:
        return p2::encode_fast_sync_read(asked_[0].address, asked_[0].length, asked_ids_, asked, tx_,
                                         sizeof tx_);
      case Kind::bulk:
        return v2() ? p2::encode_bulk_read(asked_, asked, tx_, sizeof tx_)
                    : p1::encode_bulk_read(asked_, asked, tx_, sizeof tx_);
      case Kind::fast_bulk: return p2::encode_fast_bulk_read(asked_, asked, tx_, sizeof tx_);
    }
    return {0, Status::invalid_parameter};
  }

  /// A group cycle's outcome for a servo that was asked: silent cycles in a row make it absent.
  void note_cycle(std::uint8_t id, const ServoReply& reply, std::uint32_t reprobe) noexcept {
    ServoHealth& h = health_[id];
    if (reply.status != Status::timeout) return;  // it answered (account() reset the count)
    if (h.consecutive_misses < 0xFFFF) ++h.consecutive_misses;
    const std::uint16_t n = config_.health.absent_after_misses;
    if (n > 0 && h.consecutive_misses >= n && !h.absent) {
      h.absent = true;
      h.next_probe_cycle = cycle_ + reprobe;
      ++stats_[id].absences;
    }
  }

  /// Re-probes the absent servos of this group whose probe is due, all in one group request of
  /// this cycle's kind with the short timeout (its wire time plus the probe margin), so a cycle
  /// carries at most one short timeout however many are due. Returns the servos probed.
  std::uint16_t probe(Kind kind, const BulkReadItem* items, std::size_t count, std::uint8_t* data_out,
                      ServoReply* replies, std::int64_t all_replies_ns, std::int64_t cycle_end) noexcept {
    std::size_t due = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const ServoHealth& h = health_[items[i].id];
      if (!h.absent || static_cast<std::int32_t>(cycle_ - h.next_probe_cycle) < 0) continue;
      asked_[due] = items[i];
      asked_offsets_[due] = offsets_[i];
      asked_index_[due] = static_cast<std::uint8_t>(i);
      ++stats_[items[i].id].probes;
      ++due;
    }
    if (due == 0) return 0;
    // A missed probe leaves no late-reply drain: an absent servo is in no request until its next
    // probe, and replies are matched by ID, so its late reply can only be dropped.
    probing_ = true;
    read_asked(kind, due, cycle_end, data_out, short_margin_ns(asked_[0].length));
    probing_ = false;
    for (std::size_t j = 0; j < due; ++j) {
      if (asked_replies_[j].status == Status::timeout) {
        health_[asked_[j].id].next_probe_cycle = cycle_ + reprobe_cycles(asked_[j].length, all_replies_ns);
      } else {
        replies[asked_index_[j]] = asked_replies_[j];  // back: account() re-admitted it
      }
    }
    return static_cast<std::uint16_t>(due);
  }

  void account(const BulkReadItem* items, const ServoReply* replies, std::size_t count) noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      if (replies[i].status == Status::ok || replies[i].status == Status::invalid_packet) {
        health_[items[i].id] = ServoHealth{};  // it answered: present
      }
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
  bool probing_ = false;
  std::int64_t quiet_since_ns_ = 0;  ///< while dirty_: the last byte or missed deadline [monotonic ns]
  Packet packet_{};
  BulkReadItem items_[MaxServos] = {};
  BulkReadItem asked_[MaxServos] = {};  ///< this cycle's request: the present servos
  std::uint8_t asked_ids_[MaxServos] = {};
  std::size_t asked_offsets_[MaxServos] = {};  ///< their data offsets in the caller's buffer
  std::uint8_t asked_index_[MaxServos] = {};   ///< their slots in the caller's arrays
  ServoReply asked_replies_[MaxServos] = {};
  std::size_t offsets_[MaxServos] = {};
  std::uint32_t cycle_ = 0;
  ServoStats stats_[256] = {};
  ServoHealth health_[256] = {};
  std::uint8_t tx_[max_packet_bytes] = {};
  std::uint8_t rx_[512] = {};
  std::uint8_t fast_rx_[max_packet_bytes] = {};
};

}  // namespace dxl
}  // namespace capstep
