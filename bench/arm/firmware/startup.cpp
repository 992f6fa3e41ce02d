// Startup for the capstep firmware on Cortex-M7/M4F (QEMU mps2-an500 / mps2-an386): vector
// table, .data copy, .bss clear, FPU enable, static constructors, the benchmark,
// semihosting exit.
// No C library start files (-nostartfiles) and no heap.
#include <cstdint>

#include "board.hpp"
#include "component.hpp"

extern "C" {
extern std::uint32_t __stack_top;
extern std::uint32_t __data_start, __data_end, __data_load;
extern std::uint32_t __bss_start, __bss_end;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
[[noreturn]] void capstep_fw_reset() noexcept;
}

namespace {

[[noreturn]] void fault() noexcept {
  capstep_fw::write("capstep_fw: FAULT (HardFault/MemManage/BusFault/UsageFault/NMI)\n");
  capstep_fw::exit(false);
}

using Handler = void (*)();

struct VectorTable {
  const void* initial_stack;
  Handler handlers[15];
};

}  // namespace

// ARMv7-M exceptions 1..15: reset, NMI, HardFault, MemManage, BusFault, UsageFault, 4 reserved,
// SVCall, DebugMonitor, reserved, PendSV, SysTick (never enabled: the timer is polled).
extern const VectorTable capstep_fw_vectors;
__attribute__((section(".vectors"), used))
const VectorTable capstep_fw_vectors = {&__stack_top,
                                        {capstep_fw_reset, fault, fault, fault, fault, fault, nullptr,
                                         nullptr, nullptr, nullptr, fault, fault, nullptr, fault, fault}};

extern "C" void capstep_fw_reset() noexcept {
  // Full access to CP10/CP11 (the FPU) before any floating-point instruction runs.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= 0xFu << 20;
  __asm__ volatile("dsb\n isb" ::: "memory");
  const std::uint32_t* from = &__data_load;
  for (std::uint32_t* to = &__data_start; to < &__data_end;) *to++ = *from++;
  for (std::uint32_t* to = &__bss_start; to < &__bss_end;) *to++ = 0;
  for (void (**ctor)() = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();
  capstep_fw::exit(capstep_fw::run_components());
}
