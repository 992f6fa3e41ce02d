// Bus tests through capstep_dxl_bus_sim over a real pty and the real SerialPort code path:
// group reads with per-servo status under injected faults, retries, statistics, timeouts on
// the monotonic clock without busy-waiting, chunked reads, no allocation per cycle, the tool.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "dxl/bus.hpp"
#include "dxl/control_table.hpp"
#include "dxl/parser.hpp"
#include "dxl/serial_port.hpp"
#include "oracle.hpp"
#include "sim_process.hpp"

using namespace capstep::dxl;
using capstep::dxl::Status;
using capstep_dxl_test::SimProcess;

namespace {

constexpr std::uint32_t kBaud = 1000000;

/// Generous margin: on a loaded CI machine the simulator may be descheduled for milliseconds,
/// and these tests are about injected faults, not about scheduling luck.
BusConfig test_config(Protocol protocol = Protocol::v2, std::uint8_t retries = 0) {
  BusConfig c;
  c.protocol = protocol;
  c.baud = kBaud;
  c.return_delay_us = 0;
  c.turnaround_us = 40000;
  c.retry.max_retries = retries;
  return c;
}

std::vector<std::string> sim_args(int servos, std::vector<std::string> extra) {
  // --rt: the simulator keeps its emulated timing on a loaded machine (best effort).
  std::vector<std::string> a = {
      "--servos", std::to_string(servos), "--baud", std::to_string(kBaud), "--return-delay", "0", "--rt"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Rig {
  SimProcess sim;
  SerialPort port;
  Bus<SerialPort> bus;
  Rig(int servos, std::vector<std::string> extra, BusConfig config = test_config())
      : sim(CAPSTEP_DXL_SIM, sim_args(servos, extra)), bus(port, config) {
    REQUIRE(!sim.path().empty());
    REQUIRE(port.open(sim.path().c_str(), config.baud) == Status::ok);
  }
};

std::vector<std::uint8_t> ids_1_to(int n) {
  std::vector<std::uint8_t> ids;
  for (int i = 1; i <= n; ++i) ids.push_back(static_cast<std::uint8_t>(i));
  return ids;
}

}  // namespace

TEST_CASE("bus: ping, write and read one servo through the simulator", "[dxl][bus]") {
  Rig rig(3, {});
  const PingResult ping = rig.bus.ping(2);
  REQUIRE(ping.reply.status == Status::ok);
  CHECK(ping.model_number == 1020);
  CHECK(rig.bus.ping(9).reply.status == Status::timeout);
  std::uint8_t goal[4];
  write_le(3000, goal, 4);
  REQUIRE(rig.bus.write(2, 116, goal, 4).status == Status::ok);
  std::uint8_t back[4] = {};
  REQUIRE(rig.bus.read(2, 116, 4, back).status == Status::ok);
  CHECK(read_le(back, 4) == 3000);
  // Reading past the control table: the servo answers with a data range error.
  const ServoReply bad = rig.bus.read(2, 250, 10, back);
  CHECK(bad.status == Status::ok);                // it answered ...
  CHECK(!bad.data_ok(Protocol::v2));              // ... with an error and no data
  CHECK(decode_error_p2(bad.error).number == 4);  // data range error
  CHECK(rig.bus.stats(2).error_replies == 1);
}

TEST_CASE("bus: sync write moves every servo, and sync, fast sync and bulk reads agree", "[dxl][bus]") {
  Rig rig(20, {"--tau", "0.02"});
  const auto ids = ids_1_to(20);
  std::vector<std::uint8_t> torque(20, 1), goals(80);
  for (int i = 0; i < 20; ++i) write_le(static_cast<std::uint32_t>(1500 + 50 * i), goals.data() + 4 * i, 4);
  REQUIRE(rig.bus.sync_write(64, 1, ids.data(), 20, torque.data()) == Status::ok);
  REQUIRE(rig.bus.sync_write(116, 4, ids.data(), 20, goals.data()) == Status::ok);
  usleep(300000);  // 15 time constants
  std::uint8_t data[80];
  ServoReply replies[20];
  GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 20, data, replies);
  REQUIRE(g.status == Status::ok);
  CHECK(g.ok_count == 20);
  for (int i = 0; i < 20; ++i) {
    INFO("servo " << i + 1);
    CHECK(replies[i].status == Status::ok);
    CHECK(std::abs(static_cast<int>(read_le(data + 4 * i, 4)) - (1500 + 50 * i)) <= 1);
  }
  // Torque off: the servos stand still, so the three read paths must return identical data.
  std::vector<std::uint8_t> off(20, 0);
  REQUIRE(rig.bus.sync_write(64, 1, ids.data(), 20, off.data()) == Status::ok);
  std::uint8_t a[200], b[200], c[200];
  REQUIRE(rig.bus.sync_read(126, 10, ids.data(), 20, a, replies).status == Status::ok);
  REQUIRE(rig.bus.fast_sync_read(126, 10, ids.data(), 20, b, replies).status == Status::ok);
  BulkReadItem items[20];
  for (int i = 0; i < 20; ++i) items[i] = {ids[i], 126, 10};
  REQUIRE(rig.bus.bulk_read(items, 20, c, replies).status == Status::ok);
  CHECK(std::memcmp(a, b, 200) == 0);
  CHECK(std::memcmp(a, c, 200) == 0);
  REQUIRE(rig.bus.fast_bulk_read(items, 20, c, replies).status == Status::ok);
  CHECK(std::memcmp(a, c, 200) == 0);
}

TEST_CASE("bus: one dead, corrupt, dropping or alerting servo costs its own data only",
          "[dxl][bus][faults]") {
  Rig rig(10, {"--fault", "dead:3", "--fault", "crc:5", "--fault", "drop:7", "--fault", "alert:9"});
  const auto ids = ids_1_to(10);
  std::uint8_t reference[40];
  for (int i = 0; i < 10; ++i) {
    if (i == 2 || i == 4 || i == 6) continue;
    REQUIRE(rig.bus.read(ids[i], 132, 4, reference + 4 * i).status == Status::ok);
  }
  for (int mode = 0; mode < 3; ++mode) {
    INFO("mode " << mode << " (0 sync, 1 fast sync, 2 bulk)");
    rig.bus.reset_stats();
    std::uint8_t data[40] = {};
    ServoReply replies[10];
    BulkReadItem items[10];
    for (int i = 0; i < 10; ++i) items[i] = {ids[i], 132, 4};
    const GroupResult g = mode == 0   ? rig.bus.sync_read(132, 4, ids.data(), 10, data, replies)
                          : mode == 1 ? rig.bus.fast_sync_read(132, 4, ids.data(), 10, data, replies)
                                      : rig.bus.bulk_read(items, 10, data, replies);
    CHECK(g.ok_count == 7);
    CHECK(g.status == Status::invalid_packet);
    for (int i = 0; i < 10; ++i) {
      INFO("servo " << i + 1);
      const Status expected = (i == 2 || i == 6) ? Status::timeout
                              : i == 4           ? Status::invalid_packet
                                                 : Status::ok;
      CHECK(replies[i].status == expected);
      if (expected == Status::ok) {
        CHECK(std::memcmp(data + 4 * i, reference + 4 * i, 4) == 0);  // torque off: unchanged
        CHECK(replies[i].alert(Protocol::v2) == (i == 8));
        CHECK(replies[i].data_ok(Protocol::v2));
      }
    }
    CHECK(rig.bus.stats(3).timeouts == 1);
    CHECK(rig.bus.stats(5).crc_errors == 1);
    CHECK(rig.bus.stats(7).timeouts == 1);
    CHECK(rig.bus.stats(9).alerts == 1);
    CHECK(rig.bus.stats(1).ok == 1);
  }
  // The alerting servo keeps torque off (hardware-error shutdown) until rebooted.
  std::uint8_t on = 1, torque = 9, hw = 0;
  REQUIRE(rig.bus.write(9, 64, &on, 1).status == Status::ok);
  REQUIRE(rig.bus.read(9, 64, 1, &torque).status == Status::ok);
  CHECK(torque == 0);
  REQUIRE(rig.bus.read(9, 70, 1, &hw).status == Status::ok);
  CHECK((hw & hardware_error_bit::overheating) != 0);
}

TEST_CASE("bus: the retry policy recovers replies dropped at random", "[dxl][bus][faults]") {
  Rig rig(6, {"--fault", "drop:2:0.5", "--fault", "crc:4:0.5", "--seed", "7"}, test_config(Protocol::v2, 3));
  const auto ids = ids_1_to(6);
  std::uint8_t data[24];
  ServoReply replies[6];
  int failures = 0, retried = 0;
  for (int cycle = 0; cycle < 40; ++cycle) {
    const GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
    failures += 6 - g.ok_count;
    retried += g.retried;
  }
  // P(a servo fails 4 times in a row) = 1/16 per cycle for each faulty one.
  CHECK(retried > 20);
  CHECK(failures < 15);
  CHECK(rig.bus.stats(2).retries > 0);
  CHECK(rig.bus.stats(4).crc_errors > 0);
  CHECK(rig.bus.stats(1).retries == 0);
  CHECK(rig.bus.stats(1).ok == 40);
}

TEST_CASE("bus: timeouts fire on time on the monotonic clock, without busy-waiting", "[dxl][bus][timing]") {
  BusConfig config = test_config();
  config.turnaround_us = 20000;
  Rig rig(2, {"--fault", "dead:2"}, config);
  std::uint8_t data[4];
  const std::int64_t budget = wire_time_ns(14, kBaud) + wire_time_ns(15, kBaud) + 20000000;
  // A live servo answers long before the deadline: the read ends on the reply, not on time.
  // (The fastest of a few reads, so one scheduling stall of the simulator cannot decide it.)
  std::int64_t fastest = budget * 10;
  for (int k = 0; k < 5; ++k) {
    const std::int64_t t1 = monotonic_ns();
    if (rig.bus.read(1, 132, 4, data).status == Status::ok) fastest = std::min(fastest, monotonic_ns() - t1);
  }
  CHECK(fastest < budget / 4);
  rig.bus.reset_stats();
  const std::uint64_t polls_before = rig.port.stats().poll_calls;
  const std::int64_t cpu0 = thread_cpu_ns();
  const std::int64_t t0 = monotonic_ns();
  const ServoReply r = rig.bus.read(2, 132, 4, data);
  const std::int64_t elapsed = monotonic_ns() - t0;
  const std::int64_t cpu = thread_cpu_ns() - cpu0;
  CHECK(r.status == Status::timeout);
  CHECK(elapsed >= budget);
  CHECK(elapsed < budget + 30000000);  // scheduling slack on a loaded machine
  CHECK(cpu < 3000000);                // waiting costs no CPU: not a spin loop
  CHECK(rig.port.stats().poll_calls - polls_before <= 4);
  CHECK(rig.bus.stats(2).timeouts == 1);
  // After a failure the next transaction first waits for a quiet line (one margin) ...
  const std::int64_t t3 = monotonic_ns();
  const Status after_failure = rig.bus.read(1, 132, 4, data).status;
  CHECK(monotonic_ns() - t3 >= 20000000);
  // ... and once a transaction succeeds the bus is clean: no drain before the next one.
  if (after_failure == Status::ok) {
    const std::uint64_t polls_clean = rig.port.stats().poll_calls;
    CHECK(rig.bus.read(1, 132, 4, data).status == Status::ok);
    CHECK(rig.port.stats().poll_calls - polls_clean <= 3);
  }
  // SerialPort alone: a read with nothing coming waits until its deadline.
  std::uint8_t buf[16];
  const std::int64_t t2 = monotonic_ns();
  const ReadResult none = rig.port.read_some(buf, sizeof buf, t2 + 5000000);
  CHECK(none.status == Status::timeout);
  CHECK(monotonic_ns() - t2 >= 5000000);
}

TEST_CASE("bus: replies are read in chunks, not a byte per syscall", "[dxl][bus]") {
  Rig rig(20, {});
  const auto ids = ids_1_to(20);
  std::uint8_t data[200];
  ServoReply replies[20];
  const PortStats before = rig.port.stats();
  REQUIRE(rig.bus.sync_read(126, 10, ids.data(), 20, data, replies).status == Status::ok);
  const std::uint64_t reads = rig.port.stats().read_calls - before.read_calls;
  const std::uint64_t bytes = rig.port.stats().bytes_read - before.bytes_read;
  CHECK(bytes == 20 * (11 + 10));
  CHECK(reads <= 21);  // at most one per reply (the simulator writes each when it is done)
  CHECK(bytes >= 10 * reads);
}

TEST_CASE("bus: a control cycle allocates nothing", "[dxl][bus][alloc]") {
  Rig rig(20, {});
  const auto ids = ids_1_to(20);
  static std::uint8_t goals[80], data[200];
  static ServoReply replies[20];
  for (int i = 0; i < 20; ++i) write_le(2048, goals + 4 * i, 4);
  int ok = 0;
  const auto n = capstep_test::count_allocations([&] {
    for (int cycle = 0; cycle < 5; ++cycle) {
      (void)rig.bus.sync_write(116, 4, ids.data(), 20, goals);
      ok += rig.bus.sync_read(132, 4, ids.data(), 20, data, replies).ok_count;
      ok += rig.bus.fast_sync_read(126, 10, ids.data(), 20, data, replies).ok_count;
    }
  });
  CHECK(n == 0);
  CHECK(ok == 200);
}

TEST_CASE("bus: Protocol 1.0 MX-28 sync write and bulk read, with a dead servo", "[dxl][bus][p1]") {
  Rig rig(4, {"--protocol", "1", "--model", "mx28", "--fault", "dead:3", "--tau", "0.02"},
          test_config(Protocol::v1));
  const auto ids = ids_1_to(4);
  REQUIRE(rig.bus.ping(1).reply.status == Status::ok);
  std::uint8_t model[2];
  REQUIRE(rig.bus.read(1, 0, 2, model).status == Status::ok);
  CHECK(read_le(model, 2) == 29);
  std::uint8_t torque[4] = {1, 1, 1, 1}, goals[8];
  for (int i = 0; i < 4; ++i) write_le(static_cast<std::uint32_t>(1000 + 500 * i), goals + 2 * i, 2);
  REQUIRE(rig.bus.sync_write(24, 1, ids.data(), 4, torque) == Status::ok);
  REQUIRE(rig.bus.sync_write(30, 2, ids.data(), 4, goals) == Status::ok);
  usleep(300000);
  std::uint8_t data[8];
  ServoReply replies[4];
  const GroupResult g = rig.bus.sync_read(36, 2, ids.data(), 4, data, replies);  // as a bulk read
  CHECK(g.ok_count == 3);
  CHECK(replies[2].status == Status::timeout);
  for (int i : {0, 1, 3}) {
    INFO("servo " << i + 1);
    REQUIRE(replies[i].status == Status::ok);
    CHECK(std::abs(static_cast<int>(read_le(data + 2 * i, 2)) - (1000 + 500 * i)) <= 1);
  }
}

namespace {
using Bytes = std::vector<std::uint8_t>;

/// Sends `request` as it stands (no codec in between) and returns the status packet that
/// comes back, empty if none does within `wait_ms`.
Bytes exchange(SerialPort& port, Protocol protocol, const Bytes& request, int wait_ms = 1000) {
  port.discard_input();
  REQUIRE(port.write_all(request.data(), request.size(), monotonic_ns() + 100000000) == Status::ok);
  static Parser<> parser(protocol, true);
  static Packet reply;
  parser = Parser<>(protocol, true);
  Bytes got;
  const std::int64_t deadline = monotonic_ns() + std::int64_t{wait_ms} * 1000000;
  std::uint8_t buf[256];
  for (;;) {
    const ReadResult r = port.read_some(buf, sizeof buf, deadline);
    if (r.status != Status::ok) return {};
    got.insert(got.end(), buf, buf + r.size);
    parser.push(buf, r.size);
    for (ParseEvent ev = parser.next(reply); ev != ParseEvent::need_more; ev = parser.next(reply)) {
      if (ev == ParseEvent::packet) return got;
    }
  }
}

/// What a servo sends back with no data: the e-manual's status packet, CRC from the oracle.
Bytes status_p2(std::uint8_t id, std::uint8_t error) {
  return capstep_dxl_test::packet_reference(id, {instruction::status, error});
}

/// A Protocol 2.0 instruction built by the test oracle (for the malformed ones the codec
/// refuses to encode).
Bytes request_p2(std::uint8_t id, std::uint8_t inst, Bytes params) {
  params.insert(params.begin(), inst);
  return capstep_dxl_test::packet_reference(id, params);
}

/// Protocol 1.0 packet: FF FF ID LEN CODE params CHK, checksum written out here.
Bytes packet_p1(std::uint8_t id, std::uint8_t code, const Bytes& params) {
  Bytes p = {0xFF, 0xFF, id, static_cast<std::uint8_t>(params.size() + 2), code};
  p.insert(p.end(), params.begin(), params.end());
  unsigned sum = 0;
  for (std::size_t i = 2; i < p.size(); ++i) sum += p[i];
  p.push_back(static_cast<std::uint8_t>(~sum & 0xFF));
  return p;
}

constexpr int kNoReplyMs = 150;  // a reply takes well under 1 ms of wire time at 1 Mbps
}  // namespace

TEST_CASE("sim: clear as the e-manual sends it, and malformed instructions get its error status",
          "[dxl][bus][sim]") {
  Rig rig(3, {});
  SerialPort& port = rig.port;
  const Bytes ok = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C};  // e-manual
  REQUIRE(status_p2(1, 0) == ok);
  // Clear, both kinds.
  const Bytes multi_turn_clear = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x10,
                                  0x01, 0x44, 0x58, 0x4C, 0x22, 0xB1, 0xDC};
  CHECK(exchange(port, Protocol::v2, multi_turn_clear) == ok);
  CHECK(exchange(port, Protocol::v2, request_p2(1, instruction::clear, {0x02, 0x45, 0x52, 0x43, 0x4C})) ==
        ok);
  // Issue 12: what `capstep_dxl encode clear 1` used to send. A servo takes no clear without
  // P1 and its fixed bytes: data length error.
  const Bytes bare_clear = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x10, 0x7F, 0x4E};
  CHECK(exchange(port, Protocol::v2, bare_clear) == status_p2(1, error_number_p2::data_length));
  CHECK(exchange(port, Protocol::v2, request_p2(1, instruction::clear, {0x01, 0x45, 0x52, 0x43, 0x4C})) ==
        status_p2(1, error_number_p2::data_range));  // the other kind's fixed bytes
  CHECK(exchange(port, Protocol::v2, request_p2(1, instruction::clear, {0x03, 0x44, 0x58, 0x4C, 0x22})) ==
        status_p2(1, error_number_p2::data_range));  // reserved P1
  // Factory reset and reboot: the e-manual's packets, then a bad mode and stray parameters.
  const Bytes factory_reset = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x06, 0x01, 0xA1, 0xE6};
  CHECK(exchange(port, Protocol::v2, factory_reset) == ok);
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::factory_reset, {0x07})) ==
        status_p2(2, error_number_p2::data_range));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::factory_reset, {})) ==
        status_p2(2, error_number_p2::data_length));
  const Bytes reboot = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x08, 0x2F, 0x4E};
  CHECK(exchange(port, Protocol::v2, reboot) == ok);
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::reboot, {0x00})) ==
        status_p2(2, error_number_p2::data_length));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::ping, {0x00})) ==
        status_p2(2, error_number_p2::data_length));
  // Read and write: layout, zero length, and an address past the control table.
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::read, {0x84, 0x00, 0x04})) ==
        status_p2(2, error_number_p2::data_length));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::read, {0x84, 0x00, 0x00, 0x00})) ==
        status_p2(2, error_number_p2::data_range));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::write, {0x74, 0x00})) ==
        status_p2(2, error_number_p2::data_length));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::write, {0xFE, 0x00, 0x01, 0x02, 0x03})) ==
        status_p2(2, error_number_p2::data_range));
  CHECK(exchange(port, Protocol::v2, request_p2(2, instruction::reg_write, {0xFE, 0x00, 0x01, 0x02, 0x03})) ==
        status_p2(2, error_number_p2::data_range));
  // Action: with nothing registered an instruction error (e-manual); after the e-manual's reg
  // write (200 to goal velocity, 104) it carries the write out.
  const Bytes action = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x05, 0x02, 0xCE};
  CHECK(exchange(port, Protocol::v2, action) == status_p2(1, error_number_p2::instruction));
  const Bytes reg_write = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x04,
                           0x68, 0x00, 0xC8, 0x00, 0x00, 0x00, 0xAE, 0x8E};
  CHECK(exchange(port, Protocol::v2, reg_write) == ok);
  CHECK(exchange(port, Protocol::v2, action) == ok);
  std::uint8_t velocity[4] = {};
  REQUIRE(rig.bus.read(1, 104, 4, velocity).status == Status::ok);
  CHECK(read_le(velocity, 4) == 200);
  CHECK(exchange(port, Protocol::v2, request_p2(3, instruction::backup, {0x01, 0x43, 0x54, 0x52, 0x4C})) ==
        status_p2(3, error_number_p2::instruction));
  // Broadcast group instructions get no status; a malformed one changes nothing.
  std::uint8_t goal[4] = {};
  REQUIRE(rig.bus.read(1, 116, 4, goal).status == Status::ok);
  const std::uint32_t goal_before = read_le(goal, 4);
  CHECK(exchange(port, Protocol::v2,
                 request_p2(0xFE, instruction::sync_write,
                            {0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00, 0x00, 0x02}),
                 kNoReplyMs)
            .empty());
  CHECK(exchange(port, Protocol::v2,
                 request_p2(0xFE, instruction::bulk_write,
                            {0x01, 0x74, 0x00, 0x04, 0x00, 0x96, 0x00, 0x00, 0x00, 0x02}),
                 kNoReplyMs)
            .empty());
  REQUIRE(rig.bus.read(1, 116, 4, goal).status == Status::ok);
  CHECK(read_le(goal, 4) == goal_before);
  // Group reads of zero bytes: nobody answers.
  CHECK(exchange(port, Protocol::v2, request_p2(0xFE, instruction::sync_read, {0x84, 0x00, 0x00, 0x00, 0x01}),
                 kNoReplyMs)
            .empty());
  CHECK(exchange(port, Protocol::v2, request_p2(0xFE, instruction::bulk_read, {0x01, 0x84, 0x00, 0x00, 0x00}),
                 kNoReplyMs)
            .empty());
  // The e-manual's sync read is still answered, first by ID 1 with its 4 bytes.
  const Bytes sync_read = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82,
                           0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE, 0xFA};
  const Bytes first = exchange(port, Protocol::v2, sync_read);
  static Packet reply;
  REQUIRE(p2::decode(first.data(), first.size(), reply).error == p2::DecodeError::none);
  CHECK(reply.id == 1);
  CHECK(reply.error == 0);
  CHECK(reply.param_count == 4);
}

