// capstep_dxl_bus_sim: N emulated Dynamixel servos behind a pseudo-terminal.
//
//   capstep_dxl_bus_sim [--servos N] [--first-id ID] [--baud B] [--model xm430|mx28]
//                       [--protocol 1|2] [--return-delay US] [--tau S] [--seed S]
//                       [--fault KIND:ID[:VALUE]]... [--rt]
//
// The first line on stdout is the pty's path (open it like /dev/ttyUSB0). Faults:
//   drop:ID[:P]   drop a reply with probability P (default 1)
//   crc:ID[:P]    corrupt the reply's CRC/checksum with probability P (default 1)
//   delay:ID:US   answer US microseconds late
//   alert:ID      hardware error (overheating): alert bit in every status, torque off
//   dead:ID       never answer
//   dead:ID:T0[:T1]  silent from T0 until T1 seconds after the start (no T1: for good)
//   torqueoff:ID[:T0]  Torque Enable switched to 0 at T0 seconds (default 0), as a user's write,
//                 a brown-out reset or a reboot leaves it: no alert, the servo answers and goes
//                 limp; a later torque-on write switches it back on
// Timing: a request of n bytes ends n * 10 / baud after its first byte arrived; each servo
// answers after its Return Delay Time (register, 2 us units; --return-delay sets it) and its
// reply is written to the pty when its last byte would have left the wire. Servos answer a
// sync/bulk read in request order, each after the previous reply (or the request) ended; a
// silent servo's turn is skipped. A request that arrives while replies are still due collides
// with them on the half-duplex bus: those replies are lost.
// Instructions: each is checked as a servo checks it (servo_rules.hpp) before anything is done;
// a malformed one is answered with the e-manual's error status by the servo it names (a
// broadcast gets none) and changes nothing.
// Motion: present position follows the goal with a first-order lag (time constant --tau) while
// torque is on; velocity is its derivative, current (load on MX-28) proportional to the lag.
// --rt: SCHED_FIFO (best effort), so the emulated timing holds on a loaded machine.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/prctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "dxl/clock.hpp"
#include "dxl/control_table.hpp"
#include "dxl/fast_reply.hpp"
#include "dxl/parser.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "../../cli_style.hpp"
#include "realtime.hpp"
#include "servo_rules.hpp"

namespace {

using namespace capstep::dxl;
using capstep::dxl::Status;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

enum class FaultKind { drop, crc, delay, alert, dead, torque_off };
struct Fault {
  FaultKind kind;
  int id;
  double value;
  double until = -1;  ///< dead: revived at this time [s] (negative: never)
};

constexpr std::size_t table_size = 256;

struct Servo {
  std::uint8_t id = 0;
  std::uint8_t table[table_size] = {};
  std::uint8_t pending[table_size] = {};  // reg write
  int pending_address = -1;
  int pending_size = 0;
  double position = 2048;  // [ticks]
  double velocity = 0;     // [ticks/s]
  std::int64_t last_ns = 0;
  double drop_p = 0, crc_p = 0;
  std::int64_t extra_delay_ns = 0;
  bool alert = false;
  std::int64_t dead_from_ns = -1, dead_until_ns = -1;  ///< silent in [from, until); -1 until: for good
  std::int64_t torque_off_ns = -1;                     ///< Torque Enable goes to 0 then (-1: never)
};

struct Chunk {
  std::int64_t due_ns;
  std::vector<std::uint8_t> bytes;
  bool is_reply;
};

class Simulator {
 public:
  Simulator(const ControlTable& ct, int servos, int first_id, std::uint32_t baud, int return_delay_us,
            double tau, std::uint64_t seed, const std::vector<Fault>& faults)
      : ct_(ct), baud_(baud), tau_(tau), rng_(seed), parser_(ct.protocol, false), start_ns_(monotonic_ns()) {
    for (int i = 0; i < servos; ++i) {
      Servo s;
      s.id = static_cast<std::uint8_t>(first_id + i);
      s.position = 2048 + 40 * std::sin(0.7 * i);
      reset_table(s, return_delay_us);
      for (const Fault& f : faults) {
        if (f.id != s.id) continue;
        switch (f.kind) {
          case FaultKind::drop: s.drop_p = f.value; break;
          case FaultKind::crc: s.crc_p = f.value; break;
          case FaultKind::delay: s.extra_delay_ns = static_cast<std::int64_t>(f.value * 1000); break;
          case FaultKind::alert: s.alert = true; break;
          case FaultKind::dead:
            s.dead_from_ns = start_ns_ + static_cast<std::int64_t>(f.value * 1e9);
            s.dead_until_ns = f.until < 0 ? -1 : start_ns_ + static_cast<std::int64_t>(f.until * 1e9);
            break;
          case FaultKind::torque_off:
            s.torque_off_ns = start_ns_ + static_cast<std::int64_t>(f.value * 1e9);
            break;
        }
      }
      if (s.alert) raise_alert(s);
      servos_.push_back(s);
    }
  }

