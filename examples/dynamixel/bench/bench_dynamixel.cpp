// capstep_dxl_bench: codec cost per packet, and control-cycle rate for 20 servos on the bus
// simulator (sync write of goal positions + sync read / fast sync read of present position) at
// 1 and 4 Mbps against the wire-time limit. Every benchmark reports `allocs` per iteration.
//   ./build/release/examples/dynamixel/capstep_dxl_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>

#include "bench_support.hpp"
#include "dxl/bus.hpp"
#include "dxl/control_table.hpp"
#include "dxl/fast_reply.hpp"
#include "dxl/parser.hpp"
#include "dxl/protocol1.hpp"
#include "dxl/protocol2.hpp"
#include "dxl/serial_port.hpp"
#include "realtime.hpp"
#include "sim_process.hpp"

namespace {

using namespace capstep::dxl;
using capstep::dxl::Status;

constexpr std::size_t kServos = 20;

struct Ids {
  std::uint8_t ids[kServos];
  Ids() {
    for (std::size_t i = 0; i < kServos; ++i) ids[i] = static_cast<std::uint8_t>(i + 1);
  }
};

/// Goal positions that change every call, some of them needing stuffing (FF FF FD patterns).
capstep_bench::InputRing<std::array<std::uint8_t, 4 * kServos>> goal_ring() {
  capstep_bench::InputRing<std::array<std::uint8_t, 4 * kServos>> ring{};
  for (std::size_t k = 0; k < 64; ++k) {
    for (std::size_t i = 0; i < kServos; ++i) {
      const std::uint32_t v =
          (k % 4 == 0 && i % 5 == 0) ? 0x00FDFFFFu : static_cast<std::uint32_t>(1024 + 37 * k + 11 * i);
      write_le(v, ring.items[k].data() + 4 * i, 4);
    }
  }
  return ring;
}

void BM_P2_EncodeSyncWrite20(benchmark::State& state) {
  const Ids ids;
  auto ring = goal_ring();
  std::uint8_t out[max_packet_bytes];
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const Encoded e = p2::encode_sync_write(116, 4, ids.ids, ring().data(), kServos, out, sizeof out);
    benchmark::DoNotOptimize(e);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK(BM_P2_EncodeSyncWrite20);

void BM_P2_EncodeSyncRead20(benchmark::State& state) {
  const Ids ids;
  std::uint8_t out[max_packet_bytes];
  capstep_bench::AllocationMeter meter;
  std::uint16_t address = 132;
  for (auto _ : state) {
    benchmark::DoNotOptimize(address);
    const Encoded e = p2::encode_sync_read(address, 4, ids.ids, kServos, out, sizeof out);
    benchmark::DoNotOptimize(e);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK(BM_P2_EncodeSyncRead20);

/// Decoding one 4-byte status reply (as a sync read brings 20 of), from a ring of varied ones.
void BM_P2_DecodeStatus(benchmark::State& state) {
  capstep_bench::InputRing<std::array<std::uint8_t, 24>> ring{};
  std::size_t sizes[64];
  for (std::size_t k = 0; k < 64; ++k) {
    std::uint8_t data[4];
    write_le(k % 8 == 0 ? 0xFDFFFF00u : static_cast<std::uint32_t>(2048 + 13 * k), data, 4);
    sizes[k] =
        p2::encode_status(static_cast<std::uint8_t>(1 + k % 20), 0, data, 4, ring.items[k].data(), 24).size;
  }
  static Packet packet;
  capstep_bench::AllocationMeter meter;
  std::size_t k = 0;
  for (auto _ : state) {
    const p2::Decoded d = p2::decode(ring().data(), sizes[k], packet);
    k = (k + 1) % 64;
    benchmark::DoNotOptimize(d);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK(BM_P2_DecodeStatus);

/// The parser fed a sync read's 20 replies in 64-byte chunks; per iteration = 20 packets.
void BM_P2_ParseSyncReadReplies20(benchmark::State& state) {
  std::uint8_t stream[20 * 16];
  std::size_t size = 0;
  for (std::size_t i = 0; i < kServos; ++i) {
    std::uint8_t data[4];
    write_le(static_cast<std::uint32_t>(2000 + i), data, 4);
    size +=
        p2::encode_status(static_cast<std::uint8_t>(i + 1), 0, data, 4, stream + size, sizeof stream - size)
            .size;
  }
  static Parser<> parser(Protocol::v2);
  static Packet packet;
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    std::size_t count = 0;
    for (std::size_t at = 0; at < size; at += 64) {
      parser.push(stream + at, std::min<std::size_t>(64, size - at));
      while (parser.next(packet) == ParseEvent::packet) ++count;
    }
    benchmark::DoNotOptimize(count);
  }
  meter.report(state);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kServos));
}
BENCHMARK(BM_P2_ParseSyncReadReplies20);

void BM_P2_FastReplyScan20(benchmark::State& state) {
  const Ids ids;
  std::uint16_t lengths[kServos];
  std::uint8_t buf[max_packet_bytes];
  fast::ReplyBuilder b(buf, sizeof buf, kServos, 4 * kServos);
  for (std::size_t i = 0; i < kServos; ++i) {
    lengths[i] = 4;
    std::uint8_t data[4];
    write_le(static_cast<std::uint32_t>(2000 + i), data, 4);
    b.add_block(0, ids.ids[i], data, 4);
  }
  const std::size_t size = b.result().size;
  fast::BlockState states[kServos];
  std::uint8_t out[4 * kServos];
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const fast::ScanResult r = fast::scan(
        buf, size, ids.ids, lengths, kServos, states,
        [&](std::size_t i, std::uint8_t, const std::uint8_t* d) { std::memcpy(out + 4 * i, d, 4); });
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK(BM_P2_FastReplyScan20);

void BM_P1_EncodeSyncWrite20(benchmark::State& state) {
  const Ids ids;
  auto ring = goal_ring();
  std::uint8_t out[max_packet_bytes];
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    const Encoded e = p1::encode_sync_write(30, 2, ids.ids, ring().data(), kServos, out, sizeof out);
    benchmark::DoNotOptimize(e);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK(BM_P1_EncodeSyncWrite20);

/// 20 joint angles [rad] to goal-position registers and 20 registers back.
template <typename Scalar>
void BM_Units20(benchmark::State& state) {
  Scalar angles[kServos];
  for (std::size_t i = 0; i < kServos; ++i) angles[i] = Scalar(0.05) * static_cast<Scalar>(i) - Scalar(0.5);
  std::int32_t ticks[kServos];
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    benchmark::DoNotOptimize(angles);
    for (std::size_t i = 0; i < kServos; ++i) ticks[i] = Units<Scalar>::rad_to_ticks(angles[i]);
    for (std::size_t i = 0; i < kServos; ++i) angles[i] = Units<Scalar>::ticks_to_rad(ticks[i]);
    benchmark::ClobberMemory();
  }
  meter.report(state);
}
BENCHMARK_TEMPLATE(BM_Units20, float);
BENCHMARK_TEMPLATE(BM_Units20, double);

/// One control cycle on the simulator: sync write of 20 goal positions, then a sync read
/// (range(1) == 0) or fast sync read (1) of 20 present positions. Args: baud, mode.
void BM_SimCycle20(benchmark::State& state) {
  const auto baud = static_cast<std::uint32_t>(state.range(0));
  const bool fast = state.range(1) != 0;
  // Both ends real-time (best effort): the figure is the bus loop's, not the machine's load.
  capstep_dxl_test::SimProcess sim(
      CAPSTEP_DXL_SIM, {"--servos", "20", "--baud", std::to_string(baud), "--return-delay", "0", "--rt"});
  static const bool realtime = try_realtime("capstep_dxl_bench");
  state.counters["realtime"] = realtime ? 1 : 0;
  static SerialPort port;
  if (sim.path().empty() || port.open(sim.path().c_str(), baud) != Status::ok) {
    state.SkipWithError("simulator did not start");
    return;
  }
  BusConfig config;
  config.baud = baud;
  config.return_delay_us = 0;
  config.turnaround_us = 10000;
  config.retry.max_retries = 0;
  static Bus<SerialPort> bus_storage(port, config);  // ~15 kB: not on the benchmark's stack
  Bus<SerialPort>* bus = &bus_storage;
  bus->set_config(config);
  const Ids ids;
  auto ring = goal_ring();
  std::uint8_t data[4 * kServos];
  ServoReply replies[kServos];
  std::int64_t failed = 0;
  capstep_bench::AllocationMeter meter;
  for (auto _ : state) {
    (void)bus->sync_write(116, 4, ids.ids, kServos, ring().data());
    const GroupResult g = fast ? bus->fast_sync_read(132, 4, ids.ids, kServos, data, replies)
                               : bus->sync_read(132, 4, ids.ids, kServos, data, replies);
    failed += static_cast<std::int64_t>(kServos - g.ok_count);
  }
  meter.report(state);
  port.close();
  const double bytes = fast ? (14 + 5 * kServos) + (14 + kServos) + 8 + kServos * 8.0
                            : (14 + 5 * kServos) + (14 + kServos) + kServos * 15.0;
  state.counters["cycle_hz"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["wire_limit_hz"] = static_cast<double>(baud) / (10.0 * bytes);
  state.counters["failed_reads"] = static_cast<double>(failed);
}
BENCHMARK(BM_SimCycle20)
    ->ArgNames({"baud", "fast"})
    ->Args({1000000, 0})
    ->Args({1000000, 1})
    ->Args({4000000, 0})
    ->Args({4000000, 1})
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace
