find_package(benchmark 1.7 REQUIRED)
# One executable, capstep_bench; each component adds its bench_*.cpp here.
add_executable(capstep_bench
  bench_lipm.cpp
  bench_capture_step.cpp)
target_link_libraries(capstep_bench PRIVATE capstep::capstep capstep_alloc_counter
                      benchmark::benchmark_main capstep_warnings)
target_include_directories(capstep_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Interpolation curves.
target_sources(capstep_bench PRIVATE bench_curves.cpp)

# The walker (issue 5): per-cycle update and motion generator.
target_sources(capstep_bench PRIVATE bench_walker.cpp)
