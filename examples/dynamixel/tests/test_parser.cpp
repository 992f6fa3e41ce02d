// Incremental parser: split streams, garbage, impossible lengths, corruption, random bytes.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "alloc_counter.hpp"
#include "generators.hpp"
#include "dxl/packet_codec.hpp"
#include "dxl/parser.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "oracle.hpp"
#include "random.hpp"

using namespace capstep::dxl;
using capstep::dxl::Status;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes random_packet(std::mt19937_64& rng, Protocol protocol) {
  std::uint8_t out[max_packet_bytes];
  Bytes params(rng() % 40);
  for (auto& b : params) {
    const auto r = rng() % 4;
    b = r == 0 ? 0xFF : r == 1 ? 0xFD : static_cast<std::uint8_t>(rng());
  }
  const auto id = static_cast<std::uint8_t>(rng() % 253);
  const Encoded e = protocol == Protocol::v2
                        ? p2::encode_status(id, static_cast<std::uint8_t>(rng()), params.data(),
                                            params.size(), out, sizeof out)
                        : p1::encode_status(id, static_cast<std::uint8_t>(rng()), params.data(),
                                            params.size(), out, sizeof out);
  return Bytes(out, out + e.size);
}

/// Garbage that never contains a whole header, so it cannot hide a packet.
Bytes garbage(std::mt19937_64& rng, Protocol protocol, std::size_t n) {
  Bytes g;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = rng() % 4;
    g.push_back(r == 0 ? 0xFF : r == 1 ? 0xFD : r == 2 ? 0x00 : static_cast<std::uint8_t>(rng()));
    const std::size_t k = g.size();
    const bool header = protocol == Protocol::v2 ? (k >= 4 && g[k - 4] == 0xFF && g[k - 3] == 0xFF &&
                                                    g[k - 2] == 0xFD && g[k - 1] == 0x00)
                                                 : (k >= 2 && g[k - 2] == 0xFF && g[k - 1] == 0xFF);
    if (header) g.back() = 0x11;
  }
  if (protocol == Protocol::v1 && !g.empty() && g.back() == 0xFF) g.back() = 0x22;  // FF + FF FF..
  return g;
}

/// Feeds `stream` in random chunks; returns the packets' wire bytes (re-encoded) in order.
template <std::size_t Capacity = 2 * max_packet_bytes>
std::vector<Bytes> parse_all(const Bytes& stream, Protocol protocol, std::mt19937_64& rng,
                             ParserStats* stats = nullptr) {
  static Parser<Capacity> parser(protocol);
  parser = Parser<Capacity>(protocol);
  static Packet p;
  std::vector<Bytes> out;
  std::size_t at = 0;
  std::size_t guard = 0;
  while (at < stream.size()) {
    const std::size_t chunk = std::min<std::size_t>(stream.size() - at, 1 + rng() % 64);
    std::size_t fed = 0;
    while (fed < chunk) {
      fed += parser.push(stream.data() + at + fed, chunk - fed);
      for (;;) {
        REQUIRE(++guard < 10 * stream.size() + 100);  // bounded: never stuck
        const ParseEvent ev = parser.next(p);
        if (ev == ParseEvent::need_more) break;
        if (ev == ParseEvent::packet) {
          std::uint8_t buf[max_packet_bytes];
          const Encoded e = encode_packet(p, buf, sizeof buf);
          REQUIRE(e.status == Status::ok);
          out.emplace_back(buf, buf + e.size);
        }
      }
    }
    at += chunk;
  }
  // End of the stream: what is still buffered can only complete a packet after a resync.
  while (parser.resync()) {
    for (;;) {
      REQUIRE(++guard < 10 * stream.size() + 100);
      const ParseEvent ev = parser.next(p);
      if (ev == ParseEvent::need_more) break;
      if (ev == ParseEvent::packet) {
        std::uint8_t buf[max_packet_bytes];
        const Encoded e = encode_packet(p, buf, sizeof buf);
        REQUIRE(e.status == Status::ok);
        out.emplace_back(buf, buf + e.size);
      }
    }
  }
  if (stats != nullptr) *stats = parser.stats();
  return out;
}