TEST_CASE("sim: multi-turn clear only while stopped, error clear ends a hardware-error shutdown",
          "[dxl][bus][sim]") {
  Rig rig(2, {"--tau", "0.02", "--fault", "alert:1"});
  const std::uint8_t on = 1;
  REQUIRE(rig.bus.write(2, 64, &on, 1).status == Status::ok);
  std::uint8_t goal[4];
  write_le(3 * 4096 + 100, goal, 4);  // three turns and a bit
  REQUIRE(rig.bus.write(2, 116, goal, 4).status == Status::ok);
  std::uint8_t out[32];
  const Encoded clear = p2::encode_clear(2, p2::ClearKind::multi_turn, out, sizeof out);
  REQUIRE(clear.status == Status::ok);
  const Bytes request(out, out + clear.size);
  CHECK(exchange(rig.port, Protocol::v2, request) == status_p2(2, error_number_p2::result_fail));  // moving
  usleep(400000);  // 20 time constants: stopped
  CHECK(exchange(rig.port, Protocol::v2, request) == status_p2(2, 0));
  std::uint8_t present[4] = {};
  REQUIRE(rig.bus.read(2, 132, 4, present).status == Status::ok);
  CHECK(std::abs(read_le_signed(present, 4) - 100) <= 2);
  REQUIRE(rig.bus.read(2, 116, 4, present).status == Status::ok);
  CHECK(read_le_signed(present, 4) == 100);  // the goal moved with it: the servo stays put
  // Servo 1 is in hardware-error shutdown (overheating); error clear ends it, so its reply
  // already carries no alert.
  std::uint8_t hardware_error = 0;
  REQUIRE(rig.bus.read(1, 70, 1, &hardware_error).status == Status::ok);
  REQUIRE(hardware_error == hardware_error_bit::overheating);
  const Encoded error_clear = p2::encode_clear(1, p2::ClearKind::error, out, sizeof out);
  REQUIRE(error_clear.status == Status::ok);
  CHECK(exchange(rig.port, Protocol::v2, Bytes(out, out + error_clear.size)) == status_p2(1, 0));
  const ServoReply after = rig.bus.read(1, 70, 1, &hardware_error);
  REQUIRE(after.status == Status::ok);
  CHECK(hardware_error == 0);
  CHECK(!after.alert(Protocol::v2));
}

