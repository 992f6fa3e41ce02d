// Codec tests: e-manual vectors byte-exact both ways, CRC against a bitwise oracle, stuffing
// against a reference implementation, random round trips, fast-reply blocks, units, no heap.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "../tools/packet_commands.hpp"
#include "alloc_counter.hpp"
#include "generators.hpp"
#include "dxl/control_table.hpp"
#include "dxl/crc.hpp"
#include "dxl/fast_reply.hpp"
#include "dxl/packet_codec.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "oracle.hpp"
#include "random.hpp"
#include "vectors.hpp"

using namespace capstep::dxl;
using capstep::dxl::Status;
using Bytes = std::vector<std::uint8_t>;
using capstep_dxl_test::crc16_bitwise;

namespace {

Packet& scratch() {
  static Packet p;
  return p;
}

p2::Decoded decode_any(Protocol protocol, const Bytes& b, bool as_status, Packet& out) {
  return protocol == Protocol::v2 ? p2::decode_exact(b.data(), b.size(), out)
                                  : p1::decode_exact(b.data(), b.size(), as_status, out);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
/// Payload bytes drawn mostly from {FF, FD, 00} so stuffing patterns are frequent.
rc::Gen<Bytes> stuffing_heavy_bytes() {
  return rc::gen::container<Bytes>(
      rc::gen::weightedOneOf<std::uint8_t>({{4, rc::gen::just<std::uint8_t>(0xFF)},
                                            {3, rc::gen::just<std::uint8_t>(0xFD)},
                                            {1, rc::gen::just<std::uint8_t>(0x00)},
                                            {2, rc::gen::arbitrary<std::uint8_t>()}}));
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

}  // namespace

TEST_CASE("CRC-16 matches the check value and a bitwise oracle", "[dxl][crc]") {
  const char* check = "123456789";
  CHECK(crc16(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xFEE8);
  CHECK(crc16_bitwise(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xFEE8);
  auto rng = capstep_test::seeded_rng(1);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes b(rng() % 300);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    INFO("size " << b.size() << " trial " << trial);
    REQUIRE(crc16(b.data(), b.size()) == crc16_bitwise(b.data(), b.size()));
    // Incremental = whole.
    const std::size_t cut = b.empty() ? 0 : rng() % b.size();
    REQUIRE(crc16_update(crc16(b.data(), cut), b.data() + cut, b.size() - cut) == crc16(b.data(), b.size()));
  }
}

TEST_CASE("every e-manual vector encodes byte-exactly and decodes back", "[dxl][vectors]") {
  const auto vectors = capstep_dxl_test::load_vectors(CAPSTEP_DXL_VECTORS);
  REQUIRE(vectors.size() == 27);
  for (const auto& v : vectors) {
    INFO(v.line);
    Bytes encoded;
    const char* error = cli::encode(v.protocol, v.args, encoded);
    REQUIRE(error == nullptr);
    CHECK(encoded == v.bytes);
    Packet& p = scratch();
    const bool as_status = v.args[0] == "status";
    const p2::Decoded d = decode_any(v.protocol, v.bytes, as_status, p);
    REQUIRE(d.error == p2::DecodeError::none);
    CHECK(p.is_status == as_status);
    std::uint8_t again[max_packet_bytes];
    const Encoded e = encode_packet(p, again, sizeof again);
    REQUIRE(e.status == Status::ok);
    CHECK(Bytes(again, again + e.size) == v.bytes);
  }
}

TEST_CASE("e-manual vectors carry the documented values", "[dxl][vectors]") {
  Packet& p = scratch();
  const Bytes ping_reply = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00,
                            0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D};
  REQUIRE(p2::decode_exact(ping_reply.data(), ping_reply.size(), p).error == p2::DecodeError::none);
  CHECK(p.is_status);
  CHECK(p.error == 0);
  CHECK(read_le(p.params, 2) == 0x0406);
  CHECK(p.params[2] == 0x26);
  const Bytes read_reply = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                            0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
  REQUIRE(p2::decode_exact(read_reply.data(), read_reply.size(), p).error == p2::DecodeError::none);
  CHECK(read_le(p.params, 4) == 166);
  const Bytes bulk = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0D, 0x00, 0x92, 0x01, 0x90,
                      0x00, 0x02, 0x00, 0x02, 0x92, 0x00, 0x01, 0x00, 0x1A, 0x05};
  const BulkReadItem items[2] = {{1, 144, 2}, {2, 146, 1}};
  std::uint8_t out[64];
  const Encoded e = p2::encode_bulk_read(items, 2, out, sizeof out);
  REQUIRE(e.status == Status::ok);
  CHECK(Bytes(out, out + e.size) == bulk);
  const Bytes p1_ping_reply = {0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
  REQUIRE(p1::decode_exact(p1_ping_reply.data(), p1_ping_reply.size(), true, p).error ==
          p2::DecodeError::none);
  CHECK(p.error == 0);
  CHECK(p.param_count == 0);
}

TEST_CASE("clear carries P1 and its fixed bytes, both kinds", "[dxl][vectors][clear]") {
  std::uint8_t out[32];
  // Multi-turn clear, the e-manual's example packet.
  Encoded e = p2::encode_clear(1, p2::ClearKind::multi_turn, out, sizeof out);
  REQUIRE(e.status == Status::ok);
  const Bytes multi_turn = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x10,
                            0x01, 0x44, 0x58, 0x4C, 0x22, 0xB1, 0xDC};
  CHECK(Bytes(out, out + e.size) == multi_turn);
  CHECK(capstep_dxl_test::packet_reference(1, {0x10, 0x01, 0x44, 0x58, 0x4C, 0x22}) == multi_turn);
  // Error clear: P1 0x02 and "ERCL"; its CRC from the bitwise oracle.
  e = p2::encode_clear(1, p2::ClearKind::error, out, sizeof out);
  REQUIRE(e.status == Status::ok);
  const Bytes error_clear = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x10,
                             0x02, 0x45, 0x52, 0x43, 0x4C, 0xD5, 0xEB};
  CHECK(Bytes(out, out + e.size) == error_clear);
  CHECK(capstep_dxl_test::packet_reference(1, {0x10, 0x02, 0x45, 0x52, 0x43, 0x4C}) == error_clear);
  Bytes cli_bytes;
  REQUIRE(cli::encode(Protocol::v2, {"clear", "1", "error"}, cli_bytes) == nullptr);
  CHECK(cli_bytes == error_clear);
  // The packet that used to go out (no parameters) is what a bare `clear 1` must not send.
  REQUIRE(cli::encode(Protocol::v2, {"clear", "1"}, cli_bytes) == nullptr);
  CHECK(cli_bytes == multi_turn);
  CHECK(cli::encode(Protocol::v2, {"clear", "1", "position"}, cli_bytes) != nullptr);
  CHECK(cli::encode(Protocol::v1, {"clear", "1"}, cli_bytes) != nullptr);  // 2.0 only
  // A P1 that is no kind, and IDs that are not targets, are refused.
  CHECK(p2::encode_clear(1, static_cast<p2::ClearKind>(0x03), out, sizeof out).status ==
        Status::invalid_parameter);
  CHECK(p2::encode_clear(0xFD, p2::ClearKind::multi_turn, out, sizeof out).status ==
        Status::invalid_parameter);
  CHECK(p2::encode_clear(1, p2::ClearKind::multi_turn, out, 14).status == Status::invalid_parameter);
}

