# capstep_sim: the headless MuJoCo harness (issue 5).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_core.cmake)
if(TARGET capstep_sim_core)
  capstep_add_example(capstep_sim main.cpp)
  target_link_libraries(capstep_sim PRIVATE capstep_sim_core)
  # The command line, the program run by the `sim` tests (tests/sim/test_sim_cli.cpp); tests/ is
  # configured before examples/, so test_sim exists here.
  if(TARGET test_sim)
    target_sources(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim/test_sim_cli.cpp)
    target_compile_definitions(test_sim PRIVATE CAPSTEP_SIM_EXE="$<TARGET_FILE:capstep_sim>")
    add_dependencies(test_sim capstep_sim)
  endif()
endif()
