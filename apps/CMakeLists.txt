add_executable(vsfix main.cpp dataset_commands.cpp eval_apriltag.cpp eval_stereo.cpp experiment_micron.cpp
                     experiment_registration.cpp micron_vision.cpp plotting.cpp replay.cpp
                     replay_micron.cpp)
target_link_libraries(vsfix PRIVATE vsfix::core vsfix::datasets vsfix::fixtures vsfix::registration
                                    vsfix::perception vsfix::sim opencv_imgcodecs opencv_imgproc
                                    CLI11::CLI11)
target_compile_options(vsfix PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix PRIVATE VSFIX_VERSION="${PROJECT_VERSION}"
                                         VSFIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                         VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
