# The vsfix command line: parses flags, calls a study (studies/) or a library, prints. The
# commands are a library so that tests can run them as the tool does.
add_library(vsfix_apps_commands STATIC
  cubesat_commands.cpp cubesat_replay.cpp dataset_commands.cpp eval_apriltag.cpp eval_stereo.cpp
  calibrate_command.cpp calibrate_hand_eye.cpp design_command.cpp experiment_arbitration.cpp experiment_cubesat.cpp experiment_hydraulic.cpp
  experiment_passivity.cpp experiment_shard.cpp experiment_shard_cubesat.cpp experiment_shard_micron.cpp experiment_shard_hydraulic.cpp experiment_taskboard.cpp experiment_micron.cpp experiment_registration.cpp keys_command.cpp
  hydraulic_run_replay.cpp taskboard_run_replay.cpp micron_run.cpp calibrate_micron.cpp replay.cpp run.cpp live_report.cpp cubesat_split_command.cpp
  replay_micron.cpp stop_signal.cpp)
target_include_directories(vsfix_apps_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vsfix_apps_commands PUBLIC vsfix::studies vsfix::core vsfix::datasets
                                                 vsfix::fixtures vsfix::registration
                                                 vsfix::perception vsfix::sim vsfix::cad vsfix::transport
                                          PRIVATE opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
target_compile_options(vsfix_apps_commands PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix_apps_commands PRIVATE
                           VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")

add_executable(vsfix main.cpp cli_commands.cpp)
target_link_libraries(vsfix PRIVATE vsfix_apps_commands vsfix::core CLI11::CLI11)
target_compile_options(vsfix PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix PRIVATE VSFIX_VERSION="${PROJECT_VERSION}")
