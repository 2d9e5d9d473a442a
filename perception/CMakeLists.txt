# Images in, measurements out (OpenCV, AprilTag); triangulates and fits through registration.
vsfix_add_module(perception PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::registration)
