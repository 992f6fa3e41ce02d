# capstep_sim: the headless MuJoCo harness (issue 5).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_core.cmake)
if(TARGET capstep_sim_core AND TARGET CLI11::CLI11)
  capstep_add_example(capstep_sim main.cpp)
  target_link_libraries(capstep_sim PRIVATE capstep_sim_core CLI11::CLI11)
  # The command line, the program run by the `sim` tests (tests/sim/test_sim_cli.cpp); tests/ is
  # configured before examples/, so test_sim exists here.
  if(TARGET test_sim)
    target_sources(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim/test_sim_cli.cpp)
    target_compile_definitions(test_sim PRIVATE CAPSTEP_SIM_EXE="$<TARGET_FILE:capstep_sim>")
    add_dependencies(test_sim capstep_sim)
  endif()
  if(CAPSTEP_BUILD_TESTS)
    set(sim $<TARGET_FILE:capstep_sim>)
    capstep_cli_test(example_sim_help 0 stdout "^usage: capstep_sim" ${sim} --help)
    capstep_cli_test(example_sim_nan 2 stderr "^capstep_sim: --vx: 'nan' is not a finite number" ${sim} --vx nan)
    capstep_cli_test(example_sim_negative_duration 2 stderr
                     "^capstep_sim: --duration: '-1' is not a positive finite number" ${sim} --duration -1)
    capstep_cli_test(example_sim_11_leg_joints 2 stderr
                     "^capstep_sim: --leg-joints takes 12 joint names \\(space- or comma-separated\\), got 11"
                     ${sim} --leg-joints a,b,c,d,e,f,g,h,i,j,k --json)
    capstep_cli_test(example_sim_unknown_option 2 stderr
                     "^capstep_sim: The following argument was not expected: --bogus" ${sim} --bogus)
  endif()
endif()
