vsfix_add_module(datasets
  SOURCES
    src/text.cpp
    src/png_header.cpp
    src/posix_file.cpp
    src/info_yaml.cpp
    src/tables.cpp
    src/validate.cpp
    src/prefetch.cpp
    src/reader.cpp
    src/writer.cpp
    src/summary.cpp
    src/visp_apriltag.cpp
  PUBLIC_DEPS vsfix::core
  PRIVATE_DEPS opencv_imgcodecs yaml-cpp)