TEST_CASE("sim: Protocol 1.0 factory reset as the e-manual sends it, malformed ones refused",
          "[dxl][bus][sim][p1]") {
  Rig rig(2, {"--protocol", "1", "--model", "mx28", "--first-id", "0"}, test_config(Protocol::v1));
  const Bytes factory_reset = {0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7};
  const Bytes reset_ok = {0xFF, 0xFF, 0x00, 0x02, 0x00, 0xFD};
  CHECK(packet_p1(0, instruction::factory_reset, {}) == factory_reset);
  CHECK(exchange(rig.port, Protocol::v1, factory_reset) == reset_ok);
  // 1.0's reset takes no mode; reboot and clear are not 1.0 instructions: instruction error.
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(0, instruction::factory_reset, {0xFF})) ==
        packet_p1(0, error_bit_p1::instruction, {}));
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(1, instruction::reboot, {})) ==
        packet_p1(1, error_bit_p1::instruction, {}));
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(1, instruction::clear, {0x01, 0x44, 0x58, 0x4C, 0x22})) ==
        packet_p1(1, error_bit_p1::instruction, {}));
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(1, instruction::read, {0x24})) ==
        packet_p1(1, error_bit_p1::instruction, {}));
  // Out of range: the range bit.
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(1, instruction::read, {0x24, 0x00})) ==
        packet_p1(1, error_bit_p1::range, {}));
  CHECK(exchange(rig.port, Protocol::v1, packet_p1(1, instruction::write, {0xFF, 0x01, 0x02})) ==
        packet_p1(1, error_bit_p1::range, {}));
  // The e-manual's read (1 byte at 43): answered with data.
  CHECK(exchange(rig.port, Protocol::v1, {0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC}).size() == 7);
}