  void on_bytes(const std::uint8_t* bytes, std::size_t n, std::int64_t arrival_ns) {
    if (request_start_ns_ == 0 || parser_.buffered() == 0) request_start_ns_ = arrival_ns;
    std::size_t fed = 0;
    while (fed < n) {
      fed += parser_.push(bytes + fed, n - fed);
      for (;;) {
        const ParseEvent ev = parser_.next(packet_);
        if (ev == ParseEvent::need_more) break;
        if (ev != ParseEvent::packet) continue;
        const std::size_t wire = packet_wire_bytes();
        // The master talking while replies are still due: on a half-duplex bus they collide,
        // so the pending replies are lost (and never reach the driver late).
        if (!out_.empty() && out_.back().is_reply) {
          while (!out_.empty() && out_.back().is_reply && out_.back().due_ns > request_start_ns_) {
            out_.pop_back();
          }
          bus_free_ns_ = std::min(bus_free_ns_, std::max(request_start_ns_, last_request_end_ns_));
        }
        const std::int64_t start = std::max(request_start_ns_, bus_free_ns_);
        slot_end_ns_ = start + wire_time_ns(wire, baud_);
        bus_free_ns_ = slot_end_ns_;
        last_request_end_ns_ = slot_end_ns_;
        handle();
        request_start_ns_ = arrival_ns;
      }
    }
  }

  std::deque<Chunk>& out() { return out_; }

 private:
  bool v2() const { return ct_.protocol == Protocol::v2; }
  std::size_t packet_wire_bytes() const {
    // Re-encoding gives the stuffed size the request had on the wire.
    std::uint8_t tmp[max_packet_bytes];
    const Encoded e = v2() ? p2::encode_instruction(packet_.id, packet_.instruction, packet_.params,
                                                    packet_.param_count, tmp, sizeof tmp)
                           : p1::encode_instruction(packet_.id, packet_.instruction, packet_.params,
                                                    packet_.param_count, tmp, sizeof tmp);
    return e.size;
  }

  void reset_table(Servo& s, int return_delay_us) {
    std::memset(s.table, 0, table_size);
    put(s, ct_.model_number_item, ct_.model_number);
    if (v2()) {
      s.table[6] = 46;  // firmware version: fast sync read needs 45+
      s.table[7] = s.id;
      s.table[8] = 3;  // 1 Mbps
      s.table[ct_.operating_mode.address] = 3;
    } else {
      s.table[2] = 40;
      s.table[3] = s.id;
      s.table[4] = 1;
    }
    s.table[ct_.return_delay_time.address] = static_cast<std::uint8_t>(std::min(254, return_delay_us / 2));
    s.table[ct_.status_return_level.address] = 2;
    s.table[ct_.position_p_gain.address] = ct_.position_p_gain.size == 2 ? 128 : 32;
    put(s, ct_.goal_position, static_cast<std::uint32_t>(std::lround(s.position)));
    put(s, ct_.present_voltage, 120);
    put(s, ct_.present_temperature, 35);
    s.last_ns = monotonic_ns();
    update_present(s, 0);
  }

  static void put(Servo& s, Item item, std::uint32_t value) {
    if (item.size == 0) return;
    write_le(value, s.table + item.address, item.size);
  }
  static std::uint32_t get(const Servo& s, Item item) {
    return item.size == 0 ? 0 : read_le(s.table + item.address, item.size);
  }

  void raise_alert(Servo& s) {
    s.alert = true;
    if (ct_.hardware_error_status.size) s.table[ct_.hardware_error_status.address] = 0x04;
    s.table[ct_.torque_enable.address] = 0;
  }

