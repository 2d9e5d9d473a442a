# The CubeSat scenario graph (nodes + runner), shared by the vsfix tool, tests and benchmarks.
add_library(vsfix_cubesat_scenario STATIC cubesat_graph.cpp)
target_include_directories(vsfix_cubesat_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vsfix_cubesat_scenario PUBLIC vsfix::core vsfix::datasets vsfix::fixtures
                                                    vsfix::perception vsfix::servo vsfix::sim)
target_compile_options(vsfix_cubesat_scenario PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix_cubesat_scenario PRIVATE
                           VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")

# The micron vision wiring and replays as a library, so that integration tests link the same code
# as the tool.
add_library(vsfix_apps_micron STATIC micron_vision.cpp replay_micron.cpp)
target_include_directories(vsfix_apps_micron PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vsfix_apps_micron PUBLIC vsfix::core vsfix::datasets vsfix::fixtures
                                               vsfix::registration vsfix::perception vsfix::sim)
target_compile_options(vsfix_apps_micron PRIVATE -Wall -Wextra -Wpedantic)

# Statistics of the studies' reports (Boost.Math distributions, header-only).
add_library(vsfix_study_report STATIC study_report.cpp)
target_include_directories(vsfix_study_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(vsfix_study_report PRIVATE -Wall -Wextra -Wpedantic)

# The plotting scripts' runner (a child process with an argument vector, no shell), as a library
# so that its test runs the same code.
add_library(vsfix_apps_plotting STATIC plotting.cpp)
target_include_directories(vsfix_apps_plotting PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(vsfix_apps_plotting PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix_apps_plotting PRIVATE VSFIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(vsfix main.cpp dataset_commands.cpp eval_apriltag.cpp eval_stereo.cpp
                     experiment_micron.cpp experiment_registration.cpp cubesat_commands.cpp
                     replay.cpp parallel_trials.cpp)
target_link_libraries(vsfix PRIVATE vsfix_apps_micron vsfix_cubesat_scenario vsfix_study_report
                                    vsfix_apps_plotting
                                    vsfix::core
                                    vsfix::datasets vsfix::fixtures vsfix::registration
                                    vsfix::perception vsfix::sim opencv_imgcodecs opencv_imgproc
                                    CLI11::CLI11)
target_compile_options(vsfix PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix PRIVATE VSFIX_VERSION="${PROJECT_VERSION}"
                                         VSFIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                         VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