namespace {
/// Each key of `spec` is in the JSON object `j` with the named nlohmann type ("number" for any number).
void check_keys(const nlohmann::json& j, const std::vector<std::pair<const char*, const char*>>& spec) {
  for (const auto& [key, type] : spec) {
    CAPTURE(key, type, j.dump());
    REQUIRE(j.contains(key));
    const nlohmann::json& v = j.at(key);
    CHECK(((std::string(type) == "number" && v.is_number()) || std::string(v.type_name()) == type));
  }
}

std::string run(const std::string& command, int* exit_code) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int status = pclose(p);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}
}  // namespace

TEST_CASE("tool: scan lists the live servos, decode rejects what is not one valid packet", "[dxl][tool]") {
  SimProcess sim(CAPSTEP_DXL_SIM, sim_args(5, {"--fault", "dead:4"}));
  REQUIRE(!sim.path().empty());
  int code = -1;
  const std::string scan = run(std::string(CAPSTEP_DXL_TOOL) + " scan --port " + sim.path() +
                                   " --baud 1000000 --max-id 12 --turnaround-us 40000",
                               &code);
  CHECK(code == 0);
  INFO(scan);
  CHECK(scan.find("\"ids\":[1,2,3,5]") != std::string::npos);
  const nlohmann::json scanned = nlohmann::json::parse(scan);
  check_keys(scanned, {{"ids", "array"},
                       {"models", "array"},
                       {"port", "string"},
                       {"baud", "number"},
                       {"protocol", "number"},
                       {"elapsed_s", "number"},
                       {"low_latency", "boolean"},
                       {"ftdi_latency_timer_ms", "number"}});
  CHECK(scanned.at("port") == sim.path());
  CHECK(scanned.at("models").size() == 4);
  const std::string tool = CAPSTEP_DXL_TOOL;
  std::string out = run(tool + " decode FF FF FD 00 01 07 00 02 84 00 04 00 1D 15", &code);
  CHECK(code == 0);
  CHECK(out.find("\"params\":\"84 00 04 00\"") != std::string::npos);
  CHECK(out.find("\"crc_ok\":true") != std::string::npos);
  out = run(tool + " decode FF FF FD 00 01 07 00 02 84 00 04 00 1D 16", &code);
  CHECK(code != 0);
  CHECK(out.find("\"reason\":\"bad_crc\"") != std::string::npos);
  out = run(tool + " decode FF FF FD 00 01 07 00 02 84 00", &code);
  CHECK(code != 0);
  CHECK(out.find("truncated") != std::string::npos);
  out = run(tool + " decode FF FE FD 00 01 07 00 02 84 00 04 00 1D 15", &code);
  CHECK(code != 0);
  CHECK(out.find("bad_header") != std::string::npos);
  out = run(tool + " decode FF FF FD 00 01 07 00 02 84 00 04 00 1D 15 00", &code);
  CHECK(code != 0);
  out = run(tool + " encode sync-write 116 4 1:96 00 00 00,2:AA 00 00 00", &code);
  CHECK(code == 0);
  CHECK(out == "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87\n");
  out = run(tool + " --protocol 1 encode write 1 12 64 AA", &code);
  CHECK(out == "FF FF 01 05 03 0C 64 AA DC\n");
  run(tool + " encode read 1 132 2>/dev/null", &code);
  CHECK(code != 0);
  out = run(tool + " encode clear 1", &code);
  CHECK(out == "FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC\n");
  out = run(tool + " --protocol 1 encode factory-reset 0", &code);
  CHECK(code == 0);
  CHECK(out == "FF FF 00 02 06 F7\n");
}

