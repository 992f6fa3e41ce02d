// libFuzzer target (examples/dynamixel/fuzz.sh builds it with clang -fsanitize=fuzzer,address):
// the first byte picks the protocol and the chunking; the rest is fed to the parser, to the
// whole-packet decoders and to the fast-reply scanner. Any packet the parser yields must pass an
// independent CRC/checksum check, re-encode to bytes that occur in the input, and fit its buffer.
// The same function runs under the ctest suite on random inputs (test "fuzz target ...").
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "dxl/fast_reply.hpp"
#include "dxl/packet_codec.hpp"
#include "dxl/parser.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "oracle.hpp"

namespace {

const std::uint8_t* g_input = nullptr;
std::size_t g_input_size = 0;

/// On failure prints the input (hex) so it can be replayed, then aborts.
void check(bool condition) {
  if (condition) return;
  std::fprintf(stderr, "fuzz_parser: property violated for input:");
  for (std::size_t i = 0; i < g_input_size; ++i) std::fprintf(stderr, " %02X", g_input[i]);
  std::fprintf(stderr, "\n");
  std::abort();
}

bool occurs(const std::uint8_t* hay, std::size_t n, const std::uint8_t* needle, std::size_t k) {
  for (std::size_t i = 0; i + k <= n; ++i) {
    std::size_t j = 0;
    while (j < k && hay[i + j] == needle[j]) ++j;
    if (j == k) return true;
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace capstep::dxl;
  using capstep::dxl::Status;
  if (size == 0) return 0;
  g_input = data;
  g_input_size = size;
  const std::uint8_t mode = data[0];
  const Protocol protocol = (mode & 1) ? Protocol::v1 : Protocol::v2;
  const bool as_status = (mode & 2) != 0;
  const std::size_t chunk = 1 + (mode >> 2);
  const std::uint8_t* bytes = data + 1;
  const std::size_t n = size - 1;

  static Parser<max_packet_bytes> parser(protocol);
  parser = Parser<max_packet_bytes>(protocol, as_status);
  static Packet packet;
  static std::uint8_t out[max_packet_bytes];
  std::size_t at = 0;
  while (at < n) {
    const std::size_t len = n - at < chunk ? n - at : chunk;
    std::size_t fed = 0;
    while (fed < len) {
      fed += parser.push(bytes + at + fed, len - fed);
      for (;;) {
        const ParseEvent ev = parser.next(packet);
        if (ev == ParseEvent::need_more) break;
        if (ev != ParseEvent::packet) continue;
        check(packet.param_count <= max_packet_bytes);
        const Encoded e = encode_packet(packet, out, sizeof out);
        check(e.status == Status::ok);
        if (protocol == Protocol::v2) {
          const std::uint16_t crc = capstep_dxl_test::crc16_bitwise(out, e.size - 2);
          check(out[e.size - 2] == (crc & 0xFF) && out[e.size - 1] == (crc >> 8));
        } else {
          std::uint32_t sum = 0;
          for (std::size_t i = 2; i + 1 < e.size; ++i) sum += out[i];
          check(out[e.size - 1] == static_cast<std::uint8_t>(~sum));
        }
        check(occurs(bytes, n, out, e.size));
      }
    }
    at += len;
  }
  check(parser.buffered() <= max_packet_bytes);

  // Whole-packet decoders on the raw input.
  const p2::Decoded d =
      protocol == Protocol::v2 ? p2::decode(bytes, n, packet) : p1::decode(bytes, n, as_status, packet);
  if (d.error == p2::DecodeError::none) {
    check(d.size <= n);
    const Encoded e = encode_packet(packet, out, sizeof out);
    check(e.status == Status::ok && e.size == d.size);
    for (std::size_t i = 0; i < e.size; ++i) check(out[i] == bytes[i]);
  }

  // Fast-reply scanner with a request taken from the input's first bytes.
  std::uint8_t ids[16];
  std::uint16_t lengths[16];
  const std::size_t count = 1 + (n > 0 ? bytes[0] % 16 : 0);
  for (std::size_t i = 0; i < count; ++i) {
    ids[i] = static_cast<std::uint8_t>(i < n ? bytes[i] : i);
    lengths[i] = static_cast<std::uint16_t>(1 + (i + 1 < n ? bytes[i + 1] % 12 : 3));
  }
  fast::BlockState states[16];
  std::size_t seen = 0;
  const fast::ScanResult r = fast::scan(bytes, n, ids, lengths, count, states,
                                        [&](std::size_t i, std::uint8_t, const std::uint8_t* p) {
                                          check(i < count && p >= bytes && p + lengths[i] <= bytes + n);
                                          ++seen;
                                        });
  check(r.consumed <= n);
  (void)seen;
  return 0;
}
