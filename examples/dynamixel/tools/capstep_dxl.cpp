// capstep_dxl: a command-line tool for debugging a Dynamixel bus.
//
//   capstep_dxl [--protocol 1|2] encode <instruction> <args...>  # the packet, hex bytes
//   capstep_dxl [--protocol 1|2] decode <hex bytes...>           # one JSON object
//   capstep_dxl [--protocol 1|2] scan  --port DEV [--baud B]      # {"ids":[...], ...}
//   capstep_dxl [--protocol 1|2] bench --port DEV [--baud B] --servos N
//
// encode instructions (IDs, addresses, lengths decimal; data bytes hex, one argument each):
//   ping ID | read ID ADDR LEN | write ID ADDR HEX... | reg-write ID ADDR HEX... | action ID |
//   reboot ID | factory-reset ID [MODE] | clear ID [multi-turn|error] | sync-read ADDR LEN ID,ID,... |
//   sync-write ADDR LEN ID:HEX...,... | fast-sync-read ADDR LEN ID,ID,... |
//   bulk-read ID:ADDR:LEN... | fast-bulk-read ID:ADDR:LEN... | bulk-write ID:ADDR:HEX...,... |
//   status ID ERR HEX...
// Protocol 1.0 has ping, read, write, reg-write, action, factory-reset ID (no MODE: 1.0's reset
// has no parameter), sync-write, bulk-read and status.
// decode: Protocol 1.0 status and instruction packets look alike; the byte after LEN is taken as
// an instruction when it is a 1.0 instruction code, else as a status ERR (--status or
// --instruction forces either).
#include <cctype>
#include <cerrno>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dxl/bus.hpp"
#include "dxl/clock.hpp"
#include "dxl/control_table.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "dxl/serial_port.hpp"
#include "../../cli_style.hpp"
#include "packet_commands.hpp"
#include <nlohmann/json.hpp>
#include "realtime.hpp"