namespace {
/// Runs capstep_dxl_walk with a stdin pipe; returns its stderr and exit code.
struct WalkRun {
  std::string err, out;
  int code = -1;
};
WalkRun run_walk(const std::vector<std::string>& args, const std::vector<std::string>& stdin_lines,
                 double signal_after_s) {
  int in[2], out[2], err[2];
  WalkRun r;
  if (pipe(in) != 0 || pipe(out) != 0 || pipe(err) != 0) return r;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(in[0], STDIN_FILENO);
    dup2(out[1], STDOUT_FILENO);
    dup2(err[1], STDERR_FILENO);
    for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) close(fd);
    std::vector<char*> argv{const_cast<char*>(CAPSTEP_DXL_WALK)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CAPSTEP_DXL_WALK, argv.data());
    _exit(127);
  }
  close(in[0]);
  close(out[1]);
  close(err[1]);
  usleep(300000);
  for (const std::string& line : stdin_lines) {
    const std::string l = line + "\n";
    if (write(in[1], l.data(), l.size()) < 0) break;
    usleep(200000);
  }
  if (signal_after_s > 0) {
    usleep(static_cast<useconds_t>(signal_after_s * 1e6));
    kill(pid, SIGTERM);
  }
  char buf[4096];
  for (int fd : {out[0], err[0]}) {
    ssize_t n;
    while ((n = read(fd, buf, sizeof buf)) > 0)
      (fd == out[0] ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
  }
  close(in[1]);
  int status = 0;
  waitpid(pid, &status, 0);
  close(out[0]);
  close(err[0]);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}
}  // namespace

namespace {
/// The knees' goal angles [rad, servo convention] read back from the simulator (op3 map: l_knee
/// id 14, direction +1; r_knee id 13, direction -1).
void read_knee_goals(const std::string& pty, double& left_rad, double& right_rad, std::uint8_t& torque) {
  SerialPort port;
  REQUIRE(port.open(pty.c_str(), kBaud) == Status::ok);
  Bus<SerialPort> bus(port, test_config());
  std::uint8_t goal[4];
  REQUIRE(bus.read(14, 116, 4, goal).status == Status::ok);
  left_rad = Unitsd::ticks_to_rad(static_cast<std::int32_t>(read_le(goal, 4)));
  REQUIRE(bus.read(13, 116, 4, goal).status == Status::ok);
  right_rad = Unitsd::ticks_to_rad(static_cast<std::int32_t>(read_le(goal, 4)));
  REQUIRE(bus.read(13, 64, 1, &torque).status == Status::ok);
}
}  // namespace

TEST_CASE("walk: soft start to the walker's standing pose and stop after the duration", "[dxl][walk]") {
  SimProcess sim(CAPSTEP_DXL_SIM, sim_args(12, {"--first-id", "7", "--tau", "0.02"}));
  REQUIRE(!sim.path().empty());
  const WalkRun r = run_walk({"--port", sim.path(), "--map", CAPSTEP_DXL_MAPS "/op3.txt", "--rate", "50",
                              "--soft-start", "0.3", "--duration", "1.0", "--no-stdin"},
                             {}, 0);
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("\"missing\":0") != std::string::npos);
  CHECK(r.out.find("\"steps\":0") != std::string::npos);  // no command: it stood
  const std::string last_line = r.out.substr(r.out.rfind('{'));
  check_keys(nlohmann::json::parse(last_line), {{"cycles", "number"},
                                                {"seconds", "number"},
                                                {"servos", "number"},
                                                {"missing", "number"},
                                                {"steps", "number"},
                                                {"state", "string"},
                                                {"walker_state", "string"},
                                                {"fault_joint", "null"},
                                                {"stale", "array"},
                                                {"torque_off", "array"}});
  CHECK(r.out.find("\"state\":\"standing\"") != std::string::npos);
  CHECK(r.err.find("capstep gait::Walker") != std::string::npos);
  CHECK(r.err.find(" Hz (target 50)") != std::string::npos);
  // The servos hold the walker's standing pose (torque on): knees bent, mirrored through the
  // map's opposite directions (one tick is 1.5 mrad).
  double left = 0, right = 0;
  std::uint8_t torque = 0;
  read_knee_goals(sim.path(), left, right, torque);
  CHECK(std::abs(left) > 0.2);
  CHECK(std::abs(left) < 1.6);
  CHECK(left + right == Approx(0.0).margin(3e-3));
  CHECK(torque == 1);
}

TEST_CASE("walk: the walker steps on the servos and stops to standing", "[dxl][walk]") {
  SimProcess sim(CAPSTEP_DXL_SIM, sim_args(12, {"--first-id", "7", "--tau", "0.02"}));
  REQUIRE(!sim.path().empty());
  const WalkRun r = run_walk({"--port", sim.path(), "--map", CAPSTEP_DXL_MAPS "/op3.txt", "--rate", "50",
                              "--soft-start", "0.3", "--vx", "0.1", "--duration", "3.0", "--no-stdin"},
                             {}, 0);
  INFO(r.err << r.out);
  REQUIRE(r.code == 0);
  const std::size_t at = r.out.find("\"steps\":");
  REQUIRE(at != std::string::npos);
  const long steps = std::strtol(r.out.c_str() + at + 8, nullptr, 10);
  CHECK(steps >= 4);  // the walk at 0.1 m/s lasts ~2 s after the start shift; steps take ~0.3 s
  CHECK(r.out.find("\"state\":\"standing\"") != std::string::npos);
  CHECK(r.err.find("walking") != std::string::npos);
  CHECK(r.err.find("standing, holding the pose") != std::string::npos);
  // Back to the standing pose: the knees mirror each other again.
  double left = 0, right = 0;
  std::uint8_t torque = 0;
  read_knee_goals(sim.path(), left, right, torque);
  CHECK(std::abs(left) > 0.2);
  CHECK(left + right == Approx(0.0).margin(3e-3));
}

TEST_CASE("walk: stdin velocity commands and a safe stop on SIGTERM with torque off", "[dxl][walk]") {
  SimProcess sim(CAPSTEP_DXL_SIM, sim_args(12, {"--first-id", "7"}));
  REQUIRE(!sim.path().empty());
  const WalkRun r = run_walk({"--port", sim.path(), "--map", CAPSTEP_DXL_MAPS "/op3.txt", "--rate", "50",
                              "--soft-start", "0.2", "--torque-off-on-exit"},
                             {"0.1 0 0", "nonsense"}, 0.6);
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.find("command vx 0.100 vy 0.000 vyaw 0.000") != std::string::npos);
  CHECK(r.err.find("ignored command line") != std::string::npos);
  CHECK(r.err.find("stopping") != std::string::npos);
  CHECK(r.err.find("torque off") != std::string::npos);
  SerialPort port;
  REQUIRE(port.open(sim.path().c_str(), kBaud) == Status::ok);
  Bus<SerialPort> bus(port, test_config());
  std::uint8_t torque = 1;
  REQUIRE(bus.read(9, 64, 1, &torque).status == Status::ok);
  CHECK(torque == 0);
}

namespace {
/// Health policy for the simulator tests: a USB frame of 20 ms in the probe timeout, so a live
/// servo's probe reply is caught on a loaded machine (the logic under test is the same).
BusConfig health_config(std::uint16_t reprobe_cycles, std::uint8_t retries = 1) {
  BusConfig c = test_config(Protocol::v2, retries);
  c.health.absent_after_misses = 3;
  c.health.reprobe_cycles = reprobe_cycles;
  c.health.usb_frame_us = 20000;
  return c;
}

double elapsed_s(std::int64_t since_ns) { return static_cast<double>(monotonic_ns() - since_ns) * 1e-9; }

/// Waits until `revived_s` after `t0`, then runs sync read cycles of servos 1..6 until `id` is
/// back (at most 2 * k + 1); returns the cycles it took.
int cycles_until_back(Rig& rig, std::uint8_t id, std::int64_t t0, double revived_s, int k, std::uint8_t* data,
                      ServoReply* replies) {
  while (elapsed_s(t0) < revived_s) usleep(10000);
  const auto ids = ids_1_to(6);
  int cycles = 0;
  while (rig.bus.health(id).absent && cycles <= 2 * k) {
    rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
    ++cycles;
  }
  return cycles;
}
}  // namespace

