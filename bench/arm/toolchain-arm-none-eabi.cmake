# CMake toolchain for bare-metal Cortex-M with the Debian arm-none-eabi GCC + newlib.
#   CAPSTEP_ARM_CPU = cortex-m7 (default: -mfpu=fpv5-d16, QEMU mps2-an500)
#                   | cortex-m4 (Cortex-M4F: -mfpu=fpv4-sp-d16, QEMU mps2-an386)
# Everything is built -fno-exceptions -fno-rtti with the hard-float ABI; capstep's Scalar on
# these targets is float (the M4F has no double-precision FPU at all).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
# No OS to run a test executable on: let try_compile build static libraries only.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CAPSTEP_ARM_CPU "cortex-m7" CACHE STRING "Cortex-M core: cortex-m7 or cortex-m4")
set_property(CACHE CAPSTEP_ARM_CPU PROPERTY STRINGS cortex-m7 cortex-m4)
if(CAPSTEP_ARM_CPU STREQUAL "cortex-m7")
  set(capstep_arm_fpu fpv5-d16)
elseif(CAPSTEP_ARM_CPU STREQUAL "cortex-m4")
  set(capstep_arm_fpu fpv4-sp-d16)
else()
  message(FATAL_ERROR "CAPSTEP_ARM_CPU must be cortex-m7 or cortex-m4, not '${CAPSTEP_ARM_CPU}'")
endif()
set(capstep_arm_flags
    "-mcpu=${CAPSTEP_ARM_CPU} -mthumb -mfpu=${capstep_arm_fpu} -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${capstep_arm_flags} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${capstep_arm_flags} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${capstep_arm_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${capstep_arm_flags} -Wl,--gc-sections")

# Headers (Eigen) come from the build machine; libraries and programs never do.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
