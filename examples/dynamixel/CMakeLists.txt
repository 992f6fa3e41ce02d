# Dynamixel reference driver: header-only codec (include/dxl), POSIX serial transport, group
# operations, the bus simulator and the capstep_dxl tool. See README.md, section "Dynamixel".
add_library(capstep_dxl_codec INTERFACE)
target_include_directories(capstep_dxl_codec INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(capstep_dxl_codec INTERFACE capstep::capstep)

add_library(capstep_dxl_transport STATIC src/serial_port.cpp)
target_link_libraries(capstep_dxl_transport PUBLIC capstep_dxl_codec PRIVATE capstep_warnings)

# The tools and the tests that run them need CLI11 (examples/CMakeLists.txt says when it is missing).
if(CAPSTEP_TOOL_DEPS)
  set(CAPSTEP_DXL_TOOLS ON)
  add_executable(capstep_dxl tools/capstep_dxl.cpp)
  target_link_libraries(capstep_dxl PRIVATE capstep_dxl_transport capstep_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)
  add_executable(capstep_dxl_bus_sim tools/bus_sim.cpp)
  target_link_libraries(capstep_dxl_bus_sim PRIVATE capstep_dxl_codec capstep_warnings util CLI11::CLI11)
  # capstep's walker on servos (the walker compiled once, CMakeLists.txt).
  add_executable(capstep_dxl_walk tools/walk.cpp)
  target_link_libraries(capstep_dxl_walk PRIVATE capstep_dxl_transport capstep::capstep capstep_walker_instances
                        capstep_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)
else()
  set(CAPSTEP_DXL_TOOLS OFF)
endif()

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

if(CAPSTEP_BUILD_TESTS AND CAPSTEP_DXL_TOOLS)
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
  target_link_libraries(test_dynamixel_codec PRIVATE capstep_dxl_codec CLI11::CLI11)
  target_compile_definitions(test_dynamixel_codec PRIVATE
    CAPSTEP_DXL_VECTORS="${CMAKE_CURRENT_SOURCE_DIR}/tests/vectors.txt"
    CAPSTEP_DXL_TOOL="$<TARGET_FILE:capstep_dxl>")
  add_dependencies(test_dynamixel_codec capstep_dxl)

  capstep_add_test(test_dynamixel_bus tests/test_bus.cpp tests/test_bus_fake.cpp)
  target_link_libraries(test_dynamixel_bus PRIVATE capstep_dxl_transport nlohmann_json::nlohmann_json)
  target_include_directories(test_dynamixel_bus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(test_dynamixel_bus PRIVATE
    CAPSTEP_DXL_SIM="$<TARGET_FILE:capstep_dxl_bus_sim>" CAPSTEP_DXL_TOOL="$<TARGET_FILE:capstep_dxl>"
    CAPSTEP_DXL_WALK="$<TARGET_FILE:capstep_dxl_walk>"
    CAPSTEP_DXL_MAPS="${CMAKE_CURRENT_SOURCE_DIR}/joint_maps")
  add_dependencies(test_dynamixel_bus capstep_dxl_bus_sim capstep_dxl capstep_dxl_walk)

  # The tools' command lines (tests/tools/cli_case.sh): --help, NaN, negative and out-of-range
  # values, unknown options.
  set(dxl $<TARGET_FILE:capstep_dxl>)
  set(bus_sim $<TARGET_FILE:capstep_dxl_bus_sim>)
  set(walk $<TARGET_FILE:capstep_dxl_walk>)
  capstep_json_test(example_dxl_decode_json "\"${dxl}\" decode FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"
                    /protocol:integer /id:integer /instruction:integer /instruction_name:string /error:integer
                    /alert:boolean /error_name:string /params:string /crc_ok:boolean)
  capstep_json_test(example_dxl_decode_instruction_json "\"${dxl}\" decode FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"
                    /protocol:integer /id:integer /instruction:integer /instruction_name:string /error:null
                    /params:string /crc_ok:boolean)
  capstep_json_test(example_dxl_decode_invalid_json "\"${dxl}\" decode FF FF FD 00 01 07 00 02 84 00 04 00 1D 16"
                    /status:string /reason:string "/crc_ok:boolean|null" /bytes:integer)
  capstep_cli_test(example_dxl_help 0 stdout "^usage: capstep_dxl" ${dxl} --help)
  capstep_cli_test(example_dxl_encode_help 0 stdout "sync-write ADDR LEN" ${dxl} encode --help)
  capstep_cli_test(example_dxl_no_subcommand 2 stderr "^capstep_dxl: A subcommand is required" ${dxl})
  capstep_cli_test(example_dxl_unknown_option 2 stderr "^capstep_dxl: The following argument was not expected: --bogus"
                   ${dxl} decode FF --bogus)
  capstep_cli_test(example_dxl_bench_servos 2 stderr "^capstep_dxl: --servos: Value 0 not in range 1 to 64"
                   ${dxl} bench --port /dev/null --servos 0)
  capstep_cli_test(example_dxl_encode_id 2 stderr "^capstep_dxl: ID: Value 256 not in range 0 to 255"
                   ${dxl} encode ping 256)
  capstep_cli_test(example_dxl_bus_sim_help 0 stdout "^usage: capstep_dxl_bus_sim" ${bus_sim} --help)
  capstep_cli_test(example_dxl_bus_sim_nan 2 stderr "^capstep_dxl_bus_sim: --tau: 'nan' is not a positive finite number"
                   ${bus_sim} --tau nan)
  capstep_cli_test(example_dxl_bus_sim_count 2 stderr "^capstep_dxl_bus_sim: --servos: Value 0 not in range 1 to 253"
                   ${bus_sim} --servos 0)
  capstep_cli_test(example_dxl_bus_sim_unknown_option 2 stderr
                   "^capstep_dxl_bus_sim: The following argument was not expected: --bogus" ${bus_sim} --bogus)
  capstep_cli_test(example_dxl_walk_help 0 stdout "^usage: capstep_dxl_walk" ${walk} --help)
  capstep_cli_test(example_dxl_walk_nan 2 stderr "^capstep_dxl_walk: --vx: 'nan' is not a finite number"
                   ${walk} --port /dev/null --map x --vx nan)
  capstep_cli_test(example_dxl_walk_negative_duration 2 stderr
                   "^capstep_dxl_walk: --duration: '-1' is outside \\[0, inf\\]"
                   ${walk} --port /dev/null --map x --duration -1)
  capstep_cli_test(example_dxl_walk_unknown_option 2 stderr
                   "^capstep_dxl_walk: The following argument was not expected: --bogus"
                   ${walk} --port /dev/null --map x --bogus)
endif()

if(CAPSTEP_BUILD_BENCHMARKS AND CAPSTEP_DXL_TOOLS)
  add_executable(capstep_dxl_bench bench/bench_dynamixel.cpp)
  target_link_libraries(capstep_dxl_bench PRIVATE capstep_dxl_transport capstep_alloc_counter
                        benchmark::benchmark_main capstep_warnings)
  target_include_directories(capstep_dxl_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench
                             ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_CURRENT_SOURCE_DIR}/tools)
  target_compile_definitions(capstep_dxl_bench PRIVATE
    CAPSTEP_DXL_SIM="$<TARGET_FILE:capstep_dxl_bus_sim>")
  add_dependencies(capstep_dxl_bench capstep_dxl_bus_sim)
endif()
