vsfix_add_module(core
  SOURCES
    src/config.cpp
    src/error.cpp
    src/file_io.cpp
    src/graph.cpp
    src/live.cpp
    src/replay.cpp
    src/report.cpp
    src/schema.cpp
    src/transform.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core Threads::Threads
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