TEST_CASE("Protocol 1.0 factory reset has no parameter", "[dxl][vectors][p1]") {
  std::uint8_t out[16];
  const Encoded e = p1::encode_factory_reset(0, out, sizeof out);
  REQUIRE(e.status == Status::ok);
  CHECK(Bytes(out, out + e.size) == Bytes{0xFF, 0xFF, 0x00, 0x02, 0x06, 0xF7});
  Bytes cli_bytes;
  CHECK(cli::encode(Protocol::v1, {"factory-reset", "0", "FF"}, cli_bytes) != nullptr);  // no MODE in 1.0
  CHECK(p1::encode_factory_reset(0xFF, out, sizeof out).status == Status::invalid_parameter);
}

TEST_CASE("a corrupted vector byte is always rejected", "[dxl][vectors]") {
  for (const auto& v : capstep_dxl_test::load_vectors(CAPSTEP_DXL_VECTORS)) {
    for (std::size_t i = 0; i < v.bytes.size(); ++i) {
      for (std::uint8_t flip : {0x01, 0x80, 0xFF}) {
        Bytes b = v.bytes;
        b[i] ^= flip;
        INFO(v.line << " byte " << i << " ^ " << int(flip));
        CHECK(decode_any(v.protocol, b, v.args[0] == "status", scratch()).error != p2::DecodeError::none);
      }
    }
    // Every truncation is reported as such.
    for (std::size_t n = 0; n < v.bytes.size(); ++n) {
      const Bytes b(v.bytes.begin(), v.bytes.begin() + static_cast<long>(n));
      INFO(v.line << " truncated to " << n);
      CHECK(decode_any(v.protocol, b, v.args[0] == "status", scratch()).error == p2::DecodeError::truncated);
    }
  }
}

