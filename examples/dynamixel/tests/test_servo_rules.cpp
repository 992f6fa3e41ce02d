// The simulator's parameter checks (tools/servo_rules.hpp): every e-manual instruction vector
// is accepted; each malformed variant gets the e-manual's error (2.0 numbers, 1.0 bits).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "../tools/servo_rules.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "vectors.hpp"

using namespace capstep::dxl;
using Bytes = std::vector<std::uint8_t>;

namespace {

Packet& instruction_packet(Protocol protocol, std::uint8_t inst, const Bytes& params) {
  static Packet p;
  p = Packet{};
  p.protocol = protocol;
  p.id = 1;
  p.instruction = inst;
  p.param_count = static_cast<std::uint16_t>(params.size());
  for (std::size_t i = 0; i < params.size(); ++i) p.params[i] = params[i];
  return p;
}

struct Malformed {
  Protocol protocol;
  std::uint8_t inst;
  Bytes params;
  std::uint8_t expected;  ///< Protocol 2.0 error number
  const char* what;
};

constexpr auto v1 = Protocol::v1;
constexpr auto v2 = Protocol::v2;
constexpr std::uint8_t length = error_number_p2::data_length;
constexpr std::uint8_t range = error_number_p2::data_range;
constexpr std::uint8_t undefined = error_number_p2::instruction;

}  // namespace

TEST_CASE("servo rules: every e-manual instruction vector is accepted", "[dxl][sim][rules]") {
  const auto vectors = capstep_dxl_test::load_vectors(CAPSTEP_DXL_VECTORS);
  int checked = 0;
  for (const auto& v : vectors) {
    if (v.args[0] == "status") continue;
    INFO(v.line);
    static Packet p;
    const p2::Decoded d = v.protocol == v2 ? p2::decode_exact(v.bytes.data(), v.bytes.size(), p)
                                           : p1::decode_exact(v.bytes.data(), v.bytes.size(), false, p);
    REQUIRE(d.error == p2::DecodeError::none);
    CHECK(int(sim::check_instruction(v.protocol, p)) == 0);
    ++checked;
  }
  CHECK(checked == 22);
}