TEST_CASE("bus health: a dead servo is detected, skipped, re-probed and re-admitted", "[dxl][bus][health]") {
  constexpr std::uint16_t k = 5;
  // Servo 3 silent for the first 1.5 s of the simulator's run (it starts before the rig exists).
  Rig rig(6, {"--fault", "dead:3:0:1.5"}, health_config(k));
  const std::int64_t t0 = monotonic_ns();
  const auto ids = ids_1_to(6);
  std::uint8_t data[24];
  ServoReply replies[6];
  // Detection: absent after exactly N silent cycles; the others answer every cycle.
  int cycles = 0;
  while (!rig.bus.health(3).absent && cycles < 10) {
    const GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
    ++cycles;
    CHECK(g.ok_count == 5);
    CHECK(!replies[2].absent);
  }
  REQUIRE(rig.bus.health(3).absent);
  CHECK(cycles == 3);
  CHECK(rig.bus.stats(3).absences == 1);
  // Skipped: while absent, every request to servo 3 is a probe, one every K cycles.
  const ServoStats before = rig.bus.stats(3);
  int absent_cycles = 0, probed = 0;
  while (elapsed_s(t0) < 1.0) {
    const GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
    ++absent_cycles;
    probed += g.probed;
    CHECK(g.probed <= 1);
    CHECK(g.ok_count == 5);
    CHECK(replies[2].status == Status::timeout);
    CHECK(replies[2].absent);  // a failed probe leaves the slot absent
  }
  const ServoStats during = rig.bus.stats(3);
  REQUIRE(absent_cycles >= 2 * k);
  CHECK(during.probes - before.probes == static_cast<std::uint32_t>(probed));
  CHECK(during.timeouts - before.timeouts == during.probes - before.probes);  // no group-read timeouts
  CHECK(during.skipped - before.skipped == static_cast<std::uint32_t>(absent_cycles));
  CHECK(probed >= absent_cycles / k - 1);
  CHECK(probed <= absent_cycles / k + 1);
  CHECK(rig.bus.health(3).absent);
  // Revived (the simulator's clock started before t0): back within one re-probe period.
  const int back_after = cycles_until_back(rig, 3, t0, 1.7, k, data, replies);
  CHECK(back_after <= k);
  CHECK(replies[2].data_ok(Protocol::v2));  // the probe's data is that cycle's reading
  const GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
  CHECK(g.ok_count == 6);
  CHECK(g.absent == 0);
  CHECK(rig.bus.stats(3).skipped == during.skipped + static_cast<std::uint32_t>(back_after));  // asked again
}

TEST_CASE("bus health: servos due together share one probe request and come back together",
          "[dxl][bus][health]") {
  constexpr std::uint16_t k = 4;
  Rig rig(6, {"--fault", "dead:2:0:1.0", "--fault", "dead:5:0:1.0"}, health_config(k, 0));
  const std::int64_t t0 = monotonic_ns();
  const auto ids = ids_1_to(6);
  std::uint8_t data[24];
  ServoReply replies[6];
  for (int cycle = 0; cycle < 3; ++cycle) rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
  REQUIRE(rig.bus.health(2).absent);
  REQUIRE(rig.bus.health(5).absent);
  int probing_cycles = 0;
  while (elapsed_s(t0) < 0.6) {
    const std::uint64_t writes = rig.port.stats().write_calls;
    const GroupResult g = rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
    CHECK((g.probed == 0 || g.probed == 2));
    CHECK(rig.port.stats().write_calls - writes == (g.probed > 0 ? 2u : 1u));  // the group read, one probe
    probing_cycles += g.probed > 0 ? 1 : 0;
  }
  CHECK(probing_cycles >= 2);
  CHECK(cycles_until_back(rig, 2, t0, 1.2, k, data, replies) <= k);
  CHECK(!rig.bus.health(5).absent);  // in the same probe
  CHECK(replies[1].data_ok(Protocol::v2));
  CHECK(replies[4].data_ok(Protocol::v2));
}

TEST_CASE("bus health: the derived re-probe period keeps a failed probe within its share of the wire time",
          "[dxl][bus][health]") {
  SerialPort port;  // never opened: nothing is sent
  Bus<SerialPort> bus(port, test_config());
  for (std::uint32_t baud : {57600u, 1000000u, 4000000u}) {
    for (std::uint32_t delay_us : {0u, 500u}) {
      BusConfig c = test_config();
      c.baud = baud;
      c.return_delay_us = delay_us;
      bus.set_config(c);
      const std::int64_t group_ns = 20 * (std::int64_t{delay_us} * 1000 + wire_time_ns(15, baud));
      const std::uint32_t k = bus.reprobe_cycles(4, group_ns);
      const double probe_ns = static_cast<double>(bus.probe_timeout_ns(4));
      INFO("baud " << baud << " return delay " << delay_us << " K " << k);
      // The probe: request and reply on the wire, the return delay and one USB frame.
      CHECK(bus.probe_timeout_ns(4) ==
            wire_time_ns(14, baud) + wire_time_ns(15, baud) + std::int64_t{delay_us} * 1000 + 1000000);
      CHECK(k >= c.health.absent_after_misses);
      CHECK(probe_ns / k <= 0.05 * static_cast<double>(group_ns) + 1.0);
      // ... and K is the smallest such period (unless N sets it).
      if (k > c.health.absent_after_misses) CHECK(probe_ns / (k - 1) > 0.05 * static_cast<double>(group_ns));
    }
  }
}

TEST_CASE("bus health: a cycle never exceeds its budget by more than one short timeout",
          "[dxl][bus][health]") {
  // Servo 3 dead, the last one (6) drops half its replies, so reads end on deadlines; retries
  // and the margin (60 ms each) would take far longer than the 12 ms budget.
  BusConfig config = health_config(4, 3);
  config.turnaround_us = 60000;
  config.health.usb_frame_us = 1000;
  const std::vector<std::string> faults = {"--fault", "dead:3", "--fault", "drop:6:0.5", "--seed", "3"};
  const auto ids = ids_1_to(6);
  std::uint8_t data[24];
  ServoReply replies[6];
  int first_ok = 0;  // cycles with servo 1's reading, both runs
  auto run = [&](std::uint32_t budget_us, std::vector<double>& cycle_ms, int& last_missing) {
    BusConfig c = config;
    c.cycle_budget_us = budget_us;
    Rig rig(6, faults, c);
    for (int cycle = 0; cycle < 30; ++cycle) {
      const std::int64_t t = monotonic_ns();
      rig.bus.sync_read(132, 4, ids.data(), 6, data, replies);
      cycle_ms.push_back(static_cast<double>(monotonic_ns() - t) * 1e-6);
      first_ok += replies[0].data_ok(Protocol::v2) ? 1 : 0;
      last_missing += replies[5].status == Status::ok ? 0 : 1;
    }
    return rig.bus.probe_timeout_ns(4);
  };
  std::vector<double> bounded, unbounded;
  int missing_bounded = 0, missing_unbounded = 0;
  const double budget_ms = 12;
  const double probe_ms = static_cast<double>(run(12000, bounded, missing_bounded)) * 1e-6;
  run(0, unbounded, missing_unbounded);
  std::sort(bounded.begin(), bounded.end());
  INFO("bounded cycles [ms]: median " << bounded[15] << " max " << bounded.back() << ", probe " << probe_ms);
  // Wide slack for a loaded machine, still far below one 60 ms margin.
  CHECK(bounded[15] <= budget_ms + probe_ms + 5);
  CHECK(bounded.back() <= budget_ms + probe_ms + 30);
  CHECK(missing_bounded > 0);  // what did not arrive in time is missing for that cycle
  CHECK(first_ok >= 30);       // a healthy servo's data still arrives (loaded machine: not every cycle)
  // Without a budget the first cycles wait out the 60 ms margin (the dead servo's retries).
  CHECK(*std::max_element(unbounded.begin(), unbounded.end()) >= 60);
}

