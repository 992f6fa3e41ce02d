# One executable, capstep_bench; each component adds its bench_*.cpp here. Google Benchmark and
# KDL were looked for at the top level.
add_executable(capstep_bench
  bench_lipm.cpp
  bench_capture_step.cpp)
target_link_libraries(capstep_bench PRIVATE capstep::capstep capstep_alloc_counter
                      benchmark::benchmark_main capstep_warnings)
target_include_directories(capstep_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/tests/kinematics ${PROJECT_SOURCE_DIR}/tests/support)
# Kinematics and IK side by side with KDL on the identical chain.
if(orocos_kdl_FOUND)
  target_sources(capstep_bench PRIVATE bench_kinematics.cpp)
  target_include_directories(capstep_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(capstep_bench PRIVATE ${orocos_kdl_LIBRARIES})
endif()

# Interpolation curves.
target_sources(capstep_bench PRIVATE bench_curves.cpp)

# The walker: per-cycle update and motion generator (the walker compiled once, CMakeLists.txt).
target_sources(capstep_bench PRIVATE bench_walker.cpp)
target_link_libraries(capstep_bench PRIVATE capstep_walker_instances capstep_pendulum_sim)