TEST_CASE("servo rules: malformed instructions get the e-manual's error", "[dxl][sim][rules]") {
  const std::vector<Malformed> cases = {
      {v2, instruction::ping, {0x00}, length, "ping with a parameter"},
      {v2, instruction::read, {0x84, 0x00, 0x04}, length, "read with 3 parameters"},
      {v2, instruction::read, {0x84, 0x00, 0x04, 0x00, 0x00}, length, "read with 5 parameters"},
      {v2, instruction::read, {0x84, 0x00, 0x00, 0x00}, range, "read of 0 bytes"},
      {v2, instruction::write, {0x74, 0x00}, length, "write without data"},
      {v2, instruction::write, {0x74}, length, "write with half an address"},
      {v2, instruction::reg_write, {0x68, 0x00}, length, "reg write without data"},
      {v2, instruction::action, {0x00}, length, "action with a parameter"},
      {v2, instruction::reboot, {0x00}, length, "reboot with a parameter"},
      {v2, instruction::factory_reset, {}, length, "factory reset without its mode"},
      {v2, instruction::factory_reset, {0x01, 0x00}, length, "factory reset with 2 parameters"},
      {v2, instruction::factory_reset, {0x07}, range, "factory reset mode 07"},
      {v2, instruction::factory_reset, {0x00}, range, "factory reset mode 00"},
      {v2, instruction::clear, {}, length, "clear without parameters (issue 12: what `clear 1` sent)"},
      {v2, instruction::clear, {0x01}, length, "clear without its fixed bytes"},
      {v2, instruction::clear, {0x01, 0x44, 0x58, 0x4C}, length, "clear with 3 fixed bytes"},
      {v2, instruction::clear, {0x01, 0x44, 0x58, 0x4C, 0x22, 0x00}, length, "clear with a byte too many"},
      {v2,
       instruction::clear,
       {0x01, 0x45, 0x52, 0x43, 0x4C},
       range,
       "multi-turn clear with error clear's bytes"},
      {v2, instruction::clear, {0x02, 0x44, 0x58, 0x4C, 0x22}, range, "error clear with multi-turn's bytes"},
      {v2,
       instruction::clear,
       {0x01, 0x44, 0x58, 0x4C, 0x23},
       range,
       "multi-turn clear, last fixed byte wrong"},
      {v2, instruction::clear, {0x03, 0x44, 0x58, 0x4C, 0x22}, range, "clear P1 03 (reserved)"},
      {v2, instruction::clear, {0x00, 0x44, 0x58, 0x4C, 0x22}, range, "clear P1 00"},
      {v2, instruction::sync_read, {0x84, 0x00, 0x04, 0x00}, length, "sync read naming no servo"},
      {v2, instruction::sync_read, {0x84, 0x00, 0x00, 0x00, 0x01}, range, "sync read of 0 bytes"},
      {v2, instruction::fast_sync_read, {0x84, 0x00}, length, "fast sync read without its length"},
      {v2, instruction::sync_write, {0x74, 0x00, 0x04, 0x00}, length, "sync write naming no servo"},
      {v2,
       instruction::sync_write,
       {0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00},
       length,
       "sync write block short"},
      {v2,
       instruction::sync_write,
       {0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00, 0x00, 0x02},
       length,
       "sync write with a trailing byte"},
      {v2, instruction::sync_write, {0x74, 0x00, 0x00, 0x00, 0x01}, range, "sync write of 0 bytes"},
      {v2, instruction::bulk_read, {}, length, "bulk read naming no servo"},
      {v2, instruction::bulk_read, {0x01, 0x90, 0x00, 0x02}, length, "bulk read item short"},
      {v2,
       instruction::bulk_read,
       {0x01, 0x90, 0x00, 0x02, 0x00, 0x02},
       length,
       "bulk read with a trailing byte"},
      {v2, instruction::bulk_read, {0x01, 0x90, 0x00, 0x00, 0x00}, range, "bulk read of 0 bytes"},
      {v2, instruction::fast_bulk_read, {0x01, 0x90, 0x00, 0x00, 0x00}, range, "fast bulk read of 0 bytes"},
      {v2, instruction::bulk_write, {}, length, "bulk write naming no servo"},
      {v2, instruction::bulk_write, {0x01, 0x20, 0x00, 0x02, 0x00, 0xA0}, length, "bulk write data short"},
      {v2,
       instruction::bulk_write,
       {0x01, 0x20, 0x00, 0x02, 0x00, 0xA0, 0x00, 0x02},
       length,
       "bulk write with a trailing byte"},
      {v2, instruction::bulk_write, {0x01, 0x20, 0x00, 0x00, 0x00}, range, "bulk write of 0 bytes"},
      {v2,
       instruction::backup,
       {0x01, 0x43, 0x54, 0x52, 0x4C},
       undefined,
       "control table backup (not emulated)"},
      {v2, 0x7F, {}, undefined, "undefined instruction 7F"},
      {v1, instruction::ping, {0x00}, length, "1.0 ping with a parameter"},
      {v1, instruction::read, {0x2B}, length, "1.0 read without its length"},
      {v1, instruction::read, {0x2B, 0x00}, range, "1.0 read of 0 bytes"},
      {v1, instruction::write, {0x03}, length, "1.0 write without data"},
      {v1, instruction::reg_write, {0x1E}, length, "1.0 reg write without data"},
      {v1, instruction::action, {0x00}, length, "1.0 action with a parameter"},
      {v1, instruction::factory_reset, {0xFF}, length, "1.0 factory reset with a mode (2.0 form)"},
      {v1,
       instruction::sync_write,
       {0x1E, 0x04, 0x00, 0x10, 0x00, 0x50},
       length,
       "1.0 sync write block short"},
      {v1, instruction::sync_write, {0x1E, 0x00, 0x00}, range, "1.0 sync write of 0 bytes"},
      {v1, instruction::bulk_read, {0x00, 0x02, 0x01}, length, "1.0 bulk read item short"},
      {v1,
       instruction::bulk_read,
       {0x01, 0x02, 0x01, 0x1E},
       range,
       "1.0 bulk read whose first byte is not 00"},
      {v1, instruction::bulk_read, {0x00, 0x00, 0x01, 0x1E}, range, "1.0 bulk read of 0 bytes"},
      {v1, instruction::reboot, {}, undefined, "reboot (not in 1.0)"},
      {v1, instruction::clear, {0x01, 0x44, 0x58, 0x4C, 0x22}, undefined, "clear (not in 1.0)"},
      {v1, instruction::sync_read, {0x24, 0x02, 0x01}, undefined, "sync read (not in 1.0)"},
      {v1, instruction::bulk_write, {0x01, 0x1E, 0x02, 0x00, 0x00}, undefined, "bulk write (not in 1.0)"},
  };
  for (const Malformed& c : cases) {
    INFO(c.what);
    CHECK(int(sim::check_instruction(c.protocol, instruction_packet(c.protocol, c.inst, c.params))) ==
          int(c.expected));
  }
}

TEST_CASE("servo rules: fixed-size instructions take their parameter count only", "[dxl][sim][rules]") {
  struct Fixed {
    Protocol protocol;
    std::uint8_t inst;
    std::size_t count;
    Bytes valid;  ///< a well-formed parameter list; longer lists repeat its last byte
  };
  const std::vector<Fixed> fixed = {
      {v2, instruction::ping, 0, {}},
      {v2, instruction::action, 0, {}},
      {v2, instruction::reboot, 0, {}},
      {v2, instruction::read, 4, {0x84, 0x00, 0x04, 0x00}},
      {v2, instruction::factory_reset, 1, {0x02}},
      {v2, instruction::clear, 5, {0x02, 0x45, 0x52, 0x43, 0x4C}},
      {v1, instruction::ping, 0, {}},
      {v1, instruction::action, 0, {}},
      {v1, instruction::factory_reset, 0, {}},
      {v1, instruction::read, 2, {0x24, 0x02}},
  };
  for (const Fixed& f : fixed) {
    for (std::size_t n = 0; n <= 8; ++n) {
      Bytes params(f.valid.begin(), f.valid.begin() + static_cast<long>(std::min(n, f.valid.size())));
      while (params.size() < n) params.push_back(0x01);
      INFO("instruction " << int(f.inst) << " protocol " << int(f.protocol) << " with " << n
                          << " parameters");
      const std::uint8_t got =
          sim::check_instruction(f.protocol, instruction_packet(f.protocol, f.inst, params));
      CHECK(int(got) == (n == f.count ? 0 : int(length)));
    }
  }
}

TEST_CASE("servo rules: Protocol 1.0 gets the matching error bit", "[dxl][sim][rules][p1]") {
  CHECK(sim::p1_error_bits(error_number_p2::none) == 0);
  CHECK(sim::p1_error_bits(error_number_p2::data_range) == error_bit_p1::range);
  CHECK(sim::p1_error_bits(error_number_p2::data_length) == error_bit_p1::instruction);
  CHECK(sim::p1_error_bits(error_number_p2::instruction) == error_bit_p1::instruction);
}
