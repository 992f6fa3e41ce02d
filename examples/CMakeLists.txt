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
capstep_add_example(capstep_lipm_walk 02_lipm_walk/main.cpp)
target_link_libraries(capstep_lipm_walk PRIVATE capstep_pendulum_sim)
if(CAPSTEP_BUILD_TESTS)
  # The example's command line and JSON (README "capstep_lipm_walk").
  add_test(NAME example_lipm_walk_push_recovered
           COMMAND capstep_lipm_walk --vx 0.2 --vy -0.03 --push 3:0.3:0.1)
  set_tests_properties(example_lipm_walk_push_recovered PROPERTIES
    PASS_REGULAR_EXPRESSION "^\\{\"fell\":false,\"mean_vx\":0\\.2,\"mean_vy\":-0\\.03,\"steps\":[0-9]+,\"recovered\":true,\"steps_to_recover\":[1-6]\\}")
  add_test(NAME example_lipm_walk_balance_off_falls
           COMMAND capstep_lipm_walk --push 3:0.3:0.1 --balance off)
  set_tests_properties(example_lipm_walk_balance_off_falls PROPERTIES
    PASS_REGULAR_EXPRESSION "^\\{\"fell\":true,.*\"recovered\":false,\"steps_to_recover\":null\\}")
  add_test(NAME example_lipm_walk_bad_arguments COMMAND capstep_lipm_walk --rate x)
  set_tests_properties(example_lipm_walk_bad_arguments PROPERTIES WILL_FAIL TRUE)
endif()
add_subdirectory(dynamixel)
add_subdirectory(sim)