  /// ERR for a Protocol 2.0 error number (1.0 gets the matching bit), with the alert.
  std::uint8_t error_byte(const Servo& s, std::uint8_t number) const {
    if (v2()) return static_cast<std::uint8_t>((s.alert ? 0x80 : 0) | number);
    return static_cast<std::uint8_t>((s.alert ? error_bit_p1::overheating : 0) | sim::p1_error_bits(number));
  }

  void clear_alert(Servo& s) {
    s.alert = false;
    if (ct_.hardware_error_status.size) s.table[ct_.hardware_error_status.address] = 0;
  }

  /// Advances the first-order motion to now and refreshes the present registers; a torque-off
  /// fault due by then switches the torque off at its time (the motion stops there).
  void advance(Servo& s, std::int64_t now) {
    if (s.torque_off_ns >= 0 && now >= s.torque_off_ns) {
      const std::int64_t at = std::max(s.torque_off_ns, s.last_ns);
      s.torque_off_ns = -1;
      advance(s, at);
      s.table[ct_.torque_enable.address] = 0;
    }
    const double dt = static_cast<double>(now - s.last_ns) * 1e-9;
    s.last_ns = now;
    if (dt <= 0) return;
    const double goal = goal_ticks(s);
    const double before = s.position;
    if (s.table[ct_.torque_enable.address] != 0)
      s.position += (goal - s.position) * (1 - std::exp(-dt / tau_));
    s.velocity = (s.position - before) / dt;
    update_present(s, goal - s.position);
  }

  double goal_ticks(const Servo& s) const {
    return ct_.protocol == Protocol::v1
               ? static_cast<double>(get(s, ct_.goal_position))
               : static_cast<double>(static_cast<std::int32_t>(get(s, ct_.goal_position)));
  }

  /// Whether the servo moves now: the lag's own speed, (goal - position) / tau, as the
  /// velocity register averages over the time since the last request.
  bool moving(const Servo& s) const {
    const double speed = std::abs(goal_ticks(s) - s.position) / tau_;  // [ticks/s]
    return s.table[ct_.torque_enable.address] != 0 && speed > 1.0;
  }

