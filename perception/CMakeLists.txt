# Images in, measurements out (OpenCV, AprilTag); triangulates and fits through registration.
vsfix_add_module(perception
  SOURCES src/stereo.cpp src/stereo_eval.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::registration opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d opencv_ximgproc)