namespace {
/// A joint map: the OP3 legs plus `extra` lines, written to a temporary file.
std::string map_with(const std::string& extra) {
  std::ifstream in(CAPSTEP_DXL_MAPS "/op3.txt");
  std::stringstream text;
  text << in.rdbuf() << extra;
  char path[] = "/tmp/capstep_dxl_map_XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  const std::string s = text.str();
  REQUIRE(write(fd, s.data(), s.size()) == static_cast<ssize_t>(s.size()));
  close(fd);
  return path;
}

long json_number(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\":");
  return at == std::string::npos ? -1 : std::strtol(json.c_str() + at + key.size() + 3, nullptr, 10);
}

/// capstep_dxl_walk's --trace: one row a cycle, each servo's goal and present position [ticks].
constexpr long kMissed = -1, kAbsent = -2;
struct Trace {
  std::vector<std::string> names;  ///< the servos, in the map's order
  struct Row {
    double t = 0;
    std::string state;
    std::vector<long> goal, present;  ///< present: kMissed (asked, no reading) or kAbsent (not asked)
  };
  std::vector<Row> rows;
};
Trace read_trace(const std::string& path) {
  Trace trace;
  std::ifstream in(path);
  std::string line, cell;
  std::getline(in, line);
  std::stringstream header(line);
  for (int column = 0; std::getline(header, cell, ','); ++column)
    if (column >= 2 && column % 2 == 0) trace.names.push_back(cell.substr(0, cell.size() - 5));  // _goal
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    Trace::Row row;
    std::getline(ss, cell, ',');
    row.t = std::stod(cell);
    std::getline(ss, row.state, ',');
    for (std::size_t j = 0; j < trace.names.size(); ++j) {
      std::getline(ss, cell, ',');
      row.goal.push_back(std::stol(cell));
      std::getline(ss, cell, ',');
      row.present.push_back(cell.empty() ? kMissed : cell == "absent" ? kAbsent : std::stol(cell));
    }
    trace.rows.push_back(row);
  }
  return trace;
}

std::size_t column(const Trace& trace, const std::string& name) {
  std::size_t j = 0;
  while (j < trace.names.size() && trace.names[j] != name) ++j;
  REQUIRE(j < trace.names.size());
  return j;
}

/// While the walker holds (joint_fault), every servo but `lost` keeps the goal of the first
/// held cycle, and its present position read back converges to it as the simulator's servo
/// does: a first-order lag (time constant tau) towards a constant goal never overshoots, so
/// |present - goal| never grows (the present register is the position rounded to a tick, which
/// keeps the order), and an error e0 shrinks below half a tick, the register then reading the
/// goal exactly, after tau * ln(2 e0): at most 9.1 tau for e0 within one turn (4096 ticks). The
/// check allows 10 tau, plus one period for the held goal's sync write to reach the simulator.
/// The hold is checked from the first held cycle after the tool's soft start (`from_s`), which
/// blends its goals towards the walker's targets.
void check_held_pose(const Trace& trace, const std::string& lost, double tau_s, double period_s,
                     double from_s) {
  std::size_t f = 0;
  while (f < trace.rows.size() && (trace.rows[f].state != "joint_fault" || trace.rows[f].t < from_s)) ++f;
  REQUIRE(f < trace.rows.size());
  const double settled_s = trace.rows[f].t + 10 * tau_s + period_s;
  std::ostringstream violations;
  long settled_readings = 0;
  for (std::size_t j = 0; j < trace.names.size(); ++j) {
    if (trace.names[j] == lost) continue;
    long last_error = -1;
    for (std::size_t r = f; r < trace.rows.size(); ++r) {
      const Trace::Row& row = trace.rows[r];
      if (row.state != "joint_fault")
        violations << trace.names[j] << " left joint_fault at " << row.t << "; ";
      if (row.goal[j] != trace.rows[f].goal[j])
        violations << trace.names[j] << " goal " << row.goal[j] << " at " << row.t << "; ";
      if (row.present[j] < 0) continue;
      const long error = std::labs(row.present[j] - row.goal[j]);
      if (last_error >= 0 && error > last_error)
        violations << trace.names[j] << " error grew to " << error << " at " << row.t << "; ";
      last_error = error;
      if (row.t < settled_s) continue;
      ++settled_readings;
      if (error != 0) violations << trace.names[j] << " error " << error << " at " << row.t << "; ";
    }
  }
  INFO("held from " << trace.rows[f].t << " s, settled from " << settled_s << " s");
  CHECK(violations.str() == "");
  // Every other servo read back at least 0.5 s of held cycles after settling.
  CHECK(settled_readings >= static_cast<long>(trace.names.size() - 1) * static_cast<long>(0.5 / period_s));
}

/// The steps count in the joint_fault line on stderr, -1 without one.
long steps_at_fault(const std::string& err) {
  const std::size_t at = err.find("joint_fault: leg servo");
  if (at == std::string::npos) return -1;
  const std::size_t after = err.find(" after ", at);
  return after == std::string::npos ? -1 : std::strtol(err.c_str() + after + 7, nullptr, 10);
}
}  // namespace

