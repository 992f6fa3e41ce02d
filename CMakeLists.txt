cmake_minimum_required(VERSION 3.16)
project(capstep VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++17 capture-step gait mathematics for biped robots")

# Tests, benchmarks and examples are on by default only when capstep is the top-level project,
# so `add_subdirectory(capstep)` or a vendored copy builds nothing but the interface target.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(CAPSTEP_IS_TOP_LEVEL ON)
else()
  set(CAPSTEP_IS_TOP_LEVEL OFF)
endif()
option(CAPSTEP_BUILD_TESTS "Build capstep's tests" ${CAPSTEP_IS_TOP_LEVEL})
option(CAPSTEP_BUILD_BENCHMARKS "Build capstep's benchmarks" ${CAPSTEP_IS_TOP_LEVEL})
option(CAPSTEP_BUILD_EXAMPLES "Build capstep's examples" ${CAPSTEP_IS_TOP_LEVEL})
option(CAPSTEP_INSTALL "Generate capstep's install rules" ${CAPSTEP_IS_TOP_LEVEL})

include(GNUInstallDirs)
if(CAPSTEP_IS_TOP_LEVEL)
  set(CMAKE_CXX_EXTENSIONS OFF)
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(capstep INTERFACE)
add_library(capstep::capstep ALIAS capstep)
target_compile_features(capstep INTERFACE cxx_std_17)
target_include_directories(capstep INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(capstep INTERFACE Eigen3::Eigen)

# Flags for capstep's own code (tests, benchmarks, examples). Warnings become errors only where
# asked (the dev/asan presets and CI): a newer compiler's false positive must not stop a user's
# build of the project.
option(CAPSTEP_WARNINGS_AS_ERRORS "Treat warnings in capstep's own tests, benchmarks and examples as errors" OFF)
add_library(capstep_warnings INTERFACE)
target_compile_options(capstep_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${CAPSTEP_WARNINGS_AS_ERRORS}>:-Werror>)

# The developer presets link capstep's own programs with lld where the compiler can use it: a
# Debug test binary links about 7 times faster than with ld.bfd (docs/build_times.md). Off by
# default: a user's build keeps the toolchain's linker.
option(CAPSTEP_FAST_LINKER "Link capstep's own tests, benchmarks and examples with lld if available" OFF)
if(CAPSTEP_IS_TOP_LEVEL AND CAPSTEP_FAST_LINKER)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fuse-ld=lld)
  check_cxx_source_compiles("int main() { return 0; }" CAPSTEP_HAVE_LLD)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(CAPSTEP_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  else()
    message(STATUS "capstep: CAPSTEP_FAST_LINKER is on but the compiler cannot link with lld; using its default linker")
  endif()
endif()

if(CAPSTEP_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS capstep EXPORT capstepTargets)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT capstepTargets NAMESPACE capstep::
          DESTINATION ${CMAKE_INSTALL_DATADIR}/capstep/cmake)
  # The package config is written here rather than from a template file so the source tree
  # keeps the top level the design card fixes.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/capstepConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
include("${CMAKE_CURRENT_LIST_DIR}/capstepTargets.cmake")
check_required_components(capstep)
]=])
  configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/capstepConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/capstepConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/capstep/cmake)
  # Header-only: the version file must not tie the package to one pointer size.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/capstepConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/capstepConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/capstepConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/capstep/cmake)
endif()

# Optional dependencies: only Eigen is needed for the headers, Eigen + Catch2 for the core tests.
# What is missing is skipped with a message (CI installs everything).
if(CAPSTEP_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 QUIET)
  if(NOT benchmark_FOUND)
    message(STATUS "capstep: Google Benchmark not found (Debian: libbenchmark-dev): benchmarks skipped")
    set(CAPSTEP_BUILD_BENCHMARKS OFF)
  endif()
endif()
if(CAPSTEP_BUILD_TESTS)
  find_package(Catch2 2.13 QUIET)
  if(NOT Catch2_FOUND)
    message(STATUS "capstep: Catch2 2.13 not found (Debian: catch2): tests skipped")
    set(CAPSTEP_BUILD_TESTS OFF)
  endif()
endif()
if(CAPSTEP_BUILD_TESTS OR CAPSTEP_BUILD_BENCHMARKS)
  # orocos KDL: the peer of the kinematics cross-check test and benchmarks.
  find_package(orocos_kdl QUIET)
  if(NOT orocos_kdl_FOUND)
    message(STATUS "capstep: orocos KDL not found (Debian: liborocos-kdl-dev): KDL comparisons skipped")
  endif()
endif()

if(CAPSTEP_BUILD_TESTS OR CAPSTEP_BUILD_BENCHMARKS)
  # Counting operator new / malloc, shared by the tests and the benchmarks' `allocs` counter.
  add_subdirectory(tests/support)
endif()
if(CAPSTEP_BUILD_TESTS OR CAPSTEP_BUILD_BENCHMARKS OR CAPSTEP_BUILD_EXAMPLES)
  # The walker and its stages compiled once, for float and double, in units that build in
  # parallel; every test, benchmark and example unit linking this declares them extern
  # (CAPSTEP_EXTERN_TEMPLATES, gait/walker.hpp) instead of compiling them again. The consumers
  # count Eigen's allocations (EIGEN_RUNTIME_NO_MALLOC): the instances are compiled the same way.
  set(instance_sources)
  foreach(scalar IN ITEMS float double)
    foreach(part IN ITEMS LEG_SOLVER DETAIL_WALKER DERIVE_PARAMS)
      string(TOLOWER "${part}_${scalar}" id)
      set(src ${CMAKE_CURRENT_BINARY_DIR}/walker_instances/${id}.cpp)
      file(CONFIGURE OUTPUT ${src} CONTENT "#include <capstep/gait/derive_params.hpp>
#include <capstep/gait/walker.hpp>
CAPSTEP_${part}_INSTANCES(, ${scalar})
")
      list(APPEND instance_sources ${src})
    endforeach()
  endforeach()
  add_library(capstep_walker_instances STATIC ${instance_sources})
  target_link_libraries(capstep_walker_instances PUBLIC capstep::capstep PRIVATE capstep_warnings)
  target_compile_definitions(capstep_walker_instances PUBLIC CAPSTEP_EXTERN_TEMPLATES EIGEN_RUNTIME_NO_MALLOC)
endif()
# The two-pendulum plant and closed-loop walk of the capture-step controller
# (examples/pendulum_sim/capstep/sim): a test and example harness with its own pass rules, used by
# the capture-step tests, the benchmarks and examples/02_lipm_walk. Not part of the installed
# library.
add_library(capstep_pendulum_sim INTERFACE)
target_include_directories(capstep_pendulum_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/examples/pendulum_sim)
target_link_libraries(capstep_pendulum_sim INTERFACE capstep::capstep)
if(CAPSTEP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAPSTEP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CAPSTEP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# Cortex-M firmware benchmark (bench/arm): only with the arm-none-eabi toolchain, presets
# cortex-m7 / cortex-m4f, which turn the host-only parts above off.
option(CAPSTEP_BUILD_ARM_FIRMWARE "Build the bare-metal Cortex-M benchmark firmware" OFF)
if(CAPSTEP_BUILD_ARM_FIRMWARE)
  add_subdirectory(bench/arm)
endif()
