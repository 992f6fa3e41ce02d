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
add_subdirectory(dynamixel)
add_subdirectory(sim)