TEST_CASE(
    "walk: a dead, shut-down or torque-off leg servo makes the walker hold its pose, an arm servo does not "
    "stop it",
    "[dxl][walk][health]") {
  // The tool's defaults at 50 Hz: a leg joint may be stale for 3 cycles (50 ms, at least 3).
  constexpr double rate = 50, tau = 0.02, soft_start = 0.3;
  constexpr long stale_cycles = 3;
  const std::vector<std::string> common = {"--map",      "",        "--rate", "50",         "--soft-start",
                                           "0.3",        "--vx",    "0.1",    "--duration", "3.0",
                                           "--no-stdin", "--trace", ""};
  Trace trace;
  auto walk = [&](int servos, const std::string& map, const std::string& fault) {
    SimProcess sim(CAPSTEP_DXL_SIM, sim_args(servos, {"--first-id", "7", "--tau", "0.02", "--fault", fault}));
    REQUIRE(!sim.path().empty());
    char trace_path[] = "/tmp/capstep_dxl_trace_XXXXXX";
    const int fd = mkstemp(trace_path);
    REQUIRE(fd >= 0);
    close(fd);
    std::vector<std::string> args = common;
    args[1] = map;
    args.back() = trace_path;
    args.insert(args.begin(), {"--port", sim.path()});
    const WalkRun r = run_walk(args, {}, 0);
    trace = read_trace(trace_path);
    std::remove(trace_path);
    return r;
  };
  // joint_fault by `joint` for `why` (the stderr report), no step after it, and the pose held.
  auto check_joint_fault = [&](const WalkRun& r, const std::string& joint, const std::string& why) {
    INFO(r.err << r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("\"state\":\"joint_fault\"") != std::string::npos);
    CHECK(r.out.find("\"fault_joint\":\"" + joint + "\"") != std::string::npos);
    CHECK(r.err.find(why) != std::string::npos);
    const long at_fault = steps_at_fault(r.err);
    REQUIRE(at_fault >= 0);
    CHECK(json_number(r.out, "steps") == at_fault);  // stopped stepping
    check_held_pose(trace, joint, tau, 1 / rate, soft_start);
  };
  SECTION("the right knee dies mid-run: joint_fault, no more steps, the loop keeps its rate") {
    const WalkRun r = walk(12, CAPSTEP_DXL_MAPS "/op3.txt", "dead:13:1.5");
    check_joint_fault(r, "r_knee", "servo 13 (r_knee) absent");
    // The bus skips it only once the walker has given up on it: after the walker's 3 cycles and
    // the one that faults it, in the cycle whose update enters joint_fault.
    const std::size_t knee = column(trace, "r_knee");
    std::size_t absent = 0;
    while (absent < trace.rows.size() && trace.rows[absent].present[knee] != kAbsent) ++absent;
    REQUIRE(absent < trace.rows.size());
    long missed = 0;
    while (missed < static_cast<long>(absent) && trace.rows[absent - 1 - missed].present[knee] == kMissed)
      ++missed;
    CHECK(missed == stale_cycles + 1);
    CHECK(trace.rows[absent].state == "joint_fault");
    CHECK(trace.rows[absent - 1].state != "joint_fault");
    // The sync read's budget (80% of the period) keeps the loop at its rate; 60% of it over the
    // run's 3 s leaves room for a loaded machine.
    CHECK(json_number(r.out, "cycles") >= 0.6 * rate * 3.0);
  }
  SECTION("a leg servo silent for a few cycles: joint_fault exactly when beyond the bound") {
    // 70 ms silent: 3 or 4 of the 20 ms cycles' reads miss it (3 in the runs seen, which start
    // at the same phase). The walker holds a reading 3 cycles, so it faults exactly when 4 or
    // more missed; a servo missing 3 stays in the group reads (the bus marked it absent after
    // its own 3 misses, so it stayed out until its re-probe and was faulted although it answered).
    const WalkRun r = walk(12, CAPSTEP_DXL_MAPS "/op3.txt", "dead:13:1.5:1.57");
    INFO(r.err << r.out);
    REQUIRE(r.code == 0);
    const std::size_t knee = column(trace, "r_knee");
    long gap = 0, longest = 0, absent = 0;
    for (const Trace::Row& row : trace.rows) {
      gap = row.present[knee] < 0 ? gap + 1 : 0;
      longest = std::max(longest, gap);
      absent += row.present[knee] == kAbsent ? 1 : 0;
    }
    INFO("r_knee missed " << longest << " reads in a row");
    REQUIRE(longest >= 1);
    if (longest > stale_cycles) {
      CHECK(r.out.find("\"fault_joint\":\"r_knee\"") != std::string::npos);
    } else {
      CHECK(absent == 0);  // asked every cycle
      CHECK(r.out.find("\"fault_joint\":null") != std::string::npos);
      CHECK(r.out.find("\"state\":\"standing\"") != std::string::npos);
      CHECK(json_number(r.out, "steps") >= 4);
    }
  }
  SECTION("a leg servo in hardware-error shutdown (torque off): joint_fault") {
    check_joint_fault(walk(12, CAPSTEP_DXL_MAPS "/op3.txt", "alert:15"), "r_ank_pitch",
                      "servo 15 (r_ank_pitch) in shutdown");
  }
  SECTION("a leg servo's torque switched off mid-run (no alert): joint_fault within its check's turn") {
    const WalkRun r = walk(12, CAPSTEP_DXL_MAPS "/op3.txt", "torqueoff:15:1.5");
    check_joint_fault(r, "r_ank_pitch", "servo 15 (r_ank_pitch) torque off (Torque Enable 0)");
    CHECK(r.err.find("servo 15 (r_ank_pitch) Torque Enable reads 0") != std::string::npos);
    CHECK(r.out.find("\"torque_off\":[\"r_ank_pitch\"]") != std::string::npos);
    // The simulator's 1.5 s count from before the tool's start, so every cycle from the tool's
    // 1.5 s on comes after it. One servo's Torque Enable is read a cycle in turn (12 servos:
    // read within 12 cycles), then stale for 3 cycles, then the walker's next update faults it.
    std::size_t after = 0, fault = 0;
    while (after < trace.rows.size() && trace.rows[after].t < 1.5) ++after;
    while (fault < trace.rows.size() && trace.rows[fault].state != "joint_fault") ++fault;
    REQUIRE(fault < trace.rows.size());
    CHECK(fault >= after);
    CHECK(fault - after <= 12 + stale_cycles);
  }
  // An arm servo (l_sho_pitch, id 19) added to the map with `fault`: reported as `why` once stale
  // beyond the bound, and the walk goes on to its normal stop.
  auto check_arm_fault = [&](const std::string& fault, const std::string& why) {
    const std::string map =
        map_with("l_sho_pitch    19     1        0.0             -1.5     1.5      0.0\n");
    const WalkRun r = walk(13, map, fault);
    std::remove(map.c_str());
    INFO(r.err << r.out);
    REQUIRE(r.code == 0);
    CHECK(r.err.find("servo 19 (l_sho_pitch) " + why + " for " + std::to_string(stale_cycles + 1) +
                     " cycles: not a leg joint, walking on") != std::string::npos);
    CHECK(r.out.find("\"fault_joint\":null") != std::string::npos);
    CHECK(r.out.find("\"stale\":[\"l_sho_pitch\"]") != std::string::npos);
    CHECK(r.out.find("\"state\":\"standing\"") != std::string::npos);
    CHECK(json_number(r.out, "steps") >= 4);
    return r;
  };
  SECTION("an arm servo dies: reported, and the walk goes on to its normal stop") {
    check_arm_fault("dead:19:1.0", "absent");
  }
  SECTION("an arm servo's torque switched off: reported, and the walk goes on to its normal stop") {
    const WalkRun r = check_arm_fault("torqueoff:19:1.0", "torque off (Torque Enable 0)");
    CHECK(r.err.find("servo 19 (l_sho_pitch) Torque Enable reads 0") != std::string::npos);
    CHECK(r.out.find("\"torque_off\":[\"l_sho_pitch\"]") != std::string::npos);
  }
}

TEST_CASE("tool: bench reports its rates and counts as one JSON object", "[dxl][tool]") {
  SimProcess sim(CAPSTEP_DXL_SIM, sim_args(3, {"--return-delay", "0"}));
  REQUIRE(!sim.path().empty());
  int code = -1;
  const std::string out = run(std::string(CAPSTEP_DXL_TOOL) + " bench --port " + sim.path() +
                                  " --servos 3 --cycles 20 --turnaround-us 40000",
                              &code);
  INFO(out);
  REQUIRE(code == 0);
  const nlohmann::json j = nlohmann::json::parse(out);
  check_keys(j, {{"servos", "number"},
                 {"baud", "number"},
                 {"protocol", "number"},
                 {"read_bytes", "number"},
                 {"return_delay_us", "number"},
                 {"cycles", "number"},
                 {"sync_read_hz", "number"},
                 {"sync_wire_limit_hz", "number"},
                 {"sync_bytes_per_cycle", "number"},
                 {"failed_reads", "number"},
                 {"retries", "number"},
                 {"timeouts", "number"},
                 {"crc_errors", "number"},
                 {"alerts", "number"},
                 {"sync_max_cycle_ms", "number"},
                 {"probes", "number"},
                 {"reprobe_cycles", "number"},
                 {"probe_timeout_us", "number"},
                 {"health_events", "array"},
                 {"fast_sync_read_hz", "number"},
                 {"fast_wire_limit_hz", "number"},
                 {"fast_bytes_per_cycle", "number"},
                 {"fast_failed_reads", "number"},
                 {"low_latency", "boolean"},
                 {"ftdi_latency_timer_ms", "number"}});
  CHECK(j.at("servos") == 3);
  CHECK(j.at("cycles") == 20);
  CHECK(j.at("failed_reads") == 0);
}