  void update_present(Servo& s, double lag_ticks) {
    const auto ticks = static_cast<std::int32_t>(std::lround(s.position));
    const double units = s.velocity * 60.0 / 4096.0 / Units<double>::rpm_per_unit(ct_.model);
    const long current = std::lround(std::max(-1000.0, std::min(1000.0, 0.5 * lag_ticks)));
    if (v2()) {
      put(s, ct_.present_position, static_cast<std::uint32_t>(ticks));
      put(s, ct_.present_velocity, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(units))));
      put(s, ct_.present_current, static_cast<std::uint32_t>(static_cast<std::int32_t>(current)) & 0xFFFFu);
    } else {
      put(s, ct_.present_position, static_cast<std::uint32_t>(std::max(0, std::min(4095, ticks))));
      const long v = std::min(1023L, std::labs(std::lround(units)));
      put(s, ct_.present_velocity, static_cast<std::uint32_t>(v | (units < 0 ? 0x400 : 0)));
      const long l = std::min(1023L, std::labs(current));
      put(s, ct_.present_current, static_cast<std::uint32_t>(l | (current < 0 ? 0x400 : 0)));
    }
  }

  Servo* find(std::uint8_t id) {
    for (Servo& s : servos_) {
      if (s.id == id) return &s;
    }
    return nullptr;
  }

  /// Silent at the time of the current slot (a dead fault's window).
  bool dead(const Servo& s) const {
    return s.dead_from_ns >= 0 && slot_end_ns_ >= s.dead_from_ns &&
           (s.dead_until_ns < 0 || slot_end_ns_ < s.dead_until_ns);
  }

  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < p; }

  /// Schedules `bytes` as servo `s`'s reply after the current slot.
  void reply(Servo& s, std::vector<std::uint8_t> bytes) {
    if (dead(s) || chance(s.drop_p)) return;
    if (chance(s.crc_p)) bytes.back() ^= 0x5A;
    const std::int64_t start = slot_end_ns_ + return_delay_ns(s) + s.extra_delay_ns;
    slot_end_ns_ = start + wire_time_ns(bytes.size(), baud_);
    bus_free_ns_ = slot_end_ns_;
    out_.push_back({slot_end_ns_, std::move(bytes), true});
  }
  std::int64_t return_delay_ns(const Servo& s) const {
    return static_cast<std::int64_t>(s.table[ct_.return_delay_time.address]) * 2000;
  }

  void status(Servo& s, std::uint8_t number, const std::uint8_t* params, std::size_t n) {
    std::uint8_t buf[max_packet_bytes];
    const Encoded e = v2() ? p2::encode_status(s.id, error_byte(s, number), params, n, buf, sizeof buf)
                           : p1::encode_status(s.id, error_byte(s, number), params, n, buf, sizeof buf);
    if (e.status == Status::ok) reply(s, std::vector<std::uint8_t>(buf, buf + e.size));
  }

  bool answers(const Servo& s, bool is_read) const {
    const std::uint8_t level = s.table[ct_.status_return_level.address];
    return level >= 2 || (level == 1 && is_read);
  }

  void read_reply(Servo& s, unsigned address, unsigned length) {
    advance(s, slot_end_ns_);
    if (address + length > table_size) {
      status(s, error_number_p2::data_range, nullptr, 0);
      return;
    }
    status(s, 0, s.table + address, length);
  }

  void apply_write(Servo& s, unsigned address, const std::uint8_t* data, unsigned size) {
    if (address + size > table_size) return;
    advance(s, slot_end_ns_);
    if (s.alert && address <= ct_.torque_enable.address && ct_.torque_enable.address < address + size) {
      // Hardware-error shutdown: torque stays off until a reboot.
      std::uint8_t copy[table_size];
      std::memcpy(copy, data, size);
      copy[ct_.torque_enable.address - address] = 0;
      std::memcpy(s.table + address, copy, size);
      return;
    }
    std::memcpy(s.table + address, data, size);
  }

  void handle() {
    const Packet& p = packet_;
    const std::uint8_t* a = p.params;
    const unsigned n = p.param_count;
    const bool broadcast = p.id == broadcast_id_p2;
    if (p.is_status) return;  // another servo's reply: nothing for a servo to do
    // A servo checks the whole instruction before it acts on any part of it.
    if (const std::uint8_t error = sim::check_instruction(ct_.protocol, p)) return refuse(error);
    auto u16 = [&](unsigned at) { return static_cast<unsigned>(read_le(a + at, 2)); };
    switch (p.instruction) {
      case instruction::ping:
        for (Servo& s : servos_) {
          if (!broadcast && s.id != p.id) continue;
          if (v2()) {
            const std::uint8_t params[3] = {s.table[0], s.table[1], s.table[6]};
            status(s, 0, params, 3);
          } else {
            status(s, 0, nullptr, 0);
          }
        }
        return;
      case instruction::read: {
        Servo* s = find(p.id);
        if (s == nullptr || !answers(*s, true)) return;
        return v2() ? read_reply(*s, u16(0), u16(2)) : read_reply(*s, a[0], a[1]);
      }
      case instruction::write:
      case instruction::reg_write: {
        const unsigned head = v2() ? 2 : 1;
        const unsigned address = v2() ? u16(0) : a[0];
        const unsigned size = n - head;
        const bool fits = address + size <= table_size;
        for (Servo& s : servos_) {
          if (!broadcast && s.id != p.id) continue;
          if (fits && p.instruction == instruction::write) {
            apply_write(s, address, a + head, size);
          } else if (fits) {
            std::memcpy(s.pending, a + head, size);
            s.pending_address = static_cast<int>(address);
            s.pending_size = static_cast<int>(size);
          }
          if (!broadcast && answers(s, false)) status(s, fits ? 0 : error_number_p2::data_range, nullptr, 0);
        }
        return;
      }
      case instruction::action:
        for (Servo& s : servos_) {
          if (!broadcast && s.id != p.id) continue;
          const bool registered = s.pending_address >= 0;
          if (registered) {
            apply_write(s, static_cast<unsigned>(s.pending_address), s.pending,
                        static_cast<unsigned>(s.pending_size));
          }
          s.pending_address = -1;
          // e-manual: an action with no reg write before it is an instruction error.
          const std::uint8_t result = registered ? 0 : error_number_p2::instruction;
          if (!broadcast && answers(s, false)) status(s, result, nullptr, 0);
        }
        return;
      case instruction::reboot:
      case instruction::factory_reset:
      case instruction::clear: {
        Servo* s = find(p.id);
        if (s == nullptr) return;
        std::uint8_t result = 0;
        if (p.instruction == instruction::clear) {
          result = clear(*s, a[0]);
        } else {
          clear_alert(*s);
          s->table[ct_.torque_enable.address] = 0;
        }
        if (answers(*s, false)) status(*s, result, nullptr, 0);
        return;
      }
      case instruction::sync_write: {
        const unsigned head = v2() ? 4 : 2;
        const unsigned address = v2() ? u16(0) : a[0];
        const unsigned length = v2() ? u16(2) : a[1];
        for (unsigned at = head; at + 1 + length <= n; at += 1 + length) {
          if (Servo* s = find(a[at])) apply_write(*s, address, a + at + 1, length);
        }
        return;
      }
      case instruction::bulk_write:
        for (unsigned at = 0; at < n;) {  // the layout was checked: the blocks end at n
          const unsigned length = u16(at + 3);
          if (Servo* s = find(a[at])) apply_write(*s, u16(at + 1), a + at + 5, length);
          at += 5 + length;
        }
        return;
      case instruction::sync_read:
        for (unsigned i = 4; i < n; ++i) {
          if (Servo* s = find(a[i])) read_reply(*s, u16(0), u16(2));
        }
        return;
      case instruction::bulk_read:
        if (v2()) {
          for (unsigned at = 0; at + 5 <= n; at += 5) {
            if (Servo* s = find(a[at])) read_reply(*s, u16(at + 1), u16(at + 3));
          }
        } else {
          for (unsigned at = 1; at + 3 <= n; at += 3) {
            if (Servo* s = find(a[at + 1])) read_reply(*s, a[at + 2], a[at]);
          }
        }
        return;
      case instruction::fast_sync_read:
      case instruction::fast_bulk_read:
        if (v2()) fast_read(p.instruction == instruction::fast_sync_read);
        return;
      default:  // check_instruction() refused every other instruction
        return;
    }
  }

  /// A malformed instruction: the servo it names answers the error and does nothing. A
  /// broadcast gets no status (e-manual), and a group instruction whose layout is wrong
  /// cannot be trusted to name servos: nobody answers it.
  void refuse(std::uint8_t error) {
    Servo* s = find(packet_.id);  // no servo has the broadcast ID
    if (s == nullptr) return;
    const bool is_read = packet_.instruction == instruction::read;
    if (packet_.instruction == instruction::ping || answers(*s, is_read)) status(*s, error, nullptr, 0);
  }

  /// Clear, its parameters checked. Multi-turn clear brings the present position back into
  /// one turn, and only while the servo stands still (else result fail, e-manual); the goal
  /// moves by the same turns so the servo stays where it is. Error clear ends a hardware-error
  /// shutdown as a reboot would, without the reboot.
  std::uint8_t clear(Servo& s, std::uint8_t kind) {
    advance(s, slot_end_ns_);
    if (kind == static_cast<std::uint8_t>(p2::ClearKind::error)) {
      clear_alert(s);
      return 0;
    }
    if (moving(s)) return error_number_p2::result_fail;
    const double turns = std::floor(s.position / 4096.0);
    const auto goal = static_cast<std::int32_t>(get(s, ct_.goal_position));
    s.position -= 4096.0 * turns;
    put(s, ct_.goal_position, static_cast<std::uint32_t>(goal - static_cast<std::int32_t>(4096 * turns)));
    update_present(s, 0);
    return 0;
  }

  /// One combined reply; each servo's block is written when it would have left the wire.
  void fast_read(bool sync) {
    const Packet& p = packet_;
    const std::uint8_t* a = p.params;
    struct Ask {
      Servo* servo;
      unsigned address, length;
    };
    std::vector<Ask> asks;
    std::size_t total_data = 0, asked = 0;
    if (sync) {
      if (p.param_count < 5) return;
      const unsigned address = static_cast<unsigned>(read_le(a, 2));
      const unsigned length = static_cast<unsigned>(read_le(a + 2, 2));
      for (unsigned i = 4; i < p.param_count; ++i) {
        asks.push_back({find(a[i]), address, length});
      }
    } else {
      for (unsigned at = 0; at + 5 <= p.param_count; at += 5) {
        asks.push_back({find(a[at]), static_cast<unsigned>(read_le(a + at + 1, 2)),
                        static_cast<unsigned>(read_le(a + at + 3, 2))});
      }
    }
    for (const Ask& q : asks) {
      total_data += q.length;
      ++asked;
      if (q.address + q.length > table_size) return;
    }
    std::vector<std::uint8_t> buf(fast::reply_bytes(nullptr, 0) + total_data + 4 * asked);
    fast::ReplyBuilder builder(buf.data(), buf.size(), asked, total_data);
    std::size_t sent = 0;  // bytes of buf already scheduled
    bool first = true;
    for (const Ask& q : asks) {
      Servo* s = q.servo;
      if (s == nullptr || dead(*s) || chance(s->drop_p)) continue;
      advance(*s, slot_end_ns_);
      const std::size_t at = builder.add_block(error_byte(*s, 0), s->id, s->table + q.address, q.length);
      const std::size_t end = at + 2 + q.length + 2;
      if (chance(s->crc_p)) buf[end - 1] ^= 0x5A;  // the next blocks' CRCs cover this byte as sent
      const std::size_t from = first ? 0 : sent;
      const std::int64_t start = slot_end_ns_ + (first ? return_delay_ns(*s) : 0) + s->extra_delay_ns;
      slot_end_ns_ = start + wire_time_ns(end - from, baud_);
      bus_free_ns_ = slot_end_ns_;
      out_.push_back({slot_end_ns_,
                      std::vector<std::uint8_t>(buf.begin() + static_cast<long>(from),
                                                buf.begin() + static_cast<long>(end)),
                      true});
      sent = end;
      first = false;
    }
  }

  const ControlTable& ct_;
  std::uint32_t baud_;
  double tau_;
  std::mt19937_64 rng_;
  Parser<> parser_;
  Packet packet_{};
  std::vector<Servo> servos_;
  std::deque<Chunk> out_;
  std::int64_t start_ns_;
  std::int64_t request_start_ns_ = 0, slot_end_ns_ = 0, bus_free_ns_ = 0, last_request_end_ns_ = 0;
};

