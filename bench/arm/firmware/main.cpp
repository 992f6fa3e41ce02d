// The capstep firmware benchmark: runs every linked component (see component.hpp) over its
// host-computed cases, checks each result against the host's double-precision expectation, and
// prints the instructions (QEMU) or cycles (DWT, real board) per call.
//
// Timing: a pass over all cases in one window gives the mean (the window's +-1 tick
// quantisation spread over all calls); a second pass times each call alone for min/max (+-1
// tick each). Both subtract the same loop run with an empty call (loop, indexing and the
// indirect call), so what remains is the component's own call: its inputs' unpacking, the
// library code and the stores of its outputs.
#include <cstdint>

#include "board.hpp"
#include "component.hpp"
#include "text.hpp"

extern "C" const capstep_fw::Component __capstep_components_start[];
extern "C" const capstep_fw::Component __capstep_components_end[];

namespace {

using capstep_fw::Line;

constexpr std::uint32_t max_results = 16384;  // floats: cases * outputs of the largest component
float results[max_results];

using Call = void (*)(std::uint32_t, float*) noexcept;
using Prepare = void (*)(std::uint32_t) noexcept;

void prepare_all(Prepare prepare, std::uint32_t cases) noexcept {
  if (prepare == nullptr) return;
  for (std::uint32_t i = 0; i < cases; ++i) prepare(i);
}

__attribute__((noipa)) void empty_call(std::uint32_t, float*) noexcept {}

struct Timing {
  std::uint32_t total;  ///< ticks for all calls in one window
  std::uint32_t min;    ///< fastest single call [ticks]
  std::uint32_t max;    ///< slowest single call [ticks]
  bool wrapped;         ///< the timer wrapped inside a window: the numbers are void
};

// noipa: the same code times the empty call and every component (no cloning per callee).
// A stateful component's states are prepared afresh (untimed) before each pass.
__attribute__((noipa)) Timing time_calls(Call call, Prepare prepare, std::uint32_t cases,
                                         std::uint32_t stride, float* out) noexcept {
  Timing t{0, 0xFFFFFFFFu, 0, false};
  prepare_all(prepare, cases);
  (void)capstep_fw::timer_wrapped();
  const std::uint32_t start = capstep_fw::timer_now();
  for (std::uint32_t i = 0; i < cases; ++i) call(i, out + i * stride);
  t.total = capstep_fw::timer_elapsed(start);
  t.wrapped = capstep_fw::timer_wrapped();
  prepare_all(prepare, cases);
  for (std::uint32_t i = 0; i < cases; ++i) {
    (void)capstep_fw::timer_wrapped();
    const std::uint32_t s = capstep_fw::timer_now();
    call(i, out + i * stride);
    const std::uint32_t d = capstep_fw::timer_elapsed(s);
    t.wrapped = t.wrapped || capstep_fw::timer_wrapped();
    if (d < t.min) t.min = d;
    if (d > t.max) t.max = d;
  }
  return t;
}

/// Instructions (or cycles) = ticks * scale_num / scale_den.
std::uint64_t scale_num = 1;
std::uint64_t scale_den = 1;

std::uint64_t to_units(std::uint64_t ticks, std::uint64_t calls) noexcept {
  const std::uint64_t den = scale_den * calls;
  return (ticks * scale_num + den / 2) / den;
}

std::uint64_t difference(std::uint32_t a, std::uint32_t b) noexcept { return a > b ? a - b : 0; }

struct Check {
  std::uint32_t failed;
  float worst_ratio;
};

Check check(const capstep_fw::Component& c, const float* got) noexcept {
  Check result{0, 0.0f};
  for (std::uint32_t i = 0; i < c.cases; ++i) {
    for (std::uint32_t k = 0; k < c.outputs; ++k) {
      const float g = got[i * c.outputs + k];
      const float e = c.expected[i * c.outputs + k];
      const float ratio = capstep_fw::error_ratio(g, e, c.tolerance[k]);
      if (ratio > result.worst_ratio) result.worst_ratio = ratio;
      if (!(ratio <= 1.0f)) {
        if (++result.failed <= 5) {
          Line()
              .text("  MISMATCH ")
              .text(c.name)
              .text(" case ")
              .number(i)
              .text(" output ")
              .number(k)
              .text(": got ")
              .scientific(g)
              .text(" expected ")
              .scientific(e)
              .print();
        }
      }
    }
  }
  return result;
}

void calibrate(capstep_fw::TimerSource source) noexcept {
  Line line;
  if (source == capstep_fw::TimerSource::dwt_cycles) {
    line.text("timer: DWT CYCCNT (core clock cycles; a real board)").print();
    return;
  }
  // Two runs of a known SUBS/BNE loop; their difference is exactly 2 * (n2 - n1) instructions.
  constexpr std::uint32_t n1 = 1000, n2 = 501000;
  (void)capstep_fw::timer_wrapped();
  std::uint32_t s = capstep_fw::timer_now();
  capstep_fw::run_known_instructions(n1);
  const std::uint32_t t1 = capstep_fw::timer_elapsed(s);
  s = capstep_fw::timer_now();
  capstep_fw::run_known_instructions(n2);
  const std::uint32_t t2 = capstep_fw::timer_elapsed(s);
  scale_num = 2ull * (n2 - n1);
  scale_den = t2 > t1 ? t2 - t1 : 1;
  line.text("timer: SysTick on the core clock (DWT does not count: QEMU). Calibration: ")
      .number(scale_num)
      .text(" instructions = ")
      .number(scale_den)
      .text(" ticks, 1 tick = ")
      .fixed(static_cast<float>(scale_num) / static_cast<float>(scale_den), 3)
      .text(" instructions")
      .print();
  // Under -icount shift=0 a tick is a whole number of instructions (1e9 / core clock), and the
  // calibration spans many ticks (25000 at QEMU's 25 MHz); without -icount it does neither.
  const std::uint64_t per_tick = (scale_num + scale_den / 2) / scale_den;
  const std::uint64_t off =
      per_tick * scale_den > scale_num ? per_tick * scale_den - scale_num : scale_num - per_tick * scale_den;
  if (per_tick == 0 || off * 10000 > scale_num || scale_den < 1000) {
    Line()
        .text(
            "WARNING: not a whole number of instructions per tick: run QEMU with "
            "-icount shift=0, or the figures below are not instruction counts")
        .print();
  }
}

}  // namespace

