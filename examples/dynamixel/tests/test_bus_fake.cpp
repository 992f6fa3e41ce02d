// Bus logic against a scripted in-memory port (no timing): late replies, out-of-order and
// foreign packets, oversize replies. The simulator tests cover the real serial path.
#include <catch2/catch.hpp>

#include <cstdint>
#include <deque>
#include <vector>

#include "dxl/bus.hpp"
#include "dxl/protocol2.hpp"

using namespace capstep::dxl;
using capstep::dxl::Status;
using Bytes = std::vector<std::uint8_t>;

namespace {

/// Each read_some() returns the next scripted chunk; an empty chunk is a timeout.
struct FakePort {
  std::deque<Bytes> script;
  std::vector<Bytes> written;
  int discards = 0;
  Status write_all(const std::uint8_t* b, std::size_t n, std::int64_t) noexcept {
    written.emplace_back(b, b + n);
    return Status::ok;
  }
  struct Result {
    std::size_t size;
    Status status;
  };
  Result read_some(std::uint8_t* out, std::size_t capacity, std::int64_t) noexcept {
    if (script.empty()) return {0, Status::timeout};
    Bytes chunk = script.front();
    script.pop_front();
    if (chunk.empty()) return {0, Status::timeout};
    const std::size_t n = std::min(capacity, chunk.size());
    std::copy(chunk.begin(), chunk.begin() + static_cast<long>(n), out);
    return {n, Status::ok};
  }
  void discard_input() noexcept { ++discards; }
};

Bytes status(std::uint8_t id, std::uint32_t value, std::size_t size = 4, std::uint8_t error = 0) {
  std::uint8_t data[8], out[32];
  write_le(value, data, size);
  const Encoded e = p2::encode_status(id, error, data, size, out, sizeof out);
  return Bytes(out, out + e.size);
}

BusConfig fake_config() {
  BusConfig c;
  c.retry.max_retries = 0;
  return c;
}

}  // namespace

TEST_CASE("bus: a reply arriving after its deadline is not taken for the next answer", "[dxl][bus][fake]") {
  static FakePort port;
  port = FakePort{};
  static Bus<FakePort> bus(port, fake_config());
  bus.set_config(fake_config());
  std::uint8_t data[4];
  port.script = {{}};  // first read: nothing in time
  CHECK(bus.read(1, 132, 4, data).status == Status::timeout);
  // The late reply (value 111) shows up before the next request; the fresh one says 222.
  port.script = {status(1, 111), {}, status(1, 222)};
  REQUIRE(bus.read(1, 132, 4, data).status == Status::ok);
  CHECK(read_le(data, 4) == 222);
  CHECK(port.script.empty());
}

TEST_CASE("bus: group replies out of order, foreign and oversize packets", "[dxl][bus][fake]") {
  static FakePort port;
  port = FakePort{};
  static Bus<FakePort> bus(port, fake_config());
  bus.set_config(fake_config());
  const std::uint8_t ids[3] = {1, 2, 3};
  std::uint8_t data[12];
  ServoReply replies[3];
  Bytes chunk;
  for (const Bytes& b : {status(9, 5), status(2, 20), status(1, 10, 2), status(1, 11)})
    chunk.insert(chunk.end(), b.begin(), b.end());
  port.script = {chunk, status(3, 30)};
  const GroupResult g = bus.sync_read(132, 4, ids, 3, data, replies);
  CHECK(g.ok_count == 3);
  CHECK(read_le(data, 4) == 11);  // the 2-byte reply from 1 was rejected, the right one kept
  CHECK(read_le(data + 4, 4) == 20);
  CHECK(read_le(data + 8, 4) == 30);
  CHECK(port.written.size() == 1);
  CHECK(port.written[0][7] == instruction::sync_read);
  // The last servo answering ends the read: nothing more is waited for.
  CHECK(port.script.empty());
}