namespace {

using namespace capstep::dxl;
using capstep::dxl::Status;
using namespace capstep::dxl::cli;
using Json = nlohmann::ordered_json;

int fail(const char* message) {
  std::fprintf(stderr, "capstep_dxl: %s\n", message);
  return 2;
}

bool is_p1_instruction(std::uint8_t b) {
  return b == instruction::ping || b == instruction::read || b == instruction::write ||
         b == instruction::reg_write || b == instruction::action || b == instruction::factory_reset ||
         b == instruction::sync_write || b == instruction::bulk_read;
}

int decode(Protocol protocol, int p1_kind, const std::vector<std::string>& args) {
  Bytes bytes;
  std::vector<std::string> tokens;
  for (const std::string& a : args)
    for (const std::string& t : CLI::detail::split_up(a)) tokens.push_back(t);
  for (const std::string& t : tokens) {
    std::uint8_t b = 0;
    if (!parse_hex_byte(t, b)) {
      const Json out = {{"status", "invalid_input"},
                        {"reason", "not a hex byte: " + (t.size() > 8 ? std::string("(long token)") : t)},
                        {"crc_ok", false}};
      std::printf("%s\n", out.dump().c_str());
      return 1;
    }
    bytes.push_back(b);
  }
  static Packet packet;
  bool as_status = p1_kind > 0;
  if (protocol == Protocol::v1 && p1_kind == 0 && bytes.size() > 4) as_status = !is_p1_instruction(bytes[4]);
  const p2::Decoded d = protocol == Protocol::v2
                            ? p2::decode_exact(bytes.data(), bytes.size(), packet)
                            : p1::decode_exact(bytes.data(), bytes.size(), as_status, packet);
  if (d.error != p2::DecodeError::none) {
    const bool crc_checked = d.error == p2::DecodeError::bad_crc;
    const Json out = {{"status", "invalid_packet"},
                      {"reason", p2::to_string(d.error)},
                      {"crc_ok", crc_checked ? Json(false) : Json(nullptr)},
                      {"bytes", bytes.size()}};
    std::printf("%s\n", out.dump().c_str());
    return 1;
  }
  Json out = {{"protocol", protocol == Protocol::v2 ? 2 : 1},
              {"id", packet.id},
              {"instruction", packet.instruction},
              {"instruction_name", instruction_name(packet.instruction)},
              {"error", nullptr}};
  if (packet.is_status) {
    out["error"] = packet.error;
    if (protocol == Protocol::v2) {
      const ErrorP2 e = decode_error_p2(packet.error);
      out["alert"] = e.alert;
      out["error_name"] = error_number_name_p2(e.number);
    }
  }
  out["params"] = hex(packet.params, packet.param_count);
  out["crc_ok"] = true;
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

struct PortArgs {
  std::string port;
  unsigned long baud = 1000000;
  unsigned long servos = 0, first_id = 1, cycles = 2000, read_len = 4, turnaround_us = 10000;
  unsigned long max_id = 253;
  unsigned long retries = 1;
  unsigned long budget_us = 0, absent_after = 3, reprobe_cycles = 0;
  bool realtime = false;
};

/// The port options of scan and bench.
void add_port_options(CLI::App& c, PortArgs& p) {
  c.add_option("--port", p.port, "the serial port (or the bus simulator's pty)")->required();
  c.add_option("--baud", p.baud, "baud rate")->check(CLI::Range(1UL, 12000000UL));
  c.add_option("--turnaround-us", p.turnaround_us, "the bus turnaround [us]")
      ->check(CLI::Range(0UL, 1000000UL));
}
/// The port's latency facts into `out` (and a warning on stderr when they slow the bus).
void add_port_info(Json& out, const SerialPort& port) {
  const PortInfo& info = port.info();
  out["low_latency"] = info.low_latency;
  out["ftdi_latency_timer_ms"] = info.ftdi_latency_timer_ms;
  if (info.latency_warning) {
    std::fprintf(stderr,
                 "capstep_dxl: warning: FTDI latency timer is %d ms (every transaction waits for it);"
                 " set it to 1: echo 1 > /sys/bus/usb-serial/devices/<ttyUSBn>/latency_timer\n",
                 info.ftdi_latency_timer_ms);
  }
}

/// Opens the port; on failure prints {"status":"io_error","port":...}.
bool open_port(SerialPort& port, const PortArgs& p) {
  if (port.open(p.port.c_str(), static_cast<std::uint32_t>(p.baud)) == Status::ok) return true;
  std::printf("%s\n", Json{{"status", "io_error"}, {"port", p.port}}.dump().c_str());
  return false;
}

int scan(Protocol protocol, const PortArgs& p) {
  static SerialPort port;
  if (!open_port(port, p)) return 1;
  BusConfig config;
  config.protocol = protocol;
  config.baud = static_cast<std::uint32_t>(p.baud);
  config.turnaround_us = static_cast<std::uint32_t>(p.turnaround_us);
  config.return_delay_us = 508;  // the largest 1-byte delay the scan must wait for
  static Bus<SerialPort> bus(port, config);
  bus.set_config(config);
  const int last = static_cast<int>(
      std::min<unsigned long>(p.max_id, protocol == Protocol::v2 ? max_servo_id_p2 : max_servo_id_p1));
  Json ids = Json::array(), models = Json::array();
  const std::int64_t t0 = monotonic_ns();
  for (int id = 0; id <= last; ++id) {
    const PingResult r = bus.ping(static_cast<std::uint8_t>(id));
    if (r.reply.status != Status::ok) continue;
    std::uint16_t model = r.model_number;
    if (protocol == Protocol::v1) {  // 1.0 ping carries no model: read it
      std::uint8_t m[2] = {};
      if (bus.read(static_cast<std::uint8_t>(id), 0, 2, m).status == Status::ok)
        model = static_cast<std::uint16_t>(read_le(m, 2));
    }
    ids.push_back(id);
    models.push_back(model);
  }
  const double elapsed = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  Json out = {{"ids", ids},
              {"models", models},
              {"port", p.port},
              {"baud", p.baud},
              {"protocol", protocol == Protocol::v2 ? 2 : 1},
              {"elapsed_s", elapsed}};
  add_port_info(out, port);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

/// Bytes on the wire per cycle for the wire-time limit (10 bits per byte).
struct Budget {
  std::size_t sync_cycle, fast_cycle;
};
Budget wire_budget(Protocol protocol, std::size_t n, std::size_t read_len) {
  if (protocol == Protocol::v2) {
    const std::size_t write = 14 + 5 * n, request = 14 + n;
    return {write + request + n * (11 + read_len), write + request + 8 + n * (read_len + 4)};
  }
  const std::size_t write = 8 + 3 * n, request = 7 + 3 * n;
  return {write + request + n * (6 + read_len), 0};
}

int bench(Protocol protocol, const PortArgs& p) {
  if (p.realtime) try_realtime("capstep_dxl");
  static SerialPort port;
  if (!open_port(port, p)) return 1;
  const bool v2 = protocol == Protocol::v2;
  const ControlTable& ct = v2 ? xm430_w350_table : mx28_p1_table;
  BusConfig config;
  config.protocol = protocol;
  config.baud = static_cast<std::uint32_t>(p.baud);
  config.turnaround_us = static_cast<std::uint32_t>(p.turnaround_us);
  config.retry.max_retries = static_cast<std::uint8_t>(p.retries);
  config.cycle_budget_us = static_cast<std::uint32_t>(p.budget_us);
  config.health.absent_after_misses = static_cast<std::uint16_t>(p.absent_after);
  config.health.reprobe_cycles = static_cast<std::uint16_t>(p.reprobe_cycles);
  static Bus<SerialPort> bus(port, config);
  bus.set_config(config);
  std::uint8_t ids[64];
  const std::size_t n = p.servos;
  for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint8_t>(p.first_id + i);
  // The servos' return delay sets the read timeouts: ask the first one.
  std::uint8_t rdt = 250;
  if (bus.read(ids[0], ct.return_delay_time.address, 1, &rdt).status != Status::ok) {
    std::fprintf(stderr, "capstep_dxl: servo %u does not answer; assuming 500 us return delay\n", ids[0]);
  }
  config.return_delay_us = 2u * rdt;
  bus.set_config(config);
  std::uint8_t torque[64];
  std::memset(torque, 1, sizeof torque);
  (void)bus.sync_write(ct.torque_enable.address, 1, ids, n, torque);

  const std::uint16_t read_address = v2 ? (p.read_len > 4 ? 126 : 132) : 36;
  const std::uint16_t read_len = static_cast<std::uint16_t>(v2 ? p.read_len : 2);
  const std::uint8_t goal_size = ct.goal_position.size;
  std::uint8_t goals[64 * 4];
  std::uint8_t data[64 * 10];
  ServoReply replies[64];
  struct Run {
    double hz = 0, hz_after_detection = 0, max_cycle_ms = 0;
    unsigned long cycles = 0, failed_reads = 0, retried = 0, probes = 0;
    Json events =
        Json::array();  // health transitions: {"id", "cycle", "t_s", "absent"[, "failed_probe_cycle"]}
  };
  auto run = [&](bool fast) {
    Run r;
    bus.reset_stats();
    bool was_absent[64] = {};
    std::uint32_t probes_before[64] = {};
    unsigned long failed_probe_cycle[64] = {};  // the last probe that found the servo still absent
    const std::int64_t t0 = monotonic_ns();
    std::int64_t detected_ns = -1;
    unsigned long detected_cycle = 0;
    for (unsigned long c = 0; c < p.cycles; ++c) {
      const std::int64_t cycle_start = monotonic_ns();
      for (std::size_t i = 0; i < n; ++i) {
        const double angle = 0.3 * std::sin(0.01 * static_cast<double>(c) + 0.5 * static_cast<double>(i));
        write_le(static_cast<std::uint32_t>(Unitsd::rad_to_ticks(angle)), goals + i * goal_size, goal_size);
      }
      (void)bus.sync_write(ct.goal_position.address, goal_size, ids, n, goals);
      const GroupResult g = fast ? bus.fast_sync_read(read_address, read_len, ids, n, data, replies)
                                 : bus.sync_read(read_address, read_len, ids, n, data, replies);
      r.failed_reads += n - g.ok_count;
      r.retried += g.retried;
      r.probes += g.probed;
      const std::int64_t now = monotonic_ns();
      r.max_cycle_ms = std::max(r.max_cycle_ms, static_cast<double>(now - cycle_start) * 1e-6);
      for (std::size_t i = 0; i < n; ++i) {
        const bool probed = bus.stats(ids[i]).probes != probes_before[i];
        probes_before[i] = bus.stats(ids[i]).probes;
        if (probed && bus.health(ids[i]).absent) failed_probe_cycle[i] = c + 1;
        if (bus.health(ids[i]).absent == was_absent[i]) continue;
        was_absent[i] = !was_absent[i];
        if (was_absent[i] && detected_ns < 0) {
          detected_ns = now;
          detected_cycle = c + 1;
        }
        Json event = {{"id", ids[i]},
                      {"cycle", c + 1},
                      {"t_s", static_cast<double>(now - t0) * 1e-9},
                      {"absent", was_absent[i]}};
        if (!was_absent[i] && failed_probe_cycle[i] > 0) event["failed_probe_cycle"] = failed_probe_cycle[i];
        r.events.push_back(event);
      }
    }
    const std::int64_t end = monotonic_ns();
    r.cycles = p.cycles;
    r.hz = static_cast<double>(p.cycles) / (static_cast<double>(end - t0) * 1e-9);
    if (detected_ns >= 0 && end > detected_ns) {
      r.hz_after_detection =
          static_cast<double>(p.cycles - detected_cycle) / (static_cast<double>(end - detected_ns) * 1e-9);
    }
    return r;
  };
  const Budget budget = wire_budget(protocol, n, read_len);
  const double bits = 10.0;
  const Run sync = run(false);
  std::uint32_t timeouts = 0, crc = 0, alerts = 0;
  for (std::size_t i = 0; i < n; ++i) {
    timeouts += bus.stats(ids[i]).timeouts;
    crc += bus.stats(ids[i]).crc_errors;
    alerts += bus.stats(ids[i]).alerts;
  }
  Json out = {
      {"servos", n},
      {"baud", p.baud},
      {"protocol", v2 ? 2 : 1},
      {"read_bytes", read_len},
      {"return_delay_us", config.return_delay_us},
      {"cycles", sync.cycles},
      {"sync_read_hz", sync.hz},
      {"sync_wire_limit_hz", static_cast<double>(p.baud) / (bits * static_cast<double>(budget.sync_cycle))},
      {"sync_bytes_per_cycle", budget.sync_cycle},
      {"failed_reads", sync.failed_reads},
      {"retries", sync.retried},
      {"timeouts", timeouts},
      {"crc_errors", crc},
      {"alerts", alerts},
      {"sync_max_cycle_ms", sync.max_cycle_ms},
      {"probes", sync.probes}};
  out["reprobe_cycles"] = bus.reprobe_cycles(
      read_len, static_cast<std::int64_t>(n) * (std::int64_t{config.return_delay_us} * 1000 +
                                                wire_time_ns((v2 ? 11u : 6u) + read_len, config.baud)));
  out["probe_timeout_us"] = static_cast<double>(bus.probe_timeout_ns(read_len)) * 1e-3;
  if (sync.hz_after_detection > 0) out["sync_hz_after_detection"] = sync.hz_after_detection;
  out["health_events"] = sync.events;
  if (v2) {
    const Run fast = run(true);
    out["fast_sync_read_hz"] = fast.hz;
    out["fast_wire_limit_hz"] = static_cast<double>(p.baud) / (bits * static_cast<double>(budget.fast_cycle));
    out["fast_bytes_per_cycle"] = budget.fast_cycle;
    out["fast_failed_reads"] = fast.failed_reads;
  }
  add_port_info(out, port);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

const char kDescription[] =
    "usage: capstep_dxl [--protocol 1|2] encode <instruction> <args...>\n"
    "       capstep_dxl [--protocol 1|2] [--status|--instruction] decode <hex bytes...>\n"
    "       capstep_dxl [--protocol 1|2] scan  --port DEV [--baud B] [--max-id ID] [--turnaround-us US]\n"
    "       capstep_dxl [--protocol 1|2] bench --port DEV [--baud B] --servos N [--cycles K]\n"
    "                   [--read-len 4|10] [--first-id ID] [--turnaround-us US] [--retries R] [--rt]\n"
    "                   [--budget-us US] [--absent-after N] [--reprobe-cycles K]\n"
    "instructions: ping ID | read ID ADDR LEN | write ID ADDR HEX... | reg-write ID ADDR HEX... |\n"
    "  action ID | reboot ID | factory-reset ID [MODE] | clear ID [multi-turn|error] |\n"
    "  sync-read ADDR LEN ID,ID,... |\n"
    "  sync-write ADDR LEN ID:HEX...,... | fast-sync-read ADDR LEN ID,ID,... | bulk-read ID:ADDR:LEN... |\n"
    "  fast-bulk-read ID:ADDR:LEN... | bulk-write ID:ADDR:HEX...,... | status ID ERR HEX...\n"
    "A command-line tool for debugging a Dynamixel bus (`capstep_dxl SUBCOMMAND --help`).";

}  // namespace

int main(int argc, char** argv) {
  namespace cx = capstep_examples;
  Protocol protocol = Protocol::v2;
  int p1_kind = 0;
  CLI::App app(kDescription, "capstep_dxl");
  cx::apply_style(app);
  app.require_subcommand(1);
  app.fallthrough();
  app.add_option_function<int>(
         "--protocol", [&](int v) { protocol = v == 1 ? Protocol::v1 : Protocol::v2; }, "Dynamixel protocol")
      ->check(CLI::IsMember({1, 2}))
      ->default_str("2");
  auto* as_status = app.add_flag_callback(
      "--status", [&] { p1_kind = 1; }, "decode: a Protocol 1.0 packet is a status packet");
  app.add_flag_callback(
         "--instruction", [&] { p1_kind = -1; }, "decode: a Protocol 1.0 packet is an instruction packet")
      ->excludes(as_status);

  CLI::App* encode = app.add_subcommand("encode", "the packet of one instruction, hex bytes on stdout");
  EncodeCommands encode_commands(*encode, protocol);
  CLI::App* decode_cmd = app.add_subcommand("decode", "one packet (hex bytes) as one JSON object on stdout");
  std::vector<std::string> decode_bytes;
  decode_cmd->add_option("BYTES", decode_bytes, "the packet's bytes, hex")->required();
  PortArgs port;
  CLI::App* scan_cmd = app.add_subcommand("scan", "ping every ID: {\"ids\":[...], ...}");
  add_port_options(*scan_cmd, port);
  scan_cmd->add_option("--max-id", port.max_id, "the last ID pinged")->check(CLI::Range(0UL, 253UL));
  CLI::App* bench_cmd = app.add_subcommand("bench", "sync write + sync read cycles at full speed, JSON");
  add_port_options(*bench_cmd, port);
  bench_cmd->add_option("--servos", port.servos, "servos, IDs --first-id on")
      ->required()
      ->check(CLI::Range(1UL, 64UL));
  bench_cmd->add_option("--first-id", port.first_id, "the first servo's ID")->check(CLI::Range(0UL, 252UL));
  bench_cmd->add_option("--cycles", port.cycles, "cycles per run")->check(CLI::Range(1UL, 10000000UL));
  bench_cmd->add_option("--read-len", port.read_len, "bytes read per servo")->check(CLI::Range(1UL, 10UL));
  bench_cmd->add_option("--retries", port.retries, "retries of a failed read")->check(CLI::Range(0UL, 10UL));
  bench_cmd->add_option("--budget-us", port.budget_us, "the cycle's bus budget [us], 0: none")
      ->check(CLI::Range(0UL, 1000000UL));
  bench_cmd->add_option("--absent-after", port.absent_after, "misses that mark a servo absent")
      ->check(CLI::Range(0UL, 1000UL));
  bench_cmd->add_option("--reprobe-cycles", port.reprobe_cycles, "cycles between probes of an absent servo")
      ->check(CLI::Range(0UL, 1000UL));
  bench_cmd->add_flag("--rt", port.realtime, "real-time scheduling when permitted");
  if (const int code = cx::parse(app, argc, argv); code >= 0) return code;

  if (*encode) {
    Bytes bytes;
    try {
      bytes = encode_commands.packet();
    } catch (const CLI::ValidationError& e) {
      return fail(e.what());
    }
    std::printf("%s\n", hex(bytes.data(), bytes.size()).c_str());
    return 0;
  }
  if (*decode_cmd) return decode(protocol, p1_kind, decode_bytes);
  if (*scan_cmd) return scan(protocol, port);
  return bench(protocol, port);
}
