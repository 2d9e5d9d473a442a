vsfix_add_module(datasets
  SOURCES
    src/placeholder_build.cpp
  PUBLIC_DEPS vsfix::core
  PRIVATE_DEPS opencv_imgcodecs yaml-cpp)
