vsfix_add_module(core
  SOURCES
    src/error.cpp
    src/transform.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
