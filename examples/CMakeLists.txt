# Numbered examples: each is a small program composed from capstep's components.
function(capstep_add_example name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE capstep::capstep capstep_warnings)
endfunction()

capstep_add_example(capstep_01_lipm_basics 01_lipm_basics/main.cpp)
capstep_add_example(capstep_03_leg_ik 03_leg_ik/main.cpp)
if(CAPSTEP_BUILD_TESTS)
  # The kinematics example checks itself (exit code): the README snippet cannot rot unnoticed.
  add_test(NAME example_03_leg_ik COMMAND capstep_03_leg_ik)
endif()
# The tools' command lines (cli_style.hpp) are CLI11's (Debian libcli11-dev, header-only); a
# dependency of the examples only, never of include/.
find_package(CLI11 CONFIG QUIET)
# Their JSON output and scenario files: nlohmann/json (Debian nlohmann-json3-dev, header-only).
find_package(nlohmann_json 3 CONFIG QUIET)
if(NOT TARGET nlohmann_json::nlohmann_json)
  message(STATUS "capstep: nlohmann/json not found (nlohmann-json3-dev), the example tools capstep_lipm_walk, "
                 "capstep_sim, capstep_dxl, capstep_dxl_bus_sim, capstep_dxl_walk and their tests are skipped")
endif()
# The one condition for building the tools.
if(TARGET CLI11::CLI11 AND TARGET nlohmann_json::nlohmann_json)
  set(CAPSTEP_TOOL_DEPS ON)
else()
  set(CAPSTEP_TOOL_DEPS OFF)
endif()
if(NOT TARGET CLI11::CLI11)
  message(STATUS "capstep: CLI11 not found (libcli11-dev), the example tools capstep_lipm_walk, capstep_sim, "
                 "capstep_dxl, capstep_dxl_bus_sim, capstep_dxl_walk and their tests are skipped")
endif()
# A command-line case of a tool (tests/tools/cli_case.sh): the exit code and a regex on stdout or
# stderr, label `cli`.
function(capstep_cli_test name exit_code stream regex)
  add_test(NAME ${name} COMMAND sh ${PROJECT_SOURCE_DIR}/tests/tools/cli_case.sh ${exit_code} ${stream}
                                ${regex} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS cli)
endfunction()
# A tool's JSON output parsed back (tests/tools/json_keys.cpp): `producer` is a shell command line,
# the rest POINTER:TYPE specifications, label `json`.
function(capstep_json_test name producer)
  set(specs "")
  foreach(spec IN LISTS ARGN)
    string(APPEND specs " '${spec}'")
  endforeach()
  add_test(NAME ${name} COMMAND sh -c "${producer} | \"$<TARGET_FILE:capstep_json_keys>\"${specs}")
  set_tests_properties(${name} PROPERTIES LABELS json)
endfunction()
if(CAPSTEP_TOOL_DEPS AND CAPSTEP_BUILD_TESTS)
  add_executable(capstep_json_keys ${PROJECT_SOURCE_DIR}/tests/tools/json_keys.cpp)
  target_link_libraries(capstep_json_keys PRIVATE nlohmann_json::nlohmann_json capstep_warnings)
endif()
if(CAPSTEP_TOOL_DEPS)
capstep_add_example(capstep_lipm_walk 02_lipm_walk/main.cpp)
target_link_libraries(capstep_lipm_walk PRIVATE capstep_pendulum_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
if(CAPSTEP_BUILD_TESTS AND TARGET capstep_lipm_walk)
  # The example's command line and JSON (README "capstep_lipm_walk").
  add_test(NAME example_lipm_walk_push_recovered
           COMMAND capstep_lipm_walk --vx 0.2 --vy -0.03 --push 3:0.3:0.1)
  set_tests_properties(example_lipm_walk_push_recovered PROPERTIES
    PASS_REGULAR_EXPRESSION "^\\{\"fell\":false,\"mean_vx\":0\\.(2|1999)[0-9]*,\"mean_vy\":-0\\.0(3|2999)[0-9]*,\"steps\":[0-9]+,\"recovered\":true,\"steps_to_recover\":[1-6]\\}")
  add_test(NAME example_lipm_walk_balance_off_falls
           COMMAND capstep_lipm_walk --push 3:0.3:0.1 --balance off)
  set_tests_properties(example_lipm_walk_balance_off_falls PROPERTIES
    PASS_REGULAR_EXPRESSION "^\\{\"fell\":true,.*\"recovered\":false,\"steps_to_recover\":null\\}")
  set(lipm "$<TARGET_FILE:capstep_lipm_walk>")
  capstep_json_test(example_lipm_walk_json "\"${lipm}\" --vx 0.2 --push 3:0.3:0.1" /fell:boolean
                    /mean_vx:number /mean_vy:number /steps:integer /recovered:boolean
                    "/steps_to_recover:integer|null")
  capstep_json_test(example_lipm_walk_sweep_json "\"${lipm}\" --sweep --rate 50" /sweep:array
                    /sweep/0/direction_deg:integer /sweep/0/max_push_on:number /sweep/7/max_push_off:number)
  capstep_cli_test(example_lipm_walk_bad_arguments 2 stderr "^capstep_lipm_walk: --rate: 'x' is not a number"
                   $<TARGET_FILE:capstep_lipm_walk> --rate x)
  capstep_cli_test(example_lipm_walk_help 0 stdout "^usage: capstep_lipm_walk"
                   $<TARGET_FILE:capstep_lipm_walk> --help)
  capstep_cli_test(example_lipm_walk_nan 2 stderr "^capstep_lipm_walk: --vx: 'nan' is not a finite number"
                   $<TARGET_FILE:capstep_lipm_walk> --vx nan)
  capstep_cli_test(example_lipm_walk_negative_duration 2 stderr
                   "^capstep_lipm_walk: --duration: '-1' is not a positive finite number"
                   $<TARGET_FILE:capstep_lipm_walk> --duration -1)
  capstep_cli_test(example_lipm_walk_unknown_option 2 stderr
                   "^capstep_lipm_walk: The following argument was not expected: --bogus"
                   $<TARGET_FILE:capstep_lipm_walk> --bogus)
  capstep_cli_test(example_lipm_walk_push_count 2 stderr "^capstep_lipm_walk: --push takes T:DVX:DVY"
                   $<TARGET_FILE:capstep_lipm_walk> --push 1:0.1)
endif()
add_subdirectory(dynamixel)
add_subdirectory(sim)
