// Semihosting, timers and exit for Cortex-M (see board.hpp).
#include "board.hpp"

namespace capstep_fw {
namespace {

// ARM semihosting operations (AArch32): number in r0, argument in r1, trap with BKPT 0xAB.
constexpr int sys_write0 = 0x04;
constexpr int sys_exit = 0x18;
constexpr std::uint32_t adp_stopped_application_exit = 0x20026;
constexpr std::uint32_t adp_stopped_runtime_error = 0x20023;

int semihost(int operation, const void* argument) noexcept {
  register int r0 __asm__("r0") = operation;
  register const void* r1 __asm__("r1") = argument;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

// Memory-mapped core registers (ARMv7-M architecture reference manual, B3.2 / C1.8).
inline volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}
constexpr std::uintptr_t syst_csr = 0xE000E010;  // SysTick control and status
constexpr std::uintptr_t syst_rvr = 0xE000E014;  // SysTick reload value
constexpr std::uintptr_t syst_cvr = 0xE000E018;  // SysTick current value (counts down)
constexpr std::uintptr_t demcr = 0xE000EDFC;     // debug exception and monitor control
constexpr std::uintptr_t dwt_ctrl = 0xE0001000;
constexpr std::uintptr_t dwt_cyccnt = 0xE0001004;
constexpr std::uintptr_t dwt_lar = 0xE0001FB0;  // lock access (Cortex-M7 needs the unlock)
constexpr std::uint32_t demcr_trcena = 1u << 24;
constexpr std::uint32_t dwt_ctrl_cyccntena = 1u << 0;
constexpr std::uint32_t dwt_ctrl_nocyccnt = 1u << 25;
constexpr std::uint32_t syst_enable = 1u << 0;
constexpr std::uint32_t syst_clksource_core = 1u << 2;
constexpr std::uint32_t syst_countflag = 1u << 16;
constexpr std::uint32_t systick_mask = 0x00FFFFFFu;

TimerSource source = TimerSource::systick;

bool start_dwt() noexcept {
  reg(demcr) |= demcr_trcena;
  reg(dwt_lar) = 0xC5ACCE55u;
  if ((reg(dwt_ctrl) & dwt_ctrl_nocyccnt) != 0) return false;
  reg(dwt_cyccnt) = 0;
  reg(dwt_ctrl) |= dwt_ctrl_cyccntena;
  run_known_instructions(100);
  // QEMU (7.2) does not model the DWT: its registers read as zero and never count.
  return reg(dwt_cyccnt) != 0;
}

}  // namespace

void write(const char* text) noexcept { semihost(sys_write0, text); }

void exit(bool success) noexcept {
  for (;;) {
    semihost(sys_exit, reinterpret_cast<const void*>(static_cast<std::uintptr_t>(
                           success ? adp_stopped_application_exit : adp_stopped_runtime_error)));
  }
}

TimerSource timer_start() noexcept {
  if (start_dwt()) {
    source = TimerSource::dwt_cycles;
    return source;
  }
  source = TimerSource::systick;
  reg(syst_csr) = 0;
  reg(syst_rvr) = systick_mask;
  reg(syst_cvr) = 0;                                  // any write clears the counter and COUNTFLAG
  reg(syst_csr) = syst_enable | syst_clksource_core;  // no TICKINT: polled, never interrupts
  return source;
}

std::uint32_t timer_now() noexcept {
  if (source == TimerSource::dwt_cycles) return reg(dwt_cyccnt);
  return systick_mask - (reg(syst_cvr) & systick_mask);  // counts down: flip to count up
}

std::uint32_t timer_mask() noexcept { return source == TimerSource::dwt_cycles ? 0xFFFFFFFFu : systick_mask; }

bool timer_wrapped() noexcept {
  if (source == TimerSource::dwt_cycles) return false;
  return (reg(syst_csr) & syst_countflag) != 0;
}

// Naked, so the loop is exactly these instructions whatever the optimiser does around the call.
__attribute__((naked)) void run_known_instructions(std::uint32_t /*iterations*/) noexcept {
  __asm__ volatile(
      "1: subs r0, r0, #1\n"
      "   bne 1b\n"
      "   bx lr\n");
}

}  // namespace capstep_fw
