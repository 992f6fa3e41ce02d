# capstep's Cortex-M firmware benchmark (configure with the cortex-m7 / cortex-m4f presets, which
# use toolchain-arm-none-eabi.cmake and set CAPSTEP_BUILD_ARM_FIRMWARE). Run: bench/arm/cortex-m7.
#
# A component is a header in cases/ (see cases/case_support.hpp) plus ONE line in the table at
# the end of this file. For each, the build compiles a host generator that writes the cases and
# the expected results (double on the host), then compiles the component for the target; the
# registry section in the linker script collects whatever objects an image links.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Generic" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  message(FATAL_ERROR "bench/arm is the bare-metal firmware: configure with --preset cortex-m7")
endif()

set(CAPSTEP_FW_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(CAPSTEP_FW_LINKER_SCRIPT ${CAPSTEP_FW_DIR}/mps2-an500.ld)
find_program(CAPSTEP_HOST_CXX NAMES c++ g++ REQUIRED DOC "Host C++ compiler for the case generators")
find_program(CAPSTEP_ARM_NM NAMES arm-none-eabi-nm REQUIRED)
get_target_property(capstep_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE capstep_fw_library_headers CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/capstep/*.hpp)
# A case header may include another (full_cycle.hpp uses capture_step.hpp): all are dependencies.
file(GLOB capstep_fw_case_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.hpp
     ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.inl)

# Flags of every firmware object: float math stays float (-Wdouble-promotion is an error),
# errno-free libm calls so sqrtf becomes VSQRT, no asserts (newlib's __assert_func prints).
add_library(capstep_fw_flags INTERFACE)
target_link_libraries(capstep_fw_flags INTERFACE capstep::capstep capstep_warnings)
target_compile_options(capstep_fw_flags INTERFACE -O2 -Wdouble-promotion -fno-math-errno
                       -fno-common)
target_compile_definitions(capstep_fw_flags INTERFACE NDEBUG EIGEN_NO_IO
                           CAPSTEP_FW_CPU="${CAPSTEP_ARM_CPU}")
target_include_directories(capstep_fw_flags INTERFACE ${CAPSTEP_FW_DIR}/cases
                           ${CAPSTEP_FW_DIR}/firmware)

# Startup, board support, output and the harness.
add_library(capstep_fw_runtime OBJECT firmware/startup.cpp firmware/board.cpp
            firmware/text.cpp firmware/main.cpp)
target_link_libraries(capstep_fw_runtime PRIVATE capstep_fw_flags)

# capstep_fw_image(<target> <object libraries...>): an ELF for QEMU's mps2-an500 (mps2-an386 for
# the M4F). No C++ runtime (-nodefaultlibs: no libstdc++/libsupc++, so operator new, __cxa_* and
# std::terminate cannot resolve), newlib-nano libc and libm only for memcpy and the float math,
# and the linker script's ASSERTs fail the link if the C heap or any of those is defined.
# After the link, bench/arm/heap-symbols checks the image's symbol table once more.
function(capstep_fw_image target)
  set(objects $<TARGET_OBJECTS:capstep_fw_runtime>)
  foreach(lib IN LISTS ARGN)
    list(APPEND objects $<TARGET_OBJECTS:${lib}>)
  endforeach()
  add_executable(${target} ${objects})
  set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINKER_LANGUAGE CXX
                        LINK_DEPENDS ${CAPSTEP_FW_LINKER_SCRIPT})
  target_link_options(${target} PRIVATE -T${CAPSTEP_FW_LINKER_SCRIPT} -nostartfiles
                      -nodefaultlibs "LINKER:-Map=${CMAKE_CURRENT_BINARY_DIR}/${target}.map"
                      "LINKER:--no-warn-rwx-segments")
  target_link_libraries(${target} PRIVATE "-Wl,--start-group" m c_nano gcc "-Wl,--end-group")
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CAPSTEP_FW_DIR}/heap-symbols --nm ${CAPSTEP_ARM_NM} --fail $<TARGET_FILE:${target}>
    VERBATIM)
endfunction()

# capstep_fw_component(<name> <header in cases/, no .hpp> <struct in capstep_fw>): one entry.
set(CAPSTEP_FW_COMPONENT_OBJECTS "")
function(capstep_fw_component name header type)
  set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/cases)
  set(gen_src ${gen_dir}/gen_${name}.cpp)
  set(gen_exe ${gen_dir}/gen_${name})
  set(data ${gen_dir}/${name}.inc)
  file(CONFIGURE OUTPUT ${gen_src} CONTENT
       "#include \"${header}.hpp\"\nusing Case = capstep_fw::${type};\n#include \"gen_cases_main.inl\"\n")
  set(includes -I${CAPSTEP_FW_DIR}/cases -I${PROJECT_SOURCE_DIR}/include)
  foreach(dir IN LISTS capstep_eigen_includes)
    list(APPEND includes -isystem ${dir})
  endforeach()
  add_custom_command(OUTPUT ${data}
    COMMAND ${CAPSTEP_HOST_CXX} -std=c++17 -O2 -Wall -Wextra -Wpedantic -Werror -Wdouble-promotion
            ${includes} ${gen_src} -o ${gen_exe}
    COMMAND ${gen_exe} ${data}
    DEPENDS ${gen_src} ${capstep_fw_case_headers} ${capstep_fw_library_headers}
    COMMENT "Host cases and expected results for ${name}" VERBATIM)
  set(fw_src ${gen_dir}/fw_${name}.cpp)
  file(CONFIGURE OUTPUT ${fw_src} CONTENT
       "#include \"${header}.hpp\"\nusing Case = capstep_fw::${type};\n#include \"${data}\"\n#include \"component.inl\"\n")
  add_library(capstep_fw_${name} OBJECT ${fw_src} ${data})
  target_link_libraries(capstep_fw_${name} PRIVATE capstep_fw_flags)
  # An image with this component alone: its code size over the bare harness.
  capstep_fw_image(capstep_fw_only_${name} capstep_fw_${name})
  set(CAPSTEP_FW_COMPONENT_OBJECTS ${CAPSTEP_FW_COMPONENT_OBJECTS} capstep_fw_${name} PARENT_SCOPE)
endfunction()

# ---- The component table: one line per per-cycle component, in the order they print. ----
capstep_fw_component(lipm_propagate lipm_propagate LipmPropagate)
capstep_fw_component(lipm_propagate_planar lipm_propagate_planar LipmPropagatePlanar)
capstep_fw_component(lipm_time_to_position lipm_inverse_time LipmTimeToPosition)
capstep_fw_component(lipm_time_to_velocity lipm_inverse_time LipmTimeToVelocity)
capstep_fw_component(curves curves Curves)
capstep_fw_component(leg_ik leg_ik LegIk)
capstep_fw_component(ik_iteration ik_numeric IkIteration)
capstep_fw_component(ik_solve ik_numeric IkSolve)
capstep_fw_component(capture_balance capture_step CaptureBalance)
capstep_fw_component(capture_controller_update capture_step CaptureController)
capstep_fw_component(walker_com_estimate walker_stages WalkerComEstimate)
capstep_fw_component(walker_feedforward walker_stages WalkerFeedforward)
capstep_fw_component(walker_motion walker_stages WalkerMotion)
capstep_fw_component(composed_cycle full_cycle FullCycle)
capstep_fw_component(walker_cycle walker_cycle WalkerCycle)
# ---- end of the component table ----

# The benchmark image (every component) and the bare harness (code-size baseline).
capstep_fw_image(capstep_fw ${CAPSTEP_FW_COMPONENT_OBJECTS})
capstep_fw_image(capstep_fw_harness)

# Canaries, built only by bench/arm/cortex-m7 to prove the no-heap link fails: each links the
# harness with one object that uses the heap / C++ runtime.
foreach(canary malloc new terminate)
  add_library(capstep_fw_canary_${canary}_obj OBJECT EXCLUDE_FROM_ALL canary/${canary}.cpp)
  target_link_libraries(capstep_fw_canary_${canary}_obj PRIVATE capstep_fw_flags)
  capstep_fw_image(capstep_fw_canary_${canary} capstep_fw_canary_${canary}_obj)
  set_target_properties(capstep_fw_canary_${canary} PROPERTIES EXCLUDE_FROM_ALL ON)
endforeach()
