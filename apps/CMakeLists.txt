add_executable(vsfix main.cpp dataset_commands.cpp eval_stereo.cpp)
target_link_libraries(vsfix PRIVATE vsfix::core vsfix::datasets vsfix::perception
                      opencv_imgcodecs opencv_imgproc CLI11::CLI11)
target_compile_options(vsfix PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(vsfix PRIVATE VSFIX_VERSION="${PROJECT_VERSION}")
