# capstep_sim: the headless MuJoCo harness (issue 5).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_core.cmake)
if(TARGET capstep_sim_core AND CAPSTEP_TOOL_DEPS)
  capstep_add_example(capstep_sim main.cpp metrics_json.cpp scenario.cpp)
  target_link_libraries(capstep_sim PRIVATE capstep_sim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
  # The command line, the program run by the `sim` tests (tests/sim/test_sim_cli.cpp); tests/ is
  # configured before examples/, so test_sim exists here.
  if(TARGET test_sim)
    target_sources(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim/test_sim_cli.cpp
                                    ${CMAKE_CURRENT_SOURCE_DIR}/metrics_json.cpp)
    target_link_libraries(test_sim PRIVATE nlohmann_json::nlohmann_json)
    target_compile_definitions(test_sim PRIVATE CAPSTEP_SIM_EXE="$<TARGET_FILE:capstep_sim>")
    add_dependencies(test_sim capstep_sim)
  endif()
  if(CAPSTEP_BUILD_TESTS)
    set(sim $<TARGET_FILE:capstep_sim>)
    capstep_json_test(example_sim_json "\"${sim}\" --schedule 0:0:0:0,0.5:0.1:0:0 --duration 1 --json"
                      /fell:boolean "/time_to_fall:number|null" /distance_x:number /distance_y:number
                      /mean_vx:number /mean_vy:number /mean_vyaw:number /source:string /simulated_s:number
                      /wall_s:number /realtime_factor:number /com_height_mean:number /com_height_min:number
                      /com_height_max:number /saturation:number /foot_slip:number /tracking_rms:number
                      /footsteps:integer /command_clamped:boolean /command_clamps:array /segments:array
                      /segments/1/start:number /segments/1/end:number /segments/1/vx:number
                      /segments/1/vy:number /segments/1/vyaw:number /segments/1/command_clamped:boolean
                      /segments/1/measured_from:number "/segments/1/measured_s:number|null"
                      "/segments/1/mean_vx:number|null" "/segments/1/mean_vy:number|null"
                      "/segments/1/mean_vyaw:number|null")
    capstep_json_test(example_sim_clamp_json "\"${sim}\" --vy 0.08 --duration 0.5 --json" /command_clamped:boolean
                      /command_clamps/0/start:number /command_clamps/0/component:string
                      /command_clamps/0/commanded:number /command_clamps/0/used:number
                      /command_clamps/0/limit:string)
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
