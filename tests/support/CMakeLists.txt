# capstep_alloc_counter: replaces the global operator new/delete and (on GNU ld) wraps
# malloc/calloc/realloc so a test or benchmark can count every heap allocation made by a block.
# An OBJECT library, so the replacement operators are linked even where no symbol pulls them.
add_library(capstep_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(capstep_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(capstep_alloc_counter PUBLIC capstep::capstep PRIVATE capstep_warnings)
# Eigen checks its own heap use at run time inside a NoAllocationScope (EIGEN_RUNTIME_NO_MALLOC).
target_compile_definitions(capstep_alloc_counter PUBLIC EIGEN_RUNTIME_NO_MALLOC)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  # Calls to malloc from capstep's (header) code compiled into the executable go through
  # __wrap_malloc; the replacement operator new counts C++ allocations from anywhere.
  target_link_options(capstep_alloc_counter INTERFACE
    "LINKER:--wrap=malloc" "LINKER:--wrap=calloc" "LINKER:--wrap=realloc")
  target_compile_definitions(capstep_alloc_counter PUBLIC CAPSTEP_COUNTS_MALLOC=1)
endif()

if(CAPSTEP_BUILD_TESTS)
  # Catch2 was found at the top level. RapidCheck is optional: without it each unit builds its
  # deterministic cases only (the properties sit under CAPSTEP_HAVE_RAPIDCHECK, generators.hpp).
  find_package(rapidcheck QUIET)
  # Catch2's main is compiled once and shared by every test executable.
  add_library(capstep_test_main OBJECT test_main.cpp)
  target_link_libraries(capstep_test_main PUBLIC Catch2::Catch2 capstep::capstep PRIVATE capstep_warnings)
  if(rapidcheck_FOUND)
    target_link_libraries(capstep_test_main PUBLIC rapidcheck)
    target_compile_definitions(capstep_test_main PUBLIC CAPSTEP_HAVE_RAPIDCHECK)
  else()
    message(STATUS "capstep: RapidCheck not found (Debian: librapidcheck-dev): property tests skipped")
  endif()
  target_include_directories(capstep_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  # Catch2's own main instantiates libstdc++'s <regex>, where GCC 12 with sanitizers and -O2
  # reports a known false -Wmaybe-uninitialized inside std::function (not capstep code).
  target_compile_options(capstep_test_main PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
