# capstep_sim: the headless MuJoCo harness (issue 5).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_core.cmake)
if(TARGET capstep_sim_core)
  capstep_add_example(capstep_sim main.cpp)
  target_link_libraries(capstep_sim PRIVATE capstep_sim_core)
endif()
