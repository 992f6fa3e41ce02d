include(${Catch2_DIR}/Catch.cmake)

# capstep_add_test(<name> <sources...>): one executable per component; every Catch test case is
# registered with ctest on its own. RapidCheck runs with a fixed seed under ctest so CI is
# reproducible; set RC_PARAMS yourself (e.g. "seed=42 max_success=10000") to explore.
set(CAPSTEP_RC_PARAMS "seed=20261213 max_success=500" CACHE STRING "RapidCheck parameters used under ctest")
function(capstep_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE capstep_test_main capstep_alloc_counter capstep::capstep
                        capstep_warnings)
  # --warn NoTests: a ctest entry whose name matches no test case (e.g. a name that ctest split
  # at a ';') fails instead of passing silently.
  catch_discover_tests(${name}
    TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests
    PROPERTIES ENVIRONMENT "RC_PARAMS=${CAPSTEP_RC_PARAMS}" TIMEOUT 300)
endfunction()

capstep_add_test(test_support support/test_alloc_counter.cpp)
capstep_add_test(test_scalar test_scalar.cpp)
capstep_add_test(test_lipm test_lipm.cpp)
capstep_add_test(test_cart_table test_cart_table.cpp)

# Every public header compiles on its own as C++17 with -fno-exceptions -fno-rtti and all
# warnings as errors: proves each includes what it uses and nothing needs exceptions or RTTI.
file(GLOB_RECURSE CAPSTEP_PUBLIC_HEADERS CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/capstep/*.hpp)
# The umbrella header includes every one of them.
file(READ ${PROJECT_SOURCE_DIR}/include/capstep/capstep.hpp capstep_umbrella)
set(header_check_sources)
foreach(header IN LISTS CAPSTEP_PUBLIC_HEADERS)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/include ${header})
  string(FIND "${capstep_umbrella}" "#include \"${rel}\"" at)
  if(at EQUAL -1 AND NOT rel STREQUAL "capstep/capstep.hpp")
    message(FATAL_ERROR "include/capstep/capstep.hpp does not include ${rel}")
  endif()
  string(MAKE_C_IDENTIFIER ${rel} id)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include <${rel}>\n#include <${rel}>  // include guard\n")
  list(APPEND header_check_sources ${src})
endforeach()
add_library(capstep_header_check OBJECT ${header_check_sources})
target_link_libraries(capstep_header_check PRIVATE capstep::capstep capstep_warnings)
target_compile_options(capstep_header_check PRIVATE -fno-exceptions -fno-rtti)
set_target_properties(capstep_header_check PROPERTIES CXX_STANDARD 17 CXX_EXTENSIONS OFF)

# Interpolation curves; curves_float_only.cpp proves the float path does no double math.
capstep_add_test(test_curves test_curves.cpp curves_float_only.cpp)
set_source_files_properties(curves_float_only.cpp PROPERTIES
  COMPILE_OPTIONS "-Wdouble-promotion;-Wconversion;-Wsign-conversion;-Wfloat-conversion")
# Capture-step framework (issue 3): params + reference, balance, observer, closed-loop controller.
capstep_add_test(test_capture_reference capture_step/test_reference.cpp)
capstep_add_test(test_capture_balance capture_step/test_balance.cpp)
capstep_add_test(test_capture_observer capture_step/test_observer.cpp)
capstep_add_test(test_capture_controller capture_step/test_controller.cpp)
capstep_add_test(test_capture_capturability capture_step/test_capturability.cpp)
foreach(t IN ITEMS test_capture_reference test_capture_balance test_capture_observer test_capture_controller
               test_capture_capturability)
  target_link_libraries(${t} PRIVATE capstep_pendulum_sim)
endforeach()
# Extreme finite inputs over every lipm / capture_step / curves function: finite outputs, a
# documented status; the large-T^ balance and the overflow-free forms against long double.
capstep_add_test(test_extreme_inputs test_extreme_inputs.cpp)
# Kinematics, IK, leg IK, stability (issue 4); KDL only for the cross-check test.
capstep_add_test(test_kinematics kinematics/test_kinematics.cpp)
target_include_directories(test_kinematics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)
if(orocos_kdl_FOUND)
  target_sources(test_kinematics PRIVATE kinematics/test_kinematics_kdl.cpp)
  target_include_directories(test_kinematics PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(test_kinematics PRIVATE ${orocos_kdl_LIBRARIES})
endif()
capstep_add_test(test_leg kinematics/test_leg.cpp)
target_include_directories(test_leg PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)
capstep_add_test(test_leg_ik_stretch kinematics/test_leg_ik_stretch.cpp)
target_include_directories(test_leg_ik_stretch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)
# The IK tests: one binary, split by concern into units that build in parallel. Each solver type
# is instantiated once, in its own generated unit (the list of CAPSTEP_TEST_IK_SOLVERS in
# kinematics/ik_test_support.hpp, where the test units declare them extern).
set(ik_instance_sources)
foreach(solver IN ITEMS "float, 6, 8, 4, 12" "double, 6, 8, 4, 12" "float, 6, 8, 4, 6" "double, 6, 8, 4, 6"
                        "float, 7, 9, 4, 12" "double, 7, 9, 4, 12" "float, 12, 15, 4, 12" "double, 12, 15, 4, 12")
  string(MAKE_C_IDENTIFIER "${solver}" id)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/ik_instances/ik_instance_${id}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT
       "#include \"ik_test_support.hpp\"\ntemplate class capstep::ik::IkSolver<${solver}>;\n")
  list(APPEND ik_instance_sources ${src})
endforeach()
capstep_add_test(test_ik kinematics/test_ik_dls.cpp kinematics/test_ik_leg.cpp
                 kinematics/test_ik_hierarchy.cpp kinematics/test_ik_stretched.cpp
                 kinematics/test_ik_limits.cpp kinematics/test_ik_biped.cpp kinematics/svd_oracle.cpp
                 ${ik_instance_sources})
target_include_directories(test_ik PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)
# Strict priority of the numeric IK (pose + posture + limits on the README body), double only.
capstep_add_test(test_ik_priority kinematics/test_ik_priority.cpp)
target_include_directories(test_ik_priority PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)
# Two 12-joint solves per property case: Eigen at -O0 would take minutes for ctest's 500 cases.
set_source_files_properties(kinematics/test_ik_priority.cpp PROPERTIES COMPILE_OPTIONS "-O2")
capstep_add_test(test_stability kinematics/test_stability.cpp)
target_include_directories(test_stability PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/kinematics)

# The MuJoCo simulation harness (examples/sim), label `sim`; only with libmujoco-dev installed.
include(${PROJECT_SOURCE_DIR}/examples/sim/sim_core.cmake)
if(TARGET capstep_sim_core)
  add_executable(test_sim sim/test_sim.cpp sim/test_sim_walker.cpp)
  target_link_libraries(test_sim PRIVATE capstep_test_main capstep_alloc_counter capstep_sim_core
                        capstep_warnings)
  catch_discover_tests(test_sim TEST_PREFIX "test_sim: " EXTRA_ARGS --warn NoTests
    PROPERTIES ENVIRONMENT "RC_PARAMS=${CAPSTEP_RC_PARAMS}" TIMEOUT 300 LABELS sim)
endif()

# The walker and its parts: command limits, state machine, servo correction, motion generator,
# the stages, the walker, the parameter derivation (the walker compiled once, CMakeLists.txt).
capstep_add_test(test_gait gait/test_gait.cpp gait/test_motion.cpp gait/test_walker.cpp gait/test_darwin_op.cpp
                 gait/test_derive_params.cpp gait/test_gravity_feedforward.cpp gait/test_stages.cpp)
target_link_libraries(test_gait PRIVATE capstep_walker_instances)
# The walker without the numeric leg IK (a firmware build switch): its own binary, since the
# switch changes the walker's layout and test_gait links instances compiled without it.
capstep_add_test(test_closed_form_only gait/test_closed_form_only.cpp)
target_compile_definitions(test_closed_form_only PRIVATE CAPSTEP_NO_NUMERIC_LEG_IK)
# The robot description: servo <-> canonical joint space, the body it builds, the leg geometry check.
capstep_add_test(test_robot robot/test_description.cpp robot/test_leg_axes.cpp robot/test_leg_chain.cpp
                 robot/test_solve_3x3.cpp)
target_link_libraries(test_robot PRIVATE capstep_walker_instances)