bool capstep_fw::run_components() noexcept {
  const capstep_fw::TimerSource source = capstep_fw::timer_start();
  const bool cycles = source == capstep_fw::TimerSource::dwt_cycles;
  Line()
      .text("capstep_fw: capstep per-call cost, Scalar=float, ")
      .text(CAPSTEP_FW_CPU)
      .text(cycles ? ", unit: cycles" : ", unit: emulated instructions")
      .print();
  calibrate(source);

  Line()
      .text("component")
      .pad_to(30)
      .text("cases")
      .pad_to(38)
      .text(cycles ? "cycles" : " instr")
      .pad_to(46)
      .text("   min")
      .pad_to(54)
      .text("   max")
      .pad_to(62)
      .text("check   err/tol")
      .print();

  bool all_ok = true;
  std::uint32_t count = 0;
  for (const capstep_fw::Component* c = __capstep_components_start; c < __capstep_components_end;
       ++c, ++count) {
    if (c->cases * c->outputs > max_results || c->cases == 0) {
      Line().text(c->name).text(": too many results for the buffer").print();
      all_ok = false;
      continue;
    }
    // Verification pass (also warms the caches on a real board), then the timed passes, which
    // overwrite the results with the same values.
    prepare_all(c->prepare, c->cases);
    for (std::uint32_t i = 0; i < c->cases; ++i) c->call(i, results + i * c->outputs);
    const Check verdict = check(*c, results);
    const Timing empty = time_calls(empty_call, nullptr, c->cases, c->outputs, results);
    const Timing t = time_calls(c->call, c->prepare, c->cases, c->outputs, results);
    const std::uint64_t mean = to_units(difference(t.total, empty.total), c->cases);
    const std::uint64_t fastest = to_units(difference(t.min, empty.min), 1);
    const std::uint64_t slowest = to_units(difference(t.max, empty.min), 1);
    const bool ok = verdict.failed == 0 && !t.wrapped && !empty.wrapped;
    all_ok = all_ok && ok;
    Line line;
    line.text(c->name)
        .pad_to(30)
        .right(5, c->cases)
        .pad_to(38)
        .right(6, mean)
        .pad_to(46)
        .right(6, fastest)
        .pad_to(54)
        .right(6, slowest)
        .pad_to(62)
        .text(ok ? "ok" : (t.wrapped ? "WRAPPED" : "FAILED"))
        .pad_to(70)
        .fixed(verdict.worst_ratio, 3);
    if (verdict.failed) line.text("  (").number(verdict.failed).text(" outputs out of tolerance)");
    line.print();
  }
  Line()
      .text("capstep_fw: ")
      .number(count)
      .text(" components, ")
      .text(all_ok ? "all results match the host" : "FAILURES")
      .print();
  return all_ok;
}