bool parse_fault(const char* text, Fault& f) {
  char kind[16] = {};
  int id = -1;
  double value = -1, until = -1;
  const int got = std::sscanf(text, "%15[a-z]:%d:%lf:%lf", kind, &id, &value, &until);
  if (got < 2 || id < 0 || id > 252) return false;
  const std::string k = kind;
  if (k == "dead" && got >= 3) {
    if (value < 0 || (got == 4 && !(until > value))) return false;
    f = {FaultKind::dead, id, value, got == 4 ? until : -1.0};
    return true;
  }
  if (got == 4) return false;  // a window is for dead only
  if (k == "drop")
    f = {FaultKind::drop, id, got == 3 ? value : 1.0};
  else if (k == "crc")
    f = {FaultKind::crc, id, got == 3 ? value : 1.0};
  else if (k == "delay" && got == 3)
    f = {FaultKind::delay, id, value};
  else if (k == "alert")
    f = {FaultKind::alert, id, 0};
  else if (k == "dead")
    f = {FaultKind::dead, id, 0};
  else if (k == "torqueoff" && (got == 2 || value >= 0))
    f = {FaultKind::torque_off, id, got == 3 ? value : 0.0};
  else
    return false;
  return true;
}

const char kDescription[] =
    "usage: capstep_dxl_bus_sim [--servos N] [--first-id ID] [--baud B] [--model xm430|mx28]\n"
    "       [--protocol 1|2] [--return-delay US] [--tau S] [--seed S] [--fault KIND:ID[:VALUE]]... [--rt]\n"
    "faults: drop:ID[:P] crc:ID[:P] delay:ID:US alert:ID dead:ID[:T0[:T1]] torqueoff:ID[:T0] (seconds)\n"
    "A simulated Dynamixel bus on a pseudo-terminal; its path is the first line on stdout.";

}  // namespace

int main(int argc, char** argv) {
  namespace cx = capstep_examples;
  int servos = 20, first_id = 1, protocol = 2, return_delay_us = 500;
  long baud = 1000000;
  double tau = 0.05;
  std::uint64_t seed = 1;
  std::string model = "xm430";
  std::vector<std::string> fault_texts;
  std::vector<Fault> faults;
  bool realtime = false;
  CLI::App app(kDescription, "capstep_dxl_bus_sim");
  cx::apply_style(app);
  app.add_option("--servos", servos, "simulated servos")->check(CLI::Range(1, 253));
  app.add_option("--first-id", first_id, "the first servo's ID")->check(CLI::Range(0, 253));
  app.add_option("--baud", baud, "baud rate")->check(CLI::Range(1L, 12000000L));
  app.add_option("--model", model, "servo model (xm430 speaks protocol 2 only)")
      ->check(CLI::IsMember({"xm430", "mx28"}));
  app.add_option("--protocol", protocol, "Dynamixel protocol")->check(CLI::IsMember({1, 2}));
  app.add_option("--return-delay", return_delay_us, "the servos' return delay [us]")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--tau", tau, "the servos' first-order time constant [s]")->check(cx::positive());
  app.add_option("--seed", seed, "the faults' seed");
  cx::add_repeatable(app, "--fault", fault_texts, "KIND:ID[:VALUE]", "a fault (faults: above)");
  app.add_flag("--rt", realtime, "real-time scheduling when permitted");
  app.callback([&] {
    for (const std::string& text : fault_texts) {
      Fault f{};
      if (!parse_fault(text.c_str(), f))
        throw CLI::ValidationError(
            "--fault: bad fault '" + text +
            "' (drop:ID[:P] crc:ID[:P] delay:ID:US alert:ID dead:ID[:T0[:T1]] torqueoff:ID[:T0])");
      faults.push_back(f);
    }
  });
  if (const int code = cx::parse(app, argc, argv); code >= 0) return code;
  const ControlTable* ct = nullptr;
  if (model == "xm430" && protocol == 2)
    ct = &xm430_w350_table;
  else if (model == "mx28" && protocol == 2)
    ct = &mx28_p2_table;
  else if (model == "mx28" && protocol == 1)
    ct = &mx28_p1_table;
  const int max_id = protocol == 2 ? 252 : 253;
  if (ct == nullptr || first_id + servos - 1 > max_id) {
    std::fprintf(stderr,
                 "capstep_dxl_bus_sim: --model %s does not speak --protocol %d, or IDs %d..%d exceed %d "
                 "(xm430 speaks protocol 2 only)\n",
                 model.c_str(), protocol, first_id, first_id + servos - 1, max_id);
    return cx::kBadCommandLine;
  }

  int master = -1, slave = -1;
  char name[256] = {};
  termios raw{};
  cfmakeraw(&raw);
  if (openpty(&master, &slave, name, &raw, nullptr) != 0) {
    std::perror("capstep_dxl_bus_sim: openpty");
    return 1;
  }
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  if (realtime) try_realtime("capstep_dxl_bus_sim");  // wake on time: replies are due to the microsecond
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  // Built before the path is printed: fault times count from before a client can connect.
  Simulator sim(*ct, servos, first_id, static_cast<std::uint32_t>(baud), return_delay_us, tau, seed, faults);
  std::printf("%s\n", name);
  std::fflush(stdout);
  std::uint8_t buf[4096];
  while (!g_stop) {
    auto& out = sim.out();
    timespec ts{1, 0};
    if (!out.empty()) {
      const std::int64_t wait = std::max<std::int64_t>(0, out.front().due_ns - monotonic_ns());
      ts = {static_cast<time_t>(wait / 1000000000), static_cast<long>(wait % 1000000000)};
    }
    pollfd p{master, POLLIN, 0};
    const int ready = ppoll(&p, 1, &ts, nullptr);
    if (ready < 0 && errno != EINTR) break;
    if (ready > 0 && (p.revents & POLLIN)) {
      const ssize_t n = read(master, buf, sizeof buf);
      if (n > 0) sim.on_bytes(buf, static_cast<std::size_t>(n), monotonic_ns());
    }
    const std::int64_t now = monotonic_ns();
    while (!out.empty() && out.front().due_ns <= now) {
      const auto& bytes = out.front().bytes;
      if (write(master, bytes.data(), bytes.size()) < 0 && errno != EAGAIN) break;
      out.pop_front();
    }
  }
  close(slave);
  close(master);
  return 0;
}
