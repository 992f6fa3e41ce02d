// Board support for the capstep firmware benchmark: semihosting output, the instruction/cycle
// timer (DWT cycle counter on a real Cortex-M7/M4 board, SysTick under QEMU) and exit.
#pragma once

#include <cstdint>

namespace capstep_fw {

/// Writes a NUL-terminated string to the host (ARM semihosting SYS_WRITE0). Under QEMU this is
/// `-semihosting-config enable=on`; on a board, a debugger with semihosting enabled (OpenOCD:
/// `arm semihosting enable`) prints it; without one, replace this function with a UART write.
void write(const char* text) noexcept;

/// Ends the program (semihosting SYS_EXIT): QEMU exits with status 0 when `success`, else 1.
[[noreturn]] void exit(bool success) noexcept;

/// The time base the benchmark reads.
enum class TimerSource : std::uint8_t {
  dwt_cycles,  ///< DWT CYCCNT: core clock cycles (real hardware)
  systick,     ///< SysTick on the core clock, 24 bits (QEMU: DWT is not modelled)
};

/// Starts the timer: the DWT cycle counter if it counts (a real board), else SysTick clocked
/// from the core clock with the maximum reload and no interrupt.
TimerSource timer_start() noexcept;

/// The current timer value, counting up, wrapping at timer_mask().
std::uint32_t timer_now() noexcept;

/// 0xFFFFFFFF for DWT, 0x00FFFFFF for SysTick.
std::uint32_t timer_mask() noexcept;

/// True if SysTick wrapped since the last call (COUNTFLAG; reading clears it). Always false for
/// DWT, whose 32 bits hold 19 s at 216 MHz, far longer than any window measured here.
bool timer_wrapped() noexcept;

/// Ticks from `start` to now, modulo the counter width.
inline std::uint32_t timer_elapsed(std::uint32_t start) noexcept {
  return (timer_now() - start) & timer_mask();
}

/// Runs a SUBS/BNE loop: 2 * iterations instructions plus a constant call overhead
/// (iterations >= 1). Two runs with different counts calibrate the timer in instructions: under
/// `qemu -icount shift=0` one instruction is one nanosecond of virtual time.
void run_known_instructions(std::uint32_t iterations) noexcept;

}  // namespace capstep_fw
