# Teleoperation coupling, ViSP servo laws, time synchronisation, rate transitions, estimation.
vsfix_add_module(servo
  SOURCES src/kalman.cpp src/robot_state_buffer.cpp src/teleoperation.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures)