TEST_CASE("stuffing: a present current of -1 (FF FF) followed by FD is stuffed", "[dxl][stuffing]") {
  // Reply with data FF FF FD 00: the region 55 00 FF FF FD 00 gets one FD after FF FF FD.
  const std::uint8_t data[4] = {0xFF, 0xFF, 0xFD, 0x00};
  std::uint8_t out[64];
  const Encoded e = p2::encode_status(7, 0, data, 4, out, sizeof out);
  REQUIRE(e.status == Status::ok);
  const Bytes expected = capstep_dxl_test::packet_reference(7, {0x55, 0x00, 0xFF, 0xFF, 0xFD, 0x00});
  CHECK(Bytes(out, out + e.size) == expected);
  CHECK(e.size == 7 + 1 + 1 + 4 + 1 + 2);
  CHECK(out[5] == 9);  // LEN counts the inserted byte
  Packet& p = scratch();
  REQUIRE(p2::decode_exact(out, e.size, p).error == p2::DecodeError::none);
  CHECK(Bytes(p.params, p.params + p.param_count) == Bytes(data, data + 4));
  // FF FF FD not followed by the stuffing FD is a header inside a packet: rejected.
  Bytes unstuffed = {0xFF, 0xFF, 0xFD, 0x00, 0x07, 0x08, 0x00, 0x55, 0x00, 0xFF, 0xFF, 0xFD, 0x00};
  const std::uint16_t crc = crc16_bitwise(unstuffed.data(), unstuffed.size());
  unstuffed.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  unstuffed.push_back(static_cast<std::uint8_t>(crc >> 8));
  CHECK(p2::decode_exact(unstuffed.data(), unstuffed.size(), p).error == p2::DecodeError::bad_stuffing);
}

