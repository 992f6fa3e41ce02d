# Dynamixel reference driver: header-only codec (include/dxl), POSIX serial transport, group
# operations, the bus simulator and the capstep_dxl tool. See README.md, section "Dynamixel".
add_library(capstep_dxl_codec INTERFACE)
target_include_directories(capstep_dxl_codec INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(capstep_dxl_codec INTERFACE capstep::capstep)

add_library(capstep_dxl_transport STATIC src/serial_port.cpp)
target_link_libraries(capstep_dxl_transport PUBLIC capstep_dxl_codec PRIVATE capstep_warnings)

add_executable(capstep_dxl tools/capstep_dxl.cpp)
target_link_libraries(capstep_dxl PRIVATE capstep_dxl_transport capstep_warnings)
add_executable(capstep_dxl_bus_sim tools/bus_sim.cpp)
target_link_libraries(capstep_dxl_bus_sim PRIVATE capstep_dxl_codec capstep_warnings util)
# capstep's walker on servos (the walker compiled once, CMakeLists.txt).
add_executable(capstep_dxl_walk tools/walk.cpp)
target_link_libraries(capstep_dxl_walk PRIVATE capstep_dxl_transport capstep::capstep capstep_walker_instances
                      capstep_warnings)

# Every driver header compiles alone with -fno-exceptions -fno-rtti (like capstep's own).
file(GLOB CAPSTEP_DXL_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/dxl/*.hpp)
set(dxl_header_check_sources)
foreach(header IN LISTS CAPSTEP_DXL_HEADERS)
  get_filename_component(name ${header} NAME_WE)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_check/dxl_${name}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include <dxl/${name}.hpp>\n#include <dxl/${name}.hpp>\n")
  list(APPEND dxl_header_check_sources ${src})
endforeach()
add_library(capstep_dxl_header_check OBJECT ${dxl_header_check_sources})
target_link_libraries(capstep_dxl_header_check PRIVATE capstep_dxl_codec capstep_warnings)
target_compile_options(capstep_dxl_header_check PRIVATE -fno-exceptions -fno-rtti)

if(CAPSTEP_BUILD_TESTS)
  capstep_add_test(test_dynamixel_codec tests/test_codec.cpp tests/test_parser.cpp
                   tests/fuzz_parser.cpp tests/test_fuzz_target.cpp tests/test_servo_rules.cpp)
  # GCC 12 at -O3 reports false positives inside std::vector's insert and operator[] after it has
  # inlined the tests' packet builders (-Warray-bounds and -Wstringop-overread: oracle.hpp's packet_reference;
  # -Wstringop-overflow: test_parser.cpp's bad[bad.size() - 1] on a non-empty copy). Silenced
  # for these two units only, and for GCC only.
  set_source_files_properties(tests/test_codec.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds;-Wno-stringop-overread>")
  set_source_files_properties(tests/test_parser.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-stringop-overflow>")
  target_link_libraries(test_dynamixel_codec PRIVATE capstep_dxl_codec)
  target_compile_definitions(test_dynamixel_codec PRIVATE
    CAPSTEP_DXL_VECTORS="${CMAKE_CURRENT_SOURCE_DIR}/tests/vectors.txt"
    CAPSTEP_DXL_TOOL="$<TARGET_FILE:capstep_dxl>")
  add_dependencies(test_dynamixel_codec capstep_dxl)

  capstep_add_test(test_dynamixel_bus tests/test_bus.cpp tests/test_bus_fake.cpp)
  target_link_libraries(test_dynamixel_bus PRIVATE capstep_dxl_transport)
  target_include_directories(test_dynamixel_bus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(test_dynamixel_bus PRIVATE
    CAPSTEP_DXL_SIM="$<TARGET_FILE:capstep_dxl_bus_sim>" CAPSTEP_DXL_TOOL="$<TARGET_FILE:capstep_dxl>"
    CAPSTEP_DXL_WALK="$<TARGET_FILE:capstep_dxl_walk>"
    CAPSTEP_DXL_MAPS="${CMAKE_CURRENT_SOURCE_DIR}/joint_maps")
  add_dependencies(test_dynamixel_bus capstep_dxl_bus_sim capstep_dxl capstep_dxl_walk)
endif()

if(CAPSTEP_BUILD_BENCHMARKS)
  add_executable(capstep_dxl_bench bench/bench_dynamixel.cpp)
  target_link_libraries(capstep_dxl_bench PRIVATE capstep_dxl_transport capstep_alloc_counter
                        benchmark::benchmark_main capstep_warnings)
  target_include_directories(capstep_dxl_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench
                             ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_CURRENT_SOURCE_DIR}/tools)
  target_compile_definitions(capstep_dxl_bench PRIVATE
    CAPSTEP_DXL_SIM="$<TARGET_FILE:capstep_dxl_bus_sim>")
  add_dependencies(capstep_dxl_bench capstep_dxl_bus_sim)
endif()
