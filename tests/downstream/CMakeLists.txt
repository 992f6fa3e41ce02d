# A user's project: finds the installed capstep package and builds like firmware would.
cmake_minimum_required(VERSION 3.16)
project(capstep_downstream LANGUAGES CXX)
find_package(capstep 0.1 REQUIRED)
add_executable(capstep_downstream main.cpp walker_instances.cpp)
# The walker compiled once (walker_instances.cpp), declared extern everywhere else.
target_compile_definitions(capstep_downstream PRIVATE CAPSTEP_EXTERN_TEMPLATES)
target_link_libraries(capstep_downstream PRIVATE capstep::capstep)
target_compile_options(capstep_downstream PRIVATE
  -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror)