TEST_CASE("encoders refuse bad input and never write past the buffer", "[dxl]") {
  std::uint8_t buf[64];
  const std::uint8_t ids[2] = {1, 0xFD};
  const std::uint8_t data[8] = {};
  CHECK(p2::encode_ping(0xFD, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_ping(0xFF, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_read(0xFE, 0, 4, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_sync_read(132, 4, ids, 2, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_sync_read(132, 4, ids, 0, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_write(1, 116, data, 0, buf, sizeof buf).status == Status::invalid_parameter);
  CHECK(p2::encode_factory_reset(1, 0x07, buf, sizeof buf).status == Status::invalid_parameter);
  auto rng = capstep_test::seeded_rng(2);
  for (int trial = 0; trial < 500; ++trial) {
    const std::size_t capacity = rng() % 40;
    std::uint8_t guarded[64];
    std::memset(guarded, 0xA5, sizeof guarded);
    std::uint8_t payload[24];
    for (auto& b : payload) b = static_cast<std::uint8_t>(rng() % 3 == 0 ? 0xFF : rng());
    const std::size_t n = 1 + rng() % 24;
    const Encoded e = p2::encode_write(1, 116, payload, n, guarded, capacity);
    INFO("capacity " << capacity << " payload " << n);
    for (std::size_t i = capacity; i < sizeof guarded; ++i) REQUIRE(guarded[i] == 0xA5);
    if (e.status == Status::ok) {
      REQUIRE(e.size <= capacity);
      REQUIRE(p2::decode_exact(guarded, e.size, scratch()).error == p2::DecodeError::none);
    } else {
      REQUIRE(e.size == 0);
    }
  }
}

TEMPLATE_TEST_CASE("unit conversions", "[dxl][units]", float, double) {
  using U = Units<TestType>;
  const TestType tol = std::is_same<TestType, float>::value ? TestType(1e-5) : TestType(1e-12);
  CHECK(U::ticks_to_rad(2048) == TestType(0));
  CHECK(std::abs(U::ticks_to_rad(3072) - U::pi / 2) < tol);
  CHECK(std::abs(U::ticks_to_rad(0) + U::pi) < tol);
  for (std::int32_t t = -8192; t <= 8192; t += 7) {
    INFO("ticks " << t);
    REQUIRE(U::rad_to_ticks(U::ticks_to_rad(t)) == t);
  }
  CHECK(U::rad_to_ticks(std::numeric_limits<TestType>::quiet_NaN()) == 2048);
  CHECK(U::rad_to_ticks(std::numeric_limits<TestType>::infinity()) > 0);
  // 0.229 rpm per unit: 1 rpm = 2 pi / 60 rad/s.
  CHECK(std::abs(U::velocity_to_rad_s(Model::xm430_w350, 100) -
                 TestType(100 * 0.229 * 2 * 3.14159265358979 / 60)) < tol * 10);
  CHECK(U::velocity_to_rad_s(Model::xm430_w350, 0xFFFFFFFFu) < 0);  // signed 32-bit
  CHECK(U::velocity_units(Model::mx28_p1, 0x400 | 10) == -10);
  CHECK(U::velocity_units(Model::mx28_p1, 10) == 10);
  for (std::int32_t u = -1000; u <= 1000; u += 13) {
    const auto raw = U::rad_s_to_velocity(
        Model::xm430_w350, U::velocity_to_rad_s(Model::xm430_w350, static_cast<std::uint32_t>(u)));
    REQUIRE(static_cast<std::int32_t>(raw) == u);
  }
  CHECK(std::abs(U::current_to_ampere(0xFFFF) + TestType(0.00269)) < tol);
  CHECK(std::abs(U::load_to_fraction(Model::mx28_p1, 0x400 | 500) + TestType(0.5)) < tol);
  CHECK(std::abs(U::load_to_fraction(Model::mx28_p2, 0xFFFF) + TestType(0.001)) < tol);
  CHECK(control_table(Model::mx28_p1).goal_position.address == 30);
  CHECK(control_table(Model::xm430_w350).present_position.address == 132);
}

TEST_CASE("the codec does not allocate", "[dxl][alloc]") {
  static std::uint8_t out[max_packet_bytes];
  static Packet packet;
  const std::uint8_t ids[20] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20};
  std::uint8_t data[80];
  for (int i = 0; i < 80; ++i) data[i] = static_cast<std::uint8_t>(i % 3 == 0 ? 0xFF : 0xFD);
  const std::uint16_t lengths[20] = {4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4};
  fast::BlockState states[20];
  std::size_t total = 0;
  const auto n = capstep_test::count_allocations([&] {
    Encoded e = p2::encode_sync_write(116, 4, ids, data, 20, out, sizeof out);
    total += p2::decode(out, e.size, packet).size;
    e = p2::encode_sync_read(132, 4, ids, 20, out, sizeof out);
    total += p2::decode(out, e.size, packet).size;
    e = p1::encode_sync_write(30, 2, ids, data, 20, out, sizeof out);
    total += p1::decode(out, e.size, false, packet).size;
    fast::ReplyBuilder b(out, sizeof out, 20, 80);
    for (int i = 0; i < 20; ++i) b.add_block(0, ids[i], data + 4 * i, 4);
    fast::scan(out, b.result().size, ids, lengths, 20, states,
               [&](std::size_t, std::uint8_t, const std::uint8_t*) { ++total; });
  });
  CHECK(n == 0);
  CHECK(total > 0);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEST_CASE("Protocol 2.0 encode matches the reference stuffing and decodes back",
          "[dxl][stuffing][property]") {
  rc::prop("instruction packets", [] {
    const auto id = *rc::gen::inRange<int>(0, 253);
    const auto inst =
        *rc::gen::elementOf(std::vector<std::uint8_t>{0x01, 0x02, 0x03, 0x04, 0x82, 0x83, 0x92, 0x93});
    const Bytes params = *stuffing_heavy_bytes();
    RC_PRE(params.size() <= 400);
    std::uint8_t out[max_packet_bytes];
    const Encoded e = p2::encode_instruction(static_cast<std::uint8_t>(id), inst, params.data(),
                                             params.size(), out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    Bytes region{inst};
    region.insert(region.end(), params.begin(), params.end());
    RC_ASSERT(Bytes(out, out + e.size) ==
              capstep_dxl_test::packet_reference(static_cast<std::uint8_t>(id), region));
    // No header can be seen inside the packet.
    for (std::size_t i = 1; i + 3 < e.size; ++i) {
      RC_ASSERT(!(out[i] == 0xFF && out[i + 1] == 0xFF && out[i + 2] == 0xFD && out[i + 3] == 0x00));
    }
    Packet& p = scratch();
    RC_ASSERT(p2::decode_exact(out, e.size, p).error == p2::DecodeError::none);
    RC_ASSERT(p.id == id);
    RC_ASSERT(p.instruction == inst);
    RC_ASSERT(Bytes(p.params, p.params + p.param_count) == params);
  });
  rc::prop("status packets, fast replies unstuffed", [] {
    const bool fast_reply = *rc::gen::arbitrary<bool>();
    const auto id = fast_reply ? 0xFE : *rc::gen::inRange<int>(0, 253);
    const auto err = *rc::gen::arbitrary<std::uint8_t>();
    const Bytes params = *stuffing_heavy_bytes();
    RC_PRE(params.size() <= 400);
    Packet& in = scratch();
    in.protocol = Protocol::v2;
    in.is_status = true;
    in.id = static_cast<std::uint8_t>(id);
    in.instruction = instruction::status;
    in.error = err;
    in.param_count = static_cast<std::uint16_t>(params.size());
    std::copy(params.begin(), params.end(), in.params);
    std::uint8_t out[max_packet_bytes];
    const Encoded e = encode_packet(in, out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    if (fast_reply) RC_ASSERT(e.size == p2::overhead_bytes + 1 + params.size());
    static Packet p;
    const p2::Decoded d = p2::decode_exact(out, e.size, p);
    if (fast_reply) {
      // Unstuffed bytes may contain FF FF FD; they must still decode (no unstuffing for 0xFE).
      RC_ASSERT(d.error == p2::DecodeError::none);
    }
    RC_ASSERT(d.error == p2::DecodeError::none);
    RC_ASSERT(p.error == err);
    RC_ASSERT(Bytes(p.params, p.params + p.param_count) == params);
  });
}

TEST_CASE("Protocol 1.0 round trips and checksum", "[dxl][p1][property]") {
  rc::prop("random packets", [] {
    const auto id = *rc::gen::inRange<int>(0, 255);
    const auto code = *rc::gen::arbitrary<std::uint8_t>();
    const Bytes params = *rc::gen::container<Bytes>(*rc::gen::inRange<std::size_t>(0, 254),
                                                    rc::gen::arbitrary<std::uint8_t>());
    const bool as_status = *rc::gen::arbitrary<bool>();
    std::uint8_t out[300];
    const Encoded e = as_status ? p1::encode_status(static_cast<std::uint8_t>(id), code, params.data(),
                                                    params.size(), out, sizeof out)
                                : p1::encode_instruction(static_cast<std::uint8_t>(id), code, params.data(),
                                                         params.size(), out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    RC_ASSERT(e.size == params.size() + 6);
    std::uint32_t sum = static_cast<std::uint32_t>(id) + (params.size() + 2) + code;
    for (auto b : params) sum += b;
    RC_ASSERT(out[e.size - 1] == static_cast<std::uint8_t>(~sum));
    Packet& p = scratch();
    RC_ASSERT(p1::decode_exact(out, e.size, as_status, p).error == p2::DecodeError::none);
    RC_ASSERT(Bytes(p.params, p.params + p.param_count) == params);
    RC_ASSERT((as_status ? p.error : p.instruction) == code);
  });
  std::uint8_t out[16];
  CHECK(p1::encode_ping(0xFF, out, sizeof out).status == Status::invalid_parameter);
}

TEST_CASE("group encoders lay out their parameters as the e-manual says", "[dxl][property]") {
  rc::prop("sync write / sync read / bulk write", [] {
    const auto count = *rc::gen::inRange<std::size_t>(1, 21);
    const auto length = *rc::gen::inRange<std::uint16_t>(1, 9);
    const auto address = *rc::gen::arbitrary<std::uint16_t>();
    const auto ids = *rc::gen::container<Bytes>(count, rc::gen::inRange<std::uint8_t>(0, 253));
    const auto data = *rc::gen::container<Bytes>(count * length, rc::gen::arbitrary<std::uint8_t>());
    std::uint8_t out[max_packet_bytes];
    Packet& p = scratch();
    Encoded e = p2::encode_sync_write(address, length, ids.data(), data.data(), count, out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    RC_ASSERT(p2::decode_exact(out, e.size, p).error == p2::DecodeError::none);
    RC_ASSERT(p.id == broadcast_id_p2);
    RC_ASSERT(p.param_count == 4 + count * (1u + length));
    RC_ASSERT(read_le(p.params, 2) == address);
    RC_ASSERT(read_le(p.params + 2, 2) == length);
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint8_t* block = p.params + 4 + i * (1u + length);
      RC_ASSERT(block[0] == ids[i]);
      RC_ASSERT(std::memcmp(block + 1, data.data() + i * length, length) == 0);
    }
    e = p2::encode_fast_sync_read(address, length, ids.data(), count, out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    RC_ASSERT(p2::decode_exact(out, e.size, p).error == p2::DecodeError::none);
    RC_ASSERT(p.instruction == instruction::fast_sync_read);
    RC_ASSERT(Bytes(p.params + 4, p.params + p.param_count) == ids);
    std::vector<BulkWriteItem> items;
    for (std::size_t i = 0; i < count; ++i)
      items.push_back({ids[i], address, length, data.data() + i * length});
    e = p2::encode_bulk_write(items.data(), count, out, sizeof out);
    RC_ASSERT(e.status == Status::ok);
    RC_ASSERT(p2::decode_exact(out, e.size, p).error == p2::DecodeError::none);
    RC_ASSERT(p.param_count == count * (5u + length));
  });
}

TEST_CASE("fast replies: every block found, one missing or corrupt servo costs its own data",
          "[dxl][fast][property]") {
  rc::prop("blocks", [] {
    const auto count = *rc::gen::inRange<std::size_t>(1, 21);
    const auto lengths =
        *rc::gen::container<std::vector<std::uint16_t>>(count, rc::gen::inRange<std::uint16_t>(1, 11));
    Bytes ids(count);
    for (std::size_t i = 0; i < count; ++i) ids[i] = static_cast<std::uint8_t>(i + 1);
    const auto missing = *rc::gen::inRange<std::size_t>(0, count + 1);  // == count: none
    const auto corrupt = *rc::gen::inRange<std::size_t>(0, count + 1);
    std::size_t total = 0;
    for (auto l : lengths) total += l;
    std::vector<Bytes> data(count);
    for (std::size_t i = 0; i < count; ++i)
      data[i] = *rc::gen::container<Bytes>(lengths[i], rc::gen::arbitrary<std::uint8_t>());
    std::uint8_t buf[max_packet_bytes];
    fast::ReplyBuilder b(buf, sizeof buf, count, total);
    for (std::size_t i = 0; i < count; ++i) {
      if (i == missing) continue;
      const std::size_t at =
          b.add_block(static_cast<std::uint8_t>(i == 3 ? 0x80 : 0), ids[i], data[i].data(), lengths[i]);
      if (i == corrupt) buf[at + 2 + lengths[i]] ^= 0x01;  // later CRCs cover the byte as sent
    }
    const Encoded e = b.result();
    RC_ASSERT(e.status == Status::ok);
    fast::BlockState states[32];
    std::vector<Bytes> got(count);
    const fast::ScanResult r = fast::scan(
        buf, e.size, ids.data(), lengths.data(), count, states,
        [&](std::size_t i, std::uint8_t, const std::uint8_t* d) { got[i] = Bytes(d, d + lengths[i]); });
    RC_ASSERT(r.header_ok);
    RC_ASSERT(r.consumed == e.size);
    for (std::size_t i = 0; i < count; ++i) {
      if (i == missing) {
        RC_ASSERT(states[i] == fast::BlockState::missing);
      } else if (i == corrupt) {
        RC_ASSERT(states[i] == fast::BlockState::bad_crc);
      } else {
        RC_ASSERT(states[i] == fast::BlockState::ok);
        RC_ASSERT(got[i] == data[i]);
      }
    }
    RC_ASSERT(r.complete == (missing == count));
    if (missing == count && corrupt == count) {
      // A whole fast reply is also a valid (unstuffed) status packet: last CRC = packet CRC.
      Packet& p = scratch();
      RC_ASSERT(p2::decode_exact(buf, e.size, p).error == p2::DecodeError::none);
      RC_ASSERT(p.id == broadcast_id_p2);
    }
    // Any prefix scans without reading past it and never reports a block beyond it as ok.
    const auto cut = *rc::gen::inRange<std::size_t>(0, e.size + 1);
    fast::BlockState partial[32];
    fast::scan(buf, cut, ids.data(), lengths.data(), count, partial,
               [](std::size_t, std::uint8_t, const std::uint8_t*) {});
    for (std::size_t i = 0; i < count; ++i) {
      if (partial[i] == fast::BlockState::ok) RC_ASSERT(states[i] == fast::BlockState::ok);
    }
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
