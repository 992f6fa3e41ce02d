# capstep_sim_core: the MuJoCo simulation harness (examples/sim), shared by the capstep_sim program
# and the `sim` tests. Defined once, from whichever of examples/ and tests/ includes this first.
# Debian's mujocoConfig.cmake names a qhull include directory the package does not ship, which
# CMake rejects, so the library is found directly.
include_guard(GLOBAL)
find_path(CAPSTEP_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(CAPSTEP_MUJOCO_LIBRARY mujoco)
# The animation (--gif) is written with giflib (Debian libgif-dev; CMake's FindGIF).
find_package(GIF 5 QUIET)
if(CAPSTEP_MUJOCO_INCLUDE_DIR AND CAPSTEP_MUJOCO_LIBRARY AND TARGET GIF::GIF)
  set(CAPSTEP_HAVE_MUJOCO ON)
  add_library(capstep_sim_core STATIC
    ${CMAKE_CURRENT_LIST_DIR}/robot.cpp
    ${CMAKE_CURRENT_LIST_DIR}/joint_sources.cpp
    ${CMAKE_CURRENT_LIST_DIR}/simulation.cpp
    ${CMAKE_CURRENT_LIST_DIR}/outputs.cpp
    ${CMAKE_CURRENT_LIST_DIR}/canvas.cpp
    ${CMAKE_CURRENT_LIST_DIR}/gif_writer.cpp
    ${CMAKE_CURRENT_LIST_DIR}/walker_source.cpp)
  target_include_directories(capstep_sim_core PUBLIC ${CMAKE_CURRENT_LIST_DIR} ${CAPSTEP_MUJOCO_INCLUDE_DIR})
  target_link_libraries(capstep_sim_core PUBLIC capstep::capstep capstep_walker_instances ${CAPSTEP_MUJOCO_LIBRARY}
                        PRIVATE GIF::GIF capstep_warnings)
  # The tests count allocations with Eigen's run-time check armed: compile the harness the same way.
  target_compile_definitions(capstep_sim_core PUBLIC EIGEN_RUNTIME_NO_MALLOC
    CAPSTEP_SIM_MODEL_DIR="${CMAKE_CURRENT_LIST_DIR}/models")
else()
  set(CAPSTEP_HAVE_MUJOCO OFF)
  if(NOT (CAPSTEP_MUJOCO_INCLUDE_DIR AND CAPSTEP_MUJOCO_LIBRARY))
    message(STATUS "capstep: libmujoco-dev not found, the simulation (capstep_sim, sim tests) is skipped")
  else()
    message(STATUS "capstep: giflib not found (libgif-dev), the simulation (capstep_sim, sim tests) is skipped")
  endif()
endif()
