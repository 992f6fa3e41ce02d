/* Linker script for QEMU's mps2-an500 (Cortex-M7; the Cortex-M4 mps2-an386 has the same map):
 * ZBT SSRAM1 at 0x00000000 (4 MiB, "flash": vectors, code, constants, case data) and
 * ZBT SSRAM2/3 at 0x20000000 (4 MiB, RAM: data, bss, stack). No heap section at all. */
ENTRY(capstep_fw_reset)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 32K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH

  .text : {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Component registry: one capstep_fw::Component per linked component object. */
  .capstep_components : ALIGN(4) {
    __capstep_components_start = .;
    KEEP(*(.capstep_components))
    __capstep_components_end = .;
  } > FLASH

  /* Host-computed inputs and expected outputs: test data, kept apart from the code size. */
  .capstep_cases : ALIGN(8) { *(.capstep_cases .capstep_cases.*) } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array : ALIGN(4) {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : ALIGN(8) {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8) {
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8) {
    . = . + STACK_SIZE;
    __stack_top = .;
  } > RAM

  /DISCARD/ : { *(.fini_array*) *(.note.*) }
}

/* No heap: the link fails if anything pulled in an allocator, exception support or
 * std::terminate (bench/arm/heap-symbols checks the final image's symbol table as well). */
ASSERT(!DEFINED(malloc) && !DEFINED(_malloc_r) && !DEFINED(calloc) && !DEFINED(_calloc_r) &&
       !DEFINED(realloc) && !DEFINED(_realloc_r) && !DEFINED(free) && !DEFINED(_free_r) &&
       !DEFINED(_sbrk) && !DEFINED(_sbrk_r),
       "capstep firmware: the C heap (malloc/calloc/realloc/free/sbrk) was linked")
ASSERT(!DEFINED(_Znwj) && !DEFINED(_Znaj) && !DEFINED(_ZnwjRKSt9nothrow_t) &&
       !DEFINED(_ZnajRKSt9nothrow_t) && !DEFINED(_ZdlPv) && !DEFINED(_ZdaPv) &&
       !DEFINED(_ZdlPvj) && !DEFINED(_ZdaPvj),
       "capstep firmware: operator new/delete was linked")
ASSERT(!DEFINED(__cxa_allocate_exception) && !DEFINED(__cxa_throw) &&
       !DEFINED(__cxa_begin_catch) && !DEFINED(__cxa_end_catch) && !DEFINED(__cxa_rethrow) &&
       !DEFINED(__cxa_atexit) && !DEFINED(__cxa_guard_acquire) && !DEFINED(__cxa_pure_virtual) &&
       !DEFINED(__gxx_personality_v0) && !DEFINED(_Unwind_Resume),
       "capstep firmware: C++ exception/runtime support (__cxa_*) was linked")
ASSERT(!DEFINED(_ZSt9terminatev) && !DEFINED(abort),
       "capstep firmware: std::terminate/abort was linked")