bool checks_out(const Bytes& packet, Protocol protocol) {
  if (protocol == Protocol::v2) {
    const std::uint16_t crc = capstep_dxl_test::crc16_bitwise(packet.data(), packet.size() - 2);
    return packet[packet.size() - 2] == (crc & 0xFF) && packet[packet.size() - 1] == (crc >> 8);
  }
  std::uint32_t sum = 0;
  for (std::size_t i = 2; i + 1 < packet.size(); ++i) sum += packet[i];
  return packet.back() == static_cast<std::uint8_t>(~sum);
}

}  // namespace

TEST_CASE("parser: packets split anywhere, with garbage in between, come out in order", "[dxl][parser]") {
  for (Protocol protocol : {Protocol::v2, Protocol::v1}) {
    auto rng = capstep_test::seeded_rng(protocol == Protocol::v2 ? 10 : 11);
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<Bytes> packets;
      Bytes stream;
      const int n = 1 + static_cast<int>(rng() % 8);
      for (int k = 0; k < n; ++k) {
        const Bytes g = garbage(rng, protocol, rng() % 3 == 0 ? rng() % 30 : 0);
        stream.insert(stream.end(), g.begin(), g.end());
        packets.push_back(random_packet(rng, protocol));
        stream.insert(stream.end(), packets.back().begin(), packets.back().end());
      }
      INFO("protocol " << int(protocol) << " trial " << trial << " stream of " << stream.size());
      REQUIRE(parse_all(stream, protocol, rng) == packets);
    }
  }
}

TEST_CASE("parser: impossible lengths and bad headers resynchronise on the next packet", "[dxl][parser]") {
  auto rng = capstep_test::seeded_rng(12);
  const Bytes good = random_packet(rng, Protocol::v2);
  const std::vector<Bytes> prefixes = {
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF},        // LEN 65535
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x01, 0x00},        // LEN 1 < 3
      {0xFF, 0xFF, 0xFD, 0x00, 0xFD, 0x05, 0x00},        // ID 0xFD
      {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x30, 0x00, 0x55},  // LEN runs into the good packet
      {0xFF, 0xFF, 0xFD, 0xFD},                          // stuffed pattern, not a header
  };
  for (const Bytes& prefix : prefixes) {
    Bytes stream = prefix;
    stream.insert(stream.end(), good.begin(), good.end());
    stream.insert(stream.end(), good.begin(), good.end());
    ParserStats stats;
    INFO("prefix of " << prefix.size());
    const auto got = parse_all(stream, Protocol::v2, rng, &stats);
    CHECK(got == std::vector<Bytes>{good, good});
  }
  // Rejections name the candidate's ID, so a bus can blame the right servo.
  Bytes bad = good;
  bad[bad.size() - 1] ^= 0xFF;
  Parser<> parser(Protocol::v2);
  parser.push(bad.data(), bad.size());
  static Packet p;
  REQUIRE(parser.next(p) == ParseEvent::rejected);
  CHECK(parser.last_reject().id == good[4]);
  CHECK(parser.last_reject().reason == p2::DecodeError::bad_crc);
  CHECK(parser.stats().crc_errors == 1);
}

TEST_CASE("parser: random corruption never yields a packet that fails its CRC", "[dxl][parser][property]") {
  // One victim packet per stream gets 1-4 bit flips, deletions or insertions. Every packet the
  // parser yields must pass the oracle CRC and come from the stream. Packets before the victim
  // are all recovered; in Protocol 2.0 the ones after it too (a bogus candidate would need a
  // matching CRC-16 to swallow them); Protocol 1.0's 8-bit checksum gives no such guarantee.
  for (Protocol protocol : {Protocol::v2, Protocol::v1}) {
    auto rng = capstep_test::seeded_rng(protocol == Protocol::v2 ? 13 : 14);
    for (int trial = 0; trial < 400; ++trial) {
      std::vector<Bytes> packets;
      const std::size_t victim = rng() % 6;
      Bytes stream;
      for (std::size_t k = 0; k < 6; ++k) {
        packets.push_back(random_packet(rng, protocol));
        Bytes b = packets.back();
        if (k == victim) {
          for (int f = 1 + static_cast<int>(rng() % 4); f > 0 && !b.empty(); --f) {
            const std::size_t i = rng() % b.size();
            switch (rng() % 3) {
              case 0: b[i] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
              case 1: b.erase(b.begin() + static_cast<long>(i)); break;
              default: b.insert(b.begin() + static_cast<long>(i), static_cast<std::uint8_t>(rng())); break;
            }
          }
        }
        stream.insert(stream.end(), b.begin(), b.end());
      }
      INFO("protocol " << int(protocol) << " trial " << trial << " victim " << victim);
      const auto got = parse_all(stream, protocol, rng);
      for (const Bytes& g : got) {
        REQUIRE(checks_out(g, protocol));
        REQUIRE(capstep_dxl_test::contains(stream, g.data(), g.size()));  // from the stream
      }
      for (std::size_t k = 0; k < victim; ++k) {
        REQUIRE(got.size() > k);
        REQUIRE(got[k] == packets[k]);
      }
      if (protocol == Protocol::v2) {
        // All untouched packets after the victim come out, in order, at the end of `got`.
        const std::size_t after = packets.size() - victim - 1;
        REQUIRE(got.size() >= victim + after);
        for (std::size_t k = 0; k < after; ++k) {
          REQUIRE(got[got.size() - after + k] == packets[victim + 1 + k]);
        }
      }
    }
  }
}

TEST_CASE("parser: a stream larger than its buffer goes through in one push loop", "[dxl][parser]") {
  auto rng = capstep_test::seeded_rng(15);
  Bytes stream;
  std::vector<Bytes> packets;
  while (stream.size() < 20000) {
    packets.push_back(random_packet(rng, Protocol::v2));
    stream.insert(stream.end(), packets.back().begin(), packets.back().end());
  }
  static Parser<max_packet_bytes> parser(Protocol::v2);
  static Packet p;
  std::size_t fed = 0, count = 0, rounds = 0;
  while (fed < stream.size()) {
    fed += parser.push(stream.data() + fed, stream.size() - fed);  // takes what fits
    while (parser.next(p) == ParseEvent::packet) ++count;
    REQUIRE(++rounds < stream.size());
  }
  CHECK(count == packets.size());
  CHECK(parser.buffered() == 0);
}

TEST_CASE("parser does not allocate", "[dxl][parser][alloc]") {
  auto rng = capstep_test::seeded_rng(16);
  Bytes stream;
  for (int k = 0; k < 20; ++k) {
    const Bytes b = random_packet(rng, Protocol::v2);
    stream.insert(stream.end(), b.begin(), b.end());
  }
  static Parser<> parser(Protocol::v2);
  static Packet p;
  std::size_t count = 0;
  const auto n = capstep_test::count_allocations([&] {
    for (std::size_t at = 0; at < stream.size(); at += 7) {
      parser.push(stream.data() + at, std::min<std::size_t>(7, stream.size() - at));
      while (parser.next(p) != ParseEvent::need_more) ++count;
    }
  });
  CHECK(n == 0);
  CHECK(count == 20);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEST_CASE("parser: pure random bytes never crash it or yield an unverified packet",
          "[dxl][parser][property]") {
  rc::prop("random streams", [](const std::vector<std::uint8_t>& noise, bool v1) {
    const Protocol protocol = v1 ? Protocol::v1 : Protocol::v2;
    auto rng = capstep_test::seeded_rng(noise.size());
    for (const Bytes& got : parse_all<max_packet_bytes>(noise, protocol, rng)) {
      RC_ASSERT(checks_out(got, protocol));
      RC_ASSERT(capstep_dxl_test::contains(noise, got.data(), got.size()));
    }
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
